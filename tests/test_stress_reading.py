"""Stresses read from a snapshot's link forces: the sign of a link's force on its disks, checked
by hand on one link and by the equilibrium of the loaded block on the committed fixture."""
from pathlib import Path

import numpy as np
import pytest

from postprocess.report import load_cases
from postprocess.stresses import disk_stress, plane_traction

FIXTURE = Path(__file__).parent / "fixtures" / "study-tiny"


def test_one_link_in_compression_and_shear_gives_its_hand_computed_disk_stress():
    """Two disks 2R apart along x, Fn = 3 N (compression), Fs = 2 N along t = (0, 1): the second
    disk is pushed along +x and +y, and each disk's stress is -f x l / (2 V) (tension > 0)."""
    R, t = 0.01, 0.1
    s = {"xy": np.array([[0.0, 0.0], [2 * R, 0.0]]), "links": np.array([[0, 1]]), "Fn": np.array([3.0]),
         "Fs": np.array([2.0]), "radius": R}
    V = 2 * np.sqrt(3) * R ** 2 * t
    sig = disk_stress(s, t)
    assert sig[0, 0, 0] == pytest.approx(-3.0 * 2 * R / (2 * V)) and sig[0, 0, 0] < 0   # compression < 0
    assert sig[0, 1, 0] == pytest.approx(-2.0 * 2 * R / (2 * V)) and sig[0, 0, 1] == 0.0
    assert np.allclose(sig[0], sig[1])


def test_the_links_crossing_the_shear_planes_line_carry_the_plate_load(monkeypatch):
    """Equilibrium of the block right of the plane, on the committed fixture's snapshots: the links
    crossing the vertical line of the shear plane over the whole height carry the plate's force
    (the reaction after the preload plus the preload's own, load_zero) down onto it. The fixture
    runs 10 mm disks at 100-200 mm/s, so inertia and the bars take up to a fifth; read with the
    shear force's sign reversed the links would carry under half."""
    monkeypatch.setenv("DEFA_RESULTS", str(FIXTURE.parent))
    for c in load_cases(FIXTURE.name):
        for snap in ("first_crack", "peak"):
            s = c.snap(snap)
            carried = plane_traction(s, c.case["specimen"], -np.inf, np.inf) / (s["load"] + c.run["load_zero"])
            assert 0.78 < carried < 1.05, (c.id, snap, carried)
