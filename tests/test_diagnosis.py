"""Gap diagnosis without YADE: experiment records, the effect library, and the statistics on
feature tables built so that the right answer is known."""
import json

import numpy as np
import pytest

from inverse.numbers import attribution as at
from inverse.numbers import blind_scores as dsc
from inverse.numbers import emulation as em
from inverse.numbers import gaps as gp
from inverse.numbers import signatures as sg
from inverse.numbers import verdicts as vd
from inverse.runs import effects
from inverse.runs import diagnosis_config as dcf
from inverse.runs import library as dl
from materials.errors import ConfigError
from postprocess.experiments import load_record, paper_records
from postprocess.features import FEATURES
from yade_scripts.cases import ROOT


def test_paper_records_carry_table2_values():
    recs = {r["name"]: r for r in paper_records()}
    assert recs["paper-wc0.6"]["values"]["peak_tau"] == 5.40
    assert recs["paper-wc0.9"]["values"]["peak_tau"] == 4.10
    assert recs["paper-wc0.6"]["values"]["friction"] == 0.43 and recs["paper-wc0.9"]["values"]["friction"] == 0.57
    assert recs["paper-wc0.6"]["values"]["bending_first"] == 1.0


def test_the_preliminary_records_state_only_where_they_failed_and_withhold_their_set_up():
    """The paper's preliminary tests (Section 4): a diagnosis reads the observation only; the set-up
    they lacked is there for a scorer (withheld_of), never in what load_record gives."""
    from postprocess.experiments import withheld_of
    bars, pre = load_record("paper-prelim-no-reinforcement"), load_record("paper-prelim-no-prestress")
    assert bars["values"] == {"failure_outside": 1.0} and pre["values"] == {"plate_cracking": 1.0}
    assert not any("withheld" in str(v) for v in (bars, pre))
    assert withheld_of("paper-prelim-no-reinforcement") == {"bar_rows": [], "prestress": 0.0}
    assert withheld_of("paper-prelim-no-prestress") == {"prestress": 0.0}
    assert withheld_of("paper-wc0.6") == {}


def _record(tmp_path, **over):
    d = {"name": "mine", "specimen": "configs/specimen.json", "material_set": "wc0.6-test", "sigma_n": 0.0,
         "measured": {"peak_tau": {"value": 5.0, "noise": 0.2}}, "curves": []}
    d.update(over)
    p = tmp_path / "mine.json"
    p.write_text(json.dumps(d))
    return p


@pytest.mark.parametrize("over, field", [
    ({"sigma_n": -1.0}, "sigma_n"),
    ({"measured": {"peak_strength": {"value": 1.0}}}, "measured.peak_strength"),
    ({"measured": {"peak_tau": {"noise": 1.0}}}, "measured.peak_tau"),
    ({"measured": {"peak_tau": {"ref": "concrete/0.7/fc"}}}, "measured.peak_tau.ref"),
    ({"curves": [{"file": "none.csv", "x": "gamma", "y": "tau", "noise_rel": 0.05}]}, "curves[0].file"),
    ({"curves": [{"file": "none.csv", "x": "gamma", "y": "tau"}]}, "curves[0].noise_rel"),
    ({"measured": {"peak_tau": {"value": 5.0}}}, "measured.peak_tau.noise"),
    ({"measured": {"peak_tau": {"value": 5.0, "noise": 0.0}}}, "measured.peak_tau.noise"),
    ({"measured": {"peak_tau": {"value": 5.0, "noise_rell": 0.1}}}, "measured.peak_tau.noise_rell"),
    ({"measured": {"peak_tau": {"value": float("inf"), "noise": 0.1}}}, "measured.peak_tau.value"),
    ({"materal_set": "wc0.6-test"}, "materal_set"),
    # a regime from more specimens than the record averages, or from none
    ({"specimens": 3, "measured": {"peak_tau": {"value": 5.0, "noise": 0.2, "specimens": 4}}}, "measured.peak_tau.specimens"),
    ({"measured": {"peak_tau": {"value": 5.0, "noise": 0.2, "specimens": 2}}}, "measured.peak_tau.specimens"),
    ({"specimens": 3, "measured": {"peak_tau": {"value": 5.0, "noise": 0.2, "specimens": 0}}}, "measured.peak_tau.specimens"),
    ({"specimens": 3, "measured": {"peak_tau": {"value": 5.0, "noise": 0.2, "specimen": 2}}}, "measured.peak_tau.specimen"),
    # a qualitative observation the features do not know, or a yes beyond what an indicator can be
    ({"measured": {"cracks_under_plates": {"value": 1.0, "noise": 0.3}}}, "measured.cracks_under_plates"),
    ({"measured": {"failure_outside": {"value": 2.0, "noise": 0.3}}}, "measured.failure_outside.value"),
    ({"measured": {"plate_cracking": {"value": -1.0, "noise": 0.3}}}, "measured.plate_cracking.value"),
    # a qualitative observation is a yes or no of an indicator, over specimens it does not count
    ({"measured": {"peak_tau": {"value": 5.0, "noise": 0.2, "qualitative": True}}}, "measured.peak_tau.qualitative"),
    ({"measured": {"failure_outside": {"value": 0.5, "noise": 0.3, "qualitative": True}}}, "measured.failure_outside.value"),
    ({"specimens": 3, "measured": {"failure_outside": {"value": 1.0, "noise": 0.3, "qualitative": True, "specimens": 2}}},
     "measured.failure_outside.specimens"),
    ({"measured": {"failure_outside": {"value": 1.0, "noise": 0.3, "qualitative": "yes"}}}, "measured.failure_outside.qualitative"),
    # a withheld set-up must name fields of the record's specimen config
    ({"withheld": {"specimen": {"pre_stress": 0.0}, "source": "x"}}, "withheld.specimen.pre_stress"),
    ({"withheld": {"specimen": {"prestress": 0.0}}}, "withheld.source"),
])
def test_bad_records_name_the_field(tmp_path, over, field):
    with pytest.raises(ConfigError) as e:
        load_record(_record(tmp_path, **over))
    assert e.value.field == field and "mine.json" in e.value.source


def test_a_qualitative_observation_is_compared_with_the_models_rate_not_one_run(tmp_path):
    """A yes seen in a test's specimens against a model that shows it in no seed: its scatter is the
    noise and the model mean's own error (sd^2 / m), not one specimen's seed sd on top (sd^2 (1 + 1 / m))."""
    from inverse.numbers.gaps import gap_table
    from inverse.runs.library import specimens_of
    seen = {"failure_outside": {"value": 1.0, "noise": 0.3, "qualitative": True}}
    rec = load_record(_record(tmp_path, measured=seen))
    one = load_record(_record(tmp_path, measured={"failure_outside": {"value": 1.0, "noise": 0.3}}))
    feats = ["failure_outside"]
    z = [gap_table(r["values"], r["noise"], np.zeros(1), np.array([0.35]), feats, specimens_of(r, feats), 4)[0]["z"]
         for r in (rec, one)]
    assert z[0] == pytest.approx(1.0 / np.sqrt(0.35 ** 2 / 4 + 0.3 ** 2))
    assert z[1] == pytest.approx(1.0 / np.sqrt(0.35 ** 2 * 1.25 + 0.3 ** 2))
    assert load_record("paper-prelim-no-reinforcement")["qualitative"] == ["failure_outside"]
    assert load_record("paper-prelim-no-prestress")["qualitative"] == ["plate_cracking"]


@pytest.mark.parametrize("text, field", [
    ("gamma,tau\n", "gamma"), ("gamma,tau\n0,0\n1e-4,nan\n2e-4,3\n", "tau"), ("gamma,tau\n0,0\n1e-4,x\n2e-4,3\n", "tau"),
    ("gamma,tau\n0,0\n2e-4,2\n1e-4,3\n", "gamma"), ("g,tau\n0,0\n1,1\n2,2\n", "gamma"), ("", "curves[0].file"),
])
def test_bad_curves_name_the_column(tmp_path, text, field):
    (tmp_path / "c.csv").write_text(text)
    with pytest.raises(ConfigError) as e:
        load_record(_record(tmp_path, measured={}, curves=[{"file": "c.csv", "x": "gamma", "y": "tau", "noise_rel": 0.05}]))
    assert e.value.field == field


def test_curve_gives_peak_and_strain(tmp_path):
    g = np.linspace(0, 400e-6, 41)
    tau = np.where(g < 300e-6, g * 2e4, 6.0 - (g - 300e-6) * 1e4)
    (tmp_path / "c.csv").write_text("gamma,tau\n" + "\n".join(f"{a},{b}" for a, b in zip(g, tau)))
    r = load_record(_record(tmp_path, measured={}, curves=[{"file": "c.csv", "x": "gamma", "y": "tau", "noise_rel": 0.05}]))
    assert r["values"]["peak_tau"] == pytest.approx(6.0) and r["noise"]["peak_tau"] == pytest.approx(0.3)
    assert r["values"]["gamma_peak"] == pytest.approx(300.0)
    assert r["values"]["initial_stiffness"] == pytest.approx(2e4)


def test_effects_move_the_target_field_only():
    case = {"specimen": {"radius": 5.0, "eccentricity": 1.0, "gauge_length": 40.0}, "material": {"E": 25500.0, "nu": 0.15},
            "loading": {"plate_velocity": 10.0, "max_steps": 1000}}
    alt = effects.library()["effects"]["eccentricity"]["alternative"]
    c = effects.apply(case, "eccentricity", 0.5)
    assert c["specimen"]["eccentricity"] == pytest.approx(1.0 + 0.5 * (alt - 1.0)) and case["specimen"]["eccentricity"] == 1.0
    lib = effects.library()
    f = lib["model_checks"]["particle_size"]["factor"]
    assert effects.apply(case, "particle_size", 1.0)["specimen"]["radius"] == pytest.approx(5.0 * f)
    ps = effects.apply(case, "plane_strain", 1.0)["material"]
    assert ps["E"] == pytest.approx(25500.0 / (1 - 0.15 ** 2)) and ps["nu"] == pytest.approx(0.15 / 0.85)
    fast = effects.apply(case, "dynamic_loading", 1.0)["loading"]
    assert fast["plate_velocity"] == 100.0 and fast["max_steps"] == 101   # same plate travel
    half = effects.apply(case, "dynamic_loading", 0.5)["loading"]["plate_velocity"]   # log scale: the same ratio per step in u
    assert half == pytest.approx(10.0 * 10.0 ** 0.5) and half / 10.0 == pytest.approx(100.0 / half)
    # mechanisms the case lacks: from the effect's baseline (an absent field), a nested one from 'with'
    soft = effects.apply(case, "tension_softening", 0.5)["material"]
    assert soft["fracture_energy"] == pytest.approx(0.5 * lib["effects"]["tension_softening"]["alternative"])
    meso = effects.apply(case, "meso_structure", 0.5)["material"]["aggregates"]
    assert meso["volume_fraction"] == pytest.approx(0.5 * lib["effects"]["meso_structure"]["alternative"])
    assert meso["diameter"] == lib["effects"]["meso_structure"]["with"]["aggregates"]["diameter"]
    assert "aggregates" not in case["material"] and effects.apply(case, "meso_structure", 0.0) == case   # u = 0: the baseline
    assert effects.apply(case, "plate_friction", 1.0)["specimen"]["plate_friction"] == pytest.approx(0.1)
    assert effects.apply(case, "packing_disorder", 0.01)["specimen"]["packing_disorder"] == 0.1   # a switch
    with pytest.raises(ConfigError):
        effects.apply(case, "moon_phase", 0.5)
    with pytest.raises(ConfigError):
        effects.apply(case, "eccentricity", 1.5)
    # the library holds mechanisms and set-up effects; numerical knobs are checks, never causes
    assert {"tension_softening", "meso_structure", "precracking", "plate_friction"} <= set(effects.names(lib, "effects"))
    assert not {"particle_size", "gauge"} & set(effects.names(lib, "effects") + effects.names(lib, "out_of_library"))
    assert len(effects.names(lib, "out_of_library")) >= 4


