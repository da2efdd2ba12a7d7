"""The blind pipeline of one record: determination, diagnosis after it, confirmation.

On each record: determine the link parameters from its macro values (shear strength,
friction slope, tensile strength; inverse.determine.search), then diagnose only what the
determined parameters cannot fit. That is the split of calibration and discrepancy (Kennedy and
O'Hagan): near the determined set the targets q and the other regimes f move with the log factors
k as dq = J_q dk and df = J_f dk, so an effect whose change is (S_q, S_f) leaves, once the
parameters have absorbed its share of the targets, the discrepancy P = S_f - J_f J_q^-1 S_q in the
other regimes; and the record's own regimes are compared with the determined model corrected the
same way for what the determination left of its targets. That holds inside the factors' bounds;
the model compared (inverse.numbers.confounding.bounded_model) also passes through the base set's runs,
fits the factors within the bounds under each hypothesis, and compares the targets where a bound
leaves them a residual (an effect that flattens the friction series beyond any friction factor).
The verdict rule is inverse.numbers.verdicts' with these projected signatures, checked by
simulation where a gap shows (inverse.runs.confirmation). An attributed effect is then taken out of
the targets and the parameters solved again: inside the bounds k = k_d + J_q^-1 (log q_record -
log q_d - S_q(u)).

Sensitivities, each measured once and reused by config hash: J_q and J_f from the same one-at-a-time
parameter steps at the base set (paired seeds; J_q on the determination's tests, J_f on the diagnosis
specimen), so that A = J_f J_q^-1 pairs two slopes taken alike (a record's Broyden-updated J_q, from
checks whose seed means are noisy, inflates A), S_f from the effect library, and each effect's ratio of the
targets' means (S_q its log) from its determination tests at the config's magnitudes (piecewise
linear in u through 1 at u = 0)."""
import numpy as np

from inverse.numbers import confounding as cf
from inverse.numbers import determination as det
from inverse.numbers import gaps as gp
from inverse.numbers import signatures as sg
from inverse.numbers import verdicts as vd
from inverse.runs import determination as detr
from inverse.runs import confirmation
from inverse.runs import determination_config as dcfg
from inverse.runs import effects
from inverse.runs import simulated_tests as simt
from inverse.runs.library import Library, specimens_of
from inverse.runs.library import runs_root as diagnosis_runs
from inverse.runs.diagnosis_config import compared_features
from materials import params
from postprocess import experiments
from postprocess.features import feature_of

MAGNITUDE_GRID = 21    # magnitudes tried per effect: the band of unrevealed effects, the attributed one's interval


