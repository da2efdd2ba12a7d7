"""Validation with confounding: synthetic records whose truth has link-parameter offsets and a
hidden library effect (or none), run through the whole pipeline blind.

The pipeline on each record: determine the link parameters from its macro values (shear strength,
friction slope, tensile strength; yade_scripts.determine.search), then diagnose only what the
determined parameters cannot fit. That is the split of calibration and discrepancy (Kennedy and
O'Hagan): near the determined set the targets q and the other regimes f move with the log factors
k as dq = J_q dk and df = J_f dk, so an effect whose change is (S_q, S_f) leaves, once the
parameters have absorbed its share of the targets, the discrepancy P = S_f - J_f J_q^-1 S_q in the
other regimes; and the record's own regimes are compared with the determined model corrected the
same way for what the determination left of its targets. That holds inside the factors' bounds;
the model compared (postprocess.confounding.bounded_model) also passes through the base set's runs,
fits the factors within the bounds under each hypothesis, and compares the targets where a bound
leaves them a residual (an effect that flattens the friction series beyond any friction factor).
The verdict rule is postprocess.diagnosis' with these projected signatures; where a gap shows, the
best effects are simulated at their fitted magnitude, with factors found on simulations of the
targets under each (Pipeline.determined_with), and the rule is applied again to their signatures
corrected through those simulations (Pipeline.confirmed), where the emulation's additive changes
can be wrong. An attributed effect is
then taken out of the targets and the parameters solved again: inside the bounds
k = k_d + J_q^-1 (log q_record - log q_d - S_q(u)).

Sensitivities, each measured once and reused by config hash: J_q and J_f from the same one-at-a-time
parameter steps at the base set (paired seeds; J_q on the determination's tests, J_f on the diagnosis
specimen), so that A = J_f J_q^-1 pairs two slopes taken alike (a record's Broyden-updated J_q, from
checks whose seed means are noisy, inflated A: effects showed from u 0.06 on a record that showed
from 0.5 or never at the base set), S_f from the effect library, and each effect's ratio of the
targets' means (S_q its log) from its determination tests at the config's magnitudes (piecewise
linear in u through 1 at u = 0).

  /usr/bin/python3 -m yade_scripts.diagnose confounded SEED N [configs/confounded-validation.json]
writes results/confounded-validation/<SEED>/ (records, answer key, verdicts, scores.json, scores.md)."""
import json
import time

import numpy as np

from materials import params
from materials.errors import ConfigError
from materials.schema import anything, check_fields, integer, list_of, map_of, number, obj, optional, text
from postprocess import confounding as cf
from postprocess import method_version, validation_log
from postprocess import determination as det
from postprocess import diagnosis as dg
from postprocess.confounded_scores import NOT_DETERMINED, counts_of, pooled, score, scores_markdown, share
from postprocess.experiments import load_record
from postprocess.features import feature_of
from postprocess.results_io import git_commit, results_root, write_atomic, write_json
from yade_scripts import determine, effects
from yade_scripts.cases import ROOT, check_case, read_config
from yade_scripts.diagnosis_blind import stated_noise, write_blind_record
from yade_scripts.diagnosis_library import VALIDATION_SCHEMA, CALIBRATION_SEED, Library, diagnose_record, specimens_of
from yade_scripts.diagnosis_library import compared_features as diagnosis_features
from yade_scripts.diagnosis_library import load_config as load_diagnosis_config
from yade_scripts.diagnosis_library import runs_root as diagnosis_runs

MAGNITUDE_GRID = 21    # magnitudes tried per effect: the band of unrevealed effects, the attributed one's interval
PLACEMENT_SEEDS = 20   # specimen seeds tried for a truth whose aggregates must fit
EMULATED_DRAWS = 100   # emulated records per effect (and without effect) at the base set: no simulation
REFINE_STEP = 0.02     # log factors: a smaller step of a hypothesis' factors is not checked (seed scatter of the targets ~2-4 %)
FACTOR_RANGE = list_of(number(0.05, 20.0), 2, 2)
SCHEMA = {
    "name": text(), "determine": text(), "diagnosis": text(),
    # truth: each link parameter times a factor drawn log-uniform in its range
    "offsets": obj({p: FACTOR_RANGE for p in det.PARAMETERS}),
    "fractions": obj({"null": number(0.0, 1.0), "parameters_only": number(0.0, 1.0)}),   # the rest: offsets + an effect
    "noise_rel": list_of(number(0.0, 0.5, lo_open=True), 2, 2),
    "effect_magnitudes": list_of(number(0.0, 1.0, lo_open=True), 1, 5, distinct=True),    # where S_q is measured
    "max_checks": integer(1, 10),   # of each record's determination (the determine config's max_iterations otherwise)
    "specimens": integer(1, 20),    # a synthetic record is the mean of this many specimens (a test series)
    "factor_prior_sd": number(0.01, 5.0),   # how far a record's link factors sit from the base set's (log, 1 sd)
    "confirm_hypotheses": integer(0, 8),   # effects simulated where a gap shows, the verdict made on their corrected signatures (0: the emulation's)
    "confirm_refinements": integer(0, 4),   # further checks of such an effect's targets, its factors stepped to meet them
    # fields of the diagnosis config replaced for this validation (its further_specimens: the regimes
    # left after determination on the specimens that have them at full size)
    "diagnosis_overrides": optional(map_of(text(), anything), {}),
}


