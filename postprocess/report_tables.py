"""The study report's tables and the numbers in them, computed from the cases: the case table,
the friction fit, the crack sequence, the quasi-static and rate checks, Table 2 reproduced, and
Markdown tables."""
import json
from pathlib import Path

import numpy as np

from materials import params
from postprocess import features, paper_table, stresses
from postprocess.results_io import ROOT, determination_summary, results_root

MPA = params.MPA


CRACK_MODES = ("tension_cutoff", "crack_separation", "crack_slide")   # the breaks of intact links: the cracks


def friction_fit(cases, wc):
    # the series plus its sigma_n = 0 point, the Table 2 test-set case (not the half-rate rate_check case)
    pts = sorted({(c.sigma_n, c.peak_tau) for c in cases if c.mat["wc"] == wc and
                  (c.series == "friction" or (c.series == "table2" and c.mat["name"].endswith("test")))})
    if len({p[0] for p in pts}) < 2:
        return None
    sn, tp = np.array(pts).T
    mu, C = np.polyfit(sn, tp, 1)
    return {"C_macro": float(C), "mu_macro": float(mu), "sigma_n": sn.tolist(), "tau_peak": tp.tolist()}


def crack_sequence(c):
    """Steps of the first crack off the shear plane (left / right) and on it (postprocess.features)."""
    return features.crack_sequence(c.case["specimen"], c.events) if len(c.events) else {}


KE_FROM_PEAK_FRACTION = 0.1   # the plate starts at full speed: judge KE from 10 % of the peak displacement on


def kinetic_ratio_before_peak(c):
    """Largest kinetic / elastic energy between KE_FROM_PEAK_FRACTION of the peak displacement and the peak."""
    h = c.hist
    ip = int(h.tau.idxmax())
    d_peak = h.displacement[ip]
    sel = h.iloc[: ip + 1]
    sel = sel[(sel.displacement >= KE_FROM_PEAK_FRACTION * d_peak) & (sel.elastic_energy > 0)]
    return float((sel.kinetic_energy / sel.elastic_energy).max()) if len(sel) else float("nan")


def quasi_static(cases):
    """Each rate_check case against the Table 2 case it slows down."""
    out = {}
    for slow in (c for c in cases if c.series == "rate_check"):
        fast = next((c for c in cases if c.series == "table2" and c.mat["name"] == slow.mat["name"]
                     and c.sigma_n == slow.sigma_n), None)
        if fast is None:
            continue
        out[slow.mat["name"]] = {
            "velocity_mm_s": fast.case["loading"]["plate_velocity"], "velocity_slow_mm_s": slow.case["loading"]["plate_velocity"],
            "peak_tau": fast.peak_tau, "peak_tau_slow": slow.peak_tau,
            "peak_change_pct": pct(fast.peak_tau, slow.peak_tau),
            "ke_ratio_max_before_peak": kinetic_ratio_before_peak(fast),
            "ke_ratio_max_before_peak_slow": kinetic_ratio_before_peak(slow), "fast": fast, "slow": slow}
    return out


def pct(sim, ref):
    return 100.0 * (sim - ref) / ref


def case_row(c):
    """One row of the study's case table (units in the column names)."""
    r, h = c.run, c.hist
    ip = int(h.tau.idxmax())
    ev = r.get("events_by_mode", {})
    return {"case": c.id, "series": c.series, "material_set": c.mat["name"], "sigma_n_N/mm2": c.sigma_n,
            "plate_velocity_mm/s": c.case["loading"]["plate_velocity"], "peak_tau_N/mm2": c.peak_tau,
            "gamma_at_peak_1e-6": float(h.gamma[ip]) * 1e6, "displacement_at_peak_mm": float(h.displacement[ip]) * 1e3,
            "stop_reason": r["stop_reason"], "steps": r["steps"], "wall_time_s": r["wall_time_s"],
            "max_KE/E_el_before_peak": kinetic_ratio_before_peak(c),
            **{f"n_{m}": ev.get(m, 0) for m in CRACK_MODES + ("separation",)},
            "false_breaks_undone": r.get("false_breaks_undone", 0)}


