"""The verdict rule's ceiling, emulated: records drawn from the signatures themselves tell how often
the rule can name each effect, and how often it calls a withheld one "unexplained". SciPy's
log-sum-exp keeps the evidence stable."""
import numpy as np
from scipy import special

from inverse.numbers.signatures import of_record
from inverse.numbers.verdicts import decide, revealable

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