def _synthetic_library(rng, n_seeds=4):
    """Three effects with distinct linear signatures on four features, plus seed noise."""
    feats = ["a", "b", "c", "d"]
    base = np.array([10.0, 5.0, 1.0, 2.0])
    slopes = {"e1": np.array([-3.0, 0.0, 0.0, 0.5]), "e2": np.array([0.0, 2.0, 0.0, 0.0]),
              "e3": np.array([-3.0, 0.0, 0.6, 0.0])}
    sd = np.array([0.1, 0.05, 0.02, 0.05])
    draw = lambda m: [dict(zip(feats, m + sd * rng.standard_normal(4))) for _ in range(n_seeds)]  # noqa: E731
    base_rows = draw(base)
    sens = {(e, u): draw(base + u * s) for e, s in slopes.items() for u in (0.5, 1.0)}
    mean, _ = gp.mean_sd(base_rows, feats)
    sdp = gp.pooled_sd([base_rows] + list(sens.values()), feats)
    sigs = {e: sg.signature([0, 0.5, 1.0], [mean] + [gp.mean_sd(sens[(e, u)], feats)[0] for u in (0.5, 1.0)])
            for e in slopes}
    return feats, base, slopes, sd, mean, sdp, sigs


def test_diagnosis_finds_the_effect_and_its_magnitude():
    rng = np.random.default_rng(5)
    feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng)
    x = base + 0.7 * slopes["e3"] + sd * rng.standard_normal(4)
    d = vd.decide(x, gp.scatter(mean, sdp, np.zeros(4)), mean, sigs)
    assert d["verdict"] == "attributed" and d["effect"] == "e3"   # e1 shares the first feature's shift
    assert d["magnitude"] == pytest.approx(0.7, abs=0.15)


def test_the_magnitude_interval_is_the_profile_likelihoods():
    """One regime moving 10 scatter units per unit magnitude, no effect spread, the record at u 0.5:
    the Student-t loss (nu + 1) log(1 + (10 d)^2 / nu) reaches the chi-square(1) 95 % quantile at
    |d| = sqrt(nu (exp(3.841 / (nu + 1)) - 1)) / 10 (0.220 for nu = 3); at the range's end it stops at 1."""
    from scipy import stats
    sig = sg.signature([0.0, 1.0], [[0.0], [10.0]])
    s = np.array([1.0])
    d = np.sqrt(at.NU_T * np.expm1(stats.chi2.isf(0.05, 1) / (at.NU_T + 1.0))) / 10.0
    lo, hi = at.magnitude_interval(np.array([5.0]), s, sig, 0.5, grid=1001)
    assert lo == pytest.approx(0.5 - d, abs=1e-3) and hi == pytest.approx(0.5 + d, abs=1e-3)
    lo, hi = at.magnitude_interval(np.array([9.5]), s, sig, 0.95, grid=1001)
    assert lo == pytest.approx(0.95 - d, abs=1e-3) and hi == 1.0
    # on the default grid (steps of 0.01) too, where the interval is about one step wide: its ends
    # are found between the grid points, not rounded in to them
    steep = sg.signature([0.0, 1.0], [[0.0], [200.0]])
    lo, hi = at.magnitude_interval(np.array([110.6]), s, steep, 0.553)
    assert lo == pytest.approx(0.553 - d / 20, abs=1e-6) and hi == pytest.approx(0.553 + d / 20, abs=1e-6)


def test_a_regime_the_record_lacks_carries_no_information():
    """A record without one regime (a run with no crack before its peak has no pre-peak height): the
    verdict reads the others, e3 is still told from e1 by the third feature, and no statistic is NaN."""
    rng = np.random.default_rng(5)
    feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng)
    x = base + 0.7 * slopes["e3"] + sd * rng.standard_normal(4)
    x[3] = np.nan
    d = vd.decide(x, gp.scatter(mean, sdp, np.zeros(4)), mean, sigs)
    assert d["verdict"] == "attributed" and d["effect"] == "e3" and d["magnitude"] == pytest.approx(0.7, abs=0.15)
    assert np.isfinite(d["nll_baseline"]) and all(np.isfinite(r["nll"]) for r in d["ranking"])


def test_no_gap_and_unexplained_are_not_attributed():
    rng = np.random.default_rng(6)
    feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng)
    s = gp.scatter(mean, sdp, np.zeros(4))
    null = vd.decide(base + sd * rng.standard_normal(4), s, mean, sigs)
    assert null["verdict"] == "no gap" and null["effect"] is None
    odd = vd.decide(base + np.array([0.0, -1.0, -0.5, 1.0]), s, mean, sigs)   # no effect moves b down
    assert odd["verdict"] == "unexplained"


def test_gap_inside_scatter_is_no_gap():
    rows = gp.gap_table({"a": 10.1, "b": 7.0}, {"a": 0.0, "b": 0.0}, np.array([10.0, 5.0]), np.array([0.1, 0.1]), ["a", "b"])
    assert [r["verdict"] for r in rows] == ["no gap", "gap"]
    # shrink counts the gap beyond scatter (E z^2 = 1) on the features with a gap: by hand,
    # before sqrt(16 - 1), after sqrt(4 - 1); the scatter-included ratio is 1 - 2 / 4
    assert at.shrink_squared(np.array([4.0, 0.5]), np.array([2.0, 3.0])) == pytest.approx(1 - np.sqrt(3 / 15))
    assert at.shrink_raw(np.array([4.0, 0.5]), np.array([2.0, 3.0])) == pytest.approx(0.5)
    # the verdict's loss: (NU_T + 1) log(1 + z^2 / NU_T) beyond its value at |z| = 1, by hand
    loss = lambda z: 4 * np.log(1 + z * z / 3) - 4 * np.log(1 + 1 / 3)  # noqa: E731
    assert at.NU_T == 3.0
    assert at.shrink(np.array([4.0, 0.5]), np.array([2.0, 3.0])) == pytest.approx(1 - loss(2.0) / loss(4.0))
    assert at.shrink(np.array([4.0]), np.array([0.8])) == pytest.approx(1.0)   # inside scatter: all of it closed
    # one jumped feature left open: the t-loss still credits the three that closed
    before, after = np.array([6.0, 6.0, 6.0, 6.0]), np.array([0.5, 0.5, 0.5, 9.0])
    assert at.shrink(before, after) > 0.5 > at.shrink_squared(before, after)


def _folds(rng, n_folds=6):
    """Leave-one-seed-out folds of the synthetic library, as diagnose.Library.folds builds them."""
    out = []
    for _ in range(n_folds):
        feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng, n_seeds=3)
        null = [base + sd * rng.standard_normal(4)]
        true = [(base + u * sl + sd * rng.standard_normal(4), e, u) for e, sl in slopes.items() for u in (0.5, 1.0)]
        out.append((mean, sdp, sigs, null, true))
    return out


def test_calibrated_limits_separate_null_from_true_effects():
    rng = np.random.default_rng(8)
    lim = vd.calibrate(_folds(rng), np.zeros(4), rng)
    ref = vd.default_limits(4, 3)
    assert lim["lr"] >= ref["lr"] and lim["nll_baseline"] >= ref["nll_baseline"]   # never below the chi-square ones
    assert lim["loo_top1"] > 0.8           # distinct signatures 10-60 sd apart: the rule finds them
    feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng)
    s = gp.scatter(mean, sdp, np.zeros(4))
    d = vd.decide(base + 0.8 * slopes["e2"] + sd * rng.standard_normal(4), s, mean, sigs, lim)
    assert d["effect"] == "e2" and d["limits"]["source"] == "leave-one-seed-out"
    nulls = [vd.decide(base + sd * rng.standard_normal(4), s, mean, sigs, lim)["verdict"] for _ in range(20)]
    assert nulls.count("attributed") <= 1


def test_revealable_from_is_the_magnitude_where_a_regime_leaves_its_limit():
    base, s = np.array([1.0, 1.0]), np.array([0.1, 0.1])
    sig = sg.signature([0.0, 1.0], [base, base + np.array([2.0, 0.0])])   # feature a moves 20 sd at u = 1
    lim = vd.default_limits(2, 1)
    # z = 20 u passes the per-regime limit (Sidak, 2 regimes) before the joint one: at u = z_feature / 20
    u = vd.revealable_from(sig, base, s, lim)
    assert u == pytest.approx(lim["z_feature"] / 20, abs=0.021)
    assert vd.revealable_from(sig, base, s, {**lim, "z_feature": 50.0, "nll_baseline": 1e3}) is None


def test_blind_record_round_trip_carries_no_answer(tmp_path):
    from inverse.runs.blind import write_blind_record
    ans = {"name": "blind-7-00", "kind": "library", "effect": "eccentricity", "magnitude": 0.6, "seed": 123456,
           "noise_rel": 0.02, "noise_seed": 99}
    feats = {"peak_tau": 4.0, "bending_first": 1.0, "band_angle": float("nan")}
    p = write_blind_record(tmp_path, feats, ans, "wc0.6-test", 0.0)
    text = p.read_text()
    assert "eccentricity" not in text and "123456" not in text and "library" not in text
    r = load_record(p)
    assert set(r["values"]) == {"peak_tau", "bending_first"}              # NaN features are not measured
    assert r["noise"]["peak_tau"] == pytest.approx(0.02 * 4.0)
    assert abs(r["values"]["peak_tau"] - 4.0) < 5 * 0.08                   # noise of the stated size


def test_a_feature_not_measured_leaves_the_others_noise_as_it_was(tmp_path):
    """The same truth with its band angle measured or not (a run without a band): the features after
    it get the same noisy values, so a record's targets do not move when a regime goes missing."""
    from inverse.runs.blind import write_blind_record
    ans = {"name": "blind-7-01", "noise_rel": 0.02, "noise_seed": 7}
    with_band = {"band_angle": -3.0, "peak_tau": 4.0, "ft": 2.5}
    a = load_record(write_blind_record(tmp_path / "a", with_band, ans, "wc0.6-test", 0.0))
    b = load_record(write_blind_record(tmp_path / "b", {**with_band, "band_angle": float("nan")}, ans, "wc0.6-test", 0.0))
    assert "band_angle" in a["values"] and "band_angle" not in b["values"]
    assert b["values"]["peak_tau"] == a["values"]["peak_tau"] != 4.0 and b["values"]["ft"] == a["values"]["ft"]


