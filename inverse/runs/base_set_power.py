"""What the blind pipeline can see at the base set before any record: per effect the smallest
magnitude whose signature after determination shows a gap, and the verdict rule's answers on
emulated records (no simulation). pl: an inverse.runs.pipeline.Pipeline with its sensitivities."""
import numpy as np

from inverse.numbers import confounding as cf
from inverse.numbers import determination as det
from inverse.numbers import emulation as em
from inverse.numbers import gaps as gp
from inverse.numbers import verdicts as vd
from inverse.runs.blind import stated_noise
from inverse.runs.library import CALIBRATION_SEED
from inverse.runs.pipeline import MAGNITUDE_GRID

EMULATED_DRAWS = 100   # emulated records per effect (and without effect) at the base set: no simulation


def at_base_set(pl, noise_rel, specimens):
    """What the verdict rule can see after determination at the base set, on a record of
    `specimens` with relative noise noise_rel: per effect the smallest magnitude from which its
    signature shows a gap (None: at no u <= 1), and the rule's verdicts on emulated records."""
    library = pl.lib.model(pl.feats)
    mean0 = library[0]
    # the regimes only, the targets met: every factor of the base set is far from the bounds
    sd, sigs = pl.projected(library, lambda R, S_f: mean0 + cf.after_determination(S_f, cf.log_ratio(R), pl.A))
    noise = np.array([stated_noise(f, m, noise_rel) for f, m in zip(pl.feats, mean0)])   # as truth_record's records state it
    s = gp.scatter(mean0, sd, noise, specimens, len(pl.lib.base_seeds))
    limits = pl.lib.limits(pl.feats, noise.tolist(), specimens)
    return {"from_magnitude": {e: vd.revealable_from(g, mean0, s, limits) for e, g in sigs.items()},
            "emulated": em.emulated_verdicts(sigs, mean0, s, noise, limits, pl.feats,
                                             np.random.default_rng(CALIBRATION_SEED), EMULATED_DRAWS, specimens,
                                             emulated_prior(pl, np.random.default_rng(CALIBRATION_SEED + 1)))}

def emulated_prior(pl, rng):
    """The prior an emulated record at the base set is judged with: its truth's factors drawn as
    draw_cases draws them (log-uniform over the offsets), the determined ones k_d = k_t + J_q^-1
    log R_e(u) (the targets met, the effect's change absorbed), and each hypothesis e' at u'
    needing k_d - J_q^-1 log R_e'(u') (closed forms: every factor far from the bounds here)."""
    J_inv = np.linalg.pinv(pl.J_q)
    lo, hi = (np.log([pl.cfg.offsets[p][j] for p in det.PARAMETERS]) for j in (0, 1))

    def prior(e, u):
        k_d = rng.uniform(lo, hi) + J_inv @ cf.log_ratio(pl.s_q(e, u)[0])
        return {h: cf.prior_on_magnitude(lambda v, h=h: k_d - J_inv @ cf.log_ratio(pl.s_q(h, v)[0]),
                                         pl.cfg.factor_prior_sd, MAGNITUDE_GRID, pl.q_nodes(h))
                for h in pl.lib.names}
    return prior
