"""The confounded validation's scores as Markdown: per seed, pooled, the confirmation runs and the
rule's power beside its emulated ceiling."""
import numpy as np

from inverse.numbers import determination as det
from inverse.numbers.confounded_scores import share


# each pooled score: what it counts, and the target it is read against (issue 47's, the nominal coverage)
SCORE_LABELS = {"parameter_coverage": ("true factors inside their intervals", ">= 0.9"),
                "parameter_coverage_with_unrevealed": ("... inside the intervals widened by unrevealed effects", ">= 0.9"),
                "top1": ("revealable effect records attributed to their effect (top-1)", ">= 0.9"),
                "magnitude_coverage": ("... their true magnitude inside its 95 % interval", "0.95 (nominal)"),
                "null_attributed": ("null records attributed", "0"),
                "parameter_only_attributed": ("parameter-only records attributed", "0"),
                "effect_misattributed": ("effect records (revealable or not) attributed to another effect", "0")}


def pooled_markdown(p):
    label = SCORE_LABELS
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