def test_a_regime_some_specimens_lack_is_the_mean_of_fewer_and_scatters_as_such(tmp_path):
    """A record of 3 specimens whose band formed in 1 (16-03): the record says so for that regime,
    and its scatter there is one specimen's, sqrt(3) that of a regime all 3 have."""
    from inverse.runs.blind import write_blind_record
    from inverse.runs.library import specimens_of
    ans = {"name": "blind-7-02", "noise_rel": 0.02, "noise_seed": 7}
    r = load_record(write_blind_record(tmp_path, {"band_offset": -1.0, "onset_tau": 3.0}, ans, "wc0.6-test", 0.0,
                                       specimens=3, specimens_of={"band_offset": 1}))
    assert r["specimens"] == 3 and r["specimens_of"] == {"band_offset": 1}
    feats = ["band_offset", "onset_tau"]
    n = specimens_of(r, feats)
    assert n.tolist() == [1.0, 3.0] and specimens_of(r) == 3
    s = gp.scatter(np.array([-1.0, 3.0]), np.array([0.5, 0.5]), [0.0, 0.0], n)
    assert s[0] / s[1] == pytest.approx(np.sqrt(3))
    g = sg.of_record({"e": sg.signature([0.0, 1.0], [[-1.0, 3.0], [0.0, 4.0]], [[0.3, 0.3], [0.3, 0.3]])}, n)["e"]
    assert g(1.0)[1] == pytest.approx([0.3, 0.3 / np.sqrt(3)])


def test_score_counts_every_way_to_be_wrong():
    from inverse.numbers.blind_scores import score
    key = [{"name": "a", "kind": "library", "effect": "e1", "magnitude": 0.5, "revealable": True},
           {"name": "b", "kind": "library", "effect": "e2", "magnitude": 0.8, "revealable": True},
           {"name": "b2", "kind": "library", "effect": "e2", "magnitude": 0.1, "revealable": False},
           {"name": "c", "kind": "null", "effect": None, "magnitude": 0.0, "revealable": False},
           {"name": "d", "kind": "out_of_library", "effect": "x", "magnitude": 0.7, "revealable": True},
           {"name": "e", "kind": "out_of_library", "effect": "y", "magnitude": 0.9, "revealable": True},
           {"name": "f", "kind": "library", "effect": "e1", "magnitude": 0.9, "revealable": True}]
    v = {"a": {"verdict": "attributed", "effect": "e1", "magnitude": 0.6, "magnitude_interval": [0.55, 0.7], "shrink": 0.8},
         "b": {"verdict": "attributed", "effect": "e3", "magnitude": 0.2, "shrink": 0.1, "alike": ["e2"]},   # named beside it
         "b2": {"verdict": "unexplained", "effect": None, "magnitude": None},      # a false gap
         "c": {"verdict": "no gap", "effect": None, "magnitude": None},
         "d": {"verdict": "attributed", "effect": "e1", "magnitude": 0.9, "shrink": 0.3},
         "e": {"verdict": "no gap", "effect": None, "magnitude": None},            # a missed gap, not a pass
         "f": {"verdict": "no gap", "effect": None, "magnitude": None}}            # a missed gap
    s = score(key, v)
    assert s["top1_accuracy"] == pytest.approx(1 / 3) and s["magnitude_rel_error_median"] == pytest.approx(0.2)
    assert s["top1_hits"] == 1 and s["attributed_or_alike"] == 2   # d's e1 is out of library: not counted there
    assert dsc.of_n(1, 3) == " (1 of 3, 95 % 0.01 - 0.91)" and dsc.of_n(None, 3) == ""
    assert s["magnitude_coverage"] == 0.0   # the one right attribution's interval misses its u 0.5
    assert s["null_false_attributions"] == 0 and s["out_of_library_false_attributions"] == 1
    assert s["missed_gaps"] == 2 and s["false_gaps"] == 1 and s["out_of_library_unexplained_fraction"] == 0.0
    assert s["median_shrink"] == pytest.approx(0.3)      # over every attributed case, the false one included
    assert {"truth": "e2 (not revealable)", "verdict": "unexplained", "cases": 1} in s["confusion"]
    assert [r["gap_found"] for r in s["detection_power"]["e1"]] == [True, False]


def _signatures(n):
    """Effect 'a' moves feature 0, effect 'b' feature 1 (linear in u, 5 scatter units at u = 1)."""
    def sig(j):
        def f(u):
            m = np.zeros(n)
            m[j] = 5.0 * u
            return m, np.zeros(n)
        return f
    return {"a": sig(0), "b": sig(1)}


def test_a_gap_in_one_regime_is_a_gap_and_is_named():
    n = 6
    s, base = np.ones(n), np.zeros(n)
    lim = vd.default_limits(n, 2)
    x = np.zeros(n)
    x[2] = lim["z_feature"] + 0.5          # one regime beyond its family-wise limit, the others exact
    d = vd.decide(x, s, base, _signatures(n), lim, [f"f{j}" for j in range(n)])
    assert d["verdict"] == "unexplained" and d["gaps"] == ["f2"]     # no effect moves feature 2
    x[2] = lim["z_feature"] - 0.5
    assert vd.decide(x, s, base, _signatures(n), lim)["verdict"] == "no gap"


def test_an_effect_is_attributed_only_if_it_brings_every_regime_back():
    n = 6
    s, base, sigs = np.ones(n), np.zeros(n), _signatures(n)
    lim = vd.default_limits(n, 2)
    x = np.zeros(n)
    x[0] = 4.0                              # effect a at u = 0.8
    d = vd.decide(x, s, base, sigs, lim)
    assert d["verdict"] == "attributed" and d["effect"] == "a" and d["magnitude"] == pytest.approx(0.8, abs=0.01)
    x[3] = lim["z_feature"] + 1.0           # and a regime neither effect moves
    d = vd.decide(x, s, base, sigs, lim)
    assert d["verdict"] == "unexplained" and set(d["gaps"]) == {"f0", "f3"}
    assert not vd.revealable(np.zeros(n), s, base, lim) and vd.revealable(x, s, base, lim)


def test_sidak_limit_grows_with_the_number_of_regimes():
    assert vd.sidak_z(1) == pytest.approx(2.5758, abs=1e-3)          # two-sided 1 %
    assert vd.sidak_z(10) > vd.sidak_z(5) > vd.sidak_z(1)


def test_library_folds_hold_each_seed_out_of_its_own_model():
    from inverse.runs.library import Library
    rng = np.random.default_rng(3)
    lib = Library.__new__(Library)
    lib.cfg = dcf.DiagnosisConfig.of({"seeds": [1, 2, 3], "baseline_seeds": [4, 5], "sensitivity": {"magnitudes": [1.0]}})
    lib.names = ["e1"]
    lib.base_rows = [{"a": float(v)} for v in rng.normal(10, 1, 5)]
    lib.sens_rows = {("e1", 1.0): [{"a": r["a"] + 5.0} for r in lib.base_rows[:3]]}   # exact paired shift
    folds = lib.folds(["a"])
    assert len(folds) == 5
    for i, (mean, sd, sigs, null, true) in enumerate(folds):
        others = [r["a"] for j, r in enumerate(lib.base_rows) if j != i]
        assert mean[0] == pytest.approx(np.mean(others))          # the held-out run is not in its model
        assert null[0][0] == pytest.approx(lib.base_rows[i]["a"])
        assert sigs["e1"](1.0)[0][0] == pytest.approx(mean[0] + 5.0)
        assert len(true) == (1 if i < 3 else 0)                      # baseline-only seeds have no effect runs


def test_a_held_out_run_that_lacks_a_regime_reads_as_the_mean_it_is_compared_with():
    """Seed 2's effect run has no band (NaN in b): in its fold it reads as the effect's own mean there
    (b shifted by +4 from the baseline's 0), not the baseline's, which would put the whole effect into
    a residual; its no-effect run lacking a: the baseline's mean."""
    from inverse.runs.library import Library
    lib = Library.__new__(Library)
    lib.cfg = dcf.DiagnosisConfig.of({"seeds": [1, 2, 3], "baseline_seeds": [4, 5], "sensitivity": {"magnitudes": [1.0]}})
    lib.names = ["e1"]
    lib.base_rows = [{"a": 1.0 + k, "b": 0.1 * k} for k in range(5)]
    lib.base_rows[1] = {"a": float("nan"), "b": 0.1}
    lib.sens_rows = {("e1", 1.0): [{"a": r["a"], "b": r["b"] + 4.0} for r in lib.base_rows[:3]]}
    lib.sens_rows[("e1", 1.0)][1] = {"a": 2.0, "b": float("nan")}
    mean, sd, sigs, null, true = lib.folds(["a", "b"])[1]
    (x, e, u), = true
    assert e == "e1" and x[1] == pytest.approx(sigs["e1"](1.0)[0][1]) and x[1] == pytest.approx(mean[1] + 4.0)
    assert null[0][0] == pytest.approx(mean[0])


def test_limits_for_a_record_of_several_specimens_come_from_real_means_of_held_out_runs():
    """Records of 3 specimens: every set of 3 of the 5 baseline seeds that leaves a paired seed for the
    signatures (9 of 10) is held out of its model and their mean is a no-effect pseudo-record; a crack sequence of 0 / 1 keeps its own steps
    (means 1/3, 2/3, 1), which a scaled single run would not. One specimen: leave-one-seed-out as before."""
    from inverse.runs.library import Library
    lib = Library.__new__(Library)
    lib.cfg = dcf.DiagnosisConfig.of({"seeds": [1, 2, 3], "baseline_seeds": [4, 5], "sensitivity": {"magnitudes": [1.0]}})
    lib.names = ["e1"]
    lib.base_rows = [{"a": v} for v in (1.0, 1.0, 0.0, 1.0, 1.0)]
    lib.sens_rows = {("e1", 1.0): [{"a": 0.0} for _ in range(3)]}
    folds = lib.mean_folds(["a"], 3)
    assert len(folds) == 9
    for mean, sd, sigs, null, true, means_of, m in folds:
        assert means_of == 3 and m == 2 and true == []
        assert null[0][0] in (pytest.approx(2 / 3), pytest.approx(1.0))
        assert mean[0] * 2 + null[0][0] * 3 == pytest.approx(4.0)   # model and held-out runs are the 5 runs
    assert len(lib.folds(["a"])) == 5
    assert lib.limits(["a"], [0.01], specimens=3)["n_null"] == 9 * 10     # the means, 10 noise draws each
    assert lib.limits(["a"], [0.01], specimens=1)["n_null"] == 5 * 10     # one held-out run per fold


def test_blind_draws_cover_every_effect_over_its_whole_range():
    from types import SimpleNamespace

    from inverse.runs.blind import draw_experiments
    lib = SimpleNamespace(names=["e1", "e2", "e3"], lib={"out_of_library": {"x": {}, "y": {}}},
                          with_effect=lambda e, u, seed, series: {"effect": e, "u": u, "seed": seed})
    cfg = dcf.DiagnosisConfig.of({"fractions": {"out_of_library": 0.17, "null": 0.17}, "noise_rel": [0.01, 0.03]})
    mags = []
    for n in (1, 2, 12, 13, 200):
        drawn = draw_experiments(cfg, lib, seed=n, n=n)
        kinds = [a["kind"] for _, a in drawn]
        assert len(drawn) == n
        if n in (12, 13):
            assert kinds.count("null") == 2 and kinds.count("out_of_library") == 2
        for _, a in drawn:
            assert a["seed"] >= 10 ** 5                                     # not a library seed
            if a["kind"] == "library":
                mags.append(a["magnitude"])
    assert min(mags) < 0.1 and max(mags) > 0.9                              # the whole range, small magnitudes too
    assert {a["effect"] for _, a in draw_experiments(cfg, lib, 5, 200) if a["kind"] == "library"} == {"e1", "e2", "e3"}


