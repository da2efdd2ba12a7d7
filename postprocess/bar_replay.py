"""The outside replay of a reinforced tie's bars: each segment's length rebuilt from the ends the
run recorded every step (bars.npz, yade_scripts.model.tension_test), its force and events from the
reference's bar law (postprocess.reference_law.steel_replay), against the engine's."""
from collections import Counter

import numpy as np

from postprocess import reference_law as ref


def replay(path):
    """The engine's bar forces and events against the reference's, from bars.npz."""
    d = np.load(path)
    ends = d["ends"]
    L = np.hypot(ends[..., 2] - ends[..., 0], ends[..., 3] - ends[..., 1])   # [steps, segments]
    worst, agree, modes = 0.0, True, Counter()
    for j in range(L.shape[1]):
        f, ev = ref.steel_replay(L[:, j], d["L0"][j], d["k"][j], d["f_yield"][j], d["strain_ult"][j])
        worst = max(worst, float(np.max(np.abs(f - d["force"][:, j])) / d["f_yield"][j]))
        mine = sorted((int(d["iter"][e["step"]]), e["mode"]) for e in ev)
        engine = sorted((int(s), str(m)) for s, k, m in zip(d["event_step"], d["event_link"], d["event_mode"]) if k == j)
        agree = agree and mine == engine
        modes.update(e["mode"] for e in ev)
    return {"steps": int(L.shape[0]), "segments": int(L.shape[1]), "events_by_mode": dict(modes),
            "events_agree": bool(agree), "max_force_difference_rel": worst}


def yield_plateau(path, columns):
    """The closed form of the tie's stress once its bars have yielded (Pa): the bars' yield force
    over the block's section (every segment of one bar has the same yield force)."""
    d = np.load(path)
    return columns * float(d["f_yield"][0]) / float(d["section"])
