"""Sim-to-real gap diagnosis on feature tables: pure numpy / SciPy, never imports YADE.

* gap_table: experiment against the simulated baseline over seeds, feature by feature; a gap
  inside the combined seed scatter and measurement noise (|z| < Z_GAP) is reported as no gap.
* rank_effects: each library effect's signature (features against magnitude, from sensitivity
  runs paired seed by seed with the baseline) is fitted to the experiment by its magnitude
  (scipy.optimize.minimize_scalar) under a Student-t likelihood (crack-path features jump);
  Akaike weights over the effects give the confidence.
* decide: a gap exists when any regime (feature) lies beyond its limit (|z| above z_feature, a
  family-wise limit over the features: the max-|z| statistic of the library's no-effect runs,
  never below Sidak's normal limit) or the joint misfit does. Every gapped regime is named. An
  effect explains the gap when, at its fitted magnitude, every regime is back inside z_feature
  and its chi-square is within what true effects show; the best such effect is attributed, and
  "unexplained" is the answer when none does. The fit and the ranking use the Student-t loss (a
  crack-path feature that jumped must not pull the magnitude), the explains test the chi-square:
  it tells an effect's own records from those of an effect the library lacks better
  (emulated_verdicts measures both: top-1 and the withheld effects' 'unexplained').
  Limits: calibrate(), leave-one-seed-out on the library's own runs (chi-square and Sidak limits
  are the floor and the fallback).
* shrink: how much of the gap beyond scatter the chosen effect removes, in the same loss.
SciPy is used because the bounded scalar fit, the chi-square law and a stable log-sum-exp (the ceiling's evidence) are exactly what it does well."""
import numpy as np
from scipy import optimize, special, stats

Z_GAP = 2.0            # |gap| / scatter below this: no gap
P_NULL = 0.01          # chi-square gap limits (the floor of the calibrated ones): baseline misfit at this p, and the
                       # likelihood ratio at this p / number of effects (Bonferroni)
P_EXPLAINS = 0.01      # uncalibrated fallback: an effect explains the gap if its chi-square p-value is above this
NU_T = 3.0             # Student-t degrees of freedom of the scatter: crack-path features jump between paths
Q_NULL = 0.99          # a gap needs a statistic beyond this quantile of the library's no-effect pseudo-experiments
Q_EXPLAINS = 0.95      # an effect explains a gap if its chi-square is within this quantile of true effects' ones
P_MAGNITUDE = 0.05     # a fitted magnitude's interval: 1 - its coverage (profile likelihood)
SD_FLOOR_REL = 0.01    # a feature's scatter is never below 1 % of its baseline size (features with no seed scatter)


def feature_matrix(rows, features):
    """Runs x features (NaN where a run lacks a feature)."""
    return np.array([[r.get(f, np.nan) for f in features] for r in rows], float)


def missing_as(values, reference):
    """values with each feature they lack (NaN) read as the reference's: the mean it is compared
    with, so that the missing feature carries no information."""
    return np.where(np.isnan(values), reference, values)


def mean_sd(rows, features):
    """Each feature's mean over the rows (runs) and its sample sd (0 for a single row), NaN skipped."""
    a = feature_matrix(rows, features)
    return np.nanmean(a, 0), (np.nanstd(a, 0, ddof=1) if len(a) > 1 else np.zeros(len(features)))


def pooled_sd(groups, features):
    """Seed scatter pooled over groups of runs that differ only by seed.

    Residuals about each group's mean (scaled by sqrt(n / (n - 1)) for the fitted mean), then
    the 90th percentile of their absolute values / 1.645: sigma for normal scatter, but a feature
    whose runs jump (between crack paths, a post-peak plateau or not) in more than one run in ten
    keeps those jumps in its scatter, where a median-based scale hid them."""
    res = [[] for _ in features]
    for rows in groups:
        a = feature_matrix(rows, features)
        if len(a) < 2:
            continue
        for j in range(len(features)):
            col = a[:, j][~np.isnan(a[:, j])]
            if len(col) >= 2:
                res[j].extend((col - col.mean()) * np.sqrt(len(col) / (len(col) - 1)))
    return np.array([np.quantile(np.abs(r), 0.9) / 1.645 if r else 0.0 for r in res])