def rate_convergence(cases):
    """Each set run at several plate velocities: peak and crack sequence against the half-rate run."""
    out = []
    for name in sorted({c.mat["name"] for c in cases if c.series in ("rate_convergence", "rate_check")}):
        runs = [c for c in cases if c.mat["name"] == name and c.sigma_n == 0 and
                c.series in ("table2", "rate_check", "rate_convergence")]
        v0 = next((c.case["loading"]["plate_velocity"] for c in runs if c.series == "table2"), None)
        if v0 is None:
            continue
        by_v = {c.case["loading"]["plate_velocity"]: c for c in runs}
        for v, c in sorted(by_v.items()):
            half = by_v.get(v / 2)
            seq, seq_h = crack_sequence(c), crack_sequence(half) if half else {}
            out.append({"set": name, "factor": v / v0, "velocity_mm/s": v, "peak_tau": c.peak_tau, "steps": c.run["steps"],
                        "initial_stiffness": c.initial_shear_modulus(),
                        "stiffness_change_vs_half_rate_pct": pct(c.initial_shear_modulus(), half.initial_shear_modulus())
                        if half else float("nan"),
                        "peak_change_vs_half_rate_pct": pct(c.peak_tau, half.peak_tau) if half else float("nan"),
                        "bending_first": seq.get("bending_before_shear"),
                        "same_sequence_as_half_rate": (seq.get("bending_before_shear") == seq_h.get("bending_before_shear"))
                        if half else None})
    return out


def elastic_of(assembly):
    """w/c -> (E in 1e4 N/mm2, nu) of the virtual compression test (make calibrate) on this packing,
    and the calibration's tolerances; ({}, None) where it has not run."""
    p = results_root() / "materials" / "calibration.json"
    if not p.exists():
        return {}, None
    cal = json.loads(p.read_text())
    return ({params.paper_set(wc, "test").wc: (r["E_measured"] / MPA / 1e4, r["nu_measured"])
             for wc in params.WC_VALUES for r in cal["cases"]
             if r["assembly"] == assembly and r["material_set"] == params.paper_set(wc, "test").name}, cal["spec"])


def table2(study_json, main, cases, tension):
    """The paper's Table 2 reproduced (postprocess.paper_table) from this study's cases and the
    determinations it ran -> (rows, comparison rows, {record: summary path}), ([], [], {}) without records."""
    records = study_json["study"].get("determined_sets", [])
    if not records or not main:
        return [], [], {}
    elastic, spec = elastic_of(main[0].case["assembly"])
    if spec is None:
        return [], [], {}
    sources, determined, predicted = {}, {}, {}
    for rec in records:
        p, s = determination_summary("determine", rec)
        if s:
            sources[f"determined from {rec}"], determined[rec] = (str(p), s.get("provenance"), s["wall_s"]), s
        for other in records:
            q, ps = determination_summary("predict", f"{other}-to-{rec}")
            if other != rec and ps:
                sources[f"{rec} predicted from {other}"], predicted[rec] = (str(q), ps.get("provenance"), ps["wall_s"]), ps
    peak = {c.mat["name"]: c.peak_tau for c in main if c.sigma_n == 0}
    mu = {f"wc{wc}-test": f["mu_macro"] for wc in params.WC_VALUES if (f := friction_fit(cases, wc))}
    strain = {c.mat["name"]: c.mat["tensile_strain"] * 1e6 for c in main}
    rows = paper_table.rows(records, peak, mu, tension, elastic, strain, determined, predicted, spec)
    names = {}
    for rec in records:
        wc = params.material_set(paper_table.load_record(rec)["material_set"]).wc
        names[rec] = {"table2": f"wc{wc}-test", "eq": f"wc{wc}-eq", "determined": f"det-{rec}",
                      "predicted": predicted[rec]["material_set"]["name"] if rec in predicted else None}
    return rows, paper_table.comparison_rows(rows, names), sources


