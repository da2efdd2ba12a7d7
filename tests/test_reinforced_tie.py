"""The reinforced tie's bars (no YADE): straight bars through the lattice, and the outside replay of
a recorded bar trace, which must notice a wrong force or a wrong event step."""
import numpy as np
import pytest

from postprocess import bar_replay
from postprocess import reference_law as ref
from yade_scripts.geometry import column_bars, hex_lattice


def test_a_bar_runs_straight_from_the_bottom_row_to_its_top_anchor():
    R = 2.5e-3
    xy = hex_lattice(0.1, 0.2, R)
    pitch = np.sqrt(3) * R
    row = np.round((xy[:, 1] - xy[:, 1].min()) / pitch).astype(int)
    for span in (3, 4):
        pairs = column_bars(xy, R, [0.5], span)
        chain = [pairs[0][0]] + [b for _, b in pairs]
        assert all(a == b for (_, a), (b, _) in zip(pairs[:-1], pairs[1:]))            # one chain
        assert np.ptp(xy[chain, 0]) < 1e-12                                          # vertical
        assert row[chain[0]] == 0 and row[chain[-1]] >= row.max() - 1                  # end to end
        assert set(np.diff(row[chain][:-1])) == {2 * int(np.ceil(span / 2))}             # anchors every even span
        assert abs(xy[chain[0], 0] - 0.05) <= R + 1e-12                                # near the middle


def trace(tmp_path, L, L0=0.02, k=1e9, fy=3e4, eu=0.01, shift=0, scale=1.0):
    """A bars.npz of one segment along lengths L, its forces and events from the reference
    (shifted by `shift` steps, forces times `scale`: an engine that got it wrong)."""
    f, ev = ref.steel_replay(L, L0, k, fy, eu)
    ends = np.zeros((len(L), 1, 4))
    ends[:, 0, 3] = L
    p = tmp_path / "bars.npz"
    np.savez(p, iter=np.arange(1, len(L) + 1), ends=ends, force=(f * scale)[:, None], links=np.array([[0, 1]]),
             L0=np.array([L0]), k=np.array([k]), f_yield=np.array([fy]), strain_ult=np.array([eu]),
             event_step=np.array([1 + e["step"] + shift for e in ev]), event_link=np.zeros(len(ev), int),
             event_mode=np.array([e["mode"] for e in ev]), section=0.01)
    return p


@pytest.fixture
def stretch():
    return 0.02 * (1 + np.linspace(0.0, 0.012, 400))   # through yield (at 0.15 %) to rupture (at 1 %)


def test_the_replay_agrees_with_a_trace_made_by_the_bar_law(tmp_path, stretch):
    r = bar_replay.replay(trace(tmp_path, stretch))
    assert r["events_agree"] and r["max_force_difference_rel"] == 0.0
    assert r["events_by_mode"] == {"steel_yield": 1, "steel_rupture": 1}
    assert bar_replay.yield_plateau(tmp_path / "bars.npz", 2) == pytest.approx(2 * 3e4 / 0.01)


def test_the_replay_notices_a_wrong_event_step_and_a_wrong_force(tmp_path, stretch):
    assert not bar_replay.replay(trace(tmp_path, stretch, shift=1))["events_agree"]
    assert bar_replay.replay(trace(tmp_path, stretch, scale=1.01))["max_force_difference_rel"] == pytest.approx(0.01)
