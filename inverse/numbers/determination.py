"""Determination of link parameters from a record's macro values (pure numpy/SciPy).

The simulated tests give three macro quantities per seed: the one-plane shear strength at
sigma_n = 0 (`peak_tau`), the friction series' slope (`mu`, with its intercept) and the direct
tension strength (`ft`). Three link parameters move them: the material set's cohesion, friction
and ft, each as a factor k on the record's own set. Near the solution log q is close to linear in
log k, so a Jacobian from one-at-a-time steps (seed by seed, paired) gives a surrogate; the
factors that bring it to the record are found by a bounded least-squares solve
(scipy.optimize.least_squares), checked by a rerun, and refined by the secant update (Broyden)
until the rerun meets the tolerances. The interval of each parameter propagates the seed scatter
of the simulated means and the record's noise through the Jacobian (delta method, 95 %)."""
import itertools

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

QUANTITIES = ("peak_tau", "mu", "ft")              # what the tests give (N/mm2, -, N/mm2)
PARAMETERS = ("cohesion", "friction", "ft")        # the material-set fields a factor moves
Z95 = 1.959964


def per_seed_macro(shear, tension):
    """shear: {seed: {sigma_n: peak_tau}}, tension: {seed: ft} -> {quantity: array over seeds}
    (mu and the intercept from a straight line through each seed's friction series)."""
    seeds = sorted(shear)
    out = {q: [] for q in QUANTITIES + ("intercept",)}
    for s in seeds:
        sn = np.array(sorted(shear[s]))
        tp = np.array([shear[s][x] for x in sn])
        slope, icpt = np.polyfit(sn, tp, 1)
        out["peak_tau"].append(shear[s][0.0])
        out["mu"].append(slope)
        out["intercept"].append(icpt)
        out["ft"].append(tension[s])
    return {q: np.asarray(v, float) for q, v in out.items()}


def summary(macro):
    """{quantity: {mean, sd, sd_of_mean, n}} over seeds."""
    out = {}
    for q, v in macro.items():
        sd = float(np.std(v, ddof=1)) if len(v) > 1 else float("nan")
        out[q] = {"mean": float(np.mean(v)), "sd": sd, "sd_of_mean": sd / np.sqrt(len(v)), "n": int(len(v))}
    return out


def jacobian(center, steps, log_step):
    """d log q / d log k from paired one-at-a-time steps: center and steps[p] are per-seed macro
    dicts, each step moving parameter p by exp(log_step)."""
    J = np.zeros((len(QUANTITIES), len(PARAMETERS)))
    for j, p in enumerate(PARAMETERS):
        for i, q in enumerate(QUANTITIES):
            J[i, j] = np.mean(np.log(steps[p][q]) - np.log(center[q])) / log_step
    return J


def solve(J, logq_center, logk_center, logq_target, bounds, held=None):
    """Factors (log) at which the linear surrogate meets the target, within log bounds; and
    whether a bound stops it (then some target is out of reach). held {quantity: parameter}: those
    quantities are left out and those parameters stay at logk_center (targets out of reach)."""
    lo, hi = np.log(bounds[0]), np.log(bounds[1])
    qi, pj = free_indices(held)
    logk_center = np.asarray(logk_center, float)

    def at(x):
        k = logk_center.copy()
        k[pj] = x
        return k

    def resid(x):
        return (logq_center + J @ (at(x) - logk_center) - logq_target)[qi]
    r = least_squares(resid, np.clip(logk_center[pj], lo + 1e-9, hi - 1e-9), bounds=(lo, hi), method="trf")
    at_bound = [PARAMETERS[j] for j, v in zip(pj, r.x) if min(v - lo, hi - v) < 1e-6]
    return at(r.x), at_bound, float(np.max(np.abs(r.fun)))


def free_indices(held):
    """The quantities and parameters a search still fits, with `held` ({quantity: parameter}) out."""
    held = held or {}
    return ([i for i, q in enumerate(QUANTITIES) if q not in held],
            [j for j, p in enumerate(PARAMETERS) if p not in held.values()])


def below_every_simulation(target):
    """The targets <= 0 (a friction series an effect flattened): every simulated value is > 0, so no
    parameter and no seed reaches them."""
    return [q for q in QUANTITIES if target[q] <= 0]


def out_of_reach(J, logq_center, logk_center, target, tolerance, bounds):
    """The targets left out of a search as out of reach, each with the parameter held at its start
    for it: {quantity: parameter}. Kept is the largest set of targets that the linear surrogate
    brings inside their tolerances together, with factors inside the bounds; of equal sets, the one
    whose left-out targets it misses least (in tolerances). A target <= 0 (a friction series an
    effect flattened) is always out, every simulated value being > 0. Fitting a target out of reach
    trades the others for a smaller miss of it: a record's slope of 0.02 against the model's 0.75,
    at d log mu / d log friction 0.29, took the shear strength with it. The parameter held for a
    target is the one the kept targets depend on least (the largest smallest singular value of
    their Jacobian without it): the friction factor for the friction slope."""
    logq_t = np.log([max(target[q], 1e-300) for q in QUANTITIES])

    def held_for(out):
        held = {}
        for q in out:
            qi, pj = free_indices({**held, q: None})
            sv = {j: np.linalg.svd(J[np.ix_(qi, [k for k in pj if k != j])], compute_uv=False).min() for j in pj}
            held[q] = PARAMETERS[max(sv, key=sv.get)]
        return held

    def misses(held):
        x, _, _ = solve(J, logq_center, logk_center, logq_t, bounds, held)
        fit = misfit(dict(zip(QUANTITIES, np.exp(logq_center + J @ (x - logk_center)))), target, tolerance)
        return {q: abs(f["error"]) / tolerance[q] for q, f in fit.items()}
    always = set(below_every_simulation(target))
    for n in range(len(always), len(QUANTITIES)):
        options = []
        for out in itertools.combinations(QUANTITIES, n):
            if always <= set(out):
                held = held_for(out)
                m = misses(held)
                if all(m[q] <= 1.0 for q in QUANTITIES if q not in held):
                    options.append((sum(m[q] for q in held), held))
        if options:
            return min(options, key=lambda o: o[0])[1]
    return held_for(sorted(always))   # no set is met together: the search reports what it misses