def load_config(path):
    src = str(path)
    cfg = check_fields(read_config(path, src), SCHEMA, src)
    for p, (lo, hi) in cfg["offsets"].items():
        if not lo <= 1.0 <= hi:
            raise ConfigError(src, f"offsets.{p}", "[low, high] with low <= 1 <= high", [lo, hi])
    if sum(cfg["fractions"].values()) > 1.0:
        raise ConfigError(src, "fractions", "null + parameters_only <= 1", cfg["fractions"])
    if cfg["noise_rel"][0] > cfg["noise_rel"][1]:
        raise ConfigError(src, "noise_rel", "[low, high] with low <= high", cfg["noise_rel"])
    for field, what in (("determine", "a determine config"), ("diagnosis", "a diagnosis validation config")):
        if not (ROOT / cfg[field]).is_file():   # a nested config's own bad fields are named in that file
            raise ConfigError(src, field, f"the path of {what} (JSON, from the package root)", cfg[field])
    det_cfg, det_base = determine.load_config(cfg["determine"])
    det_cfg = {**det_cfg, "max_iterations": cfg["max_checks"]}
    diag_cfg, diag_base = load_diagnosis_config(ROOT / cfg["diagnosis"], VALIDATION_SCHEMA,
                                                (cfg["diagnosis_overrides"], f"{src} diagnosis_overrides"))
    feats = compared_features(diag_cfg)
    if not feats:
        raise ConfigError(src, "diagnosis", "a diagnosis config that compares a regime besides the determination's targets",
                          cfg["diagnosis"])
    return cfg, (det_cfg, det_base), (diag_cfg, diag_base)


def compared_features(diag_cfg):
    """The regimes the diagnosis compares after determination: its features but the targets."""
    return [f for f in diagnosis_features(diag_cfg) if feature_of(f) not in det.QUANTITIES]


