"""The finished confounded validations read back from their folders and scored together, by method
version and split (validation/log.csv), each rate with its exact 95 % interval."""
import json
from pathlib import Path

from inverse.numbers import blind_scores as dsc
from inverse.numbers.confounded_scores import counts_of, score
from inverse.pages.confounded_tables import pooled_markdown
from materials.errors import ConfigError
from postprocess.results_io import results_root, write_result


def pooled(root=None, log=None):
    """The scores over every finished validation (a seed folder with its scores.json), the records
    of the seeds of one method version and split (test or development, from the validation log;
    development where the log has no row for it) together, each rate with its 95 % Clopper-Pearson
    interval: one seed's few revealable records cannot tell a top-1 of 0.9 from 0.6, and records
    of different methods are never pooled. -> {seeds, groups} (also written beside the seed
    folders as pooled.json and pooled.md). log: the log's rows (validation/log.csv if None)."""
    from inverse import validation_log
    if log is None:   # the package's own log: each row's method version checked against its commit; its page rewritten
        log = validation_log.read()
        validation_log.write_page(log)
    split_of = {(int(r["seed"]), r["method_version"]): r["split"] for r in log}
    root = Path(root or results_root() / "confounded-validation")
    done = sorted(int(p.name) for p in root.glob("*") if p.name.isdigit() and (p / "scores.json").exists())
    if not done:
        raise ConfigError(root, "<SEED>/scores.json", "written by a finished make validate-confounded SEED=<int> N=<int> "
                          "(validation/scores.md, the log's scores, is rewritten all the same)")
    groups, seeds = {}, []
    for seed in done:
        d = root / str(seed)
        k, r = read_result(d / "answers" / "key.json"), read_result(d / "results.json")
        sc, scores_file = score(k, r), read_result(d / "scores.json")
        version = scores_file.get("method_version")
        split = split_of.get((seed, version), "development")
        g = groups.setdefault((version or "not recorded", split), {"key": [], "results": {}, "seeds": []})
        g["key"], g["results"], g["seeds"] = g["key"] + k, {**g["results"], **r}, g["seeds"] + [seed]
        seeds.append({"seed": seed, "code": scores_file.get("code"), "method_version": version, "split": split, "cases": len(k),
                      **counts_of(sc), "records": [{"name": a["name"], "kind": a["kind"], "effect": a.get("effect"),
                                                   "magnitude": a.get("magnitude"), "revealable": a.get("revealable", False),
                                                   "verdict": r[a["name"]]["verdict"], "found": r[a["name"]]["effect"]}
                                                  for a in k]})
    out = {"seeds": seeds, "cases": sum(s["cases"] for s in seeds), "groups": [
        {"method_version": v, "split": sp, "seeds": g["seeds"], "cases": len(g["key"]),
         "pooled": {q: {"k": k, "n": n, "rate": k / n if n else None, "interval_95": dsc.binomial_interval(k, n)}
                    for q, (k, n) in counts_of(score(g["key"], g["results"])).items()}}
        for (v, sp), g in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] != "test"))]}
    write_result(root / "pooled.json", out)
    write_result(root / "pooled.md", pooled_markdown(out))
    return out


def read_result(path):
    """A result file written by the validation (NaN where a refused record has no factors), or a
    ConfigError naming it."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(path, "<file>", f"a readable result of make validate-confounded ({e.__class__.__name__}: {e})") from None
