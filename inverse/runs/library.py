"""The diagnosis' simulations: the effect library's baseline and sensitivity runs of one
material set, the signatures they give, and one record diagnosed against them (the statistics
are inverse.numbers). Runs go through the study's sweep runner, reused by config hash."""
import itertools
import json
import warnings

import numpy as np

from inverse.numbers import attribution as at
from inverse.numbers import gaps as gp
from inverse.numbers import signatures as sg
from inverse.numbers import verdicts as vd
from inverse.runs import effects, shipped_runs
from inverse.runs.diagnosis_config import compared_features, regimes_of
from materials import params
from postprocess.features import FEATURES, feature_of
from postprocess.results_io import results_root
from yade_scripts.cases import as_test, check_case, make_case
from yade_scripts.study import run_sweep


def runs_root():
    """Every library, synthetic and rerun case, reused by config hash."""
    return results_root() / "diagnosis-runs"


CALIBRATION_SEED = 0   # the noise draws of the limits' calibration: fixed, so a diagnosis repeats exactly
MEAN_FOLDS = 60        # sets of held-out seeds whose means calibrate the limits for a record of several specimens
class Library:
    """Baseline and sensitivity runs of one material set, and the signatures they give."""
    specimens = ()   # (specimen, its regimes, its tension block or None) per specimen, set up in __init__

    def __init__(self, cfg, spec, loading, material_set, runs_dir, effect_names=None):
        self.cfg, self.runs = cfg, runs_dir
        self.lib = effects.library()
        self.names = effects.names(self.lib, "effects") if effect_names is None else list(effect_names)
        self.mat = params.material_set(material_set).to_dict()
        self.loading = loading
        # (specimen, its regimes, its tension block or None): the main one as the caller set it up, then
        # each further one on top of it
        self.specimens = [(spec, list(cfg.features), None)] + [
            ({**spec, **more["specimen_overrides"]}, regimes_of(more), more.get("tension"))
            for more in cfg.further_specimens]
        self.features = compared_features(cfg)

    def base_case(self, seed, series="baseline"):
        return self.case_of(self.mat, seed, series)

    def case_of(self, material, seed, series):
        """One run of the diagnosis with this material set: a case per specimen (the main one first)
        with this library's loading; features_of merges their regimes."""
        return [as_test(make_case(self.cfg.name, series, material, {**spec, "seed": int(seed)}, self.loading), block)
                for spec, _, block in self.specimens]

    def with_effect(self, name, u, seed, series):
        run = self.base_case(seed, series)
        return self.add_effect(run, name, u, series) if name else run

    def add_effect(self, run, name, u, series=None):
        out = []
        for c in run:
            block = c.get("tension")
            c = effects.apply(c, name, u, self.lib)
            c = as_test(make_case(c["study"], series or c["series"], c["material"], c["specimen"], c["loading"]), block)   # id of the changed case
            c["effect"] = {"name": name, "magnitude": u}
            out.append(c)
        return out

    def run(self, runs, label):
        """Every case of these runs (through the sweep runner, reused by hash)."""
        run_all(self.cfg, [c for r in runs for c in r], self.runs, label)

    def features_of(self, run):
        """A run's regimes, each from the specimen that compares it (the main one's for the rest)."""
        main, *more = run
        out = features_of(self.runs, main)
        for c, (_, feats, _) in zip(more, self.specimens[1:]):
            f = features_of(self.runs, c)
            out.update({k: f[feature_of(k)] for k in feats})
        return out

    @property
    def base_seeds(self):
        return self.cfg.seeds + self.cfg.baseline_seeds

    def known(self, features):
        """Those of the features that the config compares and some baseline run has."""
        features = [f for f in features if f in self.features]
        return [f for f, m in zip(features, self.model(list(features))[0]) if not np.isnan(m)]

    def cases(self):
        """Baseline over the seeds (and the baseline-only seeds), every effect at each magnitude over
        the same seeds (paired): the first len(seeds) baseline cases pair with the sensitivity runs."""
        base = [self.base_case(s) for s in self.base_seeds]
        sens = {(e, u): [self.with_effect(e, u, s, "sensitivity") for s in self.cfg.seeds]
                for e in self.names for u in self.cfg.sensitivity["magnitudes"]}
        return base, sens

    def build(self):
        base, sens = self.cases()
        self.run(base + [r for g in sens.values() for r in g], "library")
        self.base_rows = [self.features_of(r) for r in base]
        self.sens_rows = {k: [self.features_of(r) for r in g] for k, g in sens.items()}
        return self

    def model(self, features, exclude=()):
        """Baseline mean, seed scatter and one signature per effect over these features, from every
        seed but those in `exclude`.

        A signature is the baseline mean plus the seed-by-seed (paired) change the effect makes,
        so the seeds' own scatter cancels out of it."""
        keep = [i for i, seed in enumerate(self.base_seeds) if seed not in exclude]
        paired = [i for i, seed in enumerate(self.cfg.seeds) if seed not in exclude]
        base = [self.base_rows[i] for i in keep]
        sens = {k: [g[i] for i in paired] for k, g in self.sens_rows.items()}
        mean, _ = gp.mean_sd(base, features)
        sd = gp.pooled_sd([base] + list(sens.values()), features)
        b = gp.feature_matrix([self.base_rows[i] for i in paired], features)
        sigs = {}
        for e in self.names:
            us = [0.0] + list(self.cfg.sensitivity["magnitudes"])
            means, sds = [mean], [np.zeros(len(features))]
            for u in us[1:]:
                a = gp.feature_matrix(sens[(e, u)], features)
                with warnings.catch_warnings():   # a feature missing in every run of the group: no change known
                    warnings.simplefilter("ignore", RuntimeWarning)
                    delta, spread = np.nanmean(a - b, 0), np.nanstd(a - b, 0, ddof=1)
                means.append(mean + np.nan_to_num(delta))
                sds.append(np.nan_to_num(spread))
            sigs[e] = sg.signature(us, means, sds, self.realized(e, features))
        return mean, sd, sigs

    def realized(self, effect, features):
        """Per feature, how the specimen that compares it realizes the effect's magnitude
        (effects.realized_magnitude; a tension block holds no plates: None)."""
        own = [None if block else effects.realized_magnitude(effect, spec, self.lib) for spec, _, block in self.specimens]
        of = {}
        for r, (_, feats, _) in zip(own, self.specimens):   # as features_of: a further specimen's regime wins
            of.update({f: r for f in feats})
        return [of.get(f, own[0] if own else None) for f in features]

    def limits(self, features, noise, specimens=1, each=None):
        """The verdict's limits for a record of `specimens` with this noise, on the leave-one-seed-out
        folds (each: per feature, where they differ: specimens_of). A record of several specimens: its
        no-effect pseudo-records are real means of that many
        held-out baseline runs (mean_folds), not one run's deviation scaled by 1 / sqrt(n), which is
        right for normal scatter only (the crack sequence is 0 or 1, a fraction of cracks is bounded)."""
        folds = self.folds(features)
        if 1 < specimens <= len(self.base_seeds) - 2:   # the model of a mean fold keeps 2 seeds at least
            folds = [f[:3] + ([], f[4]) for f in folds] + self.mean_folds(features, specimens)
        return vd.calibrate(folds, noise, np.random.default_rng(CALIBRATION_SEED),
                            specimens=specimens if each is None else each, model_runs=len(self.base_seeds) - 1)

    def mean_folds(self, features, n):
        """No-effect pseudo-records of n specimens: per set of n baseline seeds that leaves a paired
        seed for the signatures (every such set, or MEAN_FOLDS of them), the model without them and
        the mean of their runs."""
        sets = [h for h in itertools.combinations(self.base_seeds, n) if set(self.cfg.seeds) - set(h)]
        if len(sets) > MEAN_FOLDS:
            pick = np.random.default_rng(CALIBRATION_SEED).choice(len(sets), MEAN_FOLDS, replace=False)
            sets = [sets[i] for i in sorted(pick)]
        out = []
        for held in sets:
            mean, sd, sigs = self.model(features, exclude=held)
            rows = gp.feature_matrix([self.base_rows[self.base_seeds.index(seed)] for seed in held], features)
            with warnings.catch_warnings():   # a regime no held-out run has: no information
                warnings.simplefilter("ignore", RuntimeWarning)
                x = np.nanmean(rows, 0)
            out.append((mean, sd, sigs, [gp.missing_as(x, mean)], [], n, len(self.base_seeds) - n))
        return out

    def folds(self, features):
        """Leave-one-seed-out pseudo-experiments for vd.calibrate: per held-out seed the model
        without it, its baseline run (no effect) and its runs of known effect. (Seed deviations of
        the sensitivity groups are not used as no-effect runs: some effects change the scatter.)"""
        out = []
        for i, seed in enumerate(self.base_seeds):
            mean, sd, sigs = self.model(features, exclude=(seed,))
            # a feature the run lacks reads as the mean it is compared with: the baseline's for a
            # no-effect run, the effect's own for a run with it (the baseline's there would put the
            # whole effect into a residual: confinement at 1 moves the band angle from 0.66 to -6.7
            # where its runs have a band)
            null = [gp.missing_as(gp.feature_matrix([self.base_rows[i]], features)[0], mean)]
            true = []
            if seed in self.cfg.seeds:
                j = self.cfg.seeds.index(seed)
                true = [(gp.missing_as(gp.feature_matrix([g[j]], features)[0], sigs[e](u)[0]), e, u)
                        for (e, u), g in self.sens_rows.items()]
            out.append((mean, sd, sigs, null, true))
        return out


