"""Which effect fits a gap: each signature fitted by its magnitude under a Student-t loss (a
crack-path regime that jumped must not pull the magnitude), its profile-likelihood interval,
Akaike weights over the effects, and how much of the gap the chosen effect removes (shrink).
SciPy: the bounded scalar fit and the chi-square law are what it does well."""
import numpy as np
from scipy import optimize, stats

from inverse.numbers.gaps import Z_GAP

NU_T = 3.0             # Student-t degrees of freedom of the scatter: crack-path features jump between paths
P_MAGNITUDE = 0.05     # a fitted magnitude's interval: 1 - its coverage (profile likelihood)


def t_nll(r):
    """-2 log of a Student-t density (NU_T degrees of freedom) at standardised residuals r, up to a
    constant: near r^2 for small r, only logarithmic for the jumps of crack-path features."""
    r = np.nan_to_num(np.asarray(r, float))   # a feature the run lacks carries no information
    return (NU_T + 1.0) * np.log1p(r ** 2 / NU_T)


def misfit(x, s, sig, u):
    """(chi-square, Student-t -2 log-likelihood relative to the baseline's scatter) at magnitude u."""
    m, sd = sig(u)
    ss = np.sqrt(s ** 2 + sd ** 2)
    r = (x - m) / ss
    return float(np.nansum(r ** 2)), float(np.sum(t_nll(r)) + 2.0 * float(np.sum(np.log(ss / s))))


def baseline_nll(x, s, base_mean):
    return float(np.sum(t_nll((x - base_mean) / s)))


def fit_effect(x, s, sig, refine=True, penalty=None):
    """Magnitude of best likelihood in [0, 1]: a bounded scalar search refined from a coarse grid.
    penalty(u): -2 log of a prior weight on u, added to the loss (the returned chi-square and
    -2 log-likelihood are the data's alone)."""
    nll = lambda uu: misfit(x, s, sig, uu)[1] + (penalty(uu) if penalty else 0.0)  # noqa: E731
    grid = np.linspace(0, 1, 21)
    g = min(grid, key=nll)
    u = float(g)
    if refine:
        lo, hi = max(g - 0.05, 0.0), min(g + 0.05, 1.0)
        r = optimize.minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3})
        u = float(r.x) if nll(r.x) <= nll(g) else float(g)
    chi, n2 = misfit(x, s, sig, u)
    return u, chi, n2


def magnitude_interval(x, s, sig, u_fit, grid=101, penalty=None):
    """95 % interval of a fitted magnitude: the hull of the u in [0, 1] whose -2 log-likelihood (the
    fit's Student-t loss, with the prior's penalty if there is one) is within the chi-square(1)
    quantile of the fitted one's (Wilks). Its ends are where the loss crosses the limit, between the
    outermost grid points inside and their neighbours out: a steep loss (confinement near u 0.55,
    where the friction slope it leaves nears 0) kept no more than the fit's own grid point, an
    interval [0.55, 0.55] that missed truths 0.004 away."""
    loss = lambda u: misfit(x, s, sig, u)[1] + (penalty(u) if penalty else 0.0)  # noqa: E731
    limit = loss(u_fit) + stats.chi2.isf(P_MAGNITUDE, 1)   # once: the quantile costs more than a misfit
    inside = [u for u in np.linspace(0.0, 1.0, grid) if loss(u) <= limit] + [u_fit]
    step = 1.0 / (grid - 1)

    def edge(u_in, u_out):
        u_out = float(np.clip(u_out, 0.0, 1.0))
        if loss(u_out) <= limit:
            return u_out
        for _ in range(30):   # bisection to 1e-9 of a grid step
            mid = 0.5 * (u_in + u_out)
            u_in, u_out = (mid, u_out) if loss(mid) <= limit else (u_in, mid)
        return u_in
    lo, hi = min(inside), max(inside)
    return float(edge(lo, lo - step) if lo > 0 else lo), float(edge(hi, hi + step) if hi < 1 else hi)


def rank_effects(x, s, base_mean, signatures, refine=True):
    """-> list of {effect, magnitude, chi2, nll, p, weight}, best (lowest nll) first; weight is the
    Akaike weight (one fitted magnitude each, so the same penalty for all)."""
    n = len(x)
    out = []
    for name, sig in signatures.items():
        u, chi, nll = fit_effect(x, s, sig, refine)
        out.append({"effect": name, "magnitude": u, "chi2": chi, "nll": nll,
                    "p": float(stats.chi2.sf(chi, max(n - 1, 1)))})
    out.sort(key=lambda r: r["nll"])
    if out:
        best = out[0]["nll"]
        w = np.exp(-0.5 * (np.array([r["nll"] for r in out]) - best))
        for r, wi in zip(out, w / w.sum()):
            r["weight"] = float(wi)
    return out


def _gap_features(z_before):
    zb = np.asarray(z_before, float)
    sel = np.abs(zb) >= Z_GAP
    return sel if sel.any() else np.ones(len(zb), bool)


def gap_loss(z):
    """Per feature, the diagnosis' Student-t loss beyond what scatter alone gives (|z| = 1)."""
    return np.maximum(t_nll(z) - t_nll(1.0), 0.0)


def shrink(z_before, z_after):
    """Share of the gap beyond scatter that the effect removes, over the features with a gap
    (|z| >= Z_GAP before), measured with the loss the verdict uses: 1 - sum gap_loss(after) /
    sum gap_loss(before). A squared measure would let one crack-path feature that jumped in the
    experiment (and that no effect's mean reproduces) decide the shrink alone."""
    sel = _gap_features(z_before)
    b = float(np.sum(gap_loss(np.asarray(z_before, float)[sel])))
    return 1.0 - float(np.sum(gap_loss(np.asarray(z_after, float)[sel]))) / b if b > 0 else 0.0


def shrink_squared(z_before, z_after):
    """1 - G_after / G_before with G = sqrt(max(mean z^2 - 1, 0)) over the same features."""
    sel = _gap_features(z_before)
    g = lambda z: np.sqrt(max(float(np.mean(np.square(np.asarray(z, float)[sel]))) - 1.0, 0.0))  # noqa: E731
    b = g(z_before)
    return 1.0 - g(z_after) / b if b > 0 else 0.0


def shrink_raw(z_before, z_after):
    """1 - rms z after / rms z before over the same features, scatter included."""
    sel = _gap_features(z_before)
    rms = lambda z: float(np.sqrt(np.mean(np.square(np.asarray(z, float)[sel]))))  # noqa: E731
    b = rms(z_before)
    return 1.0 - rms(z_after) / b if b > 0 else 0.0