def scatter(base_mean, sd, noise, specimens=1, model_runs=None):
    """A record's scatter about the model: the seed sd of one specimen, over sqrt(n) for a record
    that is the mean of n specimens, the error of the model's mean of model_runs seeds (left out if
    not given), and the record's measurement noise."""
    floor = SD_FLOOR_REL * np.maximum(np.abs(base_mean), 1e-9)
    share = 1.0 / specimens + (1.0 / model_runs if model_runs else 0.0)
    return np.sqrt(np.maximum(sd, floor) ** 2 * share + np.asarray(noise, float) ** 2)   # the floor is on one specimen's sd


def gap_table(exp_values, exp_noise, base_mean, sd, features, specimens=1, model_runs=None):
    rows = []
    s = scatter(base_mean, sd, [exp_noise.get(f, 0.0) for f in features], specimens, model_runs)
    for j, f in enumerate(features):
        x = exp_values[f]
        gap = x - base_mean[j]
        z = gap / s[j]
        rows.append({"feature": f, "experiment": x, "simulation": base_mean[j], "seed_sd": sd[j],
                     "noise": exp_noise.get(f, 0.0), "gap": gap, "gap_pct": 100 * gap / base_mean[j] if base_mean[j] else np.nan,
                     "z": z, "verdict": "gap" if abs(z) >= Z_GAP else "no gap"})
    return rows


def combined_z(records):
    """Per feature measured in every record, Stouffer's z over the records (sum z / sqrt(n)):
    independent specimens that each sit inside scatter can together show a gap."""
    tables = [{g["feature"]: g["z"] for g in r["gap_table"]} for r in records]
    common = [f for f in tables[0] if all(f in t for t in tables)] if tables else []
    out = []
    for f in common:
        z = float(np.sum([t[f] for t in tables]) / np.sqrt(len(tables)))
        out.append({"feature": f, "z": z, "n": len(tables), "verdict": "gap" if abs(z) >= Z_GAP else "no gap"})
    return out


def signature(u_points, means, sds=None, realized=None):
    """Features against magnitude through the sensitivity points (piecewise linear in u), with
    the seed-to-seed spread of the effect's own response (0 at the baseline) -> f(u) = (mean, sd).
    realized: per feature, how its specimen realizes u (yade_scripts.effects.Realized, or None):
    that feature is read linearly in the realized magnitude between the points, and the
    signature is laid on the knots where any of them steps."""
    u = np.asarray(u_points, float)
    m = np.asarray(means, float)
    sd = np.zeros_like(m) if sds is None else np.asarray(sds, float)
    if realized is not None and any(r is not None and r.knots for r in realized):
        u, m, sd = on_realized_knots(u, m, sd, realized)
    order = np.argsort(u)
    u, m, sd = u[order], m[order], sd[order]
    return lambda uu: (np.array([np.interp(uu, u, m[:, j]) for j in range(m.shape[1])]),
                       np.array([np.interp(uu, u, sd[:, j]) for j in range(sd.shape[1])]))


def mean_where_alike(x, *values):
    """Points realized alike (equal x) are one geometry measured more than once: x's distinct values,
    sorted, and each of `values` (one row per point) averaged over the points at each."""
    xs, inv = np.unique(np.asarray(x, float), return_inverse=True)
    n = np.bincount(inv)
    out = []
    for v in values:
        v = np.asarray(v, float)
        total = np.zeros((len(xs),) + v.shape[1:])
        np.add.at(total, inv, v)
        out.append(total / n.reshape((-1,) + (1,) * (v.ndim - 1)))
    return (xs, *out)


def on_realized_knots(u, m, sd, realized):
    """The points' values re-read at the union of the points and every feature's knots: feature j at
    v is its points' values interpolated at realized_j(v) over realized_j(points) (mean_where_alike)."""
    knots = np.union1d(u, np.clip([k for r in realized if r is not None for k in r.knots], 0.0, 1.0))
    cols_m, cols_sd = [], []
    for j, r in enumerate(realized):
        x, xk = (u, knots) if r is None else (np.asarray(r.at(u), float), np.asarray(r.at(knots), float))
        xs, mj, sdj = mean_where_alike(x, m[:, j], sd[:, j])
        cols_m.append(np.interp(xk, xs, mj))
        cols_sd.append(np.interp(xk, xs, sdj))
    return knots, np.column_stack(cols_m), np.column_stack(cols_sd)


