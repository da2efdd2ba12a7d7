"""Scores of a blind validation from its answer key (with each case's revealability, judged by
the data alone) and the diagnosis' verdicts: every way to be wrong is counted (pure numpy).

Right answers: a revealable library effect attributed to itself; a revealable out-of-library
effect "unexplained"; anything the data cannot reveal (and every null case) "no gap". A rate's
interval is the binomial's exact one (SciPy's beta quantiles)."""
from collections import Counter

import numpy as np
from scipy import stats

from inverse.numbers.joined import components


def binomial_interval(k, n, level=0.95):
    """Clopper-Pearson interval of a rate k of n ([0, 1] for n = 0): exact, never narrower than the data allow."""
    a = 1.0 - level
    lo = float(stats.beta.ppf(a / 2, k, n - k + 1)) if k > 0 else 0.0
    hi = float(stats.beta.ppf(1 - a / 2, k + 1, n - k)) if k < n else 1.0
    return [lo, hi]


def truth_label(k):
    if k["kind"] == "null":
        return "null"
    name = k["effect"] if k["kind"] == "library" else f"out-of-library: {k['effect']}"
    return name if k["revealable"] else f"{name} (not revealable)"


def verdict_label(v):
    return f"attributed: {v['effect']}" if v["verdict"] == "attributed" else v["verdict"]


def right(k, v):
    if not k["revealable"]:
        return v["verdict"] == "no gap"
    if k["kind"] == "library":
        return v["verdict"] == "attributed" and v["effect"] == k["effect"]
    return v["verdict"] == "unexplained"


def score(key, verdicts):
    v = lambda k: verdicts[k["name"]]  # noqa: E731
    lib_rev = [k for k in key if k["kind"] == "library" and k["revealable"]]
    ool = [k for k in key if k["kind"] == "out_of_library"]
    ool_rev = [k for k in ool if k["revealable"]]
    revealable = [k for k in key if k["revealable"]]
    hits = [k for k in lib_rev if v(k)["verdict"] == "attributed" and v(k)["effect"] == k["effect"]]
    alike = [k for k in lib_rev if v(k)["verdict"] == "attributed" and k["effect"] in [v(k)["effect"], *(v(k).get("alike") or [])]]
    mag_err = [abs(v(k)["magnitude"] - k["magnitude"]) / k["magnitude"] for k in hits if k["magnitude"] > 0]
    mag_in = [v(k)["magnitude_interval"][0] <= k["magnitude"] <= v(k)["magnitude_interval"][1]
              for k in hits if v(k).get("magnitude_interval")]
    gapped = [k for k in key if v(k)["verdict"] == "attributed" and "shrink" in v(k)]   # a gap and an effect rerun
    shrinks = {m: [v(k)[m] for k in gapped if m in v(k)] for m in ("shrink", "shrink_squared", "shrink_raw")}
    confusion = Counter((truth_label(k), verdict_label(v(k))) for k in key)
    power = {}
    for k in key:
        if k["kind"] == "library":
            power.setdefault(k["effect"], []).append({"magnitude": k["magnitude"], "revealable": k["revealable"],
                                                      "gap_found": v(k)["verdict"] != "no gap", "right": right(k, v(k))})
    for rows in power.values():
        rows.sort(key=lambda r: r["magnitude"])
    return {"cases": len(key), "library_cases": sum(k["kind"] == "library" for k in key),
            "revealable_library_cases": len(lib_rev), "null_cases": sum(k["kind"] == "null" for k in key),
            "out_of_library_cases": len(ool), "revealable_out_of_library_cases": len(ool_rev),
            "top1_accuracy": len(hits) / len(lib_rev) if lib_rev else float("nan"), "top1_hits": len(hits),
            "attributed_or_alike": len(alike),   # the truth attributed, or named beside it as one the data cannot tell apart
            "missed_gaps": sum(v(k)["verdict"] == "no gap" for k in revealable),
            "missed_gap_rate": (sum(v(k)["verdict"] == "no gap" for k in revealable) / len(revealable)
                                if revealable else float("nan")),
            "false_gaps": sum(v(k)["verdict"] != "no gap" for k in key if not k["revealable"]),
            "null_false_attributions": sum(v(k)["verdict"] == "attributed" for k in key if k["kind"] == "null"),
            "out_of_library_false_attributions": sum(v(k)["verdict"] == "attributed" for k in ool),
            "out_of_library_unexplained_fraction": (sum(v(k)["verdict"] == "unexplained" for k in ool_rev) / len(ool_rev)
                                                    if ool_rev else float("nan")),
            "right_fraction": sum(right(k, v(k)) for k in key) / len(key) if key else float("nan"),
            "magnitude_rel_error_median": float(np.median(mag_err)) if mag_err else float("nan"),
            "magnitude_coverage": float(np.mean(mag_in)) if mag_in else float("nan"),   # true u inside its 95 % interval
            "confusion": [{"truth": t, "verdict": w, "cases": c} for (t, w), c in sorted(confusion.items())],
            "detection_power": power,
            **{f"median_{m}": float(np.median(x)) if x else float("nan") for m, x in shrinks.items()}}


