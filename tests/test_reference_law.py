"""The numpy reference against hand-computed single-link load paths (no YADE)."""
import numpy as np
import pytest

from materials.table1 import INTACT, CRACKED, SEPARATED, CRACK_SLIDE, CRACK_SEPARATION, TENSION_CUTOFF, SEPARATION
from postprocess import reference_law as ref

KN, KS, T, C, MU, L0 = 100.0, 50.0, 10.0, 20.0, 0.5, 1.0
L_UT = 1.5


def run(D, ds):
    D, ds = np.asarray(D, float)[:, None], np.asarray(ds, float)[:, None]
    return ref.replay(D, ds, L0 - D, KN, KS, T, C, MU, L_UT)


def test_compression_crack_slide_then_friction():
    # Fn = 100*0.2 = 20 -> cap 20 + 0.5*20 = 30; shear grows by ks*0.2 = 10 per step
    r = run([0.2] * 5, [-0.2] * 5)
    assert list(r["Fs"][:3, 0]) == [10.0, 20.0, 30.0]
    assert r["state"][3, 0] == CRACKED and r["Fs"][3, 0] == pytest.approx(MU * 20.0)  # crack-slide: mu Fn
    assert r["Fs"][4, 0] == pytest.approx(10.0)  # after failure: slides at mu Fn
    assert [e["mode"] for e in r["events"]] == [CRACK_SLIDE]


def test_tension_has_no_friction_but_full_cohesion():
    # Fn = -5 (tension, below T=10). Plain C + mu Fn would give 17.5; Table 1 keeps C = 20.
    r = run([-0.05] * 3, [-0.36, 0.0, -0.03])   # Fs = 18, 18, 19.5: still intact
    assert (r["state"][:, 0] == INTACT).all() and r["Fs"][2, 0] == pytest.approx(19.5)
    r = run([-0.05] * 2, [-0.36, -0.05])         # Fs 18 -> 20.5 > C: crack separation
    assert r["state"][1, 0] == CRACKED and r["Fn"][1, 0] == 0.0 and r["Fs"][1, 0] == 0.0
    assert r["events"][0]["mode"] == CRACK_SEPARATION


def test_tension_cutoff_then_open_then_reload_then_separation():
    D = [-0.05, -0.11, -0.2, 0.1, 0.1, -0.6]
    r = run(D, [0, 0, 0, 0, -0.2, 0])
    assert r["Fn"][0, 0] == -5.0 and r["state"][1, 0] == CRACKED and r["Fn"][1, 0] == 0.0
    assert r["Fn"][2, 0] == 0.0                      # open, L0 < L < L_ut
    assert r["Fn"][3, 0] == 10.0                     # re-loaded in compression
    assert r["Fs"][4, 0] == pytest.approx(5.0)       # friction only: 10 capped at mu*10
    assert r["state"][5, 0] == SEPARATED
    assert [e["mode"] for e in r["events"]] == [TENSION_CUTOFF, SEPARATION]


def test_vectorised_links_are_independent():
    D = np.array([[0.2, -0.05], [0.2, -0.05]])
    ds = np.array([[-0.2, -0.36], [-0.2, -0.05]])
    r = ref.replay(D, ds, L0 - D, KN, KS, T, C, MU, L_UT)
    assert list(r["state"][1]) == [INTACT, CRACKED]


def test_steel_elastic_yield_rupture():
    L = np.array([1.0, 1.001, 1.003, 1.002, 1.06])
    f, ev = ref.steel_replay(L, 1.0, 1000.0, 2.0, 0.05)
    assert f[1] == pytest.approx(1.0) and f[2] == 2.0 and f[3] == pytest.approx(1.0) and f[4] == 0.0
    assert [e["mode"] for e in ev] == ["steel_yield", "steel_rupture"]
