"""YADE's Table 1 composition on one link, step by step against the numpy reference.

Paths visit every row of Table 1: compression crack-slide and slide, tension with cohesion only,
crack separation, tension cut-off, open within L_ut, re-loading after a crack, separation beyond
L_ut; and a steel link through yield to rupture."""
import numpy as np
import pytest

from materials import params
from materials.table1 import INTACT, CRACKED, SEPARATED
from postprocess import reference_law as ref

sl = pytest.importorskip("yade_scripts.model.single_link")

REL_TOL = 1e-6  # forces relative to the link's strength scale max(T, C)
LP = params.link_params(params.paper_set("0.6", "test"), 0.0025, 0.1)
GAP = LP.L_ut - LP.L0


def compare(path, lp=LP):
    y = sl.drive(lp, path)
    r = ref.replay(y["D"][:, None], y["ds"][:, None], y["L"][:, None], lp.kn, lp.ks, lp.T, lp.C, lp.mu,
                   lp.L_ut, steps=y["iter"])
    scale = max(lp.T, lp.C)
    assert np.max(np.abs(r["Fn"][:, 0] - y["Fn"])) <= REL_TOL * scale
    assert np.max(np.abs(r["Fs"][:, 0] - y["Fs"])) <= REL_TOL * scale
    assert (r["state"][:, 0] == y["state"]).all()
    assert [(e["step"], e["mode"]) for e in r["events"]] == [(e["step"], e["mode"]) for e in y["events"]]
    # each event carries the forces Table 1 judged at its step (a tension cut-off: Fn only)
    for ey, er in zip(y["events"], r["events"]):
        assert abs(ey["Fn"] - er["Fn"]) <= REL_TOL * scale, (ey, er)
        if ey["mode"] != "tension_cutoff":
            assert abs(ey["Fs"] - er["Fs"]) <= REL_TOL * scale, (ey, er)
    return y, r


def test_compression_crack_slide_slide_open_reload_separate():
    fn = 0.5 * LP.C / LP.mu
    path = np.vstack([sl.ramp(-fn / LP.kn, 0, 20), sl.ramp(0, 3 * LP.C / LP.ks, 60),
                      sl.ramp(0, -0.3 * LP.C / LP.ks, 10), sl.ramp(fn / LP.kn + 0.5 * GAP, 0, 20),
                      sl.ramp(-0.5 * GAP - 0.2 * LP.C / LP.kn, 0, 20), sl.ramp(0, LP.C / LP.ks, 20),
                      sl.ramp(2 * GAP, 0, 20)])
    y, r = compare(path)
    modes = [e["mode"] for e in y["events"]]
    assert modes == ["crack_slide", "separation"]
    # after the crack-slide the link slides at mu Fn
    k = np.flatnonzero(y["state"] == CRACKED)[5]
    assert abs(y["Fs"][k]) == pytest.approx(LP.mu * y["Fn"][k], rel=1e-9)
    assert y["state"][-1] == SEPARATED and y["Fn"][-1] == 0.0


def test_tension_cohesion_only_then_crack_separation_and_reload():
    fn = -0.5 * LP.T
    # shear to between C - mu |Fn| and C: Table 1 keeps the link (plain JCFpm would break it)
    fs_mid = LP.C - 0.5 * LP.mu * abs(fn)
    path = np.vstack([sl.ramp(-fn / LP.kn, 0, 20), sl.ramp(0, fs_mid / LP.ks, 30)])
    y, _ = compare(path)
    assert y["state"][-1] == INTACT and abs(y["Fs"][-1]) > LP.C + LP.mu * fn
    assert y["diagnostics"]["false_breaks_undone"] == 0   # intact links start on the tension row: exact here
    path = np.vstack([path, sl.ramp(0, 0.2 * LP.C / LP.ks, 10), sl.ramp(fn / LP.kn - 0.3 * LP.C / LP.kn, 0, 20),
                      sl.ramp(0, 0.5 * LP.C / LP.ks, 20)])
    y, _ = compare(path)
    assert [e["mode"] for e in y["events"]] == ["crack_separation"]
    assert y["Fn"][-1] > 0 and abs(y["Fs"][-1]) == pytest.approx(LP.mu * y["Fn"][-1], rel=1e-9)


