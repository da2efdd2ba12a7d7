"""Named random streams of one case seed: each draw of a case (packing, rotation locks,
aggregates, pre-cracks) has its own independent stream, so adding a draw never shifts another.

The link strengths keep numpy's default_rng(seed) itself (the stream every cached run and the
reference's `link_strengths` were made with); every other stream is SeedSequence(seed) spawned
with the stream's own key."""
import numpy as np

STREAMS = {"packing": 1, "rotation_locks": 2, "aggregates": 3, "precracks": 4}


def stream(seed, name):
    """The generator of one named stream of `seed`."""
    if name == "strength":
        return np.random.default_rng(seed)
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(STREAMS[name],)))