def compared_after_determination(diag_cfg):
    """The regimes the diagnosis compares after determination: its features but the targets."""
    return [f for f in compared_features(diag_cfg) if feature_of(f) not in det.QUANTITIES]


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
        base = params.material_set(diag_cfg.material_set).to_dict()
        feats = compared_after_determination(diag_cfg)
        lib = Library(diag_cfg, spec, loading, diag_cfg.material_set, diagnosis_runs()).build()
        tests = simt.Tests(det_cfg, *det_base, dcfg.runs_root() / cfg.name)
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
        d = self.det_cfg.log_step
        seeds = self.diag_cfg.seeds
        steps = {p: [self.lib.case_of(simt.scaled(self.base, d * np.eye(3)[j], self.name), s, "parameter-step")
                     for s in seeds] for j, p in enumerate(det.PARAMETERS)}
        effect_runs = [(e, u) for e in self.lib.names for u in self.cfg.effect_magnitudes]
        self.lib.run([r for g in steps.values() for r in g], "parameter steps")
        base_rows = self.lib.base_rows[:len(seeds)]   # the library's paired baseline runs
        b = gp.feature_matrix(base_rows, self.feats)
        self.J_f = np.column_stack([np.nanmean(gp.feature_matrix([self.lib.features_of(r) for r in steps[p]], self.feats) - b, 0) / d
                                    for p in det.PARAMETERS])
        self.J_q, _ = detr.jacobian_at(self.tests, self.base, np.zeros(3), d, self.name, "base set")
        macros = self.tests.run([simt.scaled(self.base, np.zeros(3), self.name)], "targets without effect")
        self.base_macro = macros[0]
        self.S_q = {e: [(0.0, np.ones(3), np.zeros(3))] for e in self.lib.names}
        at_base = simt.scaled(self.base, np.zeros(3), self.name)
        self.tests.run_groups([(at_base, eu) for eu in effect_runs], "targets with each effect")   # one sweep: no core idles between
        for e, u in effect_runs:
            (m,) = self.tests.run([simt.scaled(self.base, np.zeros(3), self.name)], f"targets with {e} at {u:g}", (e, u))
            self.S_q[e].append((u, *cf.effect_on_targets(m, self.base_macro)))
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
        """S_q's points in the realized magnitude, sorted (those realized alike: their mean, sg.mean_where_alike)."""
        key = (effect, tuple(p[0] for p in self.S_q[effect]))
        if key not in self._s_q_tables:
            realized, points = self.targets_realized(effect), self.S_q[effect]
            self._s_q_tables[key] = sg.mean_where_alike([realized.at(p[0]) for p in points], [p[1] for p in points],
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
        mat_d = simt.scaled(self.base, logk_d, f"{self.name}-{rec['name']}")
        runs = [self.lib.case_of(mat_d, s, "determined") for s in self.lib.base_seeds]
        self.lib.run(runs, f"{rec['name']}: determined set")
        f_d, _ = gp.mean_sd([self.lib.features_of(run) for run in runs], self.feats)
        library = self.lib.model(self.feats)
        at_base = (library[0], np.log([np.mean(self.base_macro[q]) for q in det.QUANTITIES]))
        model = cf.bounded_model(f_d, self.J_f, self.J_q, logk_d, q_rec, logq_d, r["sd_q"], self.det_cfg.bounds,
                                 at_base,   # the base set's runs and the determined set's are paired (same seeds)
                                 [det.QUANTITIES.index(q) for q in r["held"]], [det.PARAMETERS.index(p) for p in r["held"].values()])
        sd, sigs = self.projected(library, lambda R, S_f: np.concatenate(model(R, S_f)[:2]), with_targets=True)
        nf = len(self.feats)
        base_mean = np.concatenate(model(np.ones(3), np.zeros(nf))[:2])
        x = np.array([rec["values"].get(f, np.nan) for f in self.feats] + list(q_rec))   # a regime the record lacks: no information
        noise = [rec["noise"].get(f, 0.0) for f in self.feats]
        n, n_f = specimens_of(rec), specimens_of(rec, self.feats)   # a band some specimens lack: the mean of fewer
        s = np.concatenate([gp.scatter(base_mean[:nf], sd, noise, n_f, len(runs)),   # the determined model's mean is of these runs
                            r["sd_q"]])
        limits = self.lib.limits(self.feats, noise, n)   # a target inside the bounds adds nothing to the null statistics
        feats = self.feats + list(det.QUANTITIES)
        nothing = np.zeros(nf)
        prior = {e: cf.prior_on_magnitude(lambda u, e=e: model(self.s_q(e, u)[0], nothing)[2], self.cfg.factor_prior_sd,
                                          MAGNITUDE_GRID, self.q_nodes(e)) for e in sigs}
        sigs_n = sg.of_record(sigs, np.concatenate([n_f, [n] * len(det.QUANTITIES)]))
        # a target below every simulated value (det.out_of_reach leaves it out): a gap whatever its z on
        # the model's seed scatter, for an effect to explain
        known = det.below_every_simulation(dict(zip(det.QUANTITIES, q_rec)))
        d = confirmation.confirmed(self, vd.decide(x, s, base_mean, sigs_n, limits, feats, prior, known), rec["name"], x, s, sigs_n, prior, model)
        return {**d, "features": feats, "baseline_mean": base_mean.tolist(), "scatter": s.tolist(),
                "determined_regimes": f_d.tolist()}, sigs, model

    def projected(self, library, model, with_targets=False):
        """The library's seed sd and each effect's signature after determination (library: its
        lib.model over these features): model(R, S_f), the
        determined model's features with the effect's ratio of the targets R (self.s_q) and change of
        the regimes S_f (the library's) in it, at the magnitudes where either is measured; the
        targets' seed spread is the effect's own on the determination's tests."""
        mean0, sd, sigs0 = library
        nodes = {0.0, *self.diag_cfg.sensitivity["magnitudes"], *(self.cfg.effect_magnitudes if with_targets else [])}
        sigs = {}
        for e, g in sigs0.items():
            us = sorted(nodes | set(self.knots(e)))   # each regime and the targets are linear between
            means, sds = zip(*[g(u) for u in us])
            feats = [model(self.s_q(e, u)[0], m - mean0) for u, m in zip(us, means)]
            spread = [np.concatenate([v, self.s_q(e, u)[1]]) if with_targets else v for u, v in zip(us, sds)]
            sigs[e] = sg.signature(us, feats, spread)
        return sd, sigs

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
                if not unexplained and vd.revealable(g(u)[0], s, base_mean, verdict["limits"]):
                    break
                d = model(self.s_q(e, u)[0], np.zeros(nf))[2] - k0
                lo, hi = np.minimum(lo, d), np.maximum(hi, d)
        return lo, hi

    def run_record(self, rec):
        """Determination, diagnosis after it, and the parameters once an attributed effect is out."""
        target, noise = experiments.targets_of(rec)
        r = detr.search(self.tests, self.base, target, noise, self.det_cfg, self.name, f"{rec['name']}: determine",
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
                return np.clip(k_0 + (k_s - k_0) * (u / u_s), *np.log(self.det_cfg.bounds))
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
        lo, hi, sd = det.intervals(self.J_q, logk, r["sd_logq"], r["dof"], r["held"], self.det_cfg.bounds)
        half = np.where(np.isfinite(sd), 0.5 * np.log(hi / lo), np.inf)
        # a target out of reach (above 0: no known gap) that leaves no gap elsewhere is still a gap in the targets: not "no gap"
        name = "unexplained" if r["out_of_reach"] and verdict["verdict"] == "no gap" else verdict["verdict"]
        lo_mf, hi_mf = self.unrevealed_band(verdict, sigs, model, unexplained=name == "unexplained")
        widened = cf.within_bounds(k_lo + lo_mf - half, k_hi + hi_mf + half, self.det_cfg.bounds)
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
                "interval": widened if name == "unexplained" else cf.within_bounds(k_lo - half, k_hi + half, self.det_cfg.bounds),
                # ... widened by what an effect the regimes cannot reveal could have moved the parameters by
                "interval_with_unrevealed": widened,
                "limits": verdict["limits"], "features": verdict["features"], "baseline_mean": verdict["baseline_mean"],
                "scatter": verdict["scatter"],
                # per effect, the smallest magnitude whose signature after determination shows a gap here
                "revealable_from": {e: vd.revealable_from(g, np.array(verdict["baseline_mean"]), np.array(verdict["scatter"]),
                                                          verdict["limits"]) for e, g in sigs.items()}}, sigs
