"""The paper's Table 2 reproduced: every quantity of each concrete as measured, as the Table 2 set,
the Eq. set and the determined set simulate it, and as the other concrete's determination predicts it.

Pure numbers from the study's case folders, the calibration and the determinations' summaries; the
report lays them out (postprocess.report) and comparison.csv carries them row by row."""
import numpy as np

from materials import params
from postprocess.experiments import load_record

# quantity -> (label with unit, the record's field); the determinations' three targets keep their names
QUANTITIES = {"E": ("E (1e4 N/mm2)", "E"), "nu": ("nu (-)", "nu"), "peak_tau": ("C = peak tau at sigma_n 0 (N/mm2)", "peak_tau"),
              "mu": ("mu, friction series (-)", "friction"), "ft": ("ft, direct tension (N/mm2)", "ft"),
              "tensile_strain": ("tensile strain (1e-6)", None)}   # Table 2's, not among a record's values
MODELS = ("table2", "eq", "determined", "predicted")   # the columns, in this order
RELATIVE = ("E", "peak_tau", "ft")   # judged relative to the measured value; mu and nu absolute


def within(q, sim, measured, tol):
    """Whether a simulated value meets the measured one within tolerance tol (relative for RELATIVE)."""
    if sim is None or measured is None or np.isnan(sim):
        return None
    return bool(abs(sim / measured - 1.0) <= tol if q in RELATIVE else abs(sim - measured) <= tol)


def tolerances(record, calibration_spec):
    """Per quantity, what counts as a match: the record's own noise (one sd) for the measured
    strengths, the calibration's tolerances for E and nu (the record gives them without noise)."""
    v, n = record["values"], record["noise"]
    tol = {"E": calibration_spec["E_tolerance_pct"] / 100.0, "nu": calibration_spec["nu_tolerance"]}
    for q, (_, field) in QUANTITIES.items():
        if field in n and q not in tol and n[field] > 0:
            tol[q] = n[field] / v[field] if q in RELATIVE else n[field]
    return tol


def rows(records, shear_peak, friction_mu, ft, elastic, strain, determined, predicted, calibration_spec):
    """One row per (record, quantity). shear_peak, ft: set name -> N/mm2 (the study's cases);
    friction_mu: set name -> the friction series' slope; elastic: wc -> (E in 1e4 N/mm2, nu) of the
    virtual compression test; strain: set name -> its tensile strain (1e-6), an input;
    determined, predicted: record -> summary (a determination's, the prediction of the record)."""
    out = []
    for name in records:
        rec = load_record(name)
        wc = params.material_set(rec["material_set"]).wc
        sets = {"table2": f"wc{wc}-test", "eq": f"wc{wc}-eq"}
        tol = tolerances(rec, calibration_spec)
        d, p = determined.get(name), predicted.get(name)
        for q, (label, field) in QUANTITIES.items():
            measured = rec["values"].get(field) if field else params.paper_facts()["concrete"][wc][q]["value"]
            r = {"record": name, "quantity": q, "label": label, "measured": measured,
                 "noise": rec["noise"].get(field) or None, "tolerance": tol.get(q)}
            for m in ("table2", "eq"):
                r[m] = {"E": (elastic.get(wc) or (None, None))[0], "nu": (elastic.get(wc) or (None, None))[1],
                        "peak_tau": shear_peak.get(sets[m]), "mu": friction_mu.get(sets[m]), "ft": ft.get(sets[m]),
                        "tensile_strain": strain.get(sets[m])}[q]
            for m, s, key in (("determined", d, "simulated"), ("predicted", p, "predicted")):
                if s is None:
                    r[m] = r[f"{m}_sd"] = None
                elif q in s[key]:   # the ensemble's seed mean and sd
                    r[m], r[f"{m}_sd"] = s[key][q]["mean"], s[key][q]["sd"]
                else:   # E and nu: the set's own, which the lattice reproduces as for the paper sets
                    r[m] = r["table2"] if q in ("E", "nu") else (s["material_set"]["tensile_strain"] * 1e6
                                                                 if q == "tensile_strain" else None)
                    r[f"{m}_sd"] = None
            r["input"] = q == "tensile_strain"   # the separation strain L_ut / L0 - 1 of every link: set, not simulated
            r["verdict"] = verdict(q, r)
            out.append(r)
    return out


def verdict(q, r):
    if r["input"]:
        return "input of every set (L_ut), not simulated"
    if r["measured"] is None:
        return "not measured"
    met = [m for m in MODELS if within(q, r[m], r["measured"], r["tolerance"])]
    judged = [m for m in MODELS if r[m] is not None]
    if not judged:
        return "not simulated"
    return ("met by " + ", ".join(met)) if met else "met by none"


def comparison_rows(table, names):
    """comparison.csv's rows: case, quantity, simulation, experiment, difference_pct; names: record
    -> {model: case name} (det-<record>, pred-<from>-to-<record>, the paper sets by name)."""
    out = []
    for r in table:
        if r["input"] or r["measured"] is None:
            continue
        for m in MODELS:
            if r[m] is not None:
                out.append({"case": names[r["record"]][m], "quantity": r["quantity"], "simulation": r[m],
                            "experiment": r["measured"], "difference_pct": 100.0 * (r[m] / r["measured"] - 1.0)
                            if r["measured"] else None})
    return out