def of_n(k, n):
    """' (k of n, 95 % interval lo - hi)', or '' where k is not scored."""
    if k is None or not n:
        return ""
    lo, hi = binomial_interval(k, n)
    return f" ({k} of {n}, 95 % {lo:.2f} - {hi:.2f})"


def emulated_rows(e, f):
    """The rule's top-1 beside its ceiling on emulated records (runs.blind.rule_ceiling), if scored."""
    if not e:
        return []
    return [f"| ... the rule's top-1 on emulated records ({e['revealable']} revealable, noise {e['noise_rel']:.2f}) "
            f"| {f(e['top1'])} | - |",
            f"| ... the best any rule reading these regimes reaches there (Bayes ceiling) | {f(e['top1_ceiling'])} | "
            "above the top-1 target, or the target needs other regimes |"]


def scores_markdown(s):
    f = lambda x: "" if x is None else f"{x:.2f}"  # noqa: E731
    lines = [f"# Blind validation, SEED={s['seed']} ({s['cases']} cases, {s['specimen']['radius_mm']:g} mm disks, "
             f"{s['wall_time_s'] / 60:.1f} min)", "",
             f"Compared regimes: {', '.join(s['features'])}. Every effect drawn over its whole range; whether a case "
             "could be revealed is judged from the data (its noise-free features against the record's limits).", "",
             "| score | value | target |", "|---|---|---|",
             f"| top-1 accuracy (revealable library cases: {s['revealable_library_cases']}) | {f(s['top1_accuracy'])}"
             f"{of_n(s.get('top1_hits'), s['revealable_library_cases'])} | >= 0.8 |",
             *([f"| ... the truth attributed or named among alike | {s['attributed_or_alike']}"
                f"{of_n(s['attributed_or_alike'], s['revealable_library_cases'])} | - |"] if "attributed_or_alike" in s else []),
             *emulated_rows(s.get("emulated"), f),
             f"| missed gaps (revealable cases answered no gap) | {s['missed_gaps']} | <= 1 in 10 |",
             f"| false gaps (unrevealable or null cases with a gap) | {s['false_gaps']} | - |",
             f"| null cases attributed | {s['null_false_attributions']} of {s['null_cases']} | 0 |",
             f"| out-of-library cases attributed | {s['out_of_library_false_attributions']} of "
             f"{s['out_of_library_cases']} | 0 |",
             f"| revealable out-of-library cases answered unexplained | {f(s['out_of_library_unexplained_fraction'])} "
             f"({s['revealable_out_of_library_cases']} cases) | >= 0.8 |",
             f"| median shrink on held-out seeds (attributed cases) | {f(s['median_shrink'])} | >= 0.5 |",
             f"| median relative magnitude error | {f(s['magnitude_rel_error_median'])} | - |",
             f"| true magnitude inside its 95 % interval (right attributions) | {f(s.get('magnitude_coverage'))} | 0.95 (nominal) |", "",
             "Limits (leave-one-seed-out on the library's runs): " + ", ".join(
                 f"{k} {x:.3g}" for k, x in s.get("limits", {}).items() if isinstance(x, (int, float))), "",
             "## Confusion (truth by verdict)", "", "| truth | verdict | cases |", "|---|---|---|"]
    lines += [f"| {c['truth']} | {c['verdict']} | {c['cases']} |" for c in s["confusion"]]
    lines += ["", "## Detection power (library effects, by magnitude)", "",
              "| effect | magnitude | revealable | gap found | right |", "|---|---|---|---|---|"]
    for e, rows in s["detection_power"].items():
        lines += [f"| {e} | {r['magnitude']:.2f} | {r['revealable']} | {r['gap_found']} | {r['right']} |" for r in rows]
    lines += ["", "## Cases", "", "| case | kind | hidden effect | magnitude | revealable | verdict | gaps | found | magnitude "
              "| confidence | shrink |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in s["per_case"]:
        lines.append(f"| {c['name']} | {c['kind']} | {c['effect'] or ''} | {f(c['magnitude'])} | {c['revealable']} | "
                     f"{c['verdict']} | {', '.join(c['gaps'])} | {c['found'] or ''} | {f(c['found_magnitude'])} | "
                     f"{f(c['confidence'])} | {f(c['shrink'])} |")
    return "\n".join(lines) + "\n"


def withheld_effects(set_up, library):
    """The library effects a withheld set-up is: those whose target or the field they act through
    ('needs') is a field the set-up changed. set_up: {specimen field: value}; library: {name: effect}."""
    fields = {f"specimen.{k}" for k in set_up}
    return sorted(n for n, e in library.items() if e["target"] in fields or e.get("needs") in fields)


def withheld_score(verdict, truth):
    """A real record's verdict against the set-up it withheld (truth: its library effects):
    'right' (the attributed effect is one of them, or joined ones all of them), 'among alike' (it is
    not, but one that is is named beside it), 'wrong', 'unexplained' or 'missed' (no gap)."""
    if verdict["verdict"] == "no gap":
        return "missed"
    if verdict["verdict"] != "attributed":
        return "unexplained"
    if set(components(verdict["effect"])) <= set(truth):
        return "right"
    return "among alike" if any(set(components(a)) <= set(truth) for a in verdict.get("alike") or []) else "wrong"