def test_blind_crack_sequence_is_misread_at_its_stated_noise(tmp_path):
    from inverse.runs.blind import CRACK_SEQUENCE_NOISE, write_blind_record
    flips = 0
    for k in range(400):
        ans = {"name": f"b{k}", "noise_rel": 0.02, "noise_seed": k}
        r = load_record(write_blind_record(tmp_path, {"bending_first": 1.0, "peak_tau": 4.0}, ans, "wc0.6-test", 0.0))
        flips += r["values"]["bending_first"] == 0.0
    assert flips / 400 == pytest.approx(CRACK_SEQUENCE_NOISE ** 2, abs=0.04)   # rms error = the stated 0.3


@pytest.mark.parametrize("cfg_name", ["diagnosis.json", "diagnosis-validation.json", "diagnosis-validation-setup.json"])
def test_every_effect_over_its_range_is_a_valid_case(cfg_name):
    """What make diagnose / validate-diagnosis will run passes the specimen and loading checks
    (a range beyond a field's limits once failed 8 runs after the library had started)."""
    from yade_scripts.cases import check_case
    fields = dcf.PAPER_SCHEMA if cfg_name == "diagnosis.json" else dcf.VALIDATION_SCHEMA
    cfg, (spec, loading) = dcf.load_config(ROOT / "configs" / cfg_name, fields)
    lib = dl.Library(cfg, spec, loading, "wc0.6-test", None, effect_names=cfg.effects)
    for name in lib.names + effects.names(lib.lib, "out_of_library"):
        for u in (0.0, 0.01, 0.5, 1.0):
            for c in lib.with_effect(name, u, 11, "check"):   # a case per specimen of the run
                check_case(c, name)


def test_combined_z_is_stouffers_over_the_features_all_records_have():
    recs = [{"gap_table": [{"feature": "peak_tau", "z": 2.6}, {"feature": "bending_first", "z": 1.9}]},
            {"gap_table": [{"feature": "peak_tau", "z": 1.8}, {"feature": "band_angle", "z": 5.0}]}]
    c = gp.combined_z(recs)
    assert [r["feature"] for r in c] == ["peak_tau"]
    assert c[0]["z"] == pytest.approx(4.4 / np.sqrt(2)) and c[0]["verdict"] == "gap"


@pytest.mark.parametrize("full_size_runs, verdict", [(1.0, "no gap"), (0.0, "unexplained")])
def test_full_size_check_compares_what_the_reduced_specimen_cannot(monkeypatch, full_size_runs, verdict):
    """The paper record's crack sequence (bending first, noise 0.3) is not a feature of the reduced
    diagnosis; at full size 4 runs that all bend first leave no gap, 4 that never do leave one
    (|z| 3.3 over the Sidak limit for one regime), named; the set-up effects, simulated there for
    it, leave the crack sequence as it is (here), so it stays unexplained."""
    cfg, (spec, loading) = dcf.load_config(ROOT / "configs/diagnosis.json", dcf.PAPER_SCHEMA)
    assert "bending_first" not in cfg.features
    ran = []
    monkeypatch.setattr(dl, "run_all", lambda cfg, cases, runs, label: ran.extend(cases))
    monkeypatch.setattr(dl, "features_of", lambda runs, case: {"bending_first": full_size_runs})
    full_spec = dcf.full_size_specimen(cfg, "diagnosis.json")
    out = dl.full_size_check(cfg, full_spec, loading, load_record("paper-wc0.6"), "wc0.6-test", ROOT / "nowhere")
    assert out["features"] == ["bending_first"] and out["verdict"] == verdict
    assert out["gaps"] == ([] if verdict == "no gap" else ["bending_first"])
    assert [c["specimen"]["radius"] for c in ran[:4]] == [2.5] * 4
    assert [c["specimen"]["seed"] for c in ran[:4]] == cfg.full_size["seeds"]
    assert {c["effect"]["name"] for c in ran if c.get("effect")} == (set() if verdict == "no gap" else set(cfg.full_size["effects"]))


def test_the_preliminary_records_are_diagnosed_at_full_size_against_the_set_up_effects(monkeypatch):
    """A hand-made model of the set-ups at full size: cracks under the plates without the
    post-tension (prestress below 1.5 N/mm2), and the failure in the parts only without the bars'
    stiffness too (below half). The record of cracks under the plates is explained by the missing
    post-tension alone and by both missing; the record of a failure in the parts only by both,
    and so attributed to them, which is the set-up it withheld."""
    cfg, (spec, loading) = dcf.load_config(ROOT / "configs/diagnosis.json", dcf.PAPER_SCHEMA)
    assert "plate_cracking" not in cfg.features and "prestress+reinforcement" in cfg.full_size["effects"]
    ran = []

    def regimes(runs, case):
        sp = case["specimen"]
        no_prestress, weak_bars = sp["prestress"] < 1.5, sp["steel_stiffness_factor"] < 0.5
        return {"plate_cracking": float(no_prestress), "failure_outside": float(no_prestress and weak_bars)}
    monkeypatch.setattr(dl, "run_all", lambda cfg, cases, runs, label: ran.extend(cases))
    monkeypatch.setattr(dl, "features_of", regimes)
    full_spec = dcf.full_size_specimen(cfg, "diagnosis.json")
    lib = effects.library()["effects"]
    out = {}
    for name in ("paper-prelim-no-prestress", "paper-prelim-no-reinforcement"):
        out[name] = dl.full_size_check(cfg, full_spec, loading, load_record(name), "wc0.6-test", ROOT / "nowhere", diagnose=True)
        out[name]["diagnosis"]["withheld"] = dsc.withheld_score(
            out[name]["diagnosis"], dsc.withheld_effects(__import__("postprocess.experiments").experiments.withheld_of(name), lib))
    plate, fail = out["paper-prelim-no-prestress"], out["paper-prelim-no-reinforcement"]
    assert plate["gaps"] == ["plate_cracking"] and fail["gaps"] == ["failure_outside"]
    assert fail["verdict"] == "attributed" and fail["diagnosis"]["effect"] == "prestress+reinforcement"
    assert fail["diagnosis"]["withheld"] == "right"
    d = plate["diagnosis"]
    assert d["verdict"] == "attributed" and {d["effect"], *(d.get("alike") or [])} == {"prestress", "prestress+reinforcement"}
    assert d["withheld"] == ("right" if d["effect"] == "prestress" else "among alike")
    assert {c["specimen"]["radius"] for c in ran} == {2.5}
    # the set-up effects only, at the config's magnitudes over its seeds, and the reruns on held-out seeds
    assert {c["effect"]["name"] for c in ran if c.get("effect")} <= set(cfg.full_size["effects"])
    assert {c["specimen"]["seed"] for c in ran} == set(cfg.full_size["seeds"] + cfg.full_size["heldout_seeds"])


def test_a_joined_effect_applies_each_of_its_effects_at_one_magnitude():
    from yade_scripts.cases import DEFAULT_BASE, read_base
    sp, loading = read_base(DEFAULT_BASE, "test")
    case = {"case_id": "c", "specimen": sp, "loading": loading, "material": {}}
    both = effects.apply(case, "prestress+reinforcement", 1.0)["specimen"]
    assert both["prestress"] == 0.0 and both["steel_stiffness_factor"] == pytest.approx(0.01)
    half = effects.apply(case, "prestress+reinforcement", 0.5)["specimen"]
    assert half["prestress"] == pytest.approx(0.5 * sp["prestress"]) and half["steel_stiffness_factor"] == pytest.approx(0.1)
    assert effects.check_joined("prestress+reinforcement", "x", "f") == "prestress+reinforcement"
    for bad in ("prestress+prestress", "prestress+bond", "prestress+eccentricity"):   # repeated, unknown, lattice-realized
        with pytest.raises(ConfigError) as e:
            effects.check_joined(bad, "x", "full_size.effects[0]")
        assert e.value.field == "full_size.effects[0]"


def test_a_joined_verdict_is_right_only_when_the_set_up_lacked_each_of_its_effects():
    both = {"verdict": "attributed", "effect": "prestress+reinforcement"}
    assert dsc.withheld_score(both, ["prestress", "reinforcement"]) == "right"
    assert dsc.withheld_score(both, ["prestress"]) == "wrong"
    assert dsc.withheld_score({**both, "alike": ["prestress"]}, ["prestress"]) == "among alike"
    assert dsc.withheld_score({"verdict": "attributed", "effect": "prestress"}, ["prestress", "reinforcement"]) == "right"


@pytest.mark.parametrize("full_size, field", [
    ({"effects": ["prestress", "bond"]}, "full_size.effects[1]"),
    ({"effects": ["prestress"], "heldout_seeds": []}, "full_size.heldout_seeds"),
    ({"effects": ["prestress"], "heldout_seeds": [11]}, "full_size.heldout_seeds"),
    ({"baseline_seeds": [12]}, "full_size.baseline_seeds")])
def test_full_size_effects_need_library_names_and_seeds_of_their_own(tmp_path, full_size, field):
    d = json.loads((ROOT / "configs/diagnosis.json").read_text())
    d["full_size"] = {**d["full_size"], **full_size}
    p = tmp_path / "diag.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        dcf.load_config(p, dcf.PAPER_SCHEMA)
    assert e.value.field == field


def test_a_record_no_specimen_compares_is_refused_before_any_run(tmp_path, monkeypatch):
    from inverse import diagnose
    d = json.loads((ROOT / "configs/diagnosis.json").read_text())
    d["full_size"]["effects"] = []
    p = tmp_path / "diag.json"
    p.write_text(json.dumps(d))
    monkeypatch.setattr(dl, "run_all", lambda *a: pytest.fail("a run started"))
    with pytest.raises(ConfigError) as e:
        diagnose.paper(p, ["paper-prelim-no-prestress"])
    assert e.value.field == "records[0]" and "full_size.effects" in str(e.value)
    rec = json.loads((ROOT / "materials/experiments/paper-prelim-no-prestress.json").read_text())
    rec["measured"] = {"fc": {"ref": "concrete/0.6/fc"}}   # a value kept for the record, not a regime
    (tmp_path / "only-fc.json").write_text(json.dumps(rec))
    with pytest.raises(ConfigError) as e:
        diagnose.paper(ROOT / "configs/diagnosis.json", [str(tmp_path / "only-fc.json")])
    assert e.value.field == "records[0]" and "full_size.effects" in str(e.value)


def test_a_record_of_n_specimens_scatters_by_sd_over_root_n_and_shows_what_one_cannot():
    # by hand: seed sd 0.4 of one specimen, mean of 4 -> 0.2, with noise 0.3: sqrt(0.04 + 0.09);
    # against a model mean of 16 seeds (0.1) too: sqrt(0.04 + 0.01 + 0.09)
    assert gp.scatter(np.array([10.0]), np.array([0.4]), [0.3], specimens=4)[0] == pytest.approx(np.sqrt(0.13))
    assert gp.scatter(np.array([10.0]), np.array([0.4]), [0.3], 4, model_runs=16)[0] == pytest.approx(np.sqrt(0.14))
    rng = np.random.default_rng(11)
    feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng, n_seeds=16)
    folds = _folds(rng)
    # the folds' means are of 3 seeds, the model's of 16: their error is part of the scatter
    one, nine = (vd.calibrate(folds, np.zeros(4), np.random.default_rng(0), specimens=n, model_runs=3) for n in (1, 9))
    s1, s9 = (gp.scatter(mean, sdp, np.zeros(4), n, model_runs=16) for n in (1, 9))
    # e2 at u = 0.06 moves b by 0.12: 2.3 of one specimen's scatter, below the family-wise limit (3.0);
    # 5.8 of the scatter of a mean of nine
    x = base + 0.06 * slopes["e2"] + sd * rng.standard_normal((9, 4))
    assert vd.decide(x[0], s1, mean, sigs, one)["verdict"] == "no gap"
    d = vd.decide(x.mean(0), s9, mean, sigs, nine)
    assert d["verdict"] == "attributed" and d["effect"] == "e2" and d["gaps"] == ["f1"]
    # and the mean of nine no-effect specimens stays inside the limits calibrated for nine
    nulls = [vd.decide((base + sd * rng.standard_normal((9, 4))).mean(0), s9, mean, sigs, nine)["verdict"]
             for _ in range(50)]
    assert nulls.count("no gap") >= 48


