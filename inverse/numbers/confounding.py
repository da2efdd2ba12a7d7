"""Calibration and discrepancy, linearised (pure numpy): what the link parameters absorb of a
record and what is left for the gap diagnosis (inverse.runs.confounded).

Near the determined set the log targets q (shear strength, friction slope, tensile strength) and
the other regimes f move with the log factors k as dq = J_q dk and df = J_f dk. Determining k
from q carries any change in q into f through A = J_f J_q^-1, so

  * the determined model, moved to meet the targets exactly, gives f_d + A (q_record - q_d);
  * an effect that changes q by S_q and f by S_f leaves P = S_f - A S_q in f once the parameters
    have absorbed it: the effect's signature after determination;
  * with that effect taken out of the targets, k = k_d + J_q^-1 (q_record - q_d - S_q).

These closed forms hold inside the factors' bounds; bounded_model is the model the diagnosis
compares with, which reduces to them there."""
import numpy as np

from inverse.numbers import determination as det


def carried(J_f, J_q):
    """A = J_f J_q^-1: the change of each regime per change of the log targets, through k."""
    return np.asarray(J_f, float) @ np.linalg.pinv(np.asarray(J_q, float))


def determined_regimes(f_d, A, logq_record, logq_d):
    """The determined model's regimes once it meets the record's targets exactly."""
    return np.asarray(f_d, float) + A @ (np.asarray(logq_record, float) - np.asarray(logq_d, float))


def after_determination(S_f, S_q, A):
    """An effect's change of the regimes once the parameters have absorbed its change of the targets."""
    return np.asarray(S_f, float) - A @ np.asarray(S_q, float)


def parameters(logk_d, J_q, logq_record, logq_d, S_q=None):
    """Log factors that meet the record's targets with an effect's change S_q taken out of them."""
    shift = np.zeros(len(logq_d)) if S_q is None else np.asarray(S_q, float)
    return np.asarray(logk_d, float) + np.linalg.pinv(np.asarray(J_q, float)) @ (
        np.asarray(logq_record, float) - np.asarray(logq_d, float) - shift)


# the weight of a target out of reach in the bounded model's misfit: small enough that the others
# are met first, as the determination met them, and it only uses the freedom they leave
OUT_OF_REACH_WEIGHT = 1e-3


def bounded_model(f_d, J_f, J_q, logk_d, q_record, logq_d, sd_q, bounds, base=None, out_of_reach=(), held=()):
    """The determined model moved as near the record's targets as the factors' bounds allow: a
    function (R, S_f) -> (regimes, targets, log factors) of the model with an effect in it that
    multiplies the targets by R (its ratio of means: a friction slope an effect flattens to below 0
    has R < 0, which no log change can carry) and changes the regimes by S_f. The factors minimise
    the targets' misfit on their own scale, (q_record - q) / sd_q: a friction slope of 0.02 is many
    sd_q from the model's 0.5, where log(0.02) would make it look near. Inside the bounds the
    targets are met exactly and, for R = e^S_q, the regimes are f_d + A (log q_record - q_d) +
    S_f - A S_q as above; where a bound stops the factors, or R <= 0, the targets keep a residual
    that the effect must explain with the regimes.

    base = (f_0, logq_0), the model simulated at the base set (log factors 0): the model then
    passes through both points, linear in k with the Jacobians plus their secant's correction along
    the step from the base set to k_d (Broyden's update), and with the Jacobians alone beyond
    either point. An effect the determination absorbed into far factors (a friction slope
    flattened by an effect, a friction factor at its bound) is judged near the factors it implies,
    not by extrapolating from k_d.

    out_of_reach: indices of targets the determination left out (no factor within the bounds meets
    them with the others): weighted OUT_OF_REACH_WEIGHT, they are not traded against the others
    (a friction slope of 0.02 against the model's 0.75 would pull the tensile strength's factor up
    through d log mu / d log ft, its miss in sd many times the others'), and what is left of them
    is still their residual.

    held: indices of the factors the determination held for want of a target in reach (a friction
    factor whose slope no friction reaches): they stay at logk_d, as the determination left them.
    Free, such a factor chases its target to a bound, the others' residuals no check on it, for
    every magnitude but a narrow window; the factor prior's penalty outside that window then
    decides the magnitude, with intervals a few hundredths wide."""
    from scipy.optimize import least_squares
    J_f, J_q, logk_d = np.asarray(J_f, float), np.asarray(J_q, float), np.asarray(logk_d, float)
    q_record, sd_q = np.asarray(q_record, float), np.asarray(sd_q, float)
    f_d, logq_d = np.asarray(f_d, float), np.asarray(logq_d, float)
    lo, hi = np.log(bounds[0]), np.log(bounds[1])
    start = np.clip(logk_d, lo + 1e-9, hi - 1e-9)
    free = np.setdiff1d(np.arange(len(start)), np.asarray(held, int))

    def with_free(kf):
        k = start.copy()
        k[free] = kf
        return k
    weight = np.ones(len(q_record))
    weight[list(out_of_reach)] = OUT_OF_REACH_WEIGHT
    if base is not None and logk_d @ logk_d > 0:
        f_0, logq_0 = (np.asarray(v, float) for v in base)
        c_f, c_q = f_d - f_0 - J_f @ logk_d, logq_d - logq_0 - J_q @ logk_d   # the secant's corrections at k_d

        def moved(k):
            w = float(np.clip(k @ logk_d / (logk_d @ logk_d), 0.0, 1.0))   # 0 at the base set, 1 from k_d on
            return f_0 + J_f @ k + w * c_f, logq_0 + J_q @ k + w * c_q
    else:
        def moved(k):
            return f_d + J_f @ (k - logk_d), logq_d + J_q @ (k - logk_d)

    def at(R, S_f, shift=None, k=None):
        """shift: k -> a change of the targets added to their ratio R (an effect's change as its
        simulations showed it; none where None); k: the log factors to evaluate at, not solved for."""
        R = np.asarray(R, float)
        dq = (lambda k: 0.0) if shift is None else shift
        if k is None and base is None and np.all(R > 0) and shift is None and not len(held):   # the linear model's exact answer, if the bounds allow it
            k = parameters(logk_d, J_q, np.log(q_record), logq_d, np.log(R))
            k = None if np.any((k < lo) | (k > hi)) else k
        if k is None:
            def misses(kf):
                k = with_free(kf)
                return weight * (np.exp(moved(k)[1]) * R + dq(k) - q_record) / sd_q
            k = with_free(least_squares(misses, start[free], bounds=(lo, hi), method="trf", xtol=1e-12, ftol=1e-12).x)
        f, logq = moved(k)
        return f + S_f, np.exp(logq) * R + dq(k), k
    return at


