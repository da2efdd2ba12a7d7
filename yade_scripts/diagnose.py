"""Sim-to-real gap diagnosis: `make diagnose` (the paper) and `make validate-diagnosis` (blind).

  /usr/bin/python3 -m yade_scripts.diagnose paper [configs/diagnosis.json]
  /usr/bin/python3 -m yade_scripts.diagnose validate SEED N [configs/diagnosis-validation.json]

Both build the effect library's signatures from sensitivity runs (baseline over seeds, every
effect at a few magnitudes), run on the Dask sweep runner and reused by config hash. The numbers
are computed by postprocess.diagnosis; this module only decides what to run."""
import argparse
import json
import sys
import time
import warnings

import numpy as np

from materials import params
from materials.errors import ConfigError
from materials.schema import check_fields, integer, list_of, nullable, number, obj, optional, safe_name, text
from postprocess import diagnosis as dg
from postprocess.experiments import load_record
from postprocess.features import FEATURES, case_features
from postprocess.results_io import RESULTS, write_atomic, write_json
from yade_scripts import effects
from yade_scripts.cases import OVERRIDES, ROOT, make_case, read_base, read_config
from yade_scripts.loading import validate_loading
from yade_scripts.specimen import load_specimen
from yade_scripts.study import run_sweep

RUNS = RESULTS / "diagnosis-runs"   # every library, synthetic and rerun case, reused by config hash
CRACK_SEQUENCE_NOISE = 0.3   # an observed crack sequence (0 / 1) is misread this often (the paper records' value)
DETECT_MARGIN = 1.5   # a drawn effect must stand out by this x the gap limit (yade_scripts.diagnose.detectability)
CALIBRATION_SEED = 0   # the noise draws of the limits' calibration: fixed, so a diagnosis repeats exactly
SEED = integer(0, 2 ** 32 - 1)
COMMON_SCHEMA = {   # both diagnosis configs
    "name": safe_name, "specimen": text(), "loading": text(),
    "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "seeds": list_of(SEED, 2, 50, distinct=True),
    "baseline_seeds": optional(list_of(SEED, 0, 50, distinct=True), []),
    "sensitivity": obj({"magnitudes": list_of(number(0.0, 1.0, lo_open=True), 1, 10, distinct=True)}),
    "workers": integer(1, 64), "scheduler": optional(nullable(text())),
}
PAPER_SCHEMA = {**COMMON_SCHEMA, "records": list_of(safe_name, 1, 20, distinct=True)}
VALIDATION_SCHEMA = {**COMMON_SCHEMA, "material_set": text(),
                     "fractions": obj({"out_of_library": number(0.0, 1.0), "null": number(0.0, 1.0)}),
                     "noise_rel": list_of(number(0.0, 0.5, lo_open=True), 2, 2)}


def load_config(path, fields):
    """A diagnosis config checked whole (its records and material set too) before any run."""
    src = str(path)
    cfg = check_fields(read_config(path, src), fields, src)
    if set(cfg["baseline_seeds"]) & set(cfg["seeds"]):
        raise ConfigError(src, "baseline_seeds", "further seeds for the baseline only, none of 'seeds'", cfg["baseline_seeds"])
    if "records" in cfg:
        for j, name in enumerate(cfg["records"]):
            try:
                load_record(name)
            except ConfigError as e:
                raise ConfigError(src, f"records[{j}]", f"a readable experiment record ({e})", name) from None
    if "material_set" in cfg:
        params.material_set(cfg["material_set"])
    if "fractions" in cfg and sum(cfg["fractions"].values()) > 1.0:
        raise ConfigError(src, "fractions", "out_of_library + null <= 1", cfg["fractions"])
    if "noise_rel" in cfg and cfg["noise_rel"][0] > cfg["noise_rel"][1]:
        raise ConfigError(src, "noise_rel", "[low, high] with low <= high", cfg["noise_rel"])
    return cfg, read_base(cfg, src)