def specimens_of(rec, features=None):
    """How many specimens a record's values are the mean of, for its scatter: one if it does not say.
    With features: per feature, where a regime is the mean of fewer (specimens_of in load_record),
    and infinitely many for a qualitative observation, whose noise already says how far a yes over
    the specimens seen can be from the model's rate (the model's mean is compared, not one run)."""
    n = rec.get("specimens") or 1
    if features is None:
        return n
    return np.array([np.inf if f in rec.get("qualitative", ()) else rec.get("specimens_of", {}).get(f, n)
                     for f in features], float)


def features_of(runs, case):
    return shipped_runs.features(runs, case)


def run_all(cfg, cases, runs, label):
    for c in cases:   # a bad effect range stops here, before any run
        where = f"{label} case {c['case_id']}" + (f" (effect {c['effect']['name']} at {c['effect']['magnitude']:.3g}, "
                                                  f"materials/effects.json)" if c.get("effect") else "")
        check_case(c, where)   # specimen, loading, material (mechanisms too) and calibration
    runs.mkdir(parents=True, exist_ok=True)
    todo = shipped_runs.to_run(runs, cases)
    if len(todo) < len(cases):
        print(f"{label}: {len(cases) - len(todo)} of {len(cases)} cases shipped (materials/shipped-runs/)", flush=True)
    results, _ = run_sweep(todo, runs, int(cfg.workers), cfg.scheduler, label=label)
    failed = [r["case_id"] for r in results if r["status"] == "failed"]
    if failed:
        raise SystemExit(f"{len(failed)} run(s) failed, see their log.txt under {runs}: {failed}")