def test_switch_follows_the_sign_both_ways():
    """Tension with |Fs| between C - mu |Fn| and C, then compression with |Fs| between C and
    C + mu Fn, then tension again within C: intact throughout (JCFpm's tension row breaks it once
    in compression, which is undone, and the watched link's switch follows the sign from then on),
    then the crack-slide at the step and with the forces of the reference."""
    fn_t, fn_c = -0.5 * LP.T, 0.5 * LP.C / LP.mu
    fs_mid = LP.C - 0.5 * LP.mu * abs(fn_t)
    path = np.vstack([sl.ramp(-fn_t / LP.kn, 0, 20), sl.ramp(0, fs_mid / LP.ks, 30),
                      sl.ramp((fn_t - fn_c) / LP.kn, 0, 20), sl.ramp(0, 0.2 * LP.C / LP.ks, 20)])
    y, _ = compare(path)
    assert y["state"][-1] == INTACT and LP.C < abs(y["Fs"][-1]) < LP.C + LP.mu * y["Fn"][-1]
    assert y["diagnostics"]["false_breaks_undone"] == 1
    back = np.vstack([path, sl.ramp(0, -0.15 * LP.C / LP.ks, 10), sl.ramp((fn_c - fn_t) / LP.kn, 0, 20),
                      sl.ramp((fn_t - fn_c) / LP.kn, 0, 20)])
    y, _ = compare(back)
    assert y["state"][-1] == INTACT and y["diagnostics"]["false_breaks_undone"] == 1
    y, _ = compare(np.vstack([back, sl.ramp(0, 0.8 * LP.C / LP.ks, 40)]))
    assert [e["mode"] for e in y["events"]] == ["crack_slide"]
    assert abs(y["events"][0]["Fs"]) > LP.C + LP.mu * y["events"][0]["Fn"]


def test_tension_cutoff():
    path = sl.ramp(1.5 * LP.T / LP.kn, 0, 30)
    y, _ = compare(path)
    assert [e["mode"] for e in y["events"]] == ["tension_cutoff"]
    k = np.flatnonzero(y["state"] == CRACKED)[0]
    assert -y["Fn"][k - 1] <= LP.T < LP.kn * -y["D"][k]


def test_steel_link_yield_and_rupture():
    steel = {"k": 50 * LP.kn, "f_yield": 5 * LP.T, "strain_ult": 0.01}
    path = sl.ramp(0.02 * LP.L0, 0, 200)
    y = sl.drive(LP, path, steel=steel)
    L = LP.L0 - y["D"]
    f, ev = ref.steel_replay(L, LP.L0, **steel)
    assert np.max(np.abs(f - y["steel_force"])) <= REL_TOL * steel["f_yield"]
    modes = sorted((e["step"], e["mode"]) for e in y["events"])
    assert [m for _, m in modes] == ["steel_yield", "tension_cutoff", "separation", "steel_rupture"]  # yield at 0.1 T/kn
    steel_ev = [e for e in y["events"] if e["link_class"] == "steel"]
    assert [e["step"] for e in ev] == [y["iter"].tolist().index(e["step"]) for e in steel_ev]


def test_recontact_after_separation_is_a_new_frictional_contact():
    """Table 1 is silent on re-contact; the stated rule (materials/MODEL.md): a separated pair
    that touches again meets as a new frictional contact: no cohesion, approach counted from the
    step it forms, friction mu. Tension cut-off, pulled beyond L_ut, pushed back into contact,
    then sheared: the forces follow the reference step by step and the slide is at mu Fn."""
    path = np.vstack([sl.ramp(1.5 * LP.T / LP.kn, 0, 20), sl.ramp(2 * GAP, 0, 20),
                      sl.ramp(-2 * GAP - 1.5 * LP.T / LP.kn - 0.5 * LP.C / LP.kn, 0, 30),
                      sl.ramp(0, 2 * LP.C / LP.ks, 40)])
    y, r = compare(path)
    assert [e["mode"] for e in y["events"]] == ["tension_cutoff", "separation"]
    assert y["state"][-1] == SEPARATED and y["Fn"][-1] > 0          # touching again, in compression
    assert abs(y["Fs"][-1]) == pytest.approx(LP.mu * y["Fn"][-1], rel=1e-9)   # friction only, no cohesion
    overlap = LP.L0 - y["L"]                                         # equal disks: 2 R = L0
    first = np.flatnonzero((y["state"] == SEPARATED) & (overlap > 0))[0]
    assert y["Fn"][first] == 0.0                                     # the contact forms: its approach starts here
    assert y["Fn"][first + 1] == pytest.approx(LP.kn * (overlap[first + 1] - overlap[first]), rel=1e-9)