def test_emulated_verdicts_tell_distinct_signatures_apart_and_not_identical_ones():
    rng = np.random.default_rng(12)
    feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng)
    s = gp.scatter(mean, sdp, np.zeros(4))
    lim = vd.default_limits(4, 3)
    out = em.emulated_verdicts(sigs, mean, s, np.zeros(4), lim, feats, np.random.default_rng(0), draws=40)
    # signatures 10-60 sd apart at u = 1: nearly every record shows, and the rule names its effect
    assert out["revealable"] >= 100 and out["top1"] > 0.9 and out["null_attributed"] <= 2
    # and one left out of the library is not blamed on the others, so far from it: 'unexplained'
    assert out["withheld_unexplained"] > 0.9
    # the records are drawn from the signatures' own law: their magnitude intervals cover u as stated
    hits = sum(c["hits"] for c in out["per_effect"].values())
    assert abs(out["magnitude_coverage"] - 0.95) < 3 * np.sqrt(0.95 * 0.05 / hits) and out["magnitude_coverage"] < 1.0
    json.dumps(out)   # written as it is to power_at_base_set.json: plain numbers only
    # two effects with one signature cannot be told apart: about half of their records go to the other
    twins = {"e1": sigs["e1"], "e1_twin": sigs["e1"]}
    t = em.emulated_verdicts(twins, mean, s, np.zeros(4), lim, feats, np.random.default_rng(0), draws=40)
    assert 0.3 < t["top1"] < 0.7 and 0.3 < t["top1_ceiling"] < 0.7   # no rule can do better than a coin
    assert t["withheld_unexplained"] < 0.1   # its twin fits a withheld one's records exactly: no data can tell
    # ... unless the factors each one needs tell them: a prior that costs the wrong twin 10 at every u
    told = lambda e, u: {k: (lambda v: 0.0) if k == e else (lambda v: 10.0) for k in twins}  # noqa: E731
    p = em.emulated_verdicts(twins, mean, s, np.zeros(4), lim, feats, np.random.default_rng(0), draws=40, prior=told)
    assert p["top1"] > 0.95 and p["top1_ceiling"] > 0.95 and p["revealable"] == t["revealable"]


def test_a_blind_validation_states_the_ceiling_of_its_regimes(monkeypatch):
    """The blind validation's scores state what the rule and the best rule reach on its library's
    regimes: near a coin's for twin signatures, near 1 for signatures far apart."""
    from inverse.runs import blind as bl
    monkeypatch.setattr(bl, "EMULATED_DRAWS", 50)
    rng = np.random.default_rng(12)
    feats, base, slopes, sd, mean, sdp, sigs = _synthetic_library(rng)

    class Lib:
        features, base_seeds = [f"x{j}" for j in range(4)], [1, 2, 3, 4]

        def __init__(self, effects):
            self.effects = effects

        def model(self, features):
            return mean, sdp, self.effects

        def limits(self, features, noise, n):
            return vd.default_limits(4, len(self.effects))
    apart = bl.rule_ceiling(Lib(sigs), 0.02)
    twins = bl.rule_ceiling(Lib({"e1": sigs["e1"], "e1_twin": sigs["e1"]}), 0.02)
    assert apart["top1_ceiling"] > 0.9 and 0.3 < twins["top1_ceiling"] < 0.7
    assert twins["top1"] <= twins["top1_ceiling"] + 0.1
    rows = dsc.emulated_rows(twins, lambda x: f"{x:.2f}")
    assert len(rows) == 2 and f"| {twins['top1_ceiling']:.2f} |" in rows[1] and dsc.emulated_rows(None, str) == []


def test_the_most_probable_effect_errs_as_the_closed_form_for_two_known_means_and_bounds_the_rule():
    """Two effects whose signatures are fixed shifts (for every u > 0) d scatter units apart on unit
    normal scatter: the best any rule can do is to name the nearer one, wrong with probability
    Phi(-d / 2). The ceiling's posterior meets it (d = 2: 0.841 right), and the verdict rule on the
    emulated records does not beat the ceiling it reports."""
    from scipy import stats
    base, s = np.zeros(2), np.ones(2)
    shift = lambda v: sg.signature([0.0, 1e-6, 1.0], [base, base + v, base + v])  # noqa: E731
    rng = np.random.default_rng(3)
    for d in (1.0, 2.0, 4.0):
        sigs = {"e1": shift(np.array([10.0, 0.0])), "e2": shift(np.array([10.0, d]))}
        laws = em.effect_laws(sigs, s, np.zeros(2))
        right = [em.most_probable_effect(sigs[e](1.0)[0] + rng.standard_normal(2), laws) == e
                 for e in ("e1", "e2") for _ in range(1500)]
        assert np.mean(right) == pytest.approx(stats.norm.cdf(d / 2), abs=0.03)   # 3 binomial se of 3000
    out = em.emulated_verdicts(sigs, base, s, np.zeros(2), vd.default_limits(2, 2), ["f0", "f1"],
                               np.random.default_rng(3), draws=60)
    assert out["revealable"] == 120 and out["top1"] <= out["top1_ceiling"] + 0.03
    assert out["top1_ceiling"] == pytest.approx(stats.norm.cdf(2.0), abs=0.05)   # the last pair, d = 4


def test_a_run_on_several_specimens_takes_each_regime_from_the_specimen_that_compares_it(monkeypatch):
    """further_specimens: one run is a case per specimen (the main one's fields, then the further
    overrides on top), an effect moves each, and its regimes merge: the further specimen's for the
    regimes it compares, the main one's for the rest."""
    cfg, (spec, loading) = dcf.load_config(ROOT / "configs/diagnosis-validation.json", dcf.VALIDATION_SCHEMA)
    cfg = cfg.replace(further_specimens=[{"specimen_overrides": {"radius": 4.0}, "features": ["residual", "band_angle"]}])
    lib = dl.Library(cfg, {**spec, "lateral_stress": 2.0}, loading, "wc0.6-test", ROOT / "nowhere")
    assert lib.features == cfg.features + ["residual", "band_angle"]
    run = lib.with_effect("eccentricity", 0.5, 11, "check")
    assert [c["specimen"]["radius"] for c in run] == [spec["radius"], 4.0]
    assert all(c["specimen"]["lateral_stress"] == 2.0 and c["specimen"]["seed"] == 11 for c in run)
    assert run[0]["specimen"]["eccentricity"] == run[1]["specimen"]["eccentricity"] > spec["eccentricity"]
    assert run[0]["case_id"] != run[1]["case_id"]
    own = {c["case_id"]: c["specimen"]["radius"] for c in run}
    monkeypatch.setattr(dl, "features_of", lambda runs, case: {f: own[case["case_id"]] for f in FEATURES})
    merged = lib.features_of(run)
    assert merged["residual"] == merged["band_angle"] == 4.0
    assert merged["peak_tau"] == merged["bending_first"] == spec["radius"]   # the main specimen's, compared or not


def test_a_labelled_specimen_compares_its_own_regimes_under_its_own_load(monkeypatch, tmp_path):
    """A further specimen with a label (the friction series' lateral-stress specimen) names its regimes
    feature@label, so it compares a feature the main specimen compares too, each from its own case;
    an effect on the lateral stress (confinement) shifts both loads."""
    cfg, (spec, loading) = dcf.load_config(ROOT / "configs/diagnosis-validation.json", dcf.VALIDATION_SCHEMA,
                                          ({"further_specimens": [{"label": "sn2", "specimen_overrides": {"lateral_stress": 2.0},
                                                                   "features": ["onset_tau", "outside_fraction"]}]}, "test"))
    lib = dl.Library(cfg, spec, loading, "wc0.6-test", ROOT / "nowhere")
    assert lib.features == cfg.features + ["onset_tau@sn2", "outside_fraction@sn2"] and "onset_tau" in cfg.features
    run = lib.with_effect("confinement", 1.0, 11, "check")
    shift = effects.library()["effects"]["confinement"]["shift"]
    assert [c["specimen"]["lateral_stress"] for c in run] == [spec["lateral_stress"] + shift, 2.0 + shift]
    own = {c["case_id"]: c["specimen"]["lateral_stress"] for c in run}
    monkeypatch.setattr(dl, "features_of", lambda runs, case: {f: own[case["case_id"]] for f in FEATURES})
    merged = lib.features_of(run)
    assert merged["onset_tau"] == spec["lateral_stress"] + shift and merged["onset_tau@sn2"] == 2.0 + shift
    from inverse.runs.blind import stated_noise
    assert stated_noise("bending_first@sn2", 1.0, 0.02) == stated_noise("bending_first", 1.0, 0.02)
    assert stated_noise("onset_tau@sn2", 3.0, 0.02) == pytest.approx(0.06)
    from inverse.runs.blind import write_blind_record  # a record states them as measured, and reads back
    p = write_blind_record(tmp_path, {"onset_tau": 2.0, "onset_tau@sn2": 3.0, "bending_first@sn2": 1.0},
                           {"name": "r", "noise_seed": 1, "noise_rel": 0.02}, "wc0.6-test", 0.0)
    rec = load_record(p)
    assert set(rec["values"]) == {"onset_tau", "onset_tau@sn2", "bending_first@sn2"}
    assert rec["noise"]["onset_tau@sn2"] == pytest.approx(0.06) and rec["values"]["bending_first@sn2"] in (0.0, 1.0)


def test_signature_check_judges_an_effects_change_against_the_regimes_level():
    """The reduced and full-size changes agree within one pooled sd or 5 % of the full-size level:
    a change of -10 against -10.4 (sd 0.2) on a level of 40 agrees, -10 against -14 does not; a
    regime the effect does not move (0 against 0.01 on a level of 1) agrees although its change is 0."""
    from inverse.runs.signature_check import compare
    rows = lambda a, b: [{"a": x, "b": y} for x, y in zip(a, b)]  # noqa: E731  (per seed)
    red = rows([-10.2, -9.8, -10.0, -10.0], [0.0, 0.0, 0.0, 0.0])
    close = rows([-10.6, -10.2, -10.4, -10.4], [0.01, 0.01, 0.01, 0.01])
    far = rows([-14.2, -13.8, -14.0, -14.0], [0.2, 0.2, 0.2, 0.2])
    level = {"a": 40.0, "b": 1.0}
    assert all(c["agrees"] for c in compare(red, close, level, 0.05).values())
    assert not any(c["agrees"] for c in compare(red, far, level, 0.05).values())