def compared_regimes(lib, rec):
    """The record's regimes that this library compares and has: its specimen's, then a labelled
    specimen's."""
    return lib.known([f for f in FEATURES if f in rec["values"]] +
                     [f for f in lib.features if f not in FEATURES and f in rec["values"]])


def diagnose_record(lib, rec, rerun=True):
    """Gap table, verdict (limits calibrated on the library's own runs with this record's noise),
    and the gap once the chosen effect is added (rerun over the seeds, unless rerun is False)."""
    feats = compared_regimes(lib, rec)
    mean, sd, sigs = lib.model(feats)
    x = np.array([rec["values"][f] for f in feats])
    noise = [rec["noise"].get(f, 0.0) for f in feats]
    n, n_f = specimens_of(rec), specimens_of(rec, feats)   # the limits are calibrated on means of the record's n
    s = gp.scatter(mean, sd, noise, n_f, len(lib.base_seeds))
    sigs = sg.of_record(sigs, n_f)
    limits = lib.limits(feats, noise, n, np.where(np.isinf(n_f), np.inf, n))   # a qualitative observation as in s
    gaps = gp.gap_table(rec["values"], rec["noise"], mean, sd, feats, n_f, len(lib.base_seeds))
    d = vd.decide(x, s, mean, sigs, limits, feats)
    out = {"record": rec["name"], "features": feats, "gap_table": gaps, **d,
           "baseline_mean": mean.tolist(), "scatter": s.tolist(),
           "revealable_from": {e: vd.revealable_from(g, mean, s, limits) for e, g in sigs.items()},
           "not_compared": [f for f in rec["values"] if feature_of(f) in FEATURES and f not in feats]}
    if d["verdict"] == "attributed" and rerun:
        # held out: the fitted effect rerun on seeds neither the record nor the library used
        rerun = [lib.with_effect(d["effect"], d["magnitude"], seed, "rerun") for seed in lib.cfg.heldout_seeds]
        lib.run(rerun, f"rerun with {d['effect']}")
        after, after_sd = gp.mean_sd([lib.features_of(r) for r in rerun], feats)
        z_before = (x - mean) / s
        ok, z_after, se = vd.rerun_confirms(x, s, after, after_sd / np.sqrt(len(rerun)), limits)
        out["after"] = [{"feature": f, "simulation": float(a), "z": float(z), "se_z": float(e)}
                        for f, a, z, e in zip(feats, after, z_after, se)]
        out["shrink"] = at.shrink(z_before, z_after)
        out["shrink_squared"] = at.shrink_squared(z_before, z_after)
        out["shrink_raw"] = at.shrink_raw(z_before, z_after)
        out = vd.after_rerun(out, ok)   # the rerun is part of the verdict
    return out