class Pipeline:
    """Everything the blind pipeline knows before it reads a record: the library, the tests and
    the sensitivities (J_f, S_q) at the base set. The constructor only stores; of_configs builds
    the library and the tests, sensitivities() measures J_f, J_q and S_q."""

    def __init__(self, cfg, det_cfg, diag_cfg, lib, tests, base, feats, name, realized=None,
                 J_f=None, J_q=None, S_q=None, base_macro=None):
        self.cfg, self.det_cfg, self.diag_cfg = cfg, det_cfg, diag_cfg
        self.lib, self.tests, self.base, self.feats, self.name = lib, tests, base, feats, name
        self.realized = realized or {}   # effect -> how its specimens realize u (per compared regime, the targets')
        self.J_f, self.J_q, self.S_q, self.base_macro = J_f, J_q, S_q, base_macro
        self._s_q_tables = {}   # s_q is read some 10^5 times per emulation

    @classmethod
    def of_configs(cls, cfg, det_cfg, det_base, diag_cfg, diag_base):
        """The pipeline of a validation's configs: the diagnosis library built on its specimen, the
        determination's tests, and how their specimens realize each effect's magnitude."""
        spec, loading = diag_base
        base = params.material_set(diag_cfg["material_set"]).to_dict()
        feats = compared_features(diag_cfg)
        lib = Library(diag_cfg, spec, loading, diag_cfg["material_set"], diagnosis_runs()).build()
        tests = determine.Tests(det_cfg, *det_base, determine.runs_root() / cfg["name"])
        realized = {e: (lib.realized(e, feats), effects.realized_magnitude(e, tests.spec, lib.lib)) for e in lib.names}
        return cls(cfg, det_cfg, diag_cfg, lib, tests, base, feats, f"conf-{base['name']}", realized)

    @property
    def A(self):
        """How a change of the regimes is carried through the determination (cf.carried of J_f and J_q)."""
        return cf.carried(self.J_f, self.J_q)

    def sensitivities(self):
        """J_f (regimes per log factor) and J_q (log targets per log factor), both from the same steps
        at the base set on paired seeds, and per effect and magnitude its ratio of the targets' means
        with the seed spread of its paired change (effect_on_targets)."""
        d = self.det_cfg["log_step"]
        seeds = self.diag_cfg["seeds"]
        steps = {p: [self.lib.case_of(determine.scaled(self.base, d * np.eye(3)[j], self.name), s, "parameter-step")
                     for s in seeds] for j, p in enumerate(det.PARAMETERS)}
        effect_runs = [(e, u) for e in self.lib.names for u in self.cfg["effect_magnitudes"]]
        self.lib.run([r for g in steps.values() for r in g], "parameter steps")
        base_rows = self.lib.base_rows[:len(seeds)]   # the library's paired baseline runs
        b = dg.feature_matrix(base_rows, self.feats)
        self.J_f = np.column_stack([np.nanmean(dg.feature_matrix([self.lib.features_of(r) for r in steps[p]], self.feats) - b, 0) / d
                                    for p in det.PARAMETERS])
        self.J_q, _ = determine.jacobian_at(self.tests, self.base, np.zeros(3), d, self.name, "base set")
        macros = self.tests.run([determine.scaled(self.base, np.zeros(3), self.name)], "targets without effect")
        self.base_macro = macros[0]
        self.S_q = {e: [(0.0, np.ones(3), np.zeros(3))] for e in self.lib.names}
        for e, u in effect_runs:
            (m,) = self.tests.run([determine.scaled(self.base, np.zeros(3), self.name)], f"targets with {e} at {u:g}", (e, u))
            self.S_q[e].append((u, *effect_on_targets(m, self.base_macro)))
        return self

    def s_q(self, effect, u):
        """The effect's ratio of the targets at magnitude u and the seed sd of its change there,
        between the measured magnitudes (ratio 1 and sd 0 at u = 0): the ratio log-linear where both
        neighbours are positive (a friction slope that an effect takes from 0.56 of its value at
        u 0.5 to 0.06 at 1 decays about exponentially), linear where one is not; the sd linear."""
        realized = self.targets_realized(effect)   # on a lattice, between the magnitudes it realizes
        u = realized.at(u)
        us, R, sd = self.s_q_table(effect)
        j = int(np.clip(np.searchsorted(us, u, side="right"), 1, len(us) - 1))   # u in [us[j-1], us[j]]
        w = float(np.clip((u - us[j - 1]) / (us[j] - us[j - 1]), 0.0, 1.0))
        a, b = R[j - 1], R[j]
        positive = (a > 0) & (b > 0)
        ratio = np.where(positive, np.abs(a) ** (1 - w) * np.abs(b) ** w, a + w * (b - a))
        return ratio, sd[j - 1] + w * (sd[j] - sd[j - 1])

    def s_q_table(self, effect):
        """S_q's points in the realized magnitude, sorted (those realized alike: their mean, dg.mean_where_alike)."""
        key = (effect, tuple(p[0] for p in self.S_q[effect]))
        if key not in self._s_q_tables:
            realized, points = self.targets_realized(effect), self.S_q[effect]
            self._s_q_tables[key] = dg.mean_where_alike([realized.at(p[0]) for p in points], [p[1] for p in points],
                                                        [p[2] for p in points])
        return self._s_q_tables[key]

    def q_nodes(self, effect):
        """The magnitudes where the effect's change of the targets is measured and where the tests'
        specimen realizes a step of it (its log change is linear between)."""
        return sorted({p[0] for p in self.S_q[effect]} | set(self.targets_realized(effect).knots))

    def knots(self, effect):
        """Where any specimen (the regimes' or the tests') realizes a step of the effect, in [0, 1]."""
        regimes, targets = self.realized.get(effect, ([], effects.AS_GIVEN))
        return np.clip([k for r in [*regimes, targets] if r is not None for k in r.knots], 0.0, 1.0).tolist()

    def targets_realized(self, effect):
        """How the determination's shear specimen realizes the effect's magnitude (effects.realized_magnitude)."""
        return self.realized[effect][1] if effect in self.realized else effects.AS_GIVEN

    def diagnose(self, rec, r, q_rec):
        """The record's regimes and targets against the determined model (the search's answer r,
        the record's targets q_rec), moved within the bounds, with projected signatures. The
        targets are compared too: inside the bounds the model meets them (no residual, no
        information); where a bound stops it, what is left of them is part of the gap an effect must
        explain. -> the verdict, the signatures, the model (cf.bounded_model)."""
        logk_d, logq_d = r["logk"], np.log([r["sim"][q]["mean"] for q in det.QUANTITIES])
        mat_d = determine.scaled(self.base, logk_d, f"{self.name}-{rec['name']}")
        runs = [self.lib.case_of(mat_d, s, "determined") for s in self.lib.base_seeds]
        self.lib.run(runs, f"{rec['name']}: determined set")
        f_d, _ = dg.mean_sd([self.lib.features_of(run) for run in runs], self.feats)
        library = self.lib.model(self.feats)
        at_base = (library[0], np.log([np.mean(self.base_macro[q]) for q in det.QUANTITIES]))
        model = cf.bounded_model(f_d, self.J_f, self.J_q, logk_d, q_rec, logq_d, r["sd_q"], self.det_cfg["bounds"],
                                 at_base,   # the base set's runs and the determined set's are paired (same seeds)
                                 [det.QUANTITIES.index(q) for q in r["held"]], [det.PARAMETERS.index(p) for p in r["held"].values()])
        sd, sigs = self.projected(library, lambda R, S_f: np.concatenate(model(R, S_f)[:2]), with_targets=True)
        nf = len(self.feats)
        base_mean = np.concatenate(model(np.ones(3), np.zeros(nf))[:2])
        x = np.array([rec["values"].get(f, np.nan) for f in self.feats] + list(q_rec))   # a regime the record lacks: no information
        noise = [rec["noise"].get(f, 0.0) for f in self.feats]
        n, n_f = specimens_of(rec), specimens_of(rec, self.feats)   # a band some specimens lack: the mean of fewer
        s = np.concatenate([dg.scatter(base_mean[:nf], sd, noise, n_f, len(runs)),   # the determined model's mean is of these runs
                            r["sd_q"]])
        limits = self.lib.limits(self.feats, noise, n)   # a target inside the bounds adds nothing to the null statistics
        feats = self.feats + list(det.QUANTITIES)
        nothing = np.zeros(nf)
        prior = {e: cf.prior_on_magnitude(lambda u, e=e: model(self.s_q(e, u)[0], nothing)[2], self.cfg["factor_prior_sd"],
                                          MAGNITUDE_GRID, self.q_nodes(e)) for e in sigs}
        sigs_n = dg.of_record(sigs, np.concatenate([n_f, [n] * len(det.QUANTITIES)]))
        # a target below every simulated value (det.out_of_reach leaves it out): a gap whatever its z on
        # the model's seed scatter, for an effect to explain
        known = det.below_every_simulation(dict(zip(det.QUANTITIES, q_rec)))
        d = self.confirmed(dg.decide(x, s, base_mean, sigs_n, limits, feats, prior, known), rec["name"], x, s, sigs_n, prior, model)
        return {**d, "features": feats, "baseline_mean": base_mean.tolist(), "scatter": s.tolist(),
                "determined_regimes": f_d.tolist()}, sigs, model

    def confirmed(self, d, name, x, s, sigs, prior, model):
        """The verdict d checked on simulations where a gap shows. The emulation adds an effect's
        change measured at the base set to the determined model; with factors far from the base set
        that change can be another (a softening emulated 7 sd off, simulated on it), which can swap
        two effects that mimic each other or keep the true effect from explaining at all. So
        `confirm_hypotheses` effects, the explaining ones by the emulated loss and then the others by
        it (one that does not explain emulated may in simulation), are each simulated at
        their fitted magnitude with the factors the record needs there (determined_with: found on
        simulations of the targets); each signature is corrected
        to pass through its simulation (confounding.corrected_signature) and fitted again. The rule
        is the emulation's on the corrected signatures: the best explaining one by loss is
        attributed, with its Akaike weight among them and its magnitude's interval; none
        explaining: 'unexplained'. Whether there is a gap stays the emulation's (no simulation on a
        record without one)."""
        n = self.cfg["confirm_hypotheses"]
        if d["verdict"] == "no gap" or n == 0:
            return d
        rows, corrected = [], {}
        known = np.isin(self.feats + list(det.QUANTITIES), d.get("known_gaps", []))   # as decide read them
        # the explaining ones first (each fitted with its prior by decide), then the rest by loss: a true
        # effect that explains can have a larger loss than one that does not
        for h in sorted(d["ranking"], key=lambda h: (not h["explains"], h["loss"]))[:n]:
            e, u = h["effect"], h["prior_magnitude"]
            k, xs, runs = self.determined_with(name, e, u, model, x, s)
            g = corrected[e] = cf.corrected_signature(sigs[e], u, xs)
            pen = cf.corrected_penalty(prior[e], u, cf.factor_penalty(k, self.cfg["factor_prior_sd"]))
            v, _, nll = dg.fit_effect(x, s, g, penalty=pen)
            ok, z = dg.explains(x, s, g, v, d["limits"], known)
            rows.append({"effect": e, "magnitude": u, "emulated_loss": h["loss"], "target_checks": runs,
                         "factors": dict(zip(det.PARAMETERS, np.exp(k).tolist())),   # those simulated
                         "simulated_loss": dg.misfit(x, s, g, u)[1] + pen(u),   # at the simulated point itself
                         "corrected_magnitude": v, "loss": nll + pen(v), "explains": ok, "max_residual_z": z})
            prior = {**prior, e: pen}
        explaining = sorted((c for c in rows if c["explains"]), key=lambda c: c["loss"])
        out = {**d, "emulated_choice": d["effect"], "emulated_verdict": d["verdict"]}
        if not explaining:
            out.update(verdict="unexplained", effect=None, magnitude=None, confidence=0.0)
            out.pop("magnitude_interval", None)
        else:
            b = explaining[0]
            w = np.exp(-0.5 * (np.array([c["loss"] for c in explaining]) - b["loss"]))
            out.update(verdict="attributed", effect=b["effect"], magnitude=b["corrected_magnitude"], confidence=float(w[0] / w.sum()),
                       magnitude_interval=dg.magnitude_interval(x, s, corrected[b["effect"]], b["corrected_magnitude"],
                                                                  penalty=prior[b["effect"]]))
        out["confirmation"] = rows
        return out

    def determined_with(self, name, effect, u, model, x, s):
        """The factors that meet record `name`'s targets (x, s: the record's values and scatter,
        the targets last) with `effect` at u in the model, found on simulations of the targets: first
        at the emulation's factors (the effect's ratio of the targets at the base set), then up to
        `confirm_refinements` steps, until a check meets the targets within the determination's
        tolerances. The effect's change of the targets is taken as a shift D(k),
        not a ratio: confinement at 0.75 takes the friction slope from 0.75 to 0.14 at the base set
        and from 1.00 to 0.39 at friction factor 1.84, about the same subtraction, where the ratio
        (0.18 against 0.39) sends the friction factor to its bound. D is linear in k, through its
        value at the base set (the library's S_q) and each simulated point (Broyden's update, as
        the determination's search): its confinement boost of the peak shrinks with the friction
        factor. The regimes are then simulated at the checked point nearest the targets.
        -> (log factors, their simulated regimes and targets, target checks)."""
        nothing, nf = np.zeros(len(self.feats)), len(self.feats)
        R = self.s_q(effect, u)[0]
        k_prev = np.zeros(3)
        D_prev = model(R, nothing, k=k_prev)[1] - model(np.ones(3), nothing, k=k_prev)[1]   # at the base set
        G = np.zeros((3, 3))
        k = model(R, nothing)[2]
        checks = [(k, self.targets_with(name, effect, u, k))]
        for _ in range(self.cfg["confirm_refinements"]):
            if self.meets_targets(checks[-1][1], x[nf:]):   # as the determination stops: a further step can overshoot
                break
            D = checks[-1][1] - model(np.ones(3), nothing, k=k)[1]   # the effect's change of the targets at k
            dk = k - k_prev
            if dk @ dk > 1e-12:
                G = G + np.outer(D - D_prev - G @ dk, dk) / (dk @ dk)
            k_prev, D_prev = k, D
            k_next = model(np.ones(3), nothing, shift=lambda kk, D=D, k0=k, G=G: D + G @ (kk - k0))[2]
            if np.max(np.abs(k_next - k)) < REFINE_STEP:
                break
            k = k_next
            checks.append((k, self.targets_with(name, effect, u, k)))
        best, q = min(checks, key=lambda c: float(np.sum(((x[nf:] - c[1]) / s[nf:]) ** 2)))
        return best, np.concatenate([self.regimes_with(name, effect, u, best), q]), len(checks)

    def meets_targets(self, simulated, target):
        """Whether simulated target means meet the record's targets within the determination's tolerances."""
        fit = det.misfit(dict(zip(det.QUANTITIES, simulated)), dict(zip(det.QUANTITIES, target)), self.det_cfg["tolerance"])
        return all(f["within"] for f in fit.values())

    def targets_with(self, name, effect, u, logk):
        """The determination's targets (means over its seeds) of record `name`'s model with log
        factors logk and `effect` at u in it."""
        mat = determine.scaled(self.base, logk, f"{self.name}-{name}-{effect}")
        (m,) = self.tests.run([mat], f"{name}: {effect} at {u:.2f}, its targets at factors "
                              + " / ".join(f"{v:.3f}" for v in np.exp(logk)), (effect, u))
        means = np.array([np.mean(m[q]) for q in det.QUANTITIES])
        print(f"{name}: {effect} at {u:.2f}: " + ", ".join(f"{q} {v:.3f}" for q, v in zip(det.QUANTITIES, means)), flush=True)
        return means

    def regimes_with(self, name, effect, u, logk):
        """The regimes (means over the library's seeds, those of the determined set's runs) of record
        `name`'s model with log factors logk and `effect` at u in it."""
        mat = determine.scaled(self.base, logk, f"{self.name}-{name}-{effect}")
        runs = [self.lib.add_effect(self.lib.case_of(mat, seed, "confirmed"), effect, u) for seed in self.lib.base_seeds]
        self.lib.run(runs, f"{name}: {effect} at {u:.2f}, simulated")
        return dg.mean_sd([self.lib.features_of(r) for r in runs], self.feats)[0]

    def projected(self, library, model, with_targets=False):
        """The library's seed sd and each effect's signature after determination (library: its
        lib.model over these features): model(R, S_f), the
        determined model's features with the effect's ratio of the targets R (self.s_q) and change of
        the regimes S_f (the library's) in it, at the magnitudes where either is measured; the
        targets' seed spread is the effect's own on the determination's tests."""
        mean0, sd, sigs0 = library
        nodes = {0.0, *self.diag_cfg["sensitivity"]["magnitudes"], *(self.cfg["effect_magnitudes"] if with_targets else [])}
        sigs = {}
        for e, g in sigs0.items():
            us = sorted(nodes | set(self.knots(e)))   # each regime and the targets are linear between
            means, sds = zip(*[g(u) for u in us])
            feats = [model(self.s_q(e, u)[0], m - mean0) for u, m in zip(us, means)]
            spread = [np.concatenate([v, self.s_q(e, u)[1]]) if with_targets else v for u, v in zip(us, sds)]
            sigs[e] = dg.signature(us, feats, spread)
        return sd, sigs

    def at_base_set(self, noise_rel, specimens):
        """What the verdict rule can see after determination at the base set, on a record of
        `specimens` with relative noise noise_rel: per effect the smallest magnitude from which its
        signature shows a gap (None: at no u <= 1), and the rule's verdicts on emulated records."""
        library = self.lib.model(self.feats)
        mean0 = library[0]
        # the regimes only, the targets met: every factor of the base set is far from the bounds
        sd, sigs = self.projected(library, lambda R, S_f: mean0 + cf.after_determination(S_f, log_ratio(R), self.A))
        noise = np.array([stated_noise(f, m, noise_rel) for f, m in zip(self.feats, mean0)])   # as truth_record's records state it
        s = dg.scatter(mean0, sd, noise, specimens, len(self.lib.base_seeds))
        limits = self.lib.limits(self.feats, noise.tolist(), specimens)
        return {"from_magnitude": {e: dg.revealable_from(g, mean0, s, limits) for e, g in sigs.items()},
                "emulated": dg.emulated_verdicts(sigs, mean0, s, noise, limits, self.feats,
                                                 np.random.default_rng(CALIBRATION_SEED), EMULATED_DRAWS, specimens,
                                                 self.emulated_prior(np.random.default_rng(CALIBRATION_SEED + 1)))}

    def emulated_prior(self, rng):
        """The prior an emulated record at the base set is judged with: its truth's factors drawn as
        draw_cases draws them (log-uniform over the offsets), the determined ones k_d = k_t + J_q^-1
        log R_e(u) (the targets met, the effect's change absorbed), and each hypothesis e' at u'
        needing k_d - J_q^-1 log R_e'(u') (closed forms: every factor far from the bounds here)."""
        J_inv = np.linalg.pinv(self.J_q)
        lo, hi = (np.log([self.cfg["offsets"][p][j] for p in det.PARAMETERS]) for j in (0, 1))

        def prior(e, u):
            k_d = rng.uniform(lo, hi) + J_inv @ log_ratio(self.s_q(e, u)[0])
            return {h: cf.prior_on_magnitude(lambda v, h=h: k_d - J_inv @ log_ratio(self.s_q(h, v)[0]),
                                             self.cfg["factor_prior_sd"], MAGNITUDE_GRID, self.q_nodes(h))
                    for h in self.lib.names}
        return prior

    def unrevealed_band(self, verdict, sigs, model, unexplained=False):
        """Per log factor, the range of shifts that an effect other than the attributed one could have
        put into the determined parameters while its signature stays below the gap limits: a truth
        with effect e at u has the factors of the model with S_q(u) in it (k_d - J_q^-1 S_q(u) inside
        the bounds), for every u below the one that shows. In an unexplained record a gap shows that
        no effect fits, so any of them, at any magnitude, may sit in the factors: every u counts."""
        base_mean, s = np.array(verdict["baseline_mean"]), np.array(verdict["scatter"])
        lo, hi = np.zeros(3), np.zeros(3)
        nf = len(self.feats)
        k0 = model(np.ones(3), np.zeros(nf))[2]
        for e, g in sigs.items():
            if e == verdict["effect"]:
                continue
            for u in np.linspace(0.0, 1.0, MAGNITUDE_GRID):
                if not unexplained and dg.revealable(g(u)[0], s, base_mean, verdict["limits"]):
                    break
                d = model(self.s_q(e, u)[0], np.zeros(nf))[2] - k0
                lo, hi = np.minimum(lo, d), np.maximum(hi, d)
        return lo, hi

    def run_record(self, rec):
        """Determination, diagnosis after it, and the parameters once an attributed effect is out."""
        target, noise = determine.targets_of(rec)
        r = determine.search(self.tests, self.base, target, noise, self.det_cfg, self.name, f"{rec['name']}: determine",
                             specimens=rec.get("specimens"))
        verdict, sigs, model = self.diagnose(rec, r, np.array([target[q] for q in det.QUANTITIES]))
        attributed = verdict["verdict"] == "attributed"

        def emulated(u):
            """The log factors with the attributed effect at u taken out of the targets, within the
            determination's bounds (the model's: a linear step out of them is no answer)."""
            R = self.s_q(verdict["effect"], u)[0] if attributed else np.ones(3)
            return model(R, np.zeros(len(self.feats)))[2]
        # where the attributed effect was simulated, its target checks settled on factors k_s that meet
        # the record's targets with it at u_s: the factors are then the secant in u from the
        # determination's (u = 0) to k_s, both simulated, not the emulation's curve, whose ratio can be
        # far off (a friction factor emulated at twice what the checks found)
        sim = next((h for h in verdict.get("confirmation", []) if h["effect"] == verdict["effect"] and h.get("factors")), None)
        if sim and sim["magnitude"] > 1e-6:
            k_0, k_s, u_s = emulated(0.0), np.log([sim["factors"][p] for p in det.PARAMETERS]), sim["magnitude"]

            def solved(u):   # within the bounds, as the emulation's
                return np.clip(k_0 + (k_s - k_0) * (u / u_s), *np.log(self.det_cfg["bounds"]))
        else:
            solved = emulated
        logk = solved(verdict["magnitude"])
        # the factors over the attributed magnitude's interval: its uncertainty carries into theirs
        over_u = np.array([solved(u) for u in np.linspace(*verdict["magnitude_interval"], MAGNITUDE_GRID)]) \
            if attributed else logk[None, :]
        k_lo, k_hi = over_u.min(0), over_u.max(0)
        # the interval half-widths (log): the determination's scatter of the targets through the Jacobian
        # that made the step, J_q (the search's own, Broyden-updated one only steered it)
        # (a target left out as out of reach informs none, and its held parameter is not determined: its interval the bounds)
        lo, hi, sd = det.intervals(self.J_q, logk, r["sd_logq"], r["dof"], r["held"], self.det_cfg["bounds"])
        half = np.where(np.isfinite(sd), 0.5 * np.log(hi / lo), np.inf)
        # a target out of reach (above 0: no known gap) that leaves no gap elsewhere is still a gap in the targets: not "no gap"
        name = "unexplained" if r["out_of_reach"] and verdict["verdict"] == "no gap" else verdict["verdict"]
        lo_mf, hi_mf = self.unrevealed_band(verdict, sigs, model, unexplained=name == "unexplained")
        widened = within_bounds(k_lo + lo_mf - half, k_hi + hi_mf + half, self.det_cfg["bounds"])
        return {"record": rec["name"], "verdict": name, "effect": verdict["effect"],
                "targets_not_met": r["unmet"],   # missed by the determination (out of reach if r["out_of_reach"])
                "targets_held": r["held"],   # left out of it as out of reach: {target: the parameter held, not determined}
                "magnitude": verdict["magnitude"], "confidence": verdict["confidence"], "gaps": verdict["gaps"],
                "determination_within": r["within"], "checks": sum(h["iteration"] > 0 for h in r["history"]),   # after the Jacobian (its centre is check 0)
                "factors": dict(zip(det.PARAMETERS, np.exp(logk).tolist())),
                "magnitude_interval": verdict.get("magnitude_interval"),
                # the explaining effects simulated to choose among them, and the emulation's own choice
                "confirmation": verdict.get("confirmation", []), "emulated_choice": verdict.get("emulated_choice", verdict["effect"]),
                # an unexplained record has a gap that some effect made: the interval without one is
                # conditional on what the verdict rejects, so it is the one over every effect's shift
                "interval": widened if name == "unexplained" else within_bounds(k_lo - half, k_hi + half, self.det_cfg["bounds"]),
                # ... widened by what an effect the regimes cannot reveal could have moved the parameters by
                "interval_with_unrevealed": widened,
                "limits": verdict["limits"], "features": verdict["features"], "baseline_mean": verdict["baseline_mean"],
                "scatter": verdict["scatter"],
                # per effect, the smallest magnitude whose signature after determination shows a gap here
                "revealable_from": {e: dg.revealable_from(g, np.array(verdict["baseline_mean"]), np.array(verdict["scatter"]),
                                                          verdict["limits"]) for e, g in sigs.items()}}, sigs