def test_stiffness_is_fitted_on_the_loading_branch_only():
    """tau rises at 40 N/mm2 per mm of plate travel (gamma 1e-6 per 0.01 N/mm2), peaks at 4, and its
    post-peak tail falls to 0.5, below 30 % of the peak again: the tail must not enter the fit (it once
    turned a plate stiffness of 36.8 into 7.4)."""
    import pandas as pd

    from postprocess.features import initial_stiffness, plate_stiffness
    d = np.linspace(0.0, 0.1, 51)                                 # mm, rising to the peak
    tail = np.linspace(0.11, 0.4, 30)
    tau = np.concatenate([40.0 * d, np.linspace(3.5, 0.5, 30)])   # N/mm2
    h = pd.DataFrame({"displacement": np.concatenate([d, tail]) * 1e-3, "tau": tau * 1e6,
                      "gamma": np.concatenate([40.0 * d * 1e-4, np.linspace(5e-4, 2e-3, 30)])})
    assert plate_stiffness(h) == pytest.approx(40.0)
    assert initial_stiffness(h) == pytest.approx(1e4)


def test_a_record_of_n_specimens_reads_the_effects_own_spread_over_root_n():
    """An effect whose change spreads from specimen to specimen 3x the seed scatter (as precracking's
    does): a record is the mean of 9 specimens, each with its own change. Read through of_record, the
    record's residuals about the effect's mean have unit variance and the rule names the effect; read
    with one specimen's spread, the residuals are far inside it, so the rule would also take records
    5 seed sd off the effect's mean in a regime it does not change (of an effect the library lacks)
    for the effect."""
    n = 9
    base, seed_sd = np.array([10.0, 5.0, 1.0, 2.0]), np.array([0.1, 0.05, 0.02, 0.05])
    slope, spread = np.array([-3.0, 2.0, 0.0, 0.5]), 3.0 * seed_sd
    sigs = {"wide": sg.signature([0.0, 1.0], [base, base + slope], [np.zeros(4), spread]),
            "other": sg.signature([0.0, 1.0], [base, base + np.array([0.0, 2.0, 0.6, 0.0])], [np.zeros(4), seed_sd])}
    s = gp.scatter(base, seed_sd, np.zeros(4), n)
    rng = np.random.default_rng(21)
    recs = [base + 0.8 * slope + (seed_sd * rng.standard_normal((n, 4)) + 0.8 * spread * rng.standard_normal((n, 4))).mean(0)
            for _ in range(300)]
    z = np.array([vd.residual_z(x, s, sg.of_record(sigs, n)["wide"], 0.8) for x in recs])
    assert np.var(z) == pytest.approx(1.0, abs=0.12)   # 1200 residuals: se of the variance ~0.04
    assert np.var([vd.residual_z(x, s, sigs["wide"], 0.8) for x in recs]) < 0.2
    lim = vd.default_limits(4, 2)
    named = [vd.decide(x, s, base, sg.of_record(sigs, n), lim)["effect"] for x in recs[:100]]
    assert named.count("wide") >= 90
    off = [x + np.array([0.0, 0.0, 5.0, 0.0]) * seed_sd for x in recs[:100]]
    assert [vd.decide(x, s, base, sg.of_record(sigs, n), lim)["verdict"] for x in off].count("unexplained") >= 90
    assert [vd.decide(x, s, base, sigs, lim)["effect"] for x in off].count("wide") >= 90


def test_resolution_rule_by_hand_and_its_flag_on_an_agreement_through_wide_scatter():
    """Full size (2.5 mm) against 5 mm, by hand: a peak 1.7 % off agrees (5 % tolerance); cracks off the
    plane 0.70 against 0.75 with sd 0.01 differ (0.05 > max(pooled sd, 5 % of 0.75)); a softening 0.011
    +- 0.013 against 0.0043 +- 0.0003 agrees only because the pooled sd (0.0093) exceeds the difference
    (0.0067), and the table flags it with the sd ratio. The table states the lateral stress."""
    from postprocess.resolution_summary import markdown, summarize
    runs = lambda cols: [{**{f: 1.0 for f in FEATURES}, **dict(zip(cols, v))} for v in zip(*cols.values())]  # noqa: E731
    full = runs({"peak_tau": [5.30, 5.35, 5.40, 5.35], "outside_fraction": [0.74, 0.75, 0.76, 0.75],
                 "softening_disp": [0.0040, 0.0045, 0.0041, 0.0046]})
    red = runs({"peak_tau": [5.40, 5.45, 5.50, 5.41], "outside_fraction": [0.69, 0.70, 0.71, 0.70],
                "softening_disp": [0.0, 0.03, 0.002, 0.012]})
    s = summarize({5.0: red, 2.5: full}, {"material_set": "wc0.6-test", "seeds": [1, 2, 3, 4], "tolerance_rel": 0.05}, 2.0)
    agree, disagree = s["radii"]["5"]["agree"], s["radii"]["5"]["disagree"]
    assert "peak_tau" in agree and "softening_disp" in agree and disagree == ["outside_fraction"]
    assert s["chosen_radius"] == 2.5 and s["sigma_n"] == 2.0
    table = "\n".join(markdown(s))
    assert "sigma_n = 2 N/mm2" in table
    row = lambda f: next(line for line in table.splitlines() if line.startswith(f"| {f} "))  # noqa: E731
    assert "(sd x" in row("softening_disp") and "(sd x" not in row("peak_tau") and "✗" in row("outside_fraction")


def test_a_tension_resolution_study_compares_the_tension_regimes_only():
    """Runs of a direct tension test carry its two regimes: the table and the agreement cover those,
    and a stiffness 6 % above full size's (sd 0) differs while an onset within its sd agrees."""
    from postprocess.resolution_summary import markdown, summarize
    full = [{"tension_onset": v, "tension_stiffness": 81.0} for v in (0.97, 0.99, 1.0, 0.98)]
    red = [{"tension_onset": v, "tension_stiffness": 86.0} for v in (0.96, 1.0, 0.99, 1.0)]
    s = summarize({5.0: red, 2.5: full}, {"material_set": "wc0.6-test", "seeds": [1, 2, 3, 4], "tolerance_rel": 0.05})
    assert s["features"] == ["tension_onset", "tension_stiffness"]
    assert s["radii"]["5"]["agree"] == ["tension_onset"] and s["radii"]["5"]["disagree"] == ["tension_stiffness"]
    rows = [line for line in markdown(s) if line.startswith("| ") and not line.startswith("| feature")]
    assert [r.split(" (")[0] for r in rows] == ["| tension_onset", "| tension_stiffness"]


SPEC = {"shear_plane_x": 100.0, "radius": 5.0, "shear_part_bottom": 100.0, "shear_part_top": 200.0, "slot_width": 5.0,
        "plate_width": 40.0, "eccentricity": 1.0, "height": 300.0, "width": 200.0}   # mm, the features' geometry


def test_prepeak_height_counts_concrete_cracks_before_the_peak(tmp_path):
    """Four concrete cracks before the peak at 10, 30, 40 and 80 mm above or below the shear part's
    middle (150 mm) give 40 mm; a crack after the peak, a separation and a steel break do not count."""
    import pandas as pd

    from postprocess.features import case_features
    spec = SPEC
    (tmp_path / "run.json").write_text(json.dumps({"case": {"specimen": spec}}))
    steps = np.arange(0, 1100, 100)
    tau = np.concatenate([np.linspace(0.0, 4.0, 6), np.linspace(3.5, 1.0, 5)]) * 1e6   # peak at step 500
    pd.DataFrame({"step": steps, "tau": tau, "gamma": steps * 1e-7, "displacement": steps * 1e-7}).to_csv(
        tmp_path / "history.csv", index=False)
    ev = [(100, 0.10, 0.160, "concrete", "tension_cutoff"), (200, 0.10, 0.120, "concrete", "crack_slide"),
          (300, 0.04, 0.190, "concrete", "tension_cutoff"), (500, 0.17, 0.070, "concrete", "tension_cutoff"),
          (300, 0.10, 0.290, "concrete", "separation"), (400, 0.10, 0.250, "steel", "steel_yield"),
          (600, 0.10, 0.290, "concrete", "tension_cutoff")]
    pd.DataFrame(ev, columns=["step", "x", "y", "link_class", "mode"]).to_csv(tmp_path / "events.csv", index=False)
    assert case_features(tmp_path)["prepeak_height"] == pytest.approx(40.0)


def test_a_band_needs_enough_shear_part_cracks_and_then_is_their_line(tmp_path):
    """Ten concrete cracks in the shear part on the line x = 100 + 0.2 (y - 150) mm (inside the
    window around the shear plane at x = 100) give a band of atan(0.2) = 11.31 deg and a mean offset
    of 0.2 x (mean y - 150) = 1 mm; a crack outside the shear part does not count. With nine of
    them there is no band: both features are missing (NaN), not a vertical band on the plane (0)."""
    import pandas as pd

    from postprocess.features import BAND_MIN_CRACKS, case_features
    assert BAND_MIN_CRACKS == 10   # the hand computation below is for that count
    spec = SPEC
    (tmp_path / "run.json").write_text(json.dumps({"case": {"specimen": spec}}))
    steps = np.arange(0, 1100, 100)
    tau = np.concatenate([np.linspace(0.0, 4.0, 6), np.linspace(3.5, 1.0, 5)]) * 1e6
    pd.DataFrame({"step": steps, "tau": tau, "gamma": steps * 1e-7, "displacement": steps * 1e-7}).to_csv(
        tmp_path / "history.csv", index=False)
    ys = np.linspace(110.0, 200.0, 10)   # mean 155 mm
    line = [(600, (100.0 + 0.2 * (y - 150.0)) * 1e-3, y * 1e-3, "concrete", "tension_cutoff") for y in ys]
    beside = [(700, 0.100, 0.250, "concrete", "tension_cutoff")]   # above the shear part
    cols = ["step", "x", "y", "link_class", "mode"]
    pd.DataFrame(line + beside, columns=cols).to_csv(tmp_path / "events.csv", index=False)
    f = case_features(tmp_path)
    assert f["band_angle"] == pytest.approx(np.degrees(np.arctan(0.2))) and f["band_offset"] == pytest.approx(1.0)
    pd.DataFrame(line[1:] + beside, columns=cols).to_csv(tmp_path / "events.csv", index=False)
    f = case_features(tmp_path)
    assert np.isnan(f["band_angle"]) and np.isnan(f["band_offset"])


def test_travel_ratio_interpolates_the_half_peak_travel(tmp_path):
    """tau rises 0.6 N/mm2 per 0.1 um of plate travel to 2.4, then slower to its peak of 4 at 1 um:
    half the peak (2) is reached at 0.3333 um, between two history rows, so the ratio is 3 (2 for a
    linear rise), and the peak travel 1e-3 mm."""
    import pandas as pd

    from postprocess.features import case_features
    spec = SPEC
    (tmp_path / "run.json").write_text(json.dumps({"case": {"specimen": spec}}))
    disp = np.arange(13) * 1e-7
    tau = np.array([0.0, 0.6, 1.2, 1.8, 2.4, 2.7, 3.0, 3.3, 3.6, 3.8, 4.0, 3.0, 2.0]) * 1e6
    pd.DataFrame({"step": np.arange(13) * 100, "tau": tau, "gamma": disp, "displacement": disp}).to_csv(
        tmp_path / "history.csv", index=False)
    f = case_features(tmp_path)
    assert f["travel_ratio"] == pytest.approx(3.0) and f["peak_travel"] == pytest.approx(1e-3)


