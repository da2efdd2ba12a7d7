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


def solve(J, logq_center, logk_center, logq_target, bounds):
    """Factors (log) at which the linear surrogate meets the target, within log bounds; and
    whether a bound stops it (then some target is out of reach)."""
    lo, hi = np.log(bounds[0]), np.log(bounds[1])

    def resid(logk):
        return logq_center + J @ (logk - logk_center) - logq_target
    r = least_squares(resid, np.clip(logk_center, lo + 1e-9, hi - 1e-9), bounds=(lo, hi), method="trf")
    at_bound = [PARAMETERS[j] for j, v in enumerate(r.x) if min(v - lo, hi - v) < 1e-6]
    return r.x, at_bound, float(np.max(np.abs(r.fun)))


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


def intervals(J, logk, sd_logq, dof=None):
    """95 % intervals of the factors: Var(log k) = J^-1 diag(sd_logq^2) J^-T; with dof, Student's
    quantile for a scatter estimated from dof + 1 seeds (1.96 for a known one)."""
    Jinv = np.linalg.pinv(J)
    cov = Jinv @ np.diag(np.asarray(sd_logq, float) ** 2) @ Jinv.T
    sd = np.sqrt(np.diag(cov))
    z = float(stats.t.ppf(0.975, dof)) if dof else Z95
    return np.exp(logk - z * sd), np.exp(logk + z * sd), sd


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