def within_bounds(log_lo, log_hi, bounds):
    """Per factor, its interval within the determination's bounds, the range it searches: an interval
    at both bounds says the record does not determine that factor (a friction slope near 0, say)."""
    lo, hi = np.maximum(np.exp(log_lo), bounds[0]), np.minimum(np.exp(log_hi), bounds[1])
    return {p: [float(lo[j]), float(hi[j])] for j, p in enumerate(det.PARAMETERS)}


def effect_on_targets(with_effect, without):
    """An effect's ratio of each target's mean over the seeds (a friction series it flattens can
    have a mean <= 0: a ratio carries that, a log change cannot) and the seed sd of its paired change."""
    ratio = np.array([float(np.mean(with_effect[q]) / np.mean(without[q])) for q in det.QUANTITIES])
    sd = np.array([float(np.std(np.subtract(with_effect[q], without[q]), ddof=1)) for q in det.QUANTITIES])
    return ratio, sd


def log_ratio(R):
    """The log change of a ratio of means; where it is not positive, its first-order value R - 1."""
    R = np.asarray(R, float)
    return np.where(R > 0, np.log(np.where(R > 0, R, 1.0)), R - 1.0)


def draw_cases(cfg, names, seed, n):
    """N truths: (kind, factors, effect, u, seed, noise). Parameter offsets log-uniform over the
    whole configured range; effects drawn over their whole magnitude range."""
    rng = np.random.default_rng(seed)
    n_null = int(round(cfg["fractions"]["null"] * n))
    n_par = int(round(cfg["fractions"]["parameters_only"] * n))
    kinds = (["null"] * n_null + ["parameters_only"] * n_par + ["effect"] * max(n - n_null - n_par, 0))[:n]
    rng.shuffle(kinds)
    out = []
    for i, kind in enumerate(kinds):
        factors = {p: 1.0 if kind == "null" else float(np.exp(rng.uniform(*np.log(cfg["offsets"][p]))))
                   for p in det.PARAMETERS}
        effect = str(rng.choice(names)) if kind == "effect" else None
        out.append({"name": f"confounded-{seed}-{i:02d}", "kind": kind, "factors": factors, "effect": effect,
                    "magnitude": float(rng.uniform(0.0, 1.0)) if effect else 0.0,
                    "seed": int(rng.integers(10 ** 5, 10 ** 6)),
                    "noise_rel": float(rng.uniform(*cfg["noise_rel"])), "noise_seed": int(rng.integers(2 ** 31))})
    return out