def of_record(signatures, specimens=1):
    """The signatures as a record that is the mean of n specimens sees them: the effect's own seed
    spread (of one specimen's change) over sqrt(n), as the record's seed scatter is (scatter); the
    means are the same. Every rule and law below reads a record's signatures through this.
    specimens: one count, or one per feature."""
    if np.all(np.asarray(specimens) == 1):
        return signatures
    k = 1.0 / np.sqrt(np.asarray(specimens, float))

    def scaled(g):
        def at(u):
            m, sd = g(u)
            return m, sd * k
        return at
    return {e: scaled(g) for e, g in signatures.items()}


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


def revealable(m, s, base_mean, limits):
    """Would noise-free features m show a gap under the verdict rule (any regime beyond z_feature,
    or the joint misfit beyond its limit)? The data alone decide, not the effect's name."""
    return gap_exists(np.asarray(m, float), s, base_mean, limits)[0]


def revealable_from(sig, base_mean, s, limits):
    """Smallest magnitude on a grid from which the effect's noise-free signature shows a gap by the
    verdict rule (None: at no magnitude in [0, 1])."""
    grid = np.linspace(0.0, 1.0, 51)
    ok = [revealable(sig(u)[0], s, base_mean, limits) for u in grid]
    if not ok[-1]:
        return None
    bad = [k for k, v in enumerate(ok) if not v]
    return float(grid[bad[-1] + 1]) if bad else 0.0


def sidak_z(n_features, q=Q_NULL):
    """|z| that one of n independent normal features passes with probability 1 - q (family-wise)."""
    alpha = 1.0 - q ** (1.0 / max(n_features, 1))
    return float(stats.norm.isf(alpha / 2.0))


def default_limits(n_features, n_effects):
    """Limits from the chi-square and normal laws, the joint ones scaled to the Student-t loss
    (used when no calibration is given; the diagnosis proper calibrates them, see calibrate)."""
    k = (NU_T + 1.0) / NU_T
    return {"nll_baseline": k * float(stats.chi2.isf(P_NULL, n_features)),
            "lr": k * float(stats.chi2.isf(P_NULL / max(n_effects, 1), 1)),
            "chi2_explains": float(stats.chi2.isf(P_EXPLAINS, max(n_features - 1, 1))),
            "z_feature": sidak_z(n_features), "source": "chi-square and Sidak"}


def residual_z(x, s, sig, u):
    """Per feature, the experiment's distance from the effect's mean at magnitude u, in the
    scatter plus the effect's own seed spread."""
    m, sd = sig(u)
    return (x - m) / np.sqrt(s ** 2 + sd ** 2)


def explains(x, s, sig, u, limits, known=None):
    """(does the effect at magnitude u explain the record?, its largest residual z): every feature
    within z_feature and the chi-square within chi2_explains. known: a mask of the features with a
    gap whatever their z (decide's known_gaps); there the residual must also be below Z_GAP, as the
    baseline's own z can be inside z_feature and an effect at u 0 would explain them unmoved."""
    rz = np.nan_to_num(residual_z(x, s, sig, u))
    z = float(np.max(np.abs(rz))) if len(rz) else 0.0
    moved = known is None or bool(np.all(np.abs(rz[np.asarray(known, bool)]) < Z_GAP))
    return bool(z <= limits["z_feature"] and misfit(x, s, sig, u)[0] <= limits["chi2_explains"] and moved), z


def gap_exists(x, s, base_mean, limits, ranking=None):
    """(gap?, the regimes beyond their limit): a feature beyond z_feature, or the joint misfit."""
    z = np.nan_to_num((x - base_mean) / s)
    beyond = np.abs(z) > limits["z_feature"]
    joint = baseline_nll(x, s, base_mean) > limits["nll_baseline"] or bool(
        ranking and ranking[0]["delta_nll"] > limits["lr"])
    return bool(beyond.any() or joint), beyond, z


