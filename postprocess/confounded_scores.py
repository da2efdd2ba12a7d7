"""Scores of the confounded validation (make validate-confounded) from its answer key and the
pipeline's results: coverage of the true factors by their intervals, top-1 over the revealable
effect records, attributions on null and parameter-only records, effect records blamed on
another effect, per seed (scores.json,
scores.md) and over every finished seed (pooled.json, pooled.md). Pure Python: reads and writes
files only."""
import json
from pathlib import Path

import numpy as np

from materials.errors import ConfigError
from postprocess import determination as det
from postprocess import diagnosis_scores as dsc
from postprocess.results_io import results_root, write_result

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


def pooled(root=None, log=None):
    """The scores over every finished validation (a seed folder with its scores.json), the records
    of the seeds of one method version and split (test or development, from the validation log;
    development where the log has no row for it) together, each rate with its 95 % Clopper-Pearson
    interval: one seed's few revealable records cannot tell a top-1 of 0.9 from 0.6, and records
    of different methods are never pooled. -> {seeds, groups} (also written beside the seed
    folders as pooled.json and pooled.md). log: the log's rows (validation/log.csv if None)."""
    from postprocess import validation_log
    log = validation_log.read() if log is None else log   # each row's method version checked against its commit
    split_of = {(int(r["seed"]), r["method_version"]): r["split"] for r in log}
    root = Path(root or results_root() / "confounded-validation")
    done = sorted(int(p.name) for p in root.glob("*") if p.name.isdigit() and (p / "scores.json").exists())
    if not done:
        raise ConfigError(root, "<SEED>/scores.json", "written by a finished make validate-confounded SEED=<int> N=<int>")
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


def counts_of(s):
    """score()'s rates as (successes, trials)."""
    return {"parameter_coverage": (s["parameters_covered"], s["parameter_factors"]),
            "parameter_coverage_with_unrevealed": (s["parameters_covered_with_unrevealed"], s["parameter_factors"]),
            "top1": (s["top1_right"], s["revealable_effect_cases"]),
            "magnitude_coverage": (s["magnitudes_covered"], s["magnitude_intervals"]),
            "null_attributed": (s["null_false_attributions"], s["null_cases"]),
            "parameter_only_attributed": (s["parameter_only_false_attributions"], s["parameter_only_cases"]),
            "effect_misattributed": (len(s["effect_misattributed"]), s["effect_records"])}


def pooled_markdown(p):
    label = {"parameter_coverage": ("true factors inside their intervals", ">= 0.9"),
             "parameter_coverage_with_unrevealed": ("... inside the intervals widened by unrevealed effects", ">= 0.9"),
             "top1": ("revealable effect records attributed to their effect (top-1)", ">= 0.9"),
             "magnitude_coverage": ("... their true magnitude inside its 95 % interval", "0.95 (nominal)"),
             "null_attributed": ("null records attributed", "0"),
             "parameter_only_attributed": ("parameter-only records attributed", "0"),
             "effect_misattributed": ("effect records (revealable or not) attributed to another effect", "0")}
    fmt = lambda v: "-" if v["rate"] is None else (f"{v['k']} of {v['n']} = {v['rate']:.2f} "   # noqa: E731
                                                   f"({v['interval_95'][0]:.2f}-{v['interval_95'][1]:.2f})")
    lines = [f"# Confounded validation, seeds {', '.join(str(s['seed']) for s in p['seeds'])}", "",
             f"{p['cases']} records. Records are pooled only within one method version and split (a test seed was "
             "drawn after its method version was committed and shaped no rule; validation/README.md), each rate "
             "with its 95 % interval (Clopper-Pearson: the binomial's exact one).", ""]
    for g in p["groups"]:
        lines += [f"## Method version {g['method_version']}, {g['split']} seeds {', '.join(map(str, g['seeds']))} "
                  f"({g['cases']} records)", "", "| score | pooled (95 %) | target |", "|---|---|---|",
                  *[f"| {label[q][0]} | {fmt(v)} | {label[q][1]} |" for q, v in g["pooled"].items()], ""]
    lines += ["| seed | code | method version | split | records | top-1 | magnitudes covered | factors covered | null / parameter-only attributed | effect records blamed on another |",
             "|---|---|---|---|---|---|---|---|---|---|",
             *[f"| {s['seed']} | {s['code'][:7] if s['code'] else 'not recorded'} | {s['method_version'] or 'not recorded'} | {s['split']} | {s['cases']} | {s['top1'][0]} of {s['top1'][1]} | "
               f"{s['magnitude_coverage'][0]} of {s['magnitude_coverage'][1]} | "
               f"{s['parameter_coverage'][0]} of {s['parameter_coverage'][1]} | {s['null_attributed'][0]} of {s['null_attributed'][1]} / "
               f"{s['parameter_only_attributed'][0]} of {s['parameter_only_attributed'][1]} | "
               f"{s['effect_misattributed'][0]} of {s['effect_misattributed'][1]} |" for s in p["seeds"]], "",
             "| record | kind | true effect (u) | revealable | verdict | found |", "|---|---|---|---|---|---|",
             *[f"| {r['name']} | {r['kind']} | " + (f"{r['effect']} ({r['magnitude']:.2f})" if r["effect"] else "-")
               + f" | {r['revealable']} | {r['verdict']} | {r['found'] or '-'} |" for s in p["seeds"] for r in s["records"]]]
    return "\n".join(lines) + "\n"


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