def truth_seeds(ans, specimens):
    """The specimens' seeds of a truth: its drawn seed, then further ones from its noise seed (so a
    record of one specimen is the one drawn)."""
    more = np.random.default_rng(ans["noise_seed"] + 3).integers(10 ** 5, 10 ** 6, specimens - 1)
    return [ans["seed"]] + [int(s) for s in more]


def truth_record(pl, ans, folder, specimens):
    """The synthetic experiment: `specimens` specimens of the truth (factors and effect), their mean
    macro values from the determination's tests and mean regimes from the diagnosis specimen, with noise."""
    mat = determine.scaled(pl.base, np.log([ans["factors"][p] for p in det.PARAMETERS]), f"truth-{ans['name']}")
    effect = (ans["effect"], ans["magnitude"]) if ans["effect"] else None
    rng = np.random.default_rng(ans["noise_seed"] + 2)
    seeds, cases = truth_seeds(ans, specimens), []
    for i in range(specimens):
        for _ in range(PLACEMENT_SEEDS):   # a specimen whose grains can be placed (the tension block has its outline)
            run = pl.lib.case_of(mat, seeds[i], "truth")
            if effect:
                run = pl.lib.add_effect(run, *effect)
            try:
                for c in run:
                    check_case(c, f"truth of {ans['name']}")
                break
            except ConfigError:
                seeds[i] = int(rng.integers(10 ** 5, 10 ** 6))
        cases.append(run)
    ans["seed"], ans["seeds"] = seeds[0], seeds
    tests = determine.Tests({**pl.det_cfg, "seeds": seeds}, pl.tests.spec, pl.tests.loading, pl.tests.dir)
    (m,) = tests.run([mat], f"{ans['name']}: truth", effect)
    pl.lib.run(cases, f"{ans['name']}: truth regimes")
    rows = dg.feature_matrix([pl.lib.features_of(r) for r in cases], pl.feats)
    values = dict(zip(pl.feats, np.nanmean(rows, 0).tolist()))
    having = dict(zip(pl.feats, np.isfinite(rows).sum(0).tolist()))   # a band forms in some specimens only
    values.update(peak_tau=float(np.mean(m["peak_tau"])), ft=float(np.mean(m["ft"])))
    rng = np.random.default_rng(ans["noise_seed"] + 1)   # the slope's own noise stream
    mu = float(np.mean(m["mu"]))
    sd = ans["noise_rel"] * abs(mu)
    friction = {"value": float(max(mu + sd * rng.standard_normal(), 0.0)), "noise": sd, "how": "synthetic friction series slope"}
    return write_blind_record(folder, values, ans, pl.base["name"], 0.0, {"friction": friction}, specimens=specimens,
                              specimens_of={f: k for f, k in having.items() if 0 < k < specimens})