def decide(x, s, base_mean, signatures, limits=None, features=None, prior=None, known_gaps=()):
    """The verdict: 'no gap', an attributed effect with its magnitude and confidence, or 'unexplained'.

    `gaps` names the regimes beyond their limit (with only the joint misfit beyond its limit, those
    with |z| >= Z_GAP). An effect explains when at its fitted magnitude every feature is within
    z_feature and its chi-square within chi2_explains; the attributed one is the best
    explaining effect, its confidence its Akaike weight among the explaining ones, with the 95 %
    interval of its magnitude (magnitude_interval).

    prior: {effect: penalty(u)}, -2 log of a prior weight on each effect's magnitude (the factors it
    needs, confounding.prior_on_magnitude). It weighs between the effects that explain: each is
    fitted again with its penalty and they are ranked by that loss (where a gap shows, every effect
    is, for the checks on simulations that rank them all). Whether a gap exists and which
    effects explain it stay the data's alone, so the verdict's kind never depends on the prior.

    known_gaps: features with a gap whatever their z, which an effect explains only by moving them
    (explains' known): a target no model value reaches (a friction series' slope of 0, which can
    sit inside the limits on the determined model's seed scatter)."""
    limits = limits or default_limits(len(x), len(signatures))
    features = list(features) if features is not None else [f"f{j}" for j in range(len(x))]
    known = np.isin(features, list(known_gaps))
    ranking = rank_effects(x, s, base_mean, signatures)
    nll0 = baseline_nll(x, s, base_mean)
    chi0 = float(np.nansum(((x - base_mean) / s) ** 2))
    for r in ranking:
        r["delta_nll"] = nll0 - r["nll"]   # likelihood-ratio statistic of the fitted magnitude
        r["explains"], r["max_residual_z"] = explains(x, s, signatures[r["effect"]], r["magnitude"], limits, known)
    gap, beyond, z = gap_exists(x, s, base_mean, limits, ranking)
    beyond = beyond | known
    gap = gap or bool(known.any())
    named = beyond if beyond.any() else np.abs(z) >= Z_GAP
    d = {"chi2_baseline": chi0, "p_baseline": float(stats.chi2.sf(chi0, len(x))), "nll_baseline": nll0,
         "limits": limits, "ranking": ranking, "effect": None, "magnitude": None, "confidence": 0.0,
         "known_gaps": [f for f, k in zip(features, known) if k],
         "gaps": [f for f, b in zip(features, named) if b] if gap else []}
    if prior and gap:   # every effect, explaining or not: the simulated check ranks them all by this loss
        for r in ranking:
            u, _, n2 = fit_effect(x, s, signatures[r["effect"]], penalty=prior[r["effect"]])
            pen = prior[r["effect"]](u)
            r.update(prior_magnitude=u, penalty=pen, loss=n2 + pen)
    explaining = [r for r in ranking if r["explains"]]
    if not gap:
        d["verdict"] = "no gap"
    elif explaining:
        if prior:
            explaining.sort(key=lambda r: r["loss"])
        key, at = ("loss", "prior_magnitude") if prior else ("nll", "magnitude")
        w = np.exp(-0.5 * (np.array([r[key] for r in explaining]) - explaining[0][key]))
        b = explaining[0]
        d.update(verdict="attributed", effect=b["effect"], magnitude=b[at], confidence=float(w[0] / w.sum()),
                 magnitude_interval=magnitude_interval(x, s, signatures[b["effect"]], b[at],
                                                       penalty=prior[b["effect"]] if prior else None))
    else:
        d["verdict"] = "unexplained"
    return d