def table2_markdown(rows, sources):
    """Table 2 as the report's first table: one line per quantity, a column per model."""
    def val(r, m):
        v = r[m]
        if v is None or (isinstance(v, float) and np.isnan(v)):
            return "-"
        sd = r.get(f"{m}_sd")
        f = "{:.0f}" if r["quantity"] == "tensile_strain" else "{:.3f}"
        return f.format(v) + (f" ± {sd:.3f}" if sd else "")
    lines = ["| record | quantity | measured (noise) | Table 2 set | Eq. set | determined (seed mean ± sd) | "
             "predicted from the other w/c | verdict (within the record's noise) |", "|" + "---|" * 8]
    for r in rows:
        meas = "-" if r["measured"] is None else ("{:.0f}" if r["input"] else "{:.3f}").format(r["measured"]) + (
            f" ({r['noise']:.3f})" if r["noise"] else "")
        lines.append(f"| {r['record']} | {r['label']} | {meas} | " + " | ".join(val(r, m) for m in paper_table.MODELS)
                     + f" | {r['verdict']} |")
    lines += ["", "Where the determined and predicted columns come from (the user's own results where they exist, "
              "else the determinations shipped with the package in `materials/determined/`):", ""]
    for k, (path, prov, wall) in sources.items():
        made = (f"model version {prov.get('model_version')}, config key {prov.get('config_key')}, commit "
                f"{(prov.get('commit') or '?')[:10]}, {prov.get('date')}") if prov else "no provenance recorded"
        lines.append(f"* {k}: {shown(path)} ({made}; {wall / 60:.0f} min of wall time)")
    lines += ["", "To redo them: `make determine RECORD=paper-wc0.6`, `make determine RECORD=paper-wc0.9`, "
              "`make predict FROM=paper-wc0.6 TO=paper-wc0.9` and the other way, then `make ship-determinations` "
              "to make them the package's."]
    return lines


def shown(path):
    """A path as the reader finds it: from the package root, or the results folder's parent, where it lies inside."""
    p = Path(path)
    root = next((r for r in (ROOT, results_root().parent) if p.is_relative_to(r)), None)
    return str(p.relative_to(root)) if root else str(p)


QUASI_STATIC_PCT = 2.0   # a rate is quasi-static when halving it moves the peak by less than this


def rate_remarks(rc):
    """What the rate series says, in words computed from it: per set, the peak and stiffness at each
    velocity against the study's own (factor 1), and the fastest rate still quasi-static."""
    out = []
    for name in sorted({r["set"] for r in rc}):
        rows = sorted((r for r in rc if r["set"] == name), key=lambda r: r["factor"])
        base = next((r for r in rows if r["factor"] == 1.0), None)
        if base is None:
            continue
        faster = [f"{r['factor']:g}x: peak {pct(r['peak_tau'], base['peak_tau']):+.1f} %, initial stiffness "
                  f"{pct(r['initial_stiffness'], base['initial_stiffness']):+.1f} %" for r in rows if r["factor"] > 1]
        ok = [r["factor"] for r in rows if abs(r["peak_change_vs_half_rate_pct"]) < QUASI_STATIC_PCT]
        out.append(f"* {name}, against the study's plate velocity ({base['velocity_mm/s']:g} mm/s): "
                   + ("; ".join(faster) or "no faster run") + ". "
                   + (f"The fastest run whose peak moves less than {QUASI_STATIC_PCT:g} % when its velocity is halved: "
                      f"{max(ok):g}x." if ok else f"No run's peak is within {QUASI_STATIC_PCT:g} % of the half-rate run's."))
    return out


def md_table(rows, cols, fmt=None):
    """A Markdown table of dict rows: header, separator, one line per row."""
    fmt = fmt or {}

    def cell(r, k):
        v = r[k]
        if v is None or (isinstance(v, float) and np.isnan(v)):
            return "-"
        return fmt[k].format(v) if k in fmt and isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)] + \
           ["| " + " | ".join(cell(r, k) for k in cols) + " |" for r in rows]


def stiffness_rows(cases):
    """What the tau-gamma slope compares (stresses.stiffness_reading) for each case at sigma_n 0."""
    return [r for c in cases if c.sigma_n == 0 and (r := stresses.stiffness_reading(c))]


