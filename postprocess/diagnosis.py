"""Sim-to-real gap diagnosis on feature tables: pure numpy / SciPy, never imports YADE.

* gap_table: experiment against the simulated baseline over seeds, feature by feature; a gap
  inside the combined seed scatter and measurement noise (|z| < Z_GAP) is reported as no gap.
* rank_effects: each library effect's signature (features against magnitude, from sensitivity
  runs paired seed by seed with the baseline) is fitted to the experiment by its magnitude (scipy.optimize.minimize_scalar); the misfit
  is a chi-square over the features, its p-value (scipy.stats.chi2) says whether the effect
  explains the gap, and Akaike weights over the effects give the confidence.
SciPy is used because the bounded scalar fit and the chi-square law are exactly what it does well."""
import numpy as np
from scipy import optimize, stats

Z_GAP = 2.0            # |gap| / scatter below this: no gap
P_NULL = 0.01          # the baseline explains the experiment if its chi-square p-value is above this
P_EXPLAINS = 0.01      # an effect explains the gap if its chi-square p-value is above this
MIN_CONFIDENCE = 0.5   # Akaike weight of the best effect needed for an attribution
SD_FLOOR_REL = 0.01    # a feature's scatter is never below 1 % of its baseline size (features with no seed scatter)


def feature_matrix(rows, features):
    """Runs x features (NaN where a run lacks a feature)."""
    return np.array([[r.get(f, np.nan) for f in features] for r in rows], float)


def _mean_sd(rows, features):
    a = feature_matrix(rows, features)
    return np.nanmean(a, 0), (np.nanstd(a, 0, ddof=1) if len(a) > 1 else np.zeros(len(features)))


def pooled_sd(groups, features):
    """Seed scatter pooled over groups of runs that differ only by seed, robustly.

    Residuals about each group's mean (scaled by sqrt(n / (n - 1)) for the fitted mean), then
    1.4826 x their median absolute value: a group whose features jump (a discrete crack path)
    cannot inflate the scatter of all features."""
    res = [[] for _ in features]
    for rows in groups:
        a = feature_matrix(rows, features)
        if len(a) < 2:
            continue
        for j in range(len(features)):
            col = a[:, j][~np.isnan(a[:, j])]
            if len(col) >= 2:
                res[j].extend((col - col.mean()) * np.sqrt(len(col) / (len(col) - 1)))
    return np.array([1.4826 * np.median(np.abs(r)) if r else 0.0 for r in res])


def scatter(base_mean, sd, noise):
    floor = SD_FLOOR_REL * np.maximum(np.abs(base_mean), 1e-9)
    return np.sqrt(np.maximum(sd, floor) ** 2 + np.asarray(noise, float) ** 2)


def gap_table(exp_values, exp_noise, base_mean, sd, features):
    rows = []
    s = scatter(base_mean, sd, [exp_noise.get(f, 0.0) for f in features])
    for j, f in enumerate(features):
        x = exp_values[f]
        gap = x - base_mean[j]
        z = gap / s[j]
        rows.append({"feature": f, "experiment": x, "simulation": base_mean[j], "seed_sd": sd[j],
                     "noise": exp_noise.get(f, 0.0), "gap": gap, "gap_pct": 100 * gap / base_mean[j] if base_mean[j] else np.nan,
                     "z": z, "verdict": "gap" if abs(z) >= Z_GAP else "no gap"})
    return rows


def signature(u_points, means, sds=None):
    """Features against magnitude through the sensitivity points (piecewise linear in u), with
    the seed-to-seed spread of the effect's own response (0 at the baseline) -> f(u) = (mean, sd)."""
    u = np.asarray(u_points, float)
    m = np.asarray(means, float)
    sd = np.zeros_like(m) if sds is None else np.asarray(sds, float)
    order = np.argsort(u)
    u, m, sd = u[order], m[order], sd[order]
    return lambda uu: (np.array([np.interp(uu, u, m[:, j]) for j in range(m.shape[1])]),
                       np.array([np.interp(uu, u, sd[:, j]) for j in range(sd.shape[1])]))


