"""The determination's report page: targets against the simulated means, the determined
parameters with their intervals, and the checks of each iteration (from summary.json only)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from inverse.numbers.determination import PARAMETERS, QUANTITIES, joint_chance  # noqa: E402
from postprocess.figures import savefig  # noqa: E402
from postprocess.report import to_html  # noqa: E402
from postprocess.report_tables import md_table  # noqa: E402
from postprocess.results_io import write_atomic  # noqa: E402

UNITS = {"peak_tau": "N/mm2", "mu": "-", "ft": "N/mm2"}


def fig_targets(s, figs):
    fig, ax = plt.subplots(figsize=(6, 3.5))
    x = np.arange(len(QUANTITIES))
    t = [s["targets"][q] for q in QUANTITIES]
    m = [s["simulated"][q]["mean"] for q in QUANTITIES]
    sd = [s["simulated"][q]["sd"] for q in QUANTITIES]
    ax.bar(x - 0.2, t, 0.4, yerr=[s["noise"][q] for q in QUANTITIES], capsize=3, label="record (noise)")
    ax.bar(x + 0.2, m, 0.4, yerr=sd, capsize=3, label=f"simulated mean (seed sd, n = {s['simulated']['ft']['n']})")
    ax.set_xticks(x, [f"{q} ({UNITS[q]})" for q in QUANTITIES])
    ax.legend(fontsize=7)
    ax.set_title(f"Record {s['record']} against the determined model", fontsize=9)
    return savefig(fig, figs, "targets")


def fig_parameters(s, figs):
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for j, p in enumerate(PARAMETERS):
        v = s["parameters"][p]
        b = s["base_set"][p]
        if not v.get("determined", True):   # held for a target out of reach: its interval is the bounds, no information
            ax.plot([j], [v["value"] / b], "o", mfc="none", color=f"C{j}")
            ax.annotate("held, not determined", (j, v["value"] / b), xytext=(6, 0), textcoords="offset points",
                        fontsize=7, va="center")
            continue
        ax.errorbar([j], [v["value"] / b], yerr=[[(v["value"] - v["lo"]) / b], [(v["hi"] - v["value"]) / b]],
                    fmt="o", capsize=4, color=f"C{j}")
    ax.axhline(1.0, color="k", lw=0.6, ls=":")
    ax.set_xticks(range(len(PARAMETERS)), [f"{p}\n({s['base_set']['name']}: {s['base_set'][p]:g})" for p in PARAMETERS],
                  fontsize=7)
    ax.set_ylabel("factor on the record's set (95 % interval)")
    ax.set_title("Determined link parameters", fontsize=9)
    return savefig(fig, figs, "parameters")


def write_report(out, s):
    figs = out / "figures"
    md = [f"# Determination of the link parameters: {s['record']}", "",
          f"Verdict: **{s['verdict']}**. {s['runs']} simulator runs in this invocation, {s['wall_s']:.0f} s"
          + (f"; the answer rests on {s['runs_used']} runs ({s['cpu_s'] / 60:.0f} core-minutes, reused ones included)"
             if "runs_used" in s else "") + "; "
          f"disks of radius {s['specimen']['radius_mm']} mm, seeds {s['specimen']['seeds']}, friction series at "
          f"sigma_n = 0 and {s['specimen']['lateral_stress']} N/mm2, direct tension on a "
          f"{s['specimen']['tension_block_mm']['width']:g} x {s['specimen']['tension_block_mm']['height']:g} mm block.", "",
          "## Targets and simulated means", ""]
    md += md_table([{"quantity": q, "unit": UNITS[q], "record": s["targets"][q], "noise": s["noise"][q],
                     "simulated": s["simulated"][q]["mean"], "seed_sd": s["simulated"][q]["sd"]} for q in QUANTITIES],
                   ["quantity", "unit", "record", "noise", "simulated", "seed_sd"],
                   {k: "{:.3f}" for k in ("record", "noise", "simulated", "seed_sd")})
    md += ["", "## Parameters", ""]
    why = {p: f"no: {q} out of reach, held at its start" for q, p in ((s.get("stages") or [{}])[-1].get("held") or {}).items()}
    md += md_table([{"parameter": p, **s["parameters"][p], "record_set": s["base_set"][p], "determined": why.get(p, "yes")}
                    for p in PARAMETERS],
                   ["parameter", "unit", "record_set", "value", "lo", "hi", "factor", "determined"],
                   {k: "{:.3f}" for k in ("record_set", "value", "lo", "hi", "factor")})
    md += ["", f"Strength CoV: {s['strength_cov']['value']} (not determined: {s['strength_cov']['why']}).", "",
           "## Iterations", ""]
    stages = s.get("stages") or [{"radius_mm": s["specimen"]["radius_mm"], "iterations": s["iterations"]}]
    if len(stages) > 1:
        md += [f"The search ran on {stages[0]['radius_mm']:g} mm disks; its answer and Jacobian started the checks "
               f"on {stages[-1]['radius_mm']:g} mm disks, where the determined set and its intervals come from. "
               "Each row is one check: the seed means at those factors (check 0 is the centre of the search's "
               "Jacobian, which ran every seed as a check does). A check over fewer seeds than its "
               "stage's gave the mean over all of them too small a chance of meeting every target, so the rest "
               "were not run (refine.screen_seeds, refine.screen_chance); chance_to_meet is that chance, as the "
               "first seeds of a screened check gave it.", ""]
    md += md_table([{"radius_mm": st["radius_mm"], "check": h["iteration"],
                     "seeds": h.get("seeds") or len(st.get("seeds") or s["specimen"]["seeds"]),   # older summaries: all
                     "chance_to_meet": joint_chance(h["chances_to_meet"]) if h.get("chances_to_meet") else None,
                     **{f"{q}": h["simulated"][q] for q in QUANTITIES},
                     **{f"k_{p}": h["factors"][p] for p in PARAMETERS}} for st in stages for h in st["iterations"]],
                   ["radius_mm", "check", "seeds", "chance_to_meet"] + list(QUANTITIES) + [f"k_{p}" for p in PARAMETERS],
                   {k: "{:.3f}" for k in list(QUANTITIES) + [f"k_{p}" for p in PARAMETERS]}
                   | {"radius_mm": "{:g}", "chance_to_meet": "{:.2f}"})
    seen = stages[-1].get("resolution_ratio") if len(stages) > 1 else None
    if seen:
        md += ["", f"Full size over {stages[0]['radius_mm']:g} mm disks at the first {stages[-1]['radius_mm']:g} mm check "
               f"({seen['seeds']} seeds; the {stages[0]['radius_mm']:g} mm value there from its surrogate): "
               + ", ".join(f"{q} {seen['measured'][q]:.3f}" + (f" (assumed {seen['assumed'][q]:.3f})" if seen["assumed"] else "")
                           for q in QUANTITIES)
               + (". The assumed ratio (refine.resolution_ratio) aimed that check." if seen["assumed"] else ".")]
    md += ["", f"![targets]({fig_targets(s, figs)}) ![parameters]({fig_parameters(s, figs)})"]
    write_atomic(out / "index.md", "\n".join(md) + "\n")
    write_atomic(out / "index.html", to_html(md, f"determination {s['record']}"))
