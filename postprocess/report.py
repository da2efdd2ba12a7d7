"""The study report, computed from the case folders only (never from YADE): its page, which lays
out the tables (postprocess.report_tables) and figures (postprocess.figures).

Usage: /usr/bin/python3 -m postprocess.report STUDY_NAME  -> results/report/index.html and index.md
(the default study writes to results/report/, others to results/report-<name>/)."""
import html
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from materials import params
from postprocess import features
from postprocess.figures import (
    fig_crack_pattern,
    fig_crack_parts,
    fig_crack_sequence,
    fig_displacements,
    fig_failure_mode,
    fig_forces,
    fig_friction,
    fig_photoelastic,
    fig_quasi_static,
    fig_tau_gamma,
    largest_displacement,
    magnification,
)
from postprocess.report_tables import (
    CRACK_MODES,
    KE_FROM_PEAK_FRACTION,
    case_row,
    crack_sequence,
    friction_fit,
    gamma_reversals,
    location_notes,
    setup_words,
    md_table,
    pct,
    quasi_static,
    rate_convergence,
    rate_remarks,
    stiffness_remarks,
    stiffness_rows,
    table2,
    table2_markdown,
)
from postprocess.results_io import ROOT, results_root, write_atomic
from postprocess.stresses import principal_difference

MPA = params.MPA


class Case:
    def __init__(self, folder):
        self.dir = Path(folder)
        self.run = json.loads((self.dir / "run.json").read_text())
        self.case = self.run["case"]
        self.id = self.case["case_id"]
        self.hist = pd.read_csv(self.dir / "history.csv")
        ev = self.dir / "events.csv"
        self.events = pd.read_csv(ev) if ev.exists() and ev.stat().st_size > 0 else pd.DataFrame()
        self.mat = self.case["material"]
        self.sigma_n = self.case["specimen"]["lateral_stress"]
        self.series = self.case.get("series", "table2")
        self._snaps = {}

    def snap(self, name):
        """A snapshot's arrays, read once (every figure and scale of the report asks for them)."""
        if name not in self._snaps:
            p = self.dir / "snapshots" / f"{name}.npz"
            self._snaps[name] = dict(np.load(p)) if p.exists() else None
        return self._snaps[name]

    @property
    def peak_tau(self):
        return float(self.hist["tau"].max()) / MPA

    def initial_shear_modulus(self):
        """Slope of tau against gamma below 30 % of the peak (N/mm2), as the diagnosis measures it."""
        return features.initial_stiffness(self.hist)


def load_cases(study):
    """The finished cases of the study's last run (study.json lists them: a folder of an earlier
    model version or config stays on disk, reused if asked for again, but is not reported)."""
    d = results_root() / study
    listed = d / "study.json"
    wanted = set(json.loads(listed.read_text())["cases"]) if listed.exists() else None
    cases = [Case(f) for f in sorted(d.iterdir()) if f.is_dir() and (f / "run.json").exists()
             and (wanted is None or f.name in wanted)
             and json.loads((f / "run.json").read_text()).get("completed")] if d.exists() else []
    if not cases:
        raise SystemExit(f"no finished cases under {d}: run `make study` first")
    return cases


def to_html(md_lines, title):
    import markdown
    body = markdown.markdown("\n".join(md_lines), extensions=["tables"])
    return ("<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>" + html.escape(title) + "</title><style>"
            "body{font-family:sans-serif;max-width:1150px;margin:auto;padding:0 1em} table{border-collapse:collapse;"
            "margin:0.5em 0;font-size:90%} th,td{border:1px solid #ccc;padding:3px 6px;text-align:right} "
            "th{background:#eee} img{max-width:49%;margin:4px;vertical-align:top} "
            "img[alt=tau_gamma],img[alt=quasi_static],img[alt^=resolution]{max-width:100%} "
            ".wide{overflow-x:auto}</style></head><body>\n"
            + body + "\n</body></html>\n")