def misfit(x, s, sig, u):
    """(chi-square, Gaussian -2 log-likelihood relative to the baseline's scatter) at magnitude u."""
    m, sd = sig(u)
    ss = np.sqrt(s ** 2 + sd ** 2)
    chi = float(np.sum(((x - m) / ss) ** 2))
    return chi, chi + 2.0 * float(np.sum(np.log(ss / s)))


def fit_effect(x, s, sig):
    """Magnitude of best likelihood in [0, 1]: a bounded scalar search refined from a coarse grid."""
    nll = lambda uu: misfit(x, s, sig, uu)[1]  # noqa: E731
    grid = np.linspace(0, 1, 21)
    g = min(grid, key=nll)
    lo, hi = max(g - 0.05, 0.0), min(g + 0.05, 1.0)
    r = optimize.minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3})
    u = float(r.x) if nll(r.x) <= nll(g) else float(g)
    chi, n2 = misfit(x, s, sig, u)
    return u, chi, n2


def rank_effects(x, s, base_mean, signatures):
    """-> (chi2 of the baseline, list of {effect, magnitude, chi2, nll, p, weight} best first)."""
    n = len(x)
    chi0 = float(np.sum(((x - base_mean) / s) ** 2))
    out = []
    for name, sig in signatures.items():
        u, chi, nll = fit_effect(x, s, sig)
        out.append({"effect": name, "magnitude": u, "chi2": chi, "nll": nll,
                    "p": float(stats.chi2.sf(chi, max(n - 1, 1)))})
    out.sort(key=lambda r: r["nll"])
    if out:
        best = out[0]["nll"]
        w = np.exp(-0.5 * (np.array([r["nll"] for r in out]) - best))
        for r, wi in zip(out, w / w.sum()):
            r["weight"] = float(wi)
    return chi0, out


def decide(x, s, base_mean, signatures):
    """The verdict: 'no gap', an attributed effect with its magnitude and confidence, or 'unexplained'.

    A gap exists when the baseline misfits (chi-square p < P_NULL) or when some effect's fitted
    magnitude lowers the chi-square by more than a one-parameter likelihood-ratio test allows
    by chance over all effects (Bonferroni). It is attributed when the best effect leaves a misfit
    consistent with scatter (p > P_EXPLAINS) and carries MIN_CONFIDENCE of the Akaike weight."""
    chi0, ranking = rank_effects(x, s, base_mean, signatures)
    p0 = float(stats.chi2.sf(chi0, len(x)))
    for r in ranking:
        r["delta_chi2"] = chi0 - r["nll"]   # likelihood-ratio statistic of the fitted magnitude
    lr_limit = float(stats.chi2.isf(P_NULL / max(len(ranking), 1), 1))
    d = {"chi2_baseline": chi0, "p_baseline": p0, "lr_limit": lr_limit, "ranking": ranking, "effect": None,
         "magnitude": None, "confidence": 0.0}
    if p0 > P_NULL and not (ranking and ranking[0]["delta_chi2"] > lr_limit):
        d["verdict"] = "no gap"
    elif ranking and ranking[0]["p"] > P_EXPLAINS and ranking[0]["weight"] >= MIN_CONFIDENCE:
        b = ranking[0]
        d.update(verdict="attributed", effect=b["effect"], magnitude=b["magnitude"], confidence=b["weight"])
    else:
        d["verdict"] = "unexplained"
        if ranking:
            d["confidence"] = ranking[0]["weight"]
    return d


def shrink(z_before, z_after):
    """1 - |gap after| / |gap before| (root mean square of z over the features)."""
    b = float(np.sqrt(np.mean(np.square(z_before))))
    a = float(np.sqrt(np.mean(np.square(z_after))))
    return 1.0 - a / b if b > 0 else 0.0