def test_tension_regimes_by_hand(tmp_path):
    """A direct tension run of 2000 links: the stress rises 1 N/mm2 per 0.01 mm of plate travel to its
    peak of 3 at 0.03 mm. 0.25 % of the links (5 breaks) are first counted in the row at 2.4 N/mm2; the
    onset is the row before it, 2.2, over the peak 3. The stiffness is the slope below 30 % of the
    peak: 100 N/mm2 per mm. A brittle run, whose breaks all come with the crack, reads 1."""
    import pandas as pd

    from postprocess.features import case_features
    (tmp_path / "run.json").write_text(json.dumps({"test": "tension", "links": 2000, "case": {"specimen": {}}}))
    stress = np.array([0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 2.8, 3.0, 1.0])
    events = np.array([0] * 10 + [2, 4, 5, 9, 20, 30, 200])
    disp = np.arange(len(stress)) * 0.002e-3
    pd.DataFrame({"step": np.arange(len(stress)) * 50, "displacement": disp, "stress": stress * 1e6,
                  "events": events}).to_csv(tmp_path / "history.csv", index=False)
    f = case_features(tmp_path)
    assert set(f) == {"tension_onset", "tension_stiffness"}
    assert f["tension_onset"] == pytest.approx(2.2 / 3.0) and f["tension_stiffness"] == pytest.approx(100.0)
    pd.DataFrame({"step": np.arange(len(stress)) * 50, "displacement": disp, "stress": stress * 1e6,
                  "events": [0] * 16 + [300]}).to_csv(tmp_path / "history.csv", index=False)
    assert case_features(tmp_path)["tension_onset"] == 1.0


def test_a_tension_specimen_of_the_library_is_a_tension_test_under_every_effect(monkeypatch):
    """A further specimen with a 'tension' block: its case of each run is a direct tension test of that
    block (named by a hash with the block in it), an effect keeps it one, and it gives only its own
    regimes. Tension features on a shear specimen, or shear features on the block, are refused."""
    from yade_scripts.cases import tension_case
    block = {"width": 200.0, "height": 300.0}
    over = {"further_specimens": [{"specimen_overrides": {}, "tension": block, "features": ["tension_onset", "tension_stiffness"]}]}
    cfg, (spec, loading) = dcf.load_config(ROOT / "configs/diagnosis-validation.json", dcf.VALIDATION_SCHEMA, (over, "test"))
    lib = dl.Library(cfg, spec, loading, "wc0.6-test", ROOT / "nowhere")
    assert lib.features == cfg.features + ["tension_onset", "tension_stiffness"]
    for run in (lib.base_case(11), lib.with_effect("heterogeneity", 1.0, 11, "check")):
        shear, tension = run
        assert "test" not in shear and tension["test"] == "tension" and tension["tension"] == block
        assert "-tension-" in tension["case_id"] and tension["specimen"]["seed"] == 11
    assert lib.with_effect("heterogeneity", 1.0, 11, "check")[1]["specimen"]["strength_cov"] > spec["strength_cov"]
    other = tension_case(lib.base_case(11)[0], {"width": 100.0, "height": 300.0})
    assert other["case_id"] != lib.base_case(11)[1]["case_id"]   # another block is another run
    for bad, field in (({"features": cfg.features + ["tension_onset"]}, "features"),
                       ({"further_specimens": [{"specimen_overrides": {}, "tension": block, "features": ["peak_tau"]}]},
                        "further_specimens[0].features"),
                       ({"further_specimens": [{"specimen_overrides": {"radius": 4.0}, "features": ["tension_onset"]}]},
                        "further_specimens[0].features")):
        with pytest.raises(ConfigError) as e:
            dcf.load_config(ROOT / "configs/diagnosis-validation.json", dcf.VALIDATION_SCHEMA, (bad, "test"))
        assert e.value.field == field, str(e.value)


def test_every_regime_has_a_range_a_record_may_state():
    """A regime the diagnosis can compare is a value a record may carry: each has its range."""
    from postprocess.experiments import VALUE_RANGES
    assert set(FEATURES) <= set(VALUE_RANGES)


def test_a_signature_is_read_in_the_magnitude_its_specimen_realizes():
    """Points at u 0, 0.5, 0.8 and 1 (values 0, 1, 2, 4). On a specimen that realizes u in quarter
    steps (floor(4u) / 4; 0.8 realizes 0.75) a feature is flat on each step and linear in the
    realized magnitude between the points; on one of half steps 0.5 and 0.8 are one geometry, read
    as their mean; a feature without a lattice stays linear in u."""
    from inverse.runs.effects import Realized
    quarter = Realized([0.25, 0.5, 0.75, 1.0], [0.0, 0.25, 0.5, 0.75, 1.0])
    halves = Realized([0.5, 1.0], [0.0, 0.5, 1.0])
    sig = sg.signature([0.0, 0.5, 0.8, 1.0], [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [4.0, 4.0, 4.0]],
                       realized=[quarter, halves, None])
    at = lambda u: sig(u)[0]
    assert at(0.3)[0] == pytest.approx(0.5)     # realized 0.25: halfway from 0 to 1
    assert at(0.45)[0] == pytest.approx(0.5)    # same step
    assert at(0.6)[0] == pytest.approx(1.0)     # realized 0.5: the point at 0.5
    assert at(0.9)[0] == pytest.approx(2.0)     # realized 0.75: the point at 0.8
    assert at(1.0)[0] == pytest.approx(4.0)
    # halves: 0.5 and 0.8 realize 0.5 alike, read as their mean 1.5, until 1
    assert at(0.49)[1] == pytest.approx(0.0) and at(0.7)[1] == pytest.approx(1.5) and at(0.999)[1] == pytest.approx(1.5)
    assert at(0.65)[2] == pytest.approx(1.0 + (0.65 - 0.5) / 0.3)   # as given: linear in u


def test_a_known_gap_is_a_gap_whatever_its_z_and_explained_only_by_moving_it():
    """A feature at z -3.1, inside the limit 3.26 (15-04's friction slope): without known_gaps 'no
    gap'; with it a gap there, which the effect moving that feature explains (at u 3.1 / 4), not the
    one moving another feature, whose fit near u 0 leaves the gap where it was."""
    sigs = {"moves_f1": sg.signature([0.0, 1.0], [[0.0, 0.0], [0.0, -4.0]]),
            "moves_f0": sg.signature([0.0, 1.0], [[0.0, 0.0], [-4.0, 0.0]])}
    x, s, base = np.array([0.1, -3.1]), np.ones(2), np.zeros(2)
    limits = {"z_feature": 3.26, "nll_baseline": 28.9, "lr": 13.9, "chi2_explains": 20.6}   # 15-04's
    assert vd.decide(x, s, base, sigs, limits, ["f0", "f1"])["verdict"] == "no gap"
    d = vd.decide(x, s, base, sigs, limits, ["f0", "f1"], known_gaps=["f1"])
    assert d["gaps"] == ["f1"] and d["verdict"] == "attributed" and d["effect"] == "moves_f1"
    assert d["magnitude"] == pytest.approx(3.1 / 4.0, abs=0.02)
    assert [h["explains"] for h in sorted(d["ranking"], key=lambda h: h["effect"])] == [False, True]
    only_f0 = vd.decide(x, s, base, {"moves_f0": sigs["moves_f0"]}, limits, ["f0", "f1"], known_gaps=["f1"])
    assert only_f0["verdict"] == "unexplained"


def _case_with_cracks(tmp_path, cracks, peak_step=500):
    """A case folder whose tau peaks at peak_step, with concrete cracks (step, x mm, y mm)."""
    import pandas as pd
    (tmp_path / "run.json").write_text(json.dumps({"case": {"specimen": SPEC}}))
    steps = np.arange(0, 1100, 100)
    tau = np.where(steps <= peak_step, steps, 2 * peak_step - steps).clip(1) * 1e4
    pd.DataFrame({"step": steps, "tau": tau, "gamma": steps * 1e-7, "displacement": steps * 1e-7}).to_csv(
        tmp_path / "history.csv", index=False)
    ev = [(st, x * 1e-3, y * 1e-3, "concrete", "tension_cutoff") for st, x, y in cracks]
    pd.DataFrame(ev, columns=["step", "x", "y", "link_class", "mode"]).to_csv(tmp_path / "events.csv", index=False)
    return tmp_path


def test_crack_location_counts_each_part_and_the_cracks_under_the_plates(tmp_path):
    """Before the peak (step 500): 2 cracks above the upper slot's centre line (y > 202.5 mm), 1 in
    the shear part, 1 below the lower one (y < 97.5 mm); 3 of them within 40 mm of a plate (load
    plate x 59-99 mm on the top face y = 300, support x 101-141 mm on y = 0): (80, 280) is 20 mm
    below the load plate, (150, 270) is hypot(51, 30) = 59 mm from its end, so not; (120, 30) is
    30 mm above the support. After the peak 3 of 4 cracks are in the lower part: failure outside."""
    from postprocess.features import case_features
    pre = [(100, 80.0, 280.0), (200, 150.0, 270.0), (300, 100.0, 150.0), (400, 120.0, 30.0)]
    post = [(600, 100.0, 150.0), (700, 110.0, 50.0), (800, 130.0, 20.0), (900, 140.0, 90.0)]
    f = case_features(_case_with_cracks(tmp_path, pre + post))
    assert (f["upper_share"], f["shear_share"], f["lower_share"]) == pytest.approx((0.5, 0.25, 0.25))
    assert (f["upper_share_end"], f["shear_share_end"], f["lower_share_end"]) == pytest.approx((0.25, 0.25, 0.5))
    assert f["plate_share"] == pytest.approx(0.5)   # (80, 280) and (120, 30) of 4
    assert f["plate_cracking"] == 0.0 and f["failure_outside"] == 1.0


def test_plate_cracking_is_seen_from_ten_cracks_and_a_slot_edge_crack_is_in_the_shear_part(tmp_path):
    """Ten cracks 10 mm under the load plate before the peak are 'cracks under the load'; a crack at
    y = 201 mm (inside the upper slot's half width) belongs to the shear part; post-peak cracks on
    the shear plane: the failure is not outside."""
    from postprocess.features import case_features
    pre = [(100 + i, 60.0 + 3 * i, 290.0) for i in range(10)] + [(300, 100.0, 201.0)]
    post = [(600 + i, 100.0, 120.0 + 5 * i) for i in range(5)]
    f = case_features(_case_with_cracks(tmp_path, pre + post))
    assert f["plate_cracking"] == 1.0 and f["plate_share"] == pytest.approx(10 / 11)
    assert f["shear_share"] == pytest.approx(1 / 11) and f["failure_outside"] == 0.0


def test_a_rerun_confirms_only_with_room_for_its_own_scatter():
    """A regime 2.95 scatter off the rerun's mean whose standard error is 0.2 scatter is at the
    limit 3.02 within that error: not brought back; at 2.5 it is; a regime the rerun lacks says nothing."""
    lim = {"z_feature": 3.02}
    ok, z, se = vd.rerun_confirms([10.0, 5.0], np.array([1.0, 2.0]), np.array([7.05, 5.0]), [0.2, 0.0], lim)
    assert not ok and z == pytest.approx([2.95, 0.0]) and se == pytest.approx([0.2, 0.0])
    assert vd.rerun_confirms([10.0, 5.0], np.array([1.0, 2.0]), np.array([7.5, np.nan]), [0.2, 0.0], lim)[0]
    assert not vd.rerun_confirms([10.0], np.array([1.0]), np.array([13.1]), [0.0], lim)[0]   # beyond, however sure