def scores_markdown(s):
    lines = [f"# Confounded validation, seed {s['seed']}", "",
             f"{s['cases']} cases, {s['wall_time_s']:.0f} s. Regimes compared after determination: {', '.join(s['features'])}; "
             "and the targets, where the factors' bounds leave them a residual.", "",
             "| score | value | target |", "|---|---|---|",
             f"| parameters inside their intervals (seed scatter and noise; an unexplained record's widened by every effect) | {share(s['parameter_coverage'])} | >= 0.9 |",
             f"| ... inside the intervals widened by unrevealed effects | {share(s['parameter_coverage_with_unrevealed'])} "
             f"(median width x{np.exp(s['median_log_width_with_unrevealed'] or 0.0):.2f}) | >= 0.9 |",
             f"| cases with all their determined factors inside | {share(s['cases_all_parameters_covered'])} | - |",
             f"| factors not determined, a target out of reach (held; not counted above) | {len(s.get('factors_held', []))}"
             f"{': ' + ', '.join(s['factors_held']) if s.get('factors_held') else ''} | - |",
             *[f"| ... {kind} cases ({v['factors']} factors): statistical / widened | {v['statistical']:.2f} / "
               f"{v['widened']:.2f} | - |" for kind, v in s.get("coverage_by_kind", {}).items()],
             f"| top-1 effect (revealable effect cases: {s['revealable_effect_cases']}) | {share(s['top1_accuracy'])} | >= 0.9 |",
             f"| ... true magnitude inside its 95 % interval (right attributions: {s.get('magnitude_intervals', 0)}) | "
             f"{share(s.get('magnitude_coverage'), 2)} | 0.95 (nominal) |",
             f"| null cases attributed | {s['null_false_attributions']} of {s['null_cases']} | 0 |",
             f"| parameter-only cases attributed | {s['parameter_only_false_attributions']} of {s['parameter_only_cases']} | 0 |",
             f"| effect cases (revealable or not) attributed to another effect | {len(s.get('effect_misattributed', []))} of "
             f"{s.get('effect_records', '-')}{': ' + ', '.join(s['effect_misattributed']) if s.get('effect_misattributed') else ''} | 0 |",
             *[f"| {kind} cases not determined (no interval; not scored above) | {len(v)}: {', '.join(v)} | "
               f"{'0' if kind in ('null', 'parameters_only') else '-'} |" for kind, v in sorted(s.get("not_determined", {}).items())],
             f"| without determination: parameter-only and null cases attributed | {s['without_determination_false']} of "
             f"{s['null_cases'] + s['parameter_only_cases']} | (contrast) |", "",
             *power_markdown(s),
             "| case | kind | true factors C / mu / ft | effect (u) | revealable | verdict | found (u) | determined factors | intervals | with unrevealed effects |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in s["per_case"]:
        tf = " / ".join(f"{c['factors'][p]:.3f}" for p in det.PARAMETERS)
        df = " / ".join(f"{c['determined'][p]:.3f}" for p in det.PARAMETERS)
        iv = " / ".join(interval_text(c["interval"][p]) for p in det.PARAMETERS)
        ivu = " / ".join(interval_text(c["interval_with_unrevealed"][p]) for p in det.PARAMETERS)
        eff = f"{c['effect']} ({c['magnitude']:.2f})" if c["effect"] else "-"
        mi = c.get("found_magnitude_interval")
        other = c.get("emulated_choice") not in (None, c["found"])   # the simulations chose another effect than the emulation
        emulated = f"emulated: {c['emulated_choice']}" if other else ""
        if c["found"]:
            found = f"{c['found']} ({c['found_magnitude']:.2f}" + (f"; 95 %: {mi[0]:.2f}-{mi[1]:.2f}" if mi else "") \
                + (f"; {emulated}" if emulated else "") + ")"
        else:   # no effect found; where the emulation had attributed one, the simulations explained by none
            found = "-" + (f" ({emulated})" if emulated else "")
        held = c.get("targets_held") or {}
        verdict = c["verdict"] + (f" (targets not met: {', '.join(c['targets_not_met'])})" if c.get("targets_not_met") else "") \
            + "".join(f"; {q} out of reach, {p} held" for q, p in held.items())
        lines.append(f"| {c['name']} | {c['kind']} | {tf} | {eff} | {c.get('revealable', False)} | {verdict} | {found} | {df} | {iv} | {ivu} |")
    return "\n".join(lines + confirmation_markdown(s["per_case"])) + "\n"


def confirmation_markdown(cases):
    """Per record with a gap, the effects simulated to make the verdict: at which magnitude and
    factors (those its target checks settled on), their loss and whether they explain."""
    rows = [(c["name"], h) for c in cases for h in c.get("confirmation", [])]
    if not rows:
        return []
    return ["", "Effects simulated where a gap showed: each at its fitted magnitude, with the factors C / mu / ft that "
            "its checks of the targets settled on; loss (-2 log-likelihood plus the prior's penalty) emulated, at the "
            "simulation, and refitted on the signature corrected through it.", "",
            "| case | effect | u | target checks | factors simulated | loss emulated / simulated / refitted (u) | largest residual z | explains |",
            "|---|---|---|---|---|---|---|---|",
            *[f"| {n} | {h['effect']} | {h['magnitude']:.2f} | {h.get('target_checks', 1)} | "
              + (" / ".join(f"{h['factors'][p]:.3f}" for p in det.PARAMETERS) if h.get("factors") else "-")
              + f" | {h['emulated_loss']:.1f} / {h['simulated_loss']:.1f} / {h['loss']:.1f} ({h['corrected_magnitude']:.2f}) | "
              f"{h['max_residual_z']:.2f} | {h['explains']} |" for n, h in rows]]


def power_markdown(s):
    """Per effect: from which magnitude it shows after determination at the base set (per specimens
    count), and in how many of the records, from which magnitude (median)."""
    at_base = s.get("power_at_base_set", {}).get("specimens", {})
    pw, base = s.get("power", {}), {k: v["from_magnitude"] for k, v in at_base.items()}
    if not pw and not base:
        return []
    names = sorted(set(pw) | {e for v in base.values() for e in v})
    return ["Effects after determination: from which magnitude each would show a gap by the verdict rule at the base set "
            f"(noise {s.get('power_at_base_set', {}).get('noise_rel', 0):.3f}; '-': at no magnitude up to 1), and in how "
            "many of the records (on each one's scatter), from which magnitude (median).", "",
            "| effect | " + " | ".join(f"base set, {k} specimen(s)" for k in base) + " | records where revealable | from (median) |",
            "|---|" + "---|" * len(base) + "---|---|",
            *[f"| {e} | " + " | ".join(share(v.get(e), 2) for v in base.values()) +
              (f" | {pw[e]['revealable']} of {pw[e]['records']} | {share(pw[e]['median_from'], 2)} |" if e in pw else " | - | - |")
              for e in names], "",
            *[f"Emulated records after determination at the base set ({k} specimen(s), {v['emulated']['null_cases']} per "
              f"effect at u ~ U(0, 1), normal scatter, no simulation): top-1 {share(v['emulated']['top1'], 2)} over "
              f"{v['emulated']['revealable']} revealable, against a ceiling of {share(v['emulated'].get('top1_ceiling'), 2)} "
              f"(the most probable effect under the law the records are drawn from: no rule on these regimes names "
              f"it more often); null records attributed {v['emulated']['null_attributed']} of "
              f"{v['emulated']['null_cases']}"
              + (f"; the same records judged by a library without their effect: 'unexplained' in "
                 f"{share(v['emulated']['withheld_unexplained'], 2)} (the rest blamed on another effect or no gap)"
                 if v["emulated"].get("withheld_unexplained") is not None else "")
              + (f"; right attributions whose true magnitude is inside its 95 % interval: "
                 f"{share(v['emulated']['magnitude_coverage'], 2)}" if v["emulated"].get("magnitude_coverage") is not None else "")
              + "."
              for k, v in at_base.items()], ""]


def interval_text(iv):
    """A factor's interval, three decimals (its ends lie within the bounds, >= 0.01 by the schema)."""
    return "[" + ", ".join(f"{v:.3f}" for v in iv) + "]"


def share(v, digits=3):
    """A fraction or magnitude for a line of text: `digits` decimals, '-' where there is none."""
    return "-" if v is None else f"{v:.{digits}f}"