def calibrate(folds, noise, rng, n_noise=10, specimens=1, model_runs=None):
    """Limits of decide() measured on the library's own runs, leave-one-seed-out.

    folds: (base_mean, sd, signatures, null_xs, true_xs[, means_of, model_runs]) each built without
    its held-out seeds: null_xs their no-effect runs, true_xs their (x, effect, magnitude) runs of
    known effect. The null runs get n_noise draws of the record's measurement noise, the others one.
    The gap limits are the Q_NULL quantiles of the null statistics (at least the chi-square ones),
    the explains limit the Q_EXPLAINS quantile of the true effects' chi-squares at their fitted
    magnitude. Also returns how the rule does on the pseudo-experiments (leave-one-seed-out
    accuracy), for the report. For a record
    of n specimens a held-out x that is the mean of `means_of` runs (1 unless the fold says) against
    its fold's mean of m seeds (the fold's model_runs, else model_runs) has its deviation scaled
    from the variance sd^2 (1/means_of + 1/m) to that of a mean of n, sd^2 (1/n + 1/m): exact for a
    fold whose null runs are real means of n (means_of = n), normal scatter assumed otherwise."""
    noise = np.asarray(noise, float)
    null_nll, null_lr, null_zmax, true_chi, hits, trials = [], [], [], [], 0, 0
    for fold in folds:
        base_mean, sd, sigs, null_xs, true_xs = fold[:5]
        sigs = of_record(sigs, specimens)
        means_of, m = fold[5:7] if len(fold) > 5 else (1, model_runs)
        inv_m = 1.0 / m if m else 0.0
        k = np.sqrt((1.0 / specimens + inv_m) / (1.0 / means_of + inv_m))
        mean_of_n = lambda x0, ref: ref + (np.asarray(x0, float) - ref) * k  # noqa: E731
        s = scatter(base_mean, sd, noise, specimens, m)
        null_xs = [mean_of_n(x0, base_mean) for x0 in null_xs]
        true_xs = [(mean_of_n(x0, sigs[e](u)[0]), e, u) for x0, e, u in true_xs]
        for x0 in null_xs:
            for _ in range(n_noise):
                x = x0 + noise * rng.standard_normal(len(noise))
                ranking = rank_effects(x, s, base_mean, sigs, refine=False)
                nll0 = baseline_nll(x, s, base_mean)
                null_nll.append(nll0)
                null_lr.append(nll0 - ranking[0]["nll"])
                null_zmax.append(float(np.max(np.abs(np.nan_to_num((x - base_mean) / s)))))
        for x0, effect, _u in true_xs:
            x = x0 + noise * rng.standard_normal(len(noise))
            true_chi.append(fit_effect(x, s, sigs[effect], refine=False)[1])
            trials += 1
            hits += rank_effects(x, s, base_mean, sigs, refine=False)[0]["effect"] == effect
    lim = default_limits(len(noise), len(folds[0][2]))
    out = {"nll_baseline": max(lim["nll_baseline"], float(np.quantile(null_nll, Q_NULL))),
           "lr": max(lim["lr"], float(np.quantile(null_lr, Q_NULL))),
           "chi2_explains": float(np.quantile(true_chi, Q_EXPLAINS)), "source": "leave-one-seed-out",
           "z_feature": max(lim["z_feature"], float(np.quantile(null_zmax, Q_NULL))),
           "n_null": len(null_nll), "n_true": len(true_chi), "loo_top1": hits / trials if trials else float("nan")}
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


CEILING_GRID = 101     # magnitudes the Bayes ceiling integrates each effect's likelihood over


def effect_laws(sigs, seed_part, noise):
    """Per effect, the law of an emulated record on the magnitude grid: (means, variances), u x feature.
    sigs: the record's signatures (of_record); the variance is the model's seed part of the record's
    scatter, the effect's own spread and the noise."""
    grid = np.linspace(0.0, 1.0, CEILING_GRID)
    law = lambda m, sd_e: (m, seed_part ** 2 + sd_e ** 2 + noise ** 2)  # noqa: E731
    return {e: tuple(np.array(a) for a in zip(*[law(*g(u)) for u in grid])) for e, g in sigs.items()}


def most_probable_effect(x, laws, prior=None):
    """The effect of highest posterior for record x: uniform prior over the effects and over u (times
    the decide prior's weight on u, if one is given), the likelihood normal under each effect's law
    (effect_laws), averaged over the magnitude grid."""
    def log_evidence(e):
        m, v = laws[e]
        ll = -0.5 * np.sum((x - m) ** 2 / v + np.log(v), axis=1)
        if prior:
            ll = ll - 0.5 * np.array([prior[e](u) for u in np.linspace(0.0, 1.0, len(ll))])
        return special.logsumexp(ll) - np.log(len(ll))
    return max(laws, key=log_evidence)


