"""The validation log (validation/log.csv): one row per finished validation, with the method
version it ran, whether its seed is a test or a development seed for that version, and its scores
as k of n. make validate-confounded appends its row; make validate-confounded-pooled reads it.
A seed is a test seed of a method version when the version was committed before the seed was
drawn (the working tree's version is HEAD's) and the seed appears under no earlier version: a seed
whose records were read under one version has shaped what came after it."""
import csv
from pathlib import Path

from inverse import method_version as mv
from materials.errors import ConfigError
from postprocess.results_io import ROOT, write_atomic

LOG = ROOT / "validation" / "log.csv"
PAGE = "scores.md"   # beside the log: its rows pooled, the validation's result
COLUMNS = ("date", "command", "method_version", "commit", "seed", "split", "records", "revealable",
           "top1_k", "top1_n", "null_attributed_k", "null_n", "parameter_only_attributed_k", "parameter_only_n",
           "blamed_on_another_k", "effect_records", "factor_coverage_k", "factor_coverage_n",
           "magnitude_coverage_k", "magnitude_coverage_n", "wall_s")
SPLITS = ("test", "development")
COUNTS = {"top1": ("top1_k", "top1_n"), "null_attributed": ("null_attributed_k", "null_n"),
          "parameter_only_attributed": ("parameter_only_attributed_k", "parameter_only_n"),
          "effect_misattributed": ("blamed_on_another_k", "effect_records"),
          "parameter_coverage": ("factor_coverage_k", "factor_coverage_n"),
          "magnitude_coverage": ("magnitude_coverage_k", "magnitude_coverage_n")}


def read(path=LOG, check_history=True):
    """The log's rows, each checked: its columns, its split, its counts (integers, k <= n) and, with
    check_history, that its method version is that of its commit. A bad row is a ConfigError
    naming the file, the row and the field."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) != COLUMNS:
            raise ConfigError(path, "(header)", f"the columns {', '.join(COLUMNS)}", reader.fieldnames)
        rows = list(reader)
    for j, r in enumerate(rows, start=2):   # line 1 is the header
        where = f"row {j}"
        if r["split"] not in SPLITS:
            raise ConfigError(path, f"{where}: split", f"one of {SPLITS}", r["split"])
        for a, b in COUNTS.values():
            try:
                k, n = int(r[a]), int(r[b])
            except (TypeError, ValueError):
                raise ConfigError(path, f"{where}: {a}", "an integer count", r[a]) from None
            if not 0 <= k <= n:
                raise ConfigError(path, f"{where}: {a}", f"a count in [0, {b} = {n}]", k)
        if check_history and mv.at_commit(r["commit"]) != r["method_version"]:
            raise ConfigError(path, f"{where}: method_version", f"the method version of commit {r['commit']} "
                              f"({mv.at_commit(r['commit']) or 'no such commit with the method files'})",
                              r["method_version"])
    return rows


# The confounded validation's seeds below this were drawn and read while its rules were written,
# before this log kept them: development seeds under every version
SEEDS_READ_BEFORE_THE_LOG = 20


def split_for(seed, version, committed, rows):
    """'test' where `version` is committed and the seed appears under no other version (nor before
    the log), else 'development'."""
    seen_elsewhere = int(seed) < SEEDS_READ_BEFORE_THE_LOG or \
        any(int(r["seed"]) == int(seed) and r["method_version"] != version for r in rows)
    return "test" if committed and not seen_elsewhere else "development"


def row_of(counts, seed, version, commit, split, command, date, records, revealable, wall_s):
    """A log row from a validation's counts ({score: (k, n)}, confounded_scores.counts_of)."""
    r = {"date": date, "command": command, "method_version": version, "commit": commit, "seed": seed, "split": split,
         "records": records, "revealable": revealable, "wall_s": f"{wall_s:.0f}"}
    for q, (a, b) in COUNTS.items():
        r[a], r[b] = counts[q]
    return r


def append(row, path=LOG):
    """The log with one more row (written whole, atomically), and its page of scores beside it."""
    import io
    path = Path(path)
    rows = read(path, check_history=False) + [row]
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_atomic(path, buf.getvalue())
    write_page(rows, path.with_name(PAGE))


def pooled_rows(rows):
    """The log's rows summed by (method version, split): seeds, records, revealable records and
    each score's k and n."""
    groups = {}
    for r in rows:
        g = groups.setdefault((r["method_version"], r["split"]),
                              {"seeds": [], "records": 0, "revealable": 0, **{q: [0, 0] for q in COUNTS}})
        g["seeds"].append(int(r["seed"]))
        g["records"] += int(r["records"])
        g["revealable"] += int(r["revealable"])
        for q, (a, b) in COUNTS.items():
            g[q][0] += int(r[a])
            g[q][1] += int(r[b])
    return groups


def page(rows, current):
    """The log's scores by method version and split, each k of n with its Clopper-Pearson 95 %
    interval; `current` is the method version of the tree that writes it."""
    from inverse.numbers.blind_scores import binomial_interval
    from inverse.pages.confounded_tables import SCORE_LABELS
    groups = pooled_rows(rows)
    mine = [g for (v, sp), g in groups.items() if v == current and sp == "test"]
    lines = ["# The confounded validation's scores", "",
             f"Pooled from `log.csv` by `make validate-confounded-pooled` (and by every finished `make validate-confounded`). "
             f"The method version of the tree that wrote it: `{current}`; the scores of its test seeds are the validation's "
             "result" + (f" (test seeds: {', '.join(map(str, mine[0]['seeds']))}; revealable effect records: "
                         f"{mine[0]['revealable']})." if mine else
                         ": none yet (draw one: `make validate-confounded SEED=<int >= 100> N=6`)."), ""]
    for (v, sp), g in sorted(groups.items(), key=lambda kv: (kv[0][0] != current, kv[0][0], kv[0][1] != "test")):
        lines += [f"## Method version `{v}`, {sp} seeds {', '.join(map(str, g['seeds']))}"
                  + (" (this tree's)" if v == current else ""), "",
                  f"Records: {g['records']}; revealable effect records: {g['revealable']}.", "",
                  "| score | k of n | rate | 95 % interval | target |", "|---|---|---|---|---|"]
        for q in (q for q in SCORE_LABELS if q in COUNTS):   # the pooled table's order: a "..." row follows its own
            (label, target), (k, n) = SCORE_LABELS[q], g[q]
            lo, hi = binomial_interval(k, n)
            lines.append(f"| {label} | {k} of {n} | {k / n:.2f} | {lo:.2f} - {hi:.2f} | {target} |" if n else
                         f"| {label} | 0 of 0 | - | - | {target} |")
        lines.append("")
    return "\n".join(lines)


def write_page(rows, path=LOG.with_name(PAGE)):
    write_atomic(path, page(rows, mv.method_version()))