class Library:
    """Baseline and sensitivity runs of one material set, and the signatures they give."""

    def __init__(self, cfg, spec, loading, material_set, runs_dir):
        self.cfg, self.runs = cfg, runs_dir
        self.lib = effects.library()
        self.names = effects.names(self.lib, "effects")
        self.mat = params.material_set(material_set).to_dict()
        self.spec, self.loading = spec, loading

    def base_case(self, seed, series="baseline"):
        return make_case(self.cfg["name"], series, self.mat, {**self.spec, "seed": int(seed)}, self.loading)

    def with_effect(self, name, u, seed, series):
        c = self.base_case(seed, series)
        if not name:
            return c
        c = effects.apply(c, name, u, self.lib)
        c = make_case(c["study"], series, c["material"], c["specimen"], c["loading"])   # id of the changed case
        c["effect"] = {"name": name, "magnitude": u}
        return c

    @property
    def base_seeds(self):
        return self.cfg["seeds"] + self.cfg["baseline_seeds"]

    def known(self, features):
        """Those of the features that some baseline run has (the others cannot be compared)."""
        return [f for f, m in zip(features, self.model(list(features))[0]) if not np.isnan(m)]

    def cases(self):
        """Baseline over the seeds (and the baseline-only seeds), every effect at each magnitude over
        the same seeds (paired): the first len(seeds) baseline cases pair with the sensitivity runs."""
        base = [self.base_case(s) for s in self.base_seeds]
        sens = {(e, u): [self.with_effect(e, u, s, "sensitivity") for s in self.cfg["seeds"]]
                for e in self.names for u in self.cfg["sensitivity"]["magnitudes"]}
        return base, sens

    def build(self):
        base, sens = self.cases()
        run_all(self.cfg, base + [c for g in sens.values() for c in g], self.runs, "library")
        self.base_rows = [features_of(self.runs, c) for c in base]
        self.sens_rows = {k: [features_of(self.runs, c) for c in g] for k, g in sens.items()}
        return self

    def model(self, features, exclude=None):
        """Baseline mean, seed scatter and one signature per effect over these features, from every
        seed but `exclude`.

        A signature is the baseline mean plus the seed-by-seed (paired) change the effect makes,
        so the seeds' own scatter cancels out of it."""
        keep = [i for i, seed in enumerate(self.base_seeds) if seed != exclude]
        paired = [i for i, seed in enumerate(self.cfg["seeds"]) if seed != exclude]
        base = [self.base_rows[i] for i in keep]
        sens = {k: [g[i] for i in paired] for k, g in self.sens_rows.items()}
        mean, _ = dg._mean_sd(base, features)
        sd = dg.pooled_sd([base] + list(sens.values()), features)
        b = dg.feature_matrix([self.base_rows[i] for i in paired], features)
        sigs = {}
        for e in self.names:
            us = [0.0] + list(self.cfg["sensitivity"]["magnitudes"])
            means, sds = [mean], [np.zeros(len(features))]
            for u in us[1:]:
                a = dg.feature_matrix(sens[(e, u)], features)
                with warnings.catch_warnings():   # a feature missing in every run of the group: no change known
                    warnings.simplefilter("ignore", RuntimeWarning)
                    delta, spread = np.nanmean(a - b, 0), np.nanstd(a - b, 0, ddof=1)
                means.append(mean + np.nan_to_num(delta))
                sds.append(np.nan_to_num(spread))
            sigs[e] = dg.signature(us, means, sds)
        return mean, sd, sigs

    def folds(self, features):
        """Leave-one-seed-out pseudo-experiments for dg.calibrate: per held-out seed the model
        without it, its baseline run (no effect) and its runs of known effect. (Seed deviations of
        the sensitivity groups are not used as no-effect runs: some effects change the scatter.)"""
        out = []
        for i, seed in enumerate(self.base_seeds):
            mean, sd, sigs = self.model(features, exclude=seed)
            fill = lambda v: np.where(np.isnan(v), mean, v)  # noqa: E731  (a feature the run lacks: no information)
            null = [fill(dg.feature_matrix([self.base_rows[i]], features)[0])]
            true = []
            if seed in self.cfg["seeds"]:
                j = self.cfg["seeds"].index(seed)
                true = [(fill(dg.feature_matrix([g[j]], features)[0]), e, u) for (e, u), g in self.sens_rows.items()]
            out.append((mean, sd, sigs, null, true))
        return out