class _RerunLibrary:
    """A library of two regimes (onset_tau at 5, peak_tau at 10) and two effects that both raise the
    peak by 4 at u = 1 (e2 also the onset by 0.1): what the signatures show. The rerun runs the
    attributed effect, whose onset lands where the test says."""
    cfg = dcf.DiagnosisConfig.of({"heldout_seeds": [31, 32, 33, 34]})
    base_seeds = [1, 2, 3, 4]
    features = []

    def __init__(self, rerun_onset):
        self.rerun_onset = rerun_onset

    def known(self, feats):
        return feats

    def model(self, feats):
        mean = np.array([5.0, 10.0])
        sigs = {"e1": sg.signature([0.0, 1.0], [mean, mean + [0.0, 4.0]]),
                "e2": sg.signature([0.0, 1.0], [mean, mean + [0.1, 4.0]])}
        return mean, np.array([0.1, 0.1]), sigs

    def limits(self, feats, noise, n, each=None):
        return vd.default_limits(len(feats), 2)

    def with_effect(self, effect, u, seed, series):
        return (effect, u, seed)

    def run(self, runs, label):
        pass

    def features_of(self, run):
        return {"peak_tau": 10.0 + 4.0 * run[1] + 0.01 * (run[2] - 32.5), "onset_tau": self.rerun_onset + 0.01 * (run[2] - 32.5)}


def test_an_attribution_its_own_rerun_does_not_reproduce_is_unexplained():
    """The record's peak is 3 above the model (both effects explain it at u 0.75). A rerun that keeps
    the onset at 5 confirms the attribution; one whose onset lands 3.1 scatter off the record turns
    the verdict into 'unexplained', naming both effects as the candidates it cannot tell apart."""
    from inverse.runs.library import diagnose_record
    rec = {"name": "r", "values": {"peak_tau": 13.0, "onset_tau": 5.0}, "noise": {"peak_tau": 0.3, "onset_tau": 0.3}}
    good = diagnose_record(_RerunLibrary(rerun_onset=5.0), rec)
    assert good["features"] == ["onset_tau", "peak_tau"]
    assert good["verdict"] == "attributed" and good["rerun_confirms"] and good["confidence"] > 0
    s_onset = good["scatter"][0]
    bad = diagnose_record(_RerunLibrary(rerun_onset=5.0 - 3.1 * s_onset), rec)
    assert bad["verdict"] == "unexplained" and bad["rerun_confirms"] is False and bad["confidence"] == 0.0
    assert bad["attributed_before_rerun"] == good["effect"] and set(bad["candidates"]) == {"e1", "e2"}
    assert "magnitude_interval" not in bad and "alike" not in bad and bad["after"][0]["z"] == pytest.approx(3.1, abs=0.02)


def test_an_effect_on_bars_a_specimen_lacks_is_refused_before_any_run():
    """The reinforcement effect acts through the bars: on a specimen without bar rows it would
    change nothing and be fitted as if it did, so applying it there names the effect and the field."""
    from yade_scripts.cases import DEFAULT_BASE, read_base
    spec, loading = read_base(DEFAULT_BASE, "test")
    case = {"case_id": "no-bars", "specimen": {**spec, "bar_rows": []}, "loading": loading}
    with pytest.raises(ConfigError) as e:
        effects.apply(case, "reinforcement", 0.5)
    assert e.value.field == "reinforcement" and "specimen.bar_rows" in str(e.value)
    with_bars = effects.apply({**case, "specimen": spec}, "reinforcement", 0.5)
    assert with_bars["specimen"]["steel_stiffness_factor"] == pytest.approx(0.1)   # half way to 0.01 on a log scale


def test_a_set_up_differs_in_a_regime_by_standard_errors_of_seed_means():
    """Own set-up: plate_share 0.10, 0.12, 0.08, 0.10 (sd 0.0163); without prestress 0.50, 0.52,
    0.48, 0.50: the means differ by 0.40 = 34.6 standard errors (sqrt(2 x 0.0163^2 / 4) = 0.0115);
    peak_tau 4.0, 4.2, 3.8, 4.0 against 4.02, 4.22, 3.82, 4.02: 0.02 = 0.17 standard errors, alike."""
    from postprocess.resolution_summary import set_ups_against, set_ups_markdown
    own = [{"plate_share": p, "peak_tau": t} for p, t in ((0.10, 4.0), (0.12, 4.2), (0.08, 3.8), (0.10, 4.0))]
    other = [{"plate_share": p + 0.4, "peak_tau": t + 0.02} for p, t in ((0.10, 4.0), (0.12, 4.2), (0.08, 3.8), (0.10, 4.0))]
    s = set_ups_against({2.5: own}, {"no_prestress": {2.5: other}}, {"no_prestress": {"prestress": 0.0}})
    cells = s["no_prestress"]["radii"]["2.5"]["features"]
    se = np.sqrt(2 * np.std([0.10, 0.12, 0.08, 0.10], ddof=1) ** 2 / 4)
    assert cells["plate_share"]["z"] == pytest.approx(0.4 / se) and cells["plate_share"]["differs"]
    assert cells["peak_tau"]["z"] == pytest.approx(0.02 / np.sqrt(2 * np.std([4.0, 4.2, 3.8, 4.0], ddof=1) ** 2 / 4))
    assert not cells["peak_tau"]["differs"] and s["no_prestress"]["radii"]["2.5"]["differ"] == ["plate_share"]
    assert any("**+34.6**" in line for line in set_ups_markdown({"set_ups": s}))


def test_two_changed_set_ups_are_told_apart_by_the_regimes_whose_means_differ():
    """Without prestress failure_outside 0, 0, 0, 1 (mean 0.25, sd 0.5); without bars either
    1, 1, 1, 1: 0.75 / (0.5 / 2) = 3 standard errors, told apart; their plate_share 0.20 in
    both, alike. A set-up run at a radius the other lacks is not paired."""
    from postprocess.resolution_summary import set_up_pairs, set_ups_against, set_ups_markdown
    own = [{"failure_outside": 0.0, "plate_share": 0.0}] * 4
    a = [{"failure_outside": f, "plate_share": 0.2} for f in (0.0, 0.0, 0.0, 1.0)]
    b = [{"failure_outside": 1.0, "plate_share": 0.2}] * 4
    s = set_ups_against({2.5: own, 5.0: own}, {"no_prestress": {2.5: a, 5.0: a}, "neither": {2.5: b}},
                        {"no_prestress": {"prestress": 0.0}, "neither": {"prestress": 0.0, "bar_rows": []}})
    pairs = set_up_pairs(s)
    assert [(r["pair"], r["radius"]) for r in pairs] == [(("no_prestress", "neither"), "2.5")]
    assert pairs[0]["differ"] == {"failure_outside": pytest.approx(3.0)}
    assert "| no_prestress / neither | 2.5 | failure_outside +3.0 |" in set_ups_markdown({"set_ups": s})


@pytest.mark.parametrize("bad, field", [({"set_ups": {"x": {"pre_stress": 0}}}, "set_ups.x.pre_stress"),
                                        ({"set_up_radii": [3.0]}, "set_up_radii"),
                                        ({"set_ups": {"x": {"prestress": -2.0}}}, "prestress")])
def test_a_resolution_set_up_the_specimen_cannot_take_is_refused(tmp_path, bad, field):
    from yade_scripts import resolution
    p = tmp_path / "res.json"
    p.write_text(json.dumps({**json.loads((ROOT / "configs/resolution.json").read_text()), **bad}))
    with pytest.raises(ConfigError) as e:
        resolution.load_config(p)
    assert e.value.field == field


def test_a_synthetic_record_states_every_yes_or_no_as_an_observation(tmp_path):
    """Where a specimen failed or cracked is read like the crack sequence: the value seen (0 or 1,
    misread with probability 0.3^2) and its rms misreading 0.3 as the noise, not a share of a value of 0."""
    from inverse.runs.blind import write_blind_record
    from postprocess.features import INDICATORS
    assert {"bending_first", "plate_cracking", "failure_outside"} == set(INDICATORS)
    ans = {"name": "r", "noise_seed": 5, "noise_rel": 0.02}
    p = write_blind_record(tmp_path, {"plate_cracking": 0.0, "failure_outside": 1.0, "peak_tau": 4.0}, ans, "wc0.6-test", 0.0)
    m = json.loads(p.read_text())["measured"]
    assert m["plate_cracking"]["noise"] == m["failure_outside"]["noise"] == 0.3
    assert m["plate_cracking"]["value"] in (0.0, 1.0) and m["failure_outside"]["value"] in (0.0, 1.0)
    assert m["peak_tau"]["noise"] == pytest.approx(0.08)
    load_record(p)   # a record the loader accepts


def test_effects_the_record_cannot_tell_apart_are_named_beside_the_attributed_one():
    """One regime raised by 3 scatter: e1 and e2 both bring it back exactly (the same loss, weight 0.5
    each), so one is attributed with the other beside it; e4, which moves the other regime only, does
    not explain and is never named."""
    mean = np.array([10.0, 5.0])
    sigs = {"e1": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]]), "e2": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]]),
            "e4": sg.signature([0.0, 1.0], [mean, mean + [0.0, 4.0]])}
    s = np.array([1.0, 1.0])
    d = vd.decide(mean + [3.0, 0.0], s, mean, sigs, vd.default_limits(2, 3))
    assert d["verdict"] == "attributed" and d["effect"] in ("e1", "e2")
    assert d["alike"] == [{"e1": "e2", "e2": "e1"}[d["effect"]]] and d["confidence"] == pytest.approx(0.5)
    lone = vd.decide(mean + [3.0, 0.0], s, mean, {k: sigs[k] for k in ("e1", "e4")}, vd.default_limits(2, 2))
    assert lone["effect"] == "e1" and lone["alike"] == []


def test_a_withheld_set_up_is_the_library_effects_on_its_fields_and_scores_the_verdict():
    """No bars and no prestress is the reinforcement effect (it acts through bar_rows) and the
    prestress effect (its target); a verdict is right when it attributes one, among alike when it
    names one beside another effect, and a record without a gap is missed."""
    lib = effects.library()["effects"]
    truth = dsc.withheld_effects({"bar_rows": [], "prestress": 0.0}, lib)
    assert truth == ["prestress", "reinforcement"] and dsc.withheld_effects({"prestress": 0.0}, lib) == ["prestress"]
    assert dsc.withheld_score({"verdict": "attributed", "effect": "prestress"}, truth) == "right"
    assert dsc.withheld_score({"verdict": "attributed", "effect": "confinement", "alike": ["prestress"]}, truth) == "among alike"
    assert dsc.withheld_score({"verdict": "attributed", "effect": "confinement", "alike": []}, truth) == "wrong"
    assert dsc.withheld_score({"verdict": "no gap"}, truth) == "missed"
    assert dsc.withheld_score({"verdict": "unexplained"}, truth) == "unexplained"


def test_an_effect_needing_a_field_not_named_as_section_dot_field_is_refused(tmp_path):
    """'needs' names a case field as the target does ('specimen.bar_rows'); a bare name is refused."""
    d = json.loads((ROOT / "materials/effects.json").read_text())
    d["effects"]["reinforcement"]["needs"] = "bar_rows"
    p = tmp_path / "effects.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        effects.library(p)
    assert e.value.field == "effects.reinforcement.needs"