def build(study):
    cases = load_cases(study)
    ties = [c for c in cases if c.series == "reinforced_tension"]
    tension = {c.mat["name"]: c.run["ft"] / MPA for c in cases if c.case.get("test") == "tension" and c not in ties}
    cases = [c for c in cases if c.case.get("test") != "tension"]
    out = results_root() / ("report" if study == "default" else f"report-{study}")
    figs = out / "figures"
    main = [c for c in cases if c.series == "table2"]
    setups = [c for c in cases if c.series == "setup"]
    facts = params.paper_facts()["concrete"]
    listed = results_root() / study / "study.json"
    study_json = json.loads(listed.read_text()) if listed.exists() else {"study": {}}
    t2, t2_rows, t2_sources = table2(study_json, main, cases, tension)
    rows, seq = [], {}
    for c in main:
        seq[c.id] = crack_sequence(c)
        wc = c.mat["wc"]
        if wc not in facts:    # a custom material set: no paper value to compare with
            continue
        G = c.mat["E"] / (2 * (1 + c.mat["nu"]))
        test_tau = facts[wc]["shear_strength_test"]["value"]
        Gs = c.initial_shear_modulus()
        rows.append({"case": c.mat["name"], "quantity": "peak tau (N/mm2)", "simulation": c.peak_tau,
                     "experiment": test_tau, "difference_pct": pct(c.peak_tau, test_tau)})
        rows.append({"case": c.mat["name"], "quantity": "initial tau-gamma slope (N/mm2) against E / 2(1 + nu) of "
                     "Table 2 (derived: the paper gives no slope)", "simulation": Gs, "experiment": G,
                     "difference_pct": pct(Gs, G)})
    for wc in sorted({c.mat["wc"] for c in cases} & set(facts)):
        fit = friction_fit(cases, wc)
        if fit:
            for q, key, ref in (("C_macro (N/mm2)", "C_macro", facts[wc]["cohesion_test"]["value"]),
                                ("mu_macro", "mu_macro", facts[wc]["friction"]["value"])):
                rows.append({"case": f"w/c={wc} friction series", "quantity": q, "simulation": fit[key],
                             "experiment": ref, "difference_pct": pct(fit[key], ref)})
    write_atomic(out / "comparison.csv", pd.DataFrame(t2_rows + rows).to_csv(index=False))
    table = [case_row(c) for c in cases]
    write_atomic(out / "cases.csv", pd.DataFrame(table).to_csv(index=False))
    qs = quasi_static(cases)
    rc = rate_convergence(cases)
    # one scale per quantity across the compared cases
    mag, u_max = magnification(main), largest_displacement(main)
    f_scale = max(np.abs(c.snap("peak")["Fn"]).max() for c in main)
    u_scale = max(np.abs(c.snap("peak")["xy"] - c.snap("peak")["xy0"]).max() for c in main)
    photo = max(np.percentile(d[ok], 99) for d, ok in (principal_difference(c) for c in main))
    qs_fig = fig_quasi_static(qs, cases, figs)
    reversals = [r for c in main if (r := gamma_reversals(c))]
    fig9_notes = ["The paper's gauges sat in the middle of the shear part (Section 4); the model's rosette reads "
                  "0, 45 and 90 degree strains over the gauge length there (configs/specimen.json). Where gamma runs "
                  "back before the peak, the first cracks have unloaded the gauge:", ""] + [
        f"* {r['case']}: gamma falls by {r['gamma_fall_1e-6']:.0f} micro-strain between tau {r['tau_from']:.2f} and "
        f"{r['tau_to']:.2f} N/mm2, while the tension cut-offs go from {r['cutoffs_from']} to {r['cutoffs_to']}."
        for r in reversals]
    sections = [("Shear stress - strain (Fig. 9)", [fig_tau_gamma(main, figs)], fig9_notes if reversals else []),
                ("Peak strength against lateral compression", [fig_friction(cases, figs)], []),
                ("Where the specimen cracks", [fig_crack_parts(main + setups, figs)], location_notes(main + setups))]
    if setups:   # the paper's set-up beside each change of it (its table2 case first)
        ablation = [c for c in main if c.mat["name"] == setups[0].mat["name"]] + setups
        sections.append(("The paper's set-up taken apart", [fig_crack_pattern(c, figs) for c in ablation],
                         [f"* {c.id}: {setup_words(c)}" for c in ablation]))
    for c in main:
        sections.append((f"Case {c.id}", [fig_failure_mode(c, figs, mag, u_max), fig_crack_pattern(c, figs),
                                          fig_forces(c, figs, f_scale), fig_displacements(c, figs, u_scale),
                                          fig_photoelastic(c, figs, photo), fig_crack_sequence(c, figs)], []))
    qs_json = {k: {f: v for f, v in q.items() if f not in ("fast", "slow")} for k, q in qs.items()}
    write_atomic(out / "summary.json", json.dumps({"table2": t2, "comparison": t2_rows + rows, "crack_sequence": seq, "quasi_static": qs_json,
                                                   "rate_convergence": rc,
                                                   "cases": {r["case"]: {"peak_tau": r["peak_tau_N/mm2"], **r} for r in table}},
                                                  indent=2, default=str))
    diag = results_root() / "diagnosis" / "report.html"
    md = [f"# defa-yade study '{study}'", "", "Every number below is computed from the case folders under "
          f"`results/{study}/`; the case table is also in `cases.csv`.", ""]
    if diag.exists():
        md += ["[Sim-to-real gap diagnosis against the paper (make diagnose)](../diagnosis/report.html)", ""]
    if t2:
        md += ["## The paper's Table 2 reproduced", "",
               "Each concrete's measured values (Table 2; the noise is the record's, `materials/experiments/`) against "
               "the Table 2 set, the set with C and ft from Eqs. 1 and 4, the set determined from the record "
               "(`make determine`: link cohesion, friction and ft for which the seed means over the determination's "
               "full-size seeds meet the record's peak tau, mu and ft) and the blind prediction from the other "
               "concrete's determination (`make predict`: only its f'c, E and nu). The paper sets are one seed of "
               "this study: C is the peak at sigma_n 0, mu the slope of the friction series (run for the Table 2 "
               "sets), ft a direct tension test of a block of the same lattice. E and nu are the virtual "
               "compression test (`make calibrate`); the lattice's elasticity depends on E and nu alone, which all "
               "sets of one w/c share. The determined and predicted sets are the seed means ± sd of their own runs. "
               "Where the determinations come from, and how to redo them, is listed below the table.", ""]
        md += table2_markdown(t2, t2_sources)
        md += [""]
    md += ["## Simulation against experiment", ""]
    md += md_table(rows, ["case", "quantity", "simulation", "experiment", "difference_pct"],
                   {"simulation": "{:.3f}", "experiment": "{:.3f}", "difference_pct": "{:+.1f}"}) if rows else \
        ["No case of this study has a paper value to compare with."]
    stiff = stiffness_rows(main)
    if stiff:
        md += ["", "### What the initial tau-gamma slope compares", "",
               "Its experiment value is E / 2(1 + nu) computed from Table 2, not a measurement, and the slope is not "
               "that modulus: tau = P / A is the mean shear stress over the whole plane, while the rosette reads the "
               "strain at the plane's middle, where the shear stress is not the mean (stresses.stiffness_reading, "
               "from the snapshot at the first crack: the links crossing the plane, whose forces carry the plate "
               "load across it, and the disks' displacements within the rosette's circle):", ""]
        md += md_table(stiff, ["case", "tau_nominal", "shear_part_share", "tau_at_gauge", "gamma_rosette_1e-6",
                               "gamma_affine_1e-6", "G_elastic", "G_nominal_rosette", "G_gauge_affine"],
                       {k: "{:.3f}" for k in ("tau_nominal", "shear_part_share", "tau_at_gauge")} |
                       {k: "{:.0f}" for k in ("gamma_rosette_1e-6", "gamma_affine_1e-6", "G_elastic",
                                              "G_nominal_rosette", "G_gauge_affine")})
        md += [""] + stiffness_remarks(stiff) + [
            "", "The first and last ratios are the gauge's position and reading, which the paper's own gauge shares; "
            "its Fig. 9 slope, which would tell, is missing. The middle one is left open here: the stress on the "
            "plane is the largest across the rosette's circle, and the lattice's shear modulus is not measured "
            "apart (the calibration measures E and nu in compression), so it may be either. No determined "
            "parameter moves it: C, mu and ft leave the elastic lattice as it is."]
    md += ["", "## Every case", ""]
    md += md_table(table, ["case", "series", "sigma_n_N/mm2", "plate_velocity_mm/s", "peak_tau_N/mm2",
                           "gamma_at_peak_1e-6", "stop_reason", "steps", "wall_time_s", "max_KE/E_el_before_peak"],
                   {"sigma_n_N/mm2": "{:g}", "plate_velocity_mm/s": "{:g}", "peak_tau_N/mm2": "{:.3f}",
                    "gamma_at_peak_1e-6": "{:.0f}", "wall_time_s": "{:.0f}", "max_KE/E_el_before_peak": "{:.1e}"})
    md += ["", "Links broken, by Table 1 mode:", ""]
    md += md_table(table, ["case"] + [f"n_{m}" for m in CRACK_MODES + ("separation",)] + ["false_breaks_undone"])
    if tension:
        md += ["", "Direct tension tests (a block of the same lattice, pulled; ft = peak stress):", ""]
        md += md_table([{"material_set": k, "ft_N/mm2": v} for k, v in sorted(tension.items())],
                       ["material_set", "ft_N/mm2"], {"ft_N/mm2": "{:.3f}"})
    timing = results_root() / study / "timing.json"
    tm = json.loads(timing.read_text()) if timing.exists() else None
    took = ""
    if tm:
        took = (f" The run that computed them took {tm['wall_time_s'] / 60:.0f} min on "
                f"{tm.get('machine', 'a machine not recorded')} with {tm.get('workers', '?')} workers "
                f"({tm['cases_run']} cases run, {tm['case_wall_time_total_s'] / 60:.0f} min of case time).")
    md += ["", f"Steps in all: {sum(r['steps'] for r in table)}; wall time of the shear cases (one worker each): "
           f"{sum(r['wall_time_s'] for r in table):.0f} s." + took, ""]
    md += ["## Crack sequence (bending cracks on both sides before the shear-plane crack?)", ""]
    md += md_table([{"case": k, **v} for k, v in seq.items()],
                   ["case", "first_left", "first_right", "first_shear_plane", "bending_before_shear"])
    md += ["", "## Quasi-static check", "",
           f"Kinetic / elastic energy is judged from {KE_FROM_PEAK_FRACTION:.0%} of the peak displacement to the "
           "peak. Target: peak change below 2 % when the rate is halved.", ""]
    md += md_table([{"set": k, **q} for k, q in qs.items()],
                   ["set", "velocity_mm_s", "peak_tau", "velocity_slow_mm_s", "peak_tau_slow", "peak_change_pct",
                    "ke_ratio_max_before_peak"],
                   {"velocity_mm_s": "{:g}", "peak_tau": "{:.3f}", "velocity_slow_mm_s": "{:g}", "peak_tau_slow": "{:.3f}",
                    "peak_change_pct": "{:+.2f}", "ke_ratio_max_before_peak": "{:.2e}"})
    md += ["", f"![quasi_static]({qs_fig})"]
    if rc:
        md += ["", "## Rate convergence", "", "Each run against the run at half its plate velocity: the peak, the "
               "initial stiffness (N/mm2, the slope of tau against gamma below 30 % of the peak) and the crack sequence.", ""]
        md += md_table(rc, ["set", "factor", "velocity_mm/s", "peak_tau", "peak_change_vs_half_rate_pct",
                            "initial_stiffness", "stiffness_change_vs_half_rate_pct", "steps",
                            "bending_first", "same_sequence_as_half_rate"],
                       {"factor": "{:g}", "velocity_mm/s": "{:g}", "peak_tau": "{:.3f}",
                        "peak_change_vs_half_rate_pct": "{:+.2f}", "initial_stiffness": "{:.0f}",
                        "stiffness_change_vs_half_rate_pct": "{:+.1f}"})
        md += [""] + rate_remarks(rc)
    for c in ties:   # the bars carrying the load, replayed against the reference's bar law
        from postprocess.reinforced_tie import section as tie_section
        md += ["", "## Bars that carry the load: a reinforced tie", ""] + tie_section(c, figs)
    # make resolution [CONFIG=...]: which disk size a reduced specimen may use, regime by regime (each config's own folder)
    for res in sorted(results_root().glob("resolution*/summary.json"), key=lambda q: (q.parent.name != "resolution", q.parent.name)):
        from postprocess import resolution_summary as resolution
        summary_res = json.loads(res.read_text())
        fig = resolution.figure(summary_res, figs / f"{res.parent.name}.png")
        md += ["", f"## Resolution study ({res.parent.name})", ""] + resolution.markdown(summary_res, fig.relative_to(out))
    # make dashpot-effect: the paper's link dashpots against global damping alone, at the study's speeds
    dash = results_root() / "dashpot-effect" / "summary.json"
    if dash.exists():
        from postprocess.resolution_summary import effect_markdown
        md += ["", "## The links' dashpots against global damping alone", ""] + \
            effect_markdown(json.loads(dash.read_text()), heading=False).splitlines()
    # make energy-balance: where the work on a full-size case went, each term read on its own
    energy = results_root() / "energy-balance"
    if (energy / "summary.json").exists():
        from postprocess.energy_balance import markdown as energy_markdown
        figs.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(energy / "energy.png", figs / "energy-balance.png")
        md += ["", "## Where the work went: the energy balance", "",
               "![energy-balance](figures/energy-balance.png)", ""] + \
            energy_markdown(json.loads((energy / "summary.json").read_text())).splitlines()
    # the confounded validation's scores by method version and split (validation/scores.md, pooled from its log)
    scores = ROOT / "validation" / "scores.md"
    if scores.exists():
        body = scores.read_text().split("\n", 1)[1]
        md += ["", "## The gap diagnosis, scored on seeds it was not tuned on", ""] + \
            [line.replace("## ", "### ", 1) if line.startswith("## ") else line for line in body.splitlines()]
    for title, imgs, notes in sections:
        md += ["", f"## {title}", ""] + [" ".join(f"![{Path(p).stem}]({p})" for p in imgs)] + ([""] + notes if notes else [])
    write_atomic(out / "index.md", "\n".join(md) + "\n")
    write_atomic(out / "index.html", to_html(md, f"defa-yade report: {study}"))
    print(f"report: {out / 'index.html'}")
    return out


def main(argv=None):
    import argparse

    from materials.errors import ConfigError
    from materials.schema import safe_name
    ap = argparse.ArgumentParser(prog="python3 -m postprocess.report",
                                 description="Write a study's report from its case folders (results/<study>/).")
    ap.add_argument("study", nargs="?", default="default", help="the study's name (default: %(default)s)")
    args = ap.parse_args(argv)
    try:
        safe_name(args.study, "command line", "STUDY")
        if not any((results_root() / args.study).glob("*/run.json")):
            raise ConfigError("command line", "STUDY", f"a study with finished cases in {results_root()} "
                              f"(run: python3 -m yade_scripts.study configs/<study>.json)", args.study)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    build(args.study)
    return 0


if __name__ == "__main__":
    sys.exit(main())