def features_of(runs, case):
    return case_features(runs / case["case_id"])


def run_all(cfg, cases, runs, label):
    for c in cases:   # a bad effect range stops here, before any run
        where = f"{label} case {c['case_id']}" + (f" (effect {c['effect']['name']} at {c['effect']['magnitude']:.3g}, "
                                                  f"materials/effects.json)" if c.get("effect") else "")
        load_specimen(c["specimen"], where)
        validate_loading(c["loading"], where)
    runs.mkdir(parents=True, exist_ok=True)
    results, _ = run_sweep(cases, runs, int(cfg["workers"]), cfg.get("scheduler"), label=label)
    failed = [r["case_id"] for r in results if r["status"] == "failed"]
    if failed:
        raise SystemExit(f"{len(failed)} run(s) failed, see their log.txt under {runs}: {failed}")


def diagnose_record(lib, rec):
    """Gap table, verdict (limits calibrated on the library's own runs with this record's noise),
    and the gap once the chosen effect is added (rerun over the seeds)."""
    feats = lib.known([f for f in FEATURES if f in rec["values"]])
    mean, sd, sigs = lib.model(feats)
    x = np.array([rec["values"][f] for f in feats])
    noise = [rec["noise"].get(f, 0.0) for f in feats]
    s = dg.scatter(mean, sd, noise)
    limits = dg.calibrate(lib.folds(feats), noise, np.random.default_rng(CALIBRATION_SEED))
    gaps = dg.gap_table(rec["values"], rec["noise"], mean, sd, feats)
    d = dg.decide(x, s, mean, sigs, limits)
    out = {"record": rec["name"], "features": feats, "gap_table": gaps, **d,
           "detectable_from": {e: dg.detectable_from(g, mean, s, limits["lr"], 1.0) for e, g in sigs.items()}}
    if d["verdict"] == "attributed":
        rerun = [lib.with_effect(d["effect"], d["magnitude"], seed, "rerun") for seed in lib.cfg["seeds"]]
        run_all(lib.cfg, rerun, lib.runs, f"rerun with {d['effect']}")
        after, _ = dg._mean_sd([features_of(lib.runs, c) for c in rerun], feats)
        z_before = (x - mean) / s
        z_after = (x - after) / s
        out["after"] = [{"feature": f, "simulation": float(a), "z": float(z)} for f, a, z in zip(feats, after, z_after)]
        out["shrink"] = dg.shrink(z_before, z_after)
        out["shrink_squared"] = dg.shrink_squared(z_before, z_after)
        out["shrink_raw"] = dg.shrink_raw(z_before, z_after)
    return out


def study_peak(material_set, sigma_n, study="default"):
    """Peak tau (N/mm2) of the full-size study case with this set, if `make study` has run."""
    d = RESULTS / study
    for f in sorted(d.glob("*/run.json")) if d.exists() else []:
        run = json.loads(f.read_text())
        c = run.get("case", {})
        if (run.get("completed") and c.get("series") == "table2" and c["material"]["name"] == material_set
                and c["specimen"]["lateral_stress"] == sigma_n):
            return {"peak_tau": run["peak_tau"] / 1e6, "radius_mm": c["specimen"]["radius"], "case": c["case_id"]}
    return None