def factor_penalty(logk, sd):
    """-2 log of the factors' prior density, up to a constant: each log factor normal about the
    base set (0) with sd `sd`."""
    return float(np.sum((np.asarray(logk, float) / sd) ** 2))


def prior_on_magnitude(factors_at, sd, grid=21, nodes=()):
    """An effect's magnitude weighed by the factors the record needs with it: u -> the penalty of
    factors_at(u) (the log factors that meet the record's targets with the effect at u in them).
    The factors are solved at `grid` magnitudes and at the nodes, where the effect's change of the
    targets is measured (each solve costs a fit), and read linearly between: they are linear in the
    targets' log change, which is linear between the nodes, so this is exact where no bound stops
    them. Reading the penalty itself linearly (a chord of a parabola) put its minima on the grid's
    points; where a change is steep (the friction slope's under plate friction between u 0.875 and
    1) that pinned fitted magnitudes to them, with intervals as narrow, that missed the truth."""
    us = np.union1d(np.linspace(0.0, 1.0, grid), np.clip(np.asarray(nodes, float), 0.0, 1.0))
    K = np.array([np.atleast_1d(factors_at(u)) for u in us], float)
    return lambda u: factor_penalty([np.interp(u, us, K[:, j]) for j in range(K.shape[1])], sd)


def corrected_penalty(penalty, u_star, at_star):
    """A magnitude's penalty u -> penalty(u) made to pass through at_star at u_star (the penalty of
    the factors a simulation there settled on), the change scaled by u / u_star as the signature's."""
    if u_star <= 1e-6:
        return penalty
    delta = at_star - penalty(u_star)
    return lambda u: penalty(u) + delta * (u / u_star)


def corrected_signature(sig, u_star, simulated):
    """An effect's emulated signature sig (u -> (means, sd)) made to pass through its simulation at
    u_star: the simulated means' difference from the emulated ones there, scaled by u / u_star (the
    model without the effect, u = 0, is exact). The emulation adds the effect's change measured at
    the base set; at other factors the change can be another (a secant correction, like the bounded
    model's along its step)."""
    if u_star <= 1e-6:   # a simulation without the effect says nothing about it
        return sig
    delta = np.asarray(simulated, float) - sig(u_star)[0]

    def at(u):
        m, sd = sig(u)
        return m + delta * (u / u_star), sd
    return at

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