def capped(step, largest):
    """The step scaled down so that no factor moves by more than `largest` in log."""
    step = np.asarray(step, float)
    m = float(np.max(np.abs(step))) if step.size else 0.0
    return step if m <= largest else step * (largest / m)


def broyden(J, dlogk, dlogq, se=None):
    """Secant update of the Jacobian after a step dlogk that moved log q by dlogq. With se (the
    standard error of each dlogq over the paired seeds), a row is corrected only where the move
    differs from J's prediction by more than SECANT_Z x se: a smaller difference is seed noise, and
    a secant through noise can turn a column's sign (a 3 % step against mu's 4-seed scatter)."""
    dk = np.asarray(dlogk, float)
    if not np.any(dk):
        return J
    resid = np.asarray(dlogq, float) - J @ dk
    if se is not None:
        resid = np.where(np.abs(resid) > SECANT_Z * np.asarray(se, float), resid, 0.0)
    return J + np.outer(resid, dk) / float(dk @ dk)


SECANT_Z = 2.0   # a row's secant correction must stand out of its seed noise by this many standard errors


def paired_log_se(new, old, n):
    """Standard error of each quantity's change of log mean between two checks over their first n
    seeds, from the seed-by-seed changes (None below two seeds)."""
    if n < 2:
        return None
    d = [np.log(np.asarray(new[q][:n], float)) - np.log(np.asarray(old[q][:n], float)) for q in QUANTITIES]
    return np.array([np.std(x, ddof=1) / np.sqrt(n) for x in d])


def intervals(J, logk, sd_logq, dof=None, held=None, bounds=None):
    """95 % intervals of the factors: Var(log k) = J^-1 diag(sd_logq^2) J^-T; with dof, Student's
    quantile for a scatter estimated from dof + 1 seeds (1.96 for a known one). held {quantity:
    parameter}: those quantities do not inform and those parameters are not determined, their
    interval the bounds (the Jacobian of the others inverted)."""
    qi, pj = free_indices(held)
    Jinv = np.linalg.pinv(np.asarray(J, float)[np.ix_(qi, pj)])
    cov = Jinv @ np.diag(np.asarray(sd_logq, float)[qi] ** 2) @ Jinv.T
    sd = np.full(len(PARAMETERS), np.inf)
    sd[pj] = np.sqrt(np.diag(cov))
    z = float(stats.t.ppf(0.975, dof)) if dof else Z95
    lo, hi = np.exp(logk - z * sd), np.exp(logk + z * sd)
    if held:
        lo, hi = np.maximum(lo, bounds[0]), np.minimum(hi, bounds[1])
    return lo, hi, sd


def chances_to_meet(macro, target, tolerance, n_full):
    """Per quantity, the chance that its mean over all n_full seeds will meet the tolerance, given
    the first seeds' values (macro). The other seeds' mean is predicted from these, with a flat prior
    on the true mean: the full mean is then their mean plus a Student-t error (n - 1 dof) of scale
    sd * sqrt((n_full - n) / (n_full n)), which is sd / sqrt(8) for 4 seeds of 8."""
    out = {}
    for q, st in summary({q: macro[q] for q in QUANTITIES}).items():
        n, m = st["n"], st["mean"]
        scale = 1.0 if q == "mu" else target[q]   # mu's tolerance is absolute, the others' relative
        lo, hi = target[q] - tolerance[q] * scale, target[q] + tolerance[q] * scale
        s = st["sd"] * np.sqrt((n_full - n) / (n_full * n))
        out[q] = float(lo <= m <= hi) if s == 0 else float(stats.t.cdf((hi - m) / s, n - 1) - stats.t.cdf((lo - m) / s, n - 1))
    return out


def joint_chance(chances):
    """The chance of meeting every target: the product of the quantities' chances."""
    return float(np.prod(list(chances.values())))


def screened_out(chances, least):
    """A screening's verdict: the quantities that keep the chance of meeting every target (the
    product of theirs) below `least`, those below one half or else the least likely; [] = run the rest."""
    if joint_chance(chances) >= least:
        return []
    return [q for q, c in chances.items() if c < 0.5] or [min(chances, key=chances.get)]


def misfit(sim, target, tolerance):
    """Per quantity: relative error (mu: absolute) and whether it is within its tolerance."""
    out = {}
    for q in QUANTITIES:
        err = sim[q] - target[q] if q == "mu" else sim[q] / target[q] - 1.0
        out[q] = {"error": float(err), "within": bool(abs(err) <= tolerance[q])}
    return out