# -- the paper ---------------------------------------------------------------------------------
def paper(cfg_path="configs/diagnosis.json"):
    t0 = time.time()
    cfg, (spec, loading) = load_config(ROOT / cfg_path, PAPER_SCHEMA)
    out = RESULTS / "diagnosis"
    results = []
    for name in cfg["records"]:
        rec = load_record(name)
        lib = Library(cfg, {**spec, "lateral_stress": rec["sigma_n"]}, loading, rec["material_set"], RUNS).build()
        r = diagnose_record(lib, rec)
        r["study_peak_tau"] = study_peak(rec["material_set"], rec["sigma_n"])
        results.append(r)
    summary = {"records": results, "combined": dg.combined_z(results) if len(results) > 1 else [],
               "specimen": {"radius_mm": spec["radius"], "reduced": True},
               "wall_time_s": time.time() - t0}
    write_json(out / "summary.json", summary)
    from postprocess.diagnosis_report import write_paper_report
    write_paper_report(out, summary)
    print(f"diagnosis: {out / 'report.html'} ({time.time() - t0:.0f} s)")
    return 0


# -- blind validation --------------------------------------------------------------------------
def detectability(cfg, lib, figure=None):
    """Per library effect, the smallest magnitude the diagnosis specimen can reveal (None: none):
    where the effect's noise-free detection statistic reaches DETECT_MARGIN x the gap limit, with
    measurement noise at the middle of the validation's noise range. Measured on the library;
    `figure`: a path for the statistic against magnitude."""
    feats = lib.known(FEATURES)
    mean, sd, sigs = lib.model(feats)
    rel = float(np.mean(cfg["noise_rel"]))
    noise = [CRACK_SEQUENCE_NOISE if f == "bending_first" else rel * abs(m) for f, m in zip(feats, mean)]
    s = dg.scatter(mean, sd, noise)
    limit = dg.default_limits(len(feats), len(sigs))["lr"]
    if figure:
        from postprocess.diagnosis_report import fig_detectability
        u = np.linspace(0, 1, 51)
        fig_detectability(u, {e: [dg.detection_statistic(sigs[e], mean, s, uu) for uu in u] for e in lib.names},
                          DETECT_MARGIN * limit, figure)
    return {e: dg.detectable_from(sigs[e], mean, s, limit, DETECT_MARGIN) for e in lib.names}


def draw_experiments(cfg, lib, seed, n, detectable):
    """N synthetic experiments: (case, answer). The answer key never goes where the diagnosis reads.
    Library effects are drawn among those the specimen can reveal, each from the larger of
    draw_min and its detectable magnitude up to 1."""
    rng = np.random.default_rng(seed)
    ool = effects.names(lib.lib, "out_of_library")
    drawable = [e for e in lib.names if detectable.get(e) is not None]
    if not drawable:
        raise SystemExit("no library effect is detectable on the diagnosis specimen: nothing to validate")
    least = 1 if n >= 3 else 0   # from N = 3 on, at least one null and one out-of-library case
    n_ool = max(least, int(round(cfg["fractions"]["out_of_library"] * n)))
    n_null = max(least, int(round(cfg["fractions"]["null"] * n)))
    kinds = (["null"] * n_null + ["out_of_library"] * n_ool + ["library"] * max(n - n_null - n_ool, 0))[:n]
    rng.shuffle(kinds)
    lo_noise, hi_noise = cfg["noise_rel"]
    drawn = []
    for i, kind in enumerate(kinds):
        effect = None if kind == "null" else str(rng.choice(drawable if kind == "library" else ool))
        u_lo = max(lib.lib["draw_min"], detectable.get(effect) or 0.0)
        u = float(rng.uniform(u_lo, 1.0)) if effect else 0.0
        sim_seed = int(rng.integers(10 ** 5, 10 ** 6))   # never one of the library's seeds
        case = lib.with_effect(effect, u, sim_seed, "synthetic")
        drawn.append((case, {"name": f"blind-{seed}-{i:02d}", "kind": kind, "effect": effect, "magnitude": u,
                             "seed": sim_seed, "noise_rel": float(rng.uniform(lo_noise, hi_noise)),
                             "noise_seed": int(rng.integers(2 ** 31))}))
    return drawn


