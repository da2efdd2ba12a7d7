"""The blind pipeline's check by simulation where a gap shows: the best effects simulated at their
fitted magnitude, with the factors that meet the record's targets under each found on simulations
of the targets, and the verdict rule applied again to their signatures corrected through those
simulations (the emulation adds an effect's change at the base set to the determined model, which
far from the base set can be wrong). pl: the record's inverse.runs.pipeline.Pipeline."""
import numpy as np

from inverse.numbers import attribution as at
from inverse.numbers import confounding as cf
from inverse.numbers import determination as det
from inverse.numbers import gaps as gp
from inverse.numbers import verdicts as vd
from inverse.runs import simulated_tests as simt

REFINE_STEP = 0.02     # log factors: a smaller step of a hypothesis' factors is not checked (seed scatter of the targets ~2-4 %)


def confirmed(pl, d, name, x, s, sigs, prior, model):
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
    n = pl.cfg.confirm_hypotheses
    if d["verdict"] == "no gap" or n == 0:
        return d
    rows, corrected = [], {}
    known = np.isin(pl.feats + list(det.QUANTITIES), d.get("known_gaps", []))   # as decide read them
    # the explaining ones first (each fitted with its prior by decide), then the rest by loss: a true
    # effect that explains can have a larger loss than one that does not
    for h in sorted(d["ranking"], key=lambda h: (not h["explains"], h["loss"]))[:n]:
        e, u = h["effect"], h["prior_magnitude"]
        k, xs, runs = determined_with(pl, name, e, u, model, x, s)
        g = corrected[e] = cf.corrected_signature(sigs[e], u, xs)
        pen = cf.corrected_penalty(prior[e], u, cf.factor_penalty(k, pl.cfg.factor_prior_sd))
        v, _, nll = at.fit_effect(x, s, g, penalty=pen)
        ok, z = vd.explains(x, s, g, v, d["limits"], known)
        rows.append({"effect": e, "magnitude": u, "emulated_loss": h["loss"], "target_checks": runs,
                     "factors": dict(zip(det.PARAMETERS, np.exp(k).tolist())),   # those simulated
                     "simulated_loss": at.misfit(x, s, g, u)[1] + pen(u),   # at the simulated point itself
                     "corrected_magnitude": v, "loss": nll + pen(v), "explains": ok, "max_residual_z": z})
        prior = {**prior, e: pen}
    explaining = sorted((c for c in rows if c["explains"]), key=lambda c: c["loss"])
    out = {**d, "emulated_choice": d["effect"], "emulated_verdict": d["verdict"]}
    if not explaining:
        out = vd.as_unexplained(out)
    else:
        b = explaining[0]
        w = np.exp(-0.5 * (np.array([c["loss"] for c in explaining]) - b["loss"]))
        out.update(verdict="attributed", effect=b["effect"], magnitude=b["corrected_magnitude"], confidence=float(w[0] / w.sum()),
                   alike=[c["effect"] for c, wc in zip(explaining[1:], w[1:]) if wc >= vd.ALIKE_WEIGHT],
                   magnitude_interval=at.magnitude_interval(x, s, corrected[b["effect"]], b["corrected_magnitude"],
                                                              penalty=prior[b["effect"]]))
    out["confirmation"] = rows
    return out

def determined_with(pl, name, effect, u, model, x, s):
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
    nothing, nf = np.zeros(len(pl.feats)), len(pl.feats)
    R = pl.s_q(effect, u)[0]
    k_prev = np.zeros(3)
    D_prev = model(R, nothing, k=k_prev)[1] - model(np.ones(3), nothing, k=k_prev)[1]   # at the base set
    G = np.zeros((3, 3))
    k = model(R, nothing)[2]
    checks = [(k, targets_with(pl, name, effect, u, k))]
    for _ in range(pl.cfg.confirm_refinements):
        if meets_targets(pl, checks[-1][1], x[nf:]):   # as the determination stops: a further step can overshoot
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
        checks.append((k, targets_with(pl, name, effect, u, k)))
    best, q = min(checks, key=lambda c: float(np.sum(((x[nf:] - c[1]) / s[nf:]) ** 2)))
    return best, np.concatenate([regimes_with(pl, name, effect, u, best), q]), len(checks)

def meets_targets(pl, simulated, target):
    """Whether simulated target means meet the record's targets within the determination's tolerances."""
    fit = det.misfit(dict(zip(det.QUANTITIES, simulated)), dict(zip(det.QUANTITIES, target)), pl.det_cfg.tolerance)
    return all(f["within"] for f in fit.values())

def targets_with(pl, name, effect, u, logk):
    """The determination's targets (means over its seeds) of record `name`'s model with log
    factors logk and `effect` at u in it."""
    mat = simt.scaled(pl.base, logk, f"{pl.name}-{name}-{effect}")
    (m,) = pl.tests.run([mat], f"{name}: {effect} at {u:.2f}, its targets at factors "
                          + " / ".join(f"{v:.3f}" for v in np.exp(logk)), (effect, u))
    means = np.array([np.mean(m[q]) for q in det.QUANTITIES])
    print(f"{name}: {effect} at {u:.2f}: " + ", ".join(f"{q} {v:.3f}" for q, v in zip(det.QUANTITIES, means)), flush=True)
    return means

def regimes_with(pl, name, effect, u, logk):
    """The regimes (means over the library's seeds, those of the determined set's runs) of record
    `name`'s model with log factors logk and `effect` at u in it."""
    mat = simt.scaled(pl.base, logk, f"{pl.name}-{name}-{effect}")
    runs = [pl.lib.add_effect(pl.lib.case_of(mat, seed, "confirmed"), effect, u) for seed in pl.lib.base_seeds]
    pl.lib.run(runs, f"{name}: {effect} at {u:.2f}, simulated")
    return gp.mean_sd([pl.lib.features_of(r) for r in runs], pl.feats)[0]