def emulated_verdicts(sigs, base_mean, s, noise, limits, features, rng, draws=100, specimens=1, prior=None):
    """The verdict rule on emulated records, no simulation: per effect `draws` records at u ~ U(0, 1),
    the effect's mean there plus normal scatter (the seed part of s, the effect's own seed spread of a
    record of n specimens, the noise), and `draws` records without effect. sigs: one specimen's, read
    as a record of n sees them (of_record) by the draws, the rule and the ceiling alike. Top-1 counts
    over the records whose noise-free mean shows a gap (revealable), as a validation scores it.

    top1_ceiling: on the same records, how often the effect of highest posterior under the very law
    they are drawn from (and the prior, if one is given) is the true one (most_probable_effect): no
    rule that reads these regimes names the effect more often. (It is told that an effect is there; the rule must also find the gap, and
    may answer 'unexplained'.)

    withheld_unexplained: the same records judged by a library that lacks their effect (each effect
    left out in turn): the share the rule calls 'unexplained' rather than blaming another effect or
    seeing no gap. It is the other side of the explains limit: a looser one gains top-1 and loses this.
    magnitude_coverage: over the hits, the share whose true u is inside magnitude_interval (nominal 0.95).
    prior: (effect, u) -> the decide prior of a record drawn with that effect at u (None for the null
    records), or None for none.
    -> {effect: {cases, revealable, hits, unexplained, other_effect, ceiling_hits, withheld_unexplained,
    withheld_other, magnitude_in}}, null attributions, top-1, ceiling, withheld_unexplained, magnitude_coverage."""
    noise = np.asarray(noise, float)
    sigs = of_record(sigs, specimens)
    seed_part = np.sqrt(np.maximum(s ** 2 - noise ** 2, 0.0))
    draw = lambda m, sd_e: m + np.hypot(seed_part, sd_e) * rng.standard_normal(len(m)) \
        + noise * rng.standard_normal(len(m))  # noqa: E731
    laws = effect_laws(sigs, seed_part, noise)
    per = {}
    for e, g in sigs.items():
        c = per[e] = {"cases": draws, "revealable": 0, "hits": 0, "unexplained": 0, "other_effect": 0, "ceiling_hits": 0,
                      "withheld_unexplained": 0, "withheld_other": 0, "magnitude_in": 0}
        others = {k: h for k, h in sigs.items() if k != e}
        for u in rng.uniform(0.0, 1.0, draws):
            m, sd_e = g(u)
            if not revealable(m, s, base_mean, limits):
                continue
            x = draw(m, sd_e)
            pr = prior(e, u) if prior else None
            d = decide(x, s, base_mean, sigs, limits, features, pr)
            c["revealable"] += 1
            if d["verdict"] == "attributed" and d["effect"] == e:
                c["hits"] += 1
                lo, hi = d["magnitude_interval"]
                c["magnitude_in"] += int(lo <= u <= hi)
            c["unexplained"] += d["verdict"] == "unexplained"
            c["other_effect"] += d["verdict"] == "attributed" and d["effect"] != e
            c["ceiling_hits"] += most_probable_effect(x, laws, pr) == e
            w = decide(x, s, base_mean, others, limits, features, pr)["verdict"] if others else "unexplained"
            c["withheld_unexplained"] += w == "unexplained"
            c["withheld_other"] += w == "attributed"
    null = sum(decide(draw(np.asarray(base_mean, float), 0.0), s, base_mean, sigs, limits, features)["verdict"] == "attributed"
               for _ in range(draws))
    rev = sum(c["revealable"] for c in per.values())
    return {"per_effect": per, "null_cases": draws, "null_attributed": int(null),
            "revealable": rev, "top1": sum(c["hits"] for c in per.values()) / rev if rev else None,
            "top1_ceiling": sum(c["ceiling_hits"] for c in per.values()) / rev if rev else None,
            "withheld_unexplained": sum(c["withheld_unexplained"] for c in per.values()) / rev if rev else None,
            "magnitude_coverage": (sum(c["magnitude_in"] for c in per.values()) / hits
                                   if (hits := sum(c["hits"] for c in per.values())) else None)}