def write_blind_record(folder, features, answer, material_set, sigma_n):
    """The experiment as a user would record it: measured values with noise, no hint of the cause."""
    rng = np.random.default_rng(answer["noise_seed"])
    measured = {}
    for f, v in features.items():
        if np.isnan(v):
            continue
        if f == "bending_first":
            measured[f] = {"value": v, "noise": CRACK_SEQUENCE_NOISE, "how": "observed crack sequence"}
            continue
        sd = answer["noise_rel"] * max(abs(v), 1e-9)
        measured[f] = {"value": float(v + sd * rng.standard_normal()), "noise": sd, "how": "synthetic measurement"}
    rec = {"name": answer["name"], "specimen": "configs/specimen.json", "material_set": material_set,
           "sigma_n": sigma_n, "measured": measured, "curves": []}
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{answer['name']}.json"
    p.write_text(json.dumps(rec, indent=2))
    return p


def score(key, verdicts):
    lib_cases = [k for k in key if k["kind"] == "library"]
    hits = [k for k in lib_cases if verdicts[k["name"]]["effect"] == k["effect"]]
    mag_err = [abs(verdicts[k["name"]]["magnitude"] - k["magnitude"]) / k["magnitude"] for k in hits]
    shrinks = {m: [verdicts[k["name"]][m] for k in lib_cases if m in verdicts[k["name"]]]
               for m in ("shrink", "shrink_squared", "shrink_raw")}
    false = lambda kind: sum(1 for k in key if k["kind"] == kind and verdicts[k["name"]]["verdict"] == "attributed")  # noqa: E731
    return {"cases": len(key), "library_cases": len(lib_cases),
            "null_cases": sum(1 for k in key if k["kind"] == "null"),
            "out_of_library_cases": sum(1 for k in key if k["kind"] == "out_of_library"),
            "top1_accuracy": len(hits) / len(lib_cases) if lib_cases else float("nan"),
            "magnitude_rel_error_median": float(np.median(mag_err)) if mag_err else float("nan"),
            "null_false_attributions": false("null"),
            "out_of_library_false_attributions": false("out_of_library"),
            **{f"median_{m}": float(np.median(v)) if v else float("nan") for m, v in shrinks.items()}}


def scores_markdown(s):
    lines = [f"# Blind validation, SEED={s['seed']} ({s['cases']} cases, {s['specimen']['radius_mm']:g} mm disks, "
             f"{s['wall_time_s'] / 60:.1f} min)", "",
             "| score | value | target |", "|---|---|---|",
             f"| top-1 accuracy (library cases) | {s['top1_accuracy']:.2f} | >= 0.8 |",
             f"| median relative magnitude error | {s['magnitude_rel_error_median']:.2f} | - |",
             f"| null cases attributed | {s['null_false_attributions']} of {s['null_cases']} | 0 |",
             f"| out-of-library cases attributed | {s['out_of_library_false_attributions']} of "
             f"{s['out_of_library_cases']} | 0 |",
             f"| median shrink (gap beyond scatter, Student-t loss) | {s['median_shrink']:.2f} | >= 0.5 |",
             f"| median shrink, squared z beyond scatter | {s['median_shrink_squared']:.2f} | - |",
             f"| median shrink, rms z with scatter | {s['median_shrink_raw']:.2f} | - |", "",
             "Effects drawn from the magnitude the library shows detectable (statistic >= "
             f"{s['detect_margin']:g} x the gap limit): " + ", ".join(
                 f"{e} {'not detectable' if u is None else f'from {u:.2f}'}" for e, u in s["detectable_from"].items()), "",
             "![detection statistic against magnitude](detectability.png)", "",
             "| case | kind | hidden effect | magnitude | verdict | found | magnitude | confidence | shrink |",
             "|---|---|---|---|---|---|---|---|---|"]
    f = lambda v: "" if v is None else f"{v:.2f}"  # noqa: E731
    for c in s["per_case"]:
        lines.append(f"| {c['name']} | {c['kind']} | {c['effect'] or ''} | {f(c['magnitude'])} | {c['verdict']} | "
                     f"{c['found'] or ''} | {f(c['found_magnitude'])} | {f(c['confidence'])} | {f(c['shrink'])} |")
    return "\n".join(lines) + "\n"


