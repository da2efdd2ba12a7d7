"""How a verdict is decided: a gap exists when a regime lies beyond its family-wise limit (never
below Sidak's) or the joint misfit does; an effect explains it when, at its fitted magnitude,
every regime is back inside and its chi-square is within what true effects show; otherwise
"unexplained". The limits are calibrated leave-one-seed-out on the library's own runs."""
import numpy as np
from scipy import stats

from inverse.numbers.attribution import NU_T, baseline_nll, fit_effect, magnitude_interval, misfit, rank_effects
from inverse.numbers.gaps import Z_GAP, scatter
from inverse.numbers.signatures import of_record

ALIKE_WEIGHT = 0.1     # an explaining effect within this likelihood ratio of the attributed one is named beside it: the
                       # data cannot tell them apart (a ratio of 10, 4.6 in -2 log L, is where evidence becomes strong)
P_NULL = 0.01          # chi-square gap limits (the floor of the calibrated ones): baseline misfit at this p, and the
                       # likelihood ratio at this p / number of effects (Bonferroni)
P_EXPLAINS = 0.01      # uncalibrated fallback: an effect explains the gap if its chi-square p-value is above this
Q_NULL = 0.99          # a gap needs a statistic beyond this quantile of the library's no-effect pseudo-experiments
Q_EXPLAINS = 0.95      # an effect explains a gap if its chi-square is within this quantile of true effects' ones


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
    interval of its magnitude (magnitude_interval); `alike` names the other explaining effects
    within ALIKE_WEIGHT of it, which the record cannot tell from it.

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
        d["alike"] = [r["effect"] for r, wr in zip(explaining[1:], w[1:]) if wr >= ALIKE_WEIGHT]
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


def rerun_confirms(x, s, after, after_se, limits):
    """Whether the held-out rerun of an attributed effect at its fitted magnitude reproduces the
    record: every regime within z_feature with room for the rerun mean's own scatter, so that a
    regime left at the limit within that scatter is not counted as brought back. after, after_se:
    the rerun's mean over its seeds and that mean's standard error. -> (confirmed, z, se), z and
    se per regime in units of the scatter s (a regime the rerun lacks, NaN, carries no information)."""
    z = (np.asarray(x, float) - after) / s
    se = np.asarray(after_se, float) / s
    inside = np.isnan(z) | (np.abs(z) + np.nan_to_num(se) <= limits["z_feature"])
    return bool(inside.all()), z, se


def after_rerun(d, confirmed):
    """The verdict with its rerun in it: an attribution the rerun does not confirm is 'unexplained',
    naming as candidates the effects whose signatures explained the record (which the data cannot
    tell apart from one another or from an effect the library lacks)."""
    if d["verdict"] != "attributed":
        return d
    if confirmed:
        return {**d, "rerun_confirms": True}
    return as_unexplained(d, rerun_confirms=False, attributed_before_rerun=d["effect"],
                          candidates=[r["effect"] for r in d["ranking"] if r["explains"]])


def as_unexplained(d, **why):
    """Verdict d turned 'unexplained': no effect, magnitude, interval or alike, confidence 0, and `why`."""
    out = {**d, "verdict": "unexplained", "effect": None, "magnitude": None, "confidence": 0.0, **why}
    out.pop("magnitude_interval", None)
    out.pop("alike", None)
    return out
