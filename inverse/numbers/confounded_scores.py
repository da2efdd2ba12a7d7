"""Scores of the confounded validation from its answer key and the pipeline's results: parameter
coverage, top-1, magnitude coverage and false attributions, each as successes of trials."""
import numpy as np

from inverse.numbers import determination as det

NOT_DETERMINED = "not determined"   # the verdict of a record whose determination stopped with a named field


def score(key, results):
    """Coverage of the true factors by the intervals, top-1 over revealable effect cases, false
    attributions on null and parameter-only cases, and effect cases (revealable or not) blamed on
    another effect. A record the determination refused (an effect
    that flattens the friction series, say) has no interval: it is listed by kind under
    not_determined, not counted as a miss of coverage or of top-1; a null or parameter-only one there
    is a failure of the determination itself, shown as such."""
    cover, all3, cover_mf, top, reveal, false_null, false_par, width, u_in = [], [], [], [], [], [], [], [], []
    effect_records, misattributed = [], []   # every effect record, revealable or not: blamed on another effect
    by_kind = {}   # the statistical interval is meant for records the model can reproduce: coverage per kind shows it
    undetermined = {}   # records the determination refused (a field named): no interval to cover, scored apart
    # factors a record cannot determine (a target out of reach): their interval is the bounds, which
    # covers by construction, so they are listed apart and not counted in coverage or width
    held = []
    for a in key:
        r = results[a["name"]]
        if r["verdict"].startswith(NOT_DETERMINED):
            undetermined.setdefault(a["kind"], []).append(a["name"])
            continue
        ps = determined_parameters(r)
        held += [f"{a['name']} {p}" for p in det.PARAMETERS if p not in ps]
        inside = [r["interval"][p][0] <= a["factors"][p] <= r["interval"][p][1] for p in ps]
        cover += inside
        all3.append(all(inside))
        iv = r.get("interval_with_unrevealed", r["interval"])
        inside_mf = [iv[p][0] <= a["factors"][p] <= iv[p][1] for p in ps]
        cover_mf += inside_mf
        k = by_kind.setdefault(a["kind"], {"statistical": [], "widened": []})
        k["statistical"] += inside
        k["widened"] += inside_mf
        width += [np.log(iv[p][1] / iv[p][0]) for p in ps]
        attributed = r["verdict"] == "attributed"
        if a["kind"] == "null":
            false_null.append(attributed)
        elif a["kind"] == "parameters_only":
            false_par.append(attributed)
        else:
            effect_records.append(a["name"])
            if attributed and r["effect"] != a["effect"]:
                misattributed.append(a["name"])
        if a["kind"] == "effect" and a["revealable"]:
            reveal.append(a["name"])
            top.append(attributed and r["effect"] == a["effect"])
            if top[-1] and r.get("magnitude_interval"):   # the interval the factors' one carries
                u_in.append(r["magnitude_interval"][0] <= a["magnitude"] <= r["magnitude_interval"][1])
    frac = lambda v: float(np.mean(v)) if v else None  # noqa: E731
    return {"cases": len(key), "power": power(results), "parameter_coverage": frac(cover), "cases_all_parameters_covered": frac(all3),
            "parameter_factors": len(cover), "parameters_covered": int(sum(cover)), "parameters_covered_with_unrevealed": int(sum(cover_mf)),
            "top1_right": int(sum(top)),
            "parameter_coverage_with_unrevealed": frac(cover_mf),
            "coverage_by_kind": {kind: {"factors": len(v["statistical"]), "statistical": frac(v["statistical"]),
                                        "widened": frac(v["widened"])} for kind, v in sorted(by_kind.items())},
            "median_log_width_with_unrevealed": float(np.nanmedian(width)) if width else None,
            "revealable_effect_cases": len(reveal), "top1_accuracy": frac(top),
            "magnitude_coverage": frac(u_in), "magnitude_intervals": len(u_in), "magnitudes_covered": int(sum(u_in)),   # over the right attributions
            "null_false_attributions": int(sum(false_null)), "null_cases": len(false_null),
            "parameter_only_false_attributions": int(sum(false_par)), "parameter_only_cases": len(false_par),
            "effect_records": len(effect_records), "effect_misattributed": misattributed,
            "not_determined": undetermined, "factors_held": held,
            "median_abs_log_error": {p: median_abs_log_error(key, results, p) for p in det.PARAMETERS} if key else {}}


def counts_of(s):
    """score()'s rates as (successes, trials)."""
    return {"parameter_coverage": (s["parameters_covered"], s["parameter_factors"]),
            "parameter_coverage_with_unrevealed": (s["parameters_covered_with_unrevealed"], s["parameter_factors"]),
            "top1": (s["top1_right"], s["revealable_effect_cases"]),
            "magnitude_coverage": (s["magnitudes_covered"], s["magnitude_intervals"]),
            "null_attributed": (s["null_false_attributions"], s["null_cases"]),
            "parameter_only_attributed": (s["parameter_only_false_attributions"], s["parameter_only_cases"]),
            "effect_misattributed": (len(s["effect_misattributed"]), s["effect_records"])}


def determined_parameters(r):
    """The parameters record result r determined: all but those held for a target out of reach."""
    held = set(r.get("targets_held", {}).values())
    return [p for p in det.PARAMETERS if p not in held]


def median_abs_log_error(key, results, p):
    """Median |log(determined / true)| of factor p over the records that determined it (None: none did)."""
    e = [abs(np.log(results[a["name"]]["factors"][p] / a["factors"][p])) for a in key
         if p in determined_parameters(results[a["name"]])]
    e = [v for v in e if np.isfinite(v)]   # a refused record's factors are nan
    return float(np.median(e)) if e else None


def power(results):
    """Per effect, over the records: from which magnitude its signature after determination would
    show a gap (None: at no magnitude up to 1). What top-1 can be scored on at this resolution."""
    out = {}
    for r in results.values():
        for e, u in r.get("revealable_from", {}).items():
            out.setdefault(e, []).append(u)
    return {e: {"records": len(v), "revealable": sum(u is not None for u in v),
                "median_from": float(np.median([u for u in v if u is not None])) if any(u is not None for u in v) else None}
            for e, v in sorted(out.items())}


def share(v, digits=3):
    """A fraction or magnitude for a line of text: `digits` decimals, '-' where there is none."""
    return "-" if v is None else f"{v:.{digits}f}"