def validate(seed, n, cfg_path="configs/diagnosis-validation.json"):
    t0 = time.time()
    cfg, (spec, loading) = load_config(ROOT / cfg_path, VALIDATION_SCHEMA)
    if n < 1:
        raise ConfigError("make validate-diagnosis", "N", "an integer >= 1", n)
    top = RESULTS / "diagnosis-validation"
    out = top / str(seed)
    if (out / "scores.json").exists():
        raise SystemExit(f"{out / 'scores.json'} exists: a finished validation is never overwritten "
                         f"(move it aside to redo it)")
    runs = RUNS
    lib = Library(cfg, spec, loading, cfg["material_set"], runs).build()
    out.mkdir(parents=True, exist_ok=True)
    detectable = detectability(cfg, lib, figure=out / "detectability.png")
    drawn = draw_experiments(cfg, lib, seed, n, detectable)
    run_all(cfg, [c for c, _ in drawn], runs, "synthetic experiments")
    for case, ans in drawn:
        write_blind_record(out / "experiments", features_of(runs, case), ans, lib.mat["name"], spec["lateral_stress"])
    write_json(out / "answers" / "key.json", [a for _, a in drawn])   # written after, read only by the scorer
    verdicts = {}
    for p in sorted((out / "experiments").glob("*.json")):   # blind: records only
        rec = load_record(p)
        verdicts[rec["name"]] = diagnose_record(lib, rec)
    write_json(out / "diagnosis.json", verdicts)
    key = json.loads((out / "answers" / "key.json").read_text())
    scores = {**score(key, verdicts), "seed": seed, "wall_time_s": time.time() - t0,
              "detectable_from": detectable, "detect_margin": DETECT_MARGIN,
              "specimen": {"radius_mm": spec["radius"], "reduced": True},
              "per_case": [{**k, "verdict": verdicts[k["name"]]["verdict"], "found": verdicts[k["name"]]["effect"],
                            "found_magnitude": verdicts[k["name"]]["magnitude"],
                            "confidence": verdicts[k["name"]]["confidence"],
                            "shrink": verdicts[k["name"]].get("shrink")} for k in key]}
    write_json(out / "scores.json", scores)
    write_atomic(out / "scores.md", scores_markdown(scores))
    print(json.dumps({k: scores[k] for k in ("cases", "top1_accuracy", "magnitude_rel_error_median",
                                             "null_false_attributions", "out_of_library_false_attributions",
                                             "median_shrink", "wall_time_s")}))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.diagnose", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("paper", help="the paper's records against the model (make diagnose)")
    p.add_argument("config", nargs="?", default="configs/diagnosis.json")
    v = sub.add_parser("validate", help="blind validation on synthetic records (make validate-diagnosis)")
    v.add_argument("seed", type=int, help="seed of the draws (an integer >= 0)")
    v.add_argument("n", type=int, help="number of synthetic records (an integer >= 1)")
    v.add_argument("config", nargs="?", default="configs/diagnosis-validation.json")
    args = ap.parse_args(argv)
    try:
        if args.command == "paper":
            return paper(args.config)
        if args.seed < 0:
            raise ConfigError("make validate-diagnosis", "SEED", "an integer >= 0", args.seed)
        return validate(args.seed, args.n, args.config)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