def full_size_check(cfg, spec, loading, rec, material_set, runs, diagnose=False):
    """The record's regimes that the reduced specimen does not compare, on the full-size specimen
    `spec` with `material_set`: a gap table over the full_size seeds (and baseline_seeds) with the
    family-wise normal limit for that many regimes. Where it shows a gap and full_size names
    `effects` (the set-up effects, which the regimes of where a specimen cracks and fails tell
    apart), those are simulated at full size and the record diagnosed against them; any other
    gap there is named and left unexplained, never attributed. diagnose: simulate the effects even
    without a gap here (a record with nothing else compared needs a verdict from them). None when
    nothing is left."""
    feats = [f for f in FEATURES if f in rec["values"] and f not in compared_features(cfg)]
    if not feats:
        return None
    fs = cfg.full_size
    full_cfg = cfg.replace(features=feats, further_specimens=[], seeds=fs["seeds"], baseline_seeds=fs["baseline_seeds"],
                           heldout_seeds=fs["heldout_seeds"], sensitivity={"magnitudes": fs["magnitudes"]})
    base = Library(full_cfg, spec, loading, material_set, runs, effect_names=()).build()
    mean, sd, _ = base.model(feats)
    z_limit = vd.sidak_z(len(feats))
    table = gp.gap_table(rec["values"], rec["noise"], mean, sd, feats, specimens_of(rec, feats), len(base.base_seeds))
    for g in table:
        g["verdict"] = "gap" if abs(g["z"]) > z_limit else "no gap"
    gaps = [g["feature"] for g in table if g["verdict"] == "gap"]
    out = {"radius_mm": spec["radius"], "seeds": base.base_seeds, "material_set": base.mat["name"],
           "features": feats, "gap_table": table, "z_limit": z_limit, "gaps": gaps,
           "verdict": "unexplained" if gaps else "no gap", "effects": list(fs["effects"]), "diagnosis": None}
    if fs["effects"] and (gaps or diagnose):
        lib = Library(full_cfg, spec, loading, material_set, runs, effect_names=fs["effects"]).build()
        d = diagnose_record(lib, rec)
        out["diagnosis"] = d
        out["verdict"], out["gaps"] = d["verdict"], d["gaps"]
    return out


VERDICT_FIELDS = ("verdict", "gaps", "effect", "magnitude", "magnitude_interval", "confidence", "alike", "shrink",
                  "shrink_squared", "shrink_raw", "candidates")


def with_full_size(r, full):
    """A reduced specimen's verdict r with what full size found: a gap there turns its "no gap" into
    the full-size verdict (the set-up effects' attribution where they were simulated, else
    unexplained)."""
    r["full_size"] = full
    if not full:
        return r
    r["not_compared"] = [f for f in r["not_compared"] if f not in full["features"]]
    if full["gaps"] and r["verdict"] == "no gap":   # a gap only the full-size specimen shows
        d = full["diagnosis"] or {"verdict": full["verdict"], "gaps": full["gaps"]}
        r.update({k: d[k] for k in VERDICT_FIELDS if k in d})
        r["verdict_at_full_size"] = True
    return r


def study_peak(material_set, sigma_n, study="default"):
    """Peak tau (N/mm2) of the full-size study case with this set, if `make study` has run."""
    d = results_root() / study
    for f in sorted(d.glob("*/run.json")) if d.exists() else []:
        run = json.loads(f.read_text())
        c = run.get("case", {})
        if (run.get("completed") and c.get("series") == "table2" and c["material"]["name"] == material_set
                and c["specimen"]["lateral_stress"] == sigma_n):
            return {"peak_tau": run["peak_tau"] / 1e6, "radius_mm": c["specimen"]["radius"], "case": c["case_id"]}
    return None