# -- mechanisms (materials/mechanisms.py) ------------------------------------------------------
G_F = 50.0   # J/m2 (0.05 N/mm): fracture energy of the softening tests


def test_tension_softening_dissipates_fracture_energy_times_area():
    """Pulled apart monotonically, the link's work is the elastic triangle plus G_f A under the
    softening branch (closed form), and every step agrees with the reference's bridging rule."""
    peak, w_c = LP.T / LP.kn, 2 * G_F * LP.area / LP.T
    gap = max(LP.L_ut - LP.L0, peak + w_c)
    path = np.vstack([sl.ramp(peak, 0, 50), sl.ramp(w_c, 0, 4000), sl.ramp(0.5 * gap, 0, 20)])
    y = sl.drive(LP, path, fracture_energy=G_F)
    r = ref.replay(y["D"][:, None], y["ds"][:, None], y["L"][:, None], LP.kn, LP.ks, LP.T, LP.C, LP.mu,
                   LP.L_ut, steps=y["iter"], w_c=w_c)
    assert np.max(np.abs(r["Fn"][:, 0] - y["Fn"])) <= REL_TOL * LP.T
    assert [(e["step"], e["mode"]) for e in r["events"]] == [(e["step"], e["mode"]) for e in y["events"]]
    assert [e["mode"] for e in y["events"]] == ["tension_cutoff", "separation"]
    w = np.concatenate([[0.0], -y["D"]])          # opening before each step, then after
    f = np.concatenate([[0.0], -y["Fn"]])         # tensile force
    work = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(w))
    soft = w[:-1] >= peak * (1 - 1e-9)   # from the peak (YADE's D carries ~1e-11 relative rounding)
    softening_work = np.sum((0.5 * (f[1:] + f[:-1]) * np.diff(w))[soft])
    assert softening_work == pytest.approx(G_F * LP.area, rel=1e-6)
    assert work == pytest.approx(0.5 * LP.T * peak + G_F * LP.area, rel=1e-6)
    assert y["diagnostics"]["bridges_open"] == 0


def test_tension_softening_unloads_along_the_secant_and_closes_in_friction():
    peak, w_c = LP.T / LP.kn, 2 * G_F * LP.area / LP.T
    w1 = peak + 0.4 * w_c
    path = np.vstack([sl.ramp(w1, 0, 200), sl.ramp(-1.5 * w1, 0, 60), sl.ramp(0, LP.C / LP.ks, 30),
                      sl.ramp(1.2 * w1, 0, 60)])
    y = sl.drive(LP, path, fracture_energy=G_F)
    r = ref.replay(y["D"][:, None], y["ds"][:, None], y["L"][:, None], LP.kn, LP.ks, LP.T, LP.C, LP.mu,
                   LP.L_ut, steps=y["iter"], w_c=w_c)
    for key in ("Fn", "Fs"):
        assert np.max(np.abs(r[key][:, 0] - y[key])) <= REL_TOL * max(LP.T, LP.C)
    k = 200 + 20   # unloading: secant through the origin from (w1, envelope at w1)
    env = LP.T * (1 - 0.4)
    assert -y["Fn"][k] == pytest.approx(env * -y["D"][k] / w1, rel=1e-6)
    closed = y["D"] > 0
    assert closed.any() and np.all(np.abs(y["Fs"][closed]) <= LP.mu * y["Fn"][closed] * (1 + 1e-9))


def test_precracked_link_has_friction_only():
    fn = 0.5 * LP.C / LP.mu
    path = np.vstack([sl.ramp(0.5 * LP.T / LP.kn, 0, 10), sl.ramp(-fn / LP.kn - 0.5 * LP.T / LP.kn, 0, 20),
                      sl.ramp(0, 2 * LP.C / LP.ks, 40)])
    y = sl.drive(LP, path, setup={"precracked": [True]})
    r = ref.replay(y["D"][:, None], y["ds"][:, None], y["L"][:, None], LP.kn, LP.ks, LP.T, LP.C, LP.mu,
                   LP.L_ut, steps=y["iter"], state0=np.array([CRACKED]))
    for key in ("Fn", "Fs"):
        assert np.max(np.abs(r[key][:, 0] - y[key])) <= REL_TOL * max(LP.T, LP.C)
    assert np.all(y["Fn"][:10] == 0.0)                              # open: no cohesion, no tension
    assert abs(y["Fs"][-1]) == pytest.approx(LP.mu * y["Fn"][-1], rel=1e-9)   # slides at mu Fn
    assert y["events"] == [] and y["diagnostics"]["precracked_links"] == 1