def stiffness_remarks(rows):
    """The initial slope's gap to E / 2(1 + nu), taken apart per case into the three ratios whose
    product it is: nominal tau over the plane's stress at the gauge, that stress over G times the
    gauge circle's affine gamma, and the affine gamma over the rosette's."""
    out = []
    for r in rows:
        a = r["tau_nominal"] / r["tau_at_gauge"]
        b = r["G_gauge_affine"] / r["G_elastic"]
        g = r["gamma_affine_1e-6"] / r["gamma_rosette_1e-6"]
        out.append(f"* {r['case']} (at its {r['snapshot'].replace('_', ' ')} snapshot): P / A over E / 2(1 + nu) "
                   f"x the rosette's gamma is {r['G_nominal_rosette'] / r['G_elastic']:.2f} = {a:.2f} (P / A over the "
                   f"shear stress on the plane along the rosette's {r['gauge_length_mm']:g} mm; the shear part carries "
                   f"{r['shear_part_share']:.0%} of P across the plane) x {b:.2f} (that stress over G x the affine "
                   f"gamma of the disks in the rosette's circle) x {g:.2f} (the affine gamma over the rosette's).")
    return out


def gamma_reversals(c):
    """The largest fall of the rosette's gamma before the peak, with tau and the tension cut-offs
    where it falls: the first cracks unload the gauge. None where gamma never falls."""
    h = c.hist.iloc[: int(c.hist.tau.idxmax()) + 1]
    g = h.gamma.to_numpy()
    drop = np.maximum.accumulate(g) - g
    k = int(np.argmax(drop))
    if drop[k] <= 0:
        return None
    j = int(np.argmax(g[: k + 1]))   # where gamma was highest before it fell
    return {"case": c.id, "gamma_fall_1e-6": float(drop[k]) * 1e6, "tau_from": float(h.tau.iloc[j]) / MPA,
            "tau_to": float(h.tau.iloc[k]) / MPA, "cutoffs_from": int(h.n_tension_cutoff.iloc[j]),
            "cutoffs_to": int(h.n_tension_cutoff.iloc[k])}


LOCATION_FEATURES = ("upper_share", "shear_share", "lower_share", "plate_share", "plate_cracking", "failure_outside")


def location_notes(cases):
    """Where each case cracks and fails (postprocess.features' crack-location regimes), with what the
    paper saw of its set-up (Section 4)."""
    rows = []
    for c in cases:
        f = features.location_features(c.case["specimen"], features.concrete_cracks(c.events),
                                       int(c.hist.step[c.hist.tau.idxmax()]))
        sp = c.case["specimen"]
        rows.append({"case": c.id, "prestress": sp["prestress"], "bars": len(sp["bar_rows"]), **f})
    return (["Shares of the concrete cracks before the peak by part, the share within a plate's width of the load "
             f"and support plates, whether at least {features.PLATE_MIN_CRACKS} cracks lie there, and whether most "
             "cracks after the peak lie outside the shear part (postprocess/features.py). The paper's set-up has "
             "bars in the upper and lower parts and post-tensions them; it reports (Section 4) that its first "
             "specimens, without bars, failed in the upper and lower parts instead of on the shear plane, and that "
             "with bars but no prestress cracks still formed under the load and the support.", ""]
            + md_table(rows, ["case", "prestress", "bars", *LOCATION_FEATURES],
                       {k: "{:.2f}" for k in LOCATION_FEATURES[:4]} | {"prestress": "{:g}", "plate_cracking": "{:.0f}",
                                                                     "failure_outside": "{:.0f}"}))


def setup_words(c):
    """A case's set-up (post-tension of the upper and lower parts, bars) and what the paper says of it."""
    sp = c.case["specimen"]
    prestress, bars = sp["prestress"] > 0, bool(sp["bar_rows"])
    said = {(True, True): "the paper's set-up (Fig. 3b, d); bending cracks on both sides before the shear-plane crack (Section 6)",
            (False, True): "the paper's preliminary tests with bars: cracks still formed under the load and the support (Section 4)",
            (False, False): "the paper's first preliminary tests: the load did not reach the shear plane, the upper and lower parts "
                            "failed (Section 4)",
            (True, False): "not tested in the paper"}[(prestress, bars)]
    return f"prestress {sp['prestress']:g} N/mm2, {'bars' if bars else 'no bars'}: {said}"