def claim_folder(out, cfg_path, configs):
    """The folder of one validation: resumed only with the configs it was started with (a stopped
    run resumes; another config would mix its records with the first one's)."""
    configs = json.loads(json.dumps(configs, sort_keys=True))
    p = out / "configs.json"
    old = json.loads(p.read_text()) if p.exists() else configs
    if old != configs:
        changed = sorted(f"{k}.{f}" for k in configs for f in set(configs[k]) | set(old.get(k, {}))
                         if configs[k].get(f) != old.get(k, {}).get(f))
        raise ConfigError(cfg_path, ", ".join(changed), f"as when {out} was started ({p}; move that folder aside to start "
                          "another validation with this seed)")
    write_json(p, configs)


def validate(seed, n, cfg_path="configs/confounded-validation.json"):
    t0 = time.time()
    version = method_version.method_version()   # the method that runs: a test of it only where committed
    committed = version == method_version.at_commit("HEAD")
    cfg, (det_cfg, det_base), (diag_cfg, diag_base) = load_config(cfg_path)
    if n < 1:
        raise ConfigError("make validate-confounded", "N", "an integer >= 1", n)
    out = results_root() / "confounded-validation" / str(seed)
    if (out / "scores.json").exists():
        raise SystemExit(f"{out / 'scores.json'} exists: a finished validation is never overwritten (move it aside to redo it)")
    claim_folder(out, cfg_path, {"confounded": cfg, "determine": det_cfg, "diagnosis": diag_cfg})
    pl = Pipeline.of_configs(cfg, det_cfg, det_base, diag_cfg, diag_base).sensitivities()
    # what the regimes can reveal after determination at all, before any record: one specimen and the config's
    noise_mid = float(np.mean(cfg["noise_rel"]))
    power_base = {"noise_rel": noise_mid, "specimens": {str(k): pl.at_base_set(noise_mid, k)
                                                        for k in sorted({1, cfg["specimens"]})}}
    write_json(out / "power_at_base_set.json", power_base)
    for k, v in power_base["specimens"].items():
        print(f"after determination at the base set, {k} specimen(s): shows from magnitude "
              f"{json.dumps({e: None if u is None else round(u, 2) for e, u in v['from_magnitude'].items()})}; "
              f"emulated records: top-1 {share(v['emulated']['top1'])} (ceiling {share(v['emulated']['top1_ceiling'])}) over "
              f"{v['emulated']['revealable']} revealable, "
              f"{v['emulated']['null_attributed']} of {v['emulated']['null_cases']} null attributed, "
              f"withheld effects 'unexplained' {share(v['emulated']['withheld_unexplained'])}, "
              f"true magnitude inside its interval {share(v['emulated']['magnitude_coverage'])}", flush=True)
    key = draw_cases(cfg, pl.lib.names, seed, n)
    for a in key:
        truth_record(pl, a, out / "experiments", cfg["specimens"])
    write_json(out / "answers" / "key.json", key)   # read only by the scorer, after the verdicts
    results, sigs_of = {}, {}
    for p in sorted((out / "experiments").glob("*.json")):   # blind: records only
        rec = load_record(p)
        try:
            results[rec["name"]], sigs_of[rec["name"]] = pl.run_record(rec)
        except ConfigError as e:   # a record the determination cannot take: its verdict, not the end of the run
            nan = float("nan")
            results[rec["name"]] = {"record": rec["name"], "verdict": f"{NOT_DETERMINED}: {e}", "effect": None,
                                    "magnitude": None, "confidence": 0.0, "gaps": [],
                                    "factors": {q: nan for q in det.PARAMETERS},
                                    "interval": {q: [nan, nan] for q in det.PARAMETERS},
                                    "interval_with_unrevealed": {q: [nan, nan] for q in det.PARAMETERS}}
            sigs_of[rec["name"]] = None
        write_json(out / "results.json", results)
    without = 0   # contrast: the same records diagnosed on the base set, no determination
    for a in key:
        r = results[a["name"]]
        if a["effect"] and sigs_of[a["name"]] is None:
            a["revealable"] = False
        elif a["effect"]:   # revealable: the truth's projected signature shows a gap by the verdict rule
            m = sigs_of[a["name"]][a["effect"]](a["magnitude"])[0]
            a["revealable"] = bool(dg.revealable(m, np.array(r["scatter"]), np.array(r["baseline_mean"]), r["limits"]))
        else:
            d = diagnose_record(pl.lib, load_record(out / "experiments" / f"{a['name']}.json"), rerun=False)
            a["without_determination"] = d["verdict"] + (f" ({d['effect']})" if d["effect"] else "")
            without += d["verdict"] == "attributed"
    write_json(out / "answers" / "key.json", key)
    s = {**score(key, results), "seed": seed, "code": git_commit(), "method_version": version, "method_committed": committed,
         "wall_time_s": time.time() - t0, "features": pl.feats,
         "specimens": cfg["specimens"], "power_at_base_set": power_base,
         "without_determination_false": without, "offsets": cfg["offsets"],
         "specimen": {"radius_mm": diag_base[0]["radius"], "radii_mm": [sp["radius"] for sp, _, _ in pl.lib.specimens]},
         "per_case": [{**a, "verdict": results[a["name"]]["verdict"], "found": results[a["name"]]["effect"],
                       "method_version": version,
                       "found_magnitude": results[a["name"]]["magnitude"],
                       "found_magnitude_interval": results[a["name"]].get("magnitude_interval"),
                       "emulated_choice": results[a["name"]].get("emulated_choice"),
                       "confirmation": results[a["name"]].get("confirmation", []),
                       "determined": results[a["name"]]["factors"],
                       "interval": results[a["name"]]["interval"], "gaps": results[a["name"]]["gaps"],
                       "interval_with_unrevealed": results[a["name"]]["interval_with_unrevealed"],
                       "targets_not_met": results[a["name"]].get("targets_not_met", []),
                       "targets_held": results[a["name"]].get("targets_held", {})} for a in key]}
    write_json(out / "scores.json", s)
    write_atomic(out / "scores.md", scores_markdown(s))
    rows = validation_log.read(check_history=False)   # the package's log, whatever the results folder
    validation_log.append(validation_log.row_of(
        counts_of(s), seed, version, git_commit(), validation_log.split_for(seed, version, committed, rows),
        f"make validate-confounded SEED={seed} N={n}", time.strftime("%Y-%m-%d"), len(key),
        s["revealable_effect_cases"], s["wall_time_s"]))
    print(json.dumps({k: s[k] for k in ("cases", "parameter_coverage", "parameter_coverage_with_unrevealed", "top1_accuracy", "revealable_effect_cases",
                                         "null_false_attributions", "parameter_only_false_attributions",
                                         "without_determination_false", "wall_time_s")}))
    for g in pooled(out.parent)["groups"]:
        print(f"pooled, method version {g['method_version']}, {g['split']} seeds {', '.join(map(str, g['seeds']))}: "
              + ", ".join(f"{q} {v['k']} of {v['n']}" for q, v in g["pooled"].items()))
    print(f"({out.parent / 'pooled.md'})")
    return 0
