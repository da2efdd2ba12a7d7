"""The confounded validation's draws and scores (no YADE): the truths cover the configured range,
and the scorer counts coverage, top-1 and false attributions as defined."""
import json
import subprocess

import numpy as np
import pytest

from inverse.numbers import attribution as at
from inverse.numbers import signatures as sg
from inverse.numbers import verdicts as vd
from inverse.numbers.confounded_scores import score
from inverse.pages.confounded_tables import power_markdown
from inverse.runs import base_set_power
from inverse.runs import pipeline as pipe
from inverse.runs.confounded import ConfoundedConfig
from inverse.runs.determination_config import DeterminationConfig
from inverse.runs.diagnosis_config import DiagnosisConfig
from inverse.runs.truths import draw_cases
from yade_scripts.cases import ROOT

CONF = ConfoundedConfig.of({k: v for k, v in json.loads((ROOT / "configs/confounded-validation.json").read_text()).items()
                            if not k.startswith("_")})
NAMES = ["tension_softening", "meso_structure", "eccentricity"]


def pipeline(**given):
    """A confounded-validation pipeline built through its constructor from what a test gives
    (the rest empty): no library or tests are built, no run is made."""
    parts = {"cfg": {}, "det_cfg": {}, "diag_cfg": {}, "lib": None, "tests": None, "base": {}, "feats": [], "name": "t", **given}
    for k, kind in (("cfg", ConfoundedConfig), ("det_cfg", DeterminationConfig), ("diag_cfg", DiagnosisConfig)):
        parts[k] = kind.of(parts[k])
    return pipe.Pipeline(**parts)


def test_draws_cover_the_offset_range_and_keep_null_cases_at_the_base_set():
    key = draw_cases(CONF, NAMES, 5, 200)
    kinds = [a["kind"] for a in key]
    assert kinds.count("null") == round(CONF.fractions["null"] * 200)
    assert kinds.count("parameters_only") == round(CONF.fractions["parameters_only"] * 200)
    for a in key:
        if a["kind"] == "null":
            assert all(v == 1.0 for v in a["factors"].values()) and a["effect"] is None
        else:
            for p, v in a["factors"].items():
                lo, hi = CONF.offsets[p]
                assert lo <= v <= hi
        assert (a["effect"] is not None) == (a["kind"] == "effect")
    for p, (lo, hi) in CONF.offsets.items():   # the whole range is drawn, both sides of 1
        v = np.array([a["factors"][p] for a in key if a["kind"] != "null"])
        assert v.min() < lo * 1.05 and v.max() > hi / 1.05
    assert len({a["seed"] for a in key}) == 200
    assert draw_cases(CONF, NAMES, 5, 200) == key   # the seed decides


def test_score_counts_coverage_top1_and_false_attributions():
    f = {"cohesion": 0.8, "friction": 1.2, "ft": 1.0}
    key = [{"name": "a", "kind": "null", "factors": {p: 1.0 for p in f}, "effect": None},
           {"name": "b", "kind": "parameters_only", "factors": f, "effect": None},
           {"name": "c", "kind": "effect", "factors": f, "effect": "eccentricity", "magnitude": 0.8, "revealable": True},
           {"name": "d", "kind": "effect", "factors": f, "effect": "meso_structure", "revealable": False}]
    inside = {p: [0.9 * v, 1.1 * v] for p, v in f.items()}
    res = {"a": {"verdict": "no gap", "effect": None, "factors": {p: 1.0 for p in f},
                 "interval": {p: [0.9, 1.1] for p in f}},
           "b": {"verdict": "attributed", "effect": "eccentricity", "factors": f, "interval": inside},
           "c": {"verdict": "attributed", "effect": "eccentricity", "factors": f, "magnitude_interval": [0.5, 0.7],
                 "interval": {**inside, "ft": [1.2, 1.3]}},
           "d": {"verdict": "no gap", "effect": None, "factors": f, "interval": inside,
                 "revealable_from": {"eccentricity": 0.4, "meso_structure": None}}}
    res["c"]["revealable_from"] = {"eccentricity": 0.6, "meso_structure": None}
    s = score(key, res)
    assert s["power"] == {"eccentricity": {"records": 2, "revealable": 2, "median_from": 0.5},
                          "meso_structure": {"records": 2, "revealable": 0, "median_from": None}}
    assert s["parameter_coverage"] == 11 / 12 and s["cases_all_parameters_covered"] == 0.75
    assert s["top1_accuracy"] == 1.0 and s["revealable_effect_cases"] == 1
    assert s["magnitude_coverage"] == 0.0 and s["magnitude_intervals"] == 1   # u 0.8 outside [0.5, 0.7]
    assert s["null_false_attributions"] == 0 and s["parameter_only_false_attributions"] == 1
    assert s["coverage_by_kind"] == {"effect": {"factors": 6, "statistical": 5 / 6, "widened": 5 / 6},
                                     "null": {"factors": 3, "statistical": 1.0, "widened": 1.0},
                                     "parameters_only": {"factors": 3, "statistical": 1.0, "widened": 1.0}}
    assert s["not_determined"] == {}
    assert s["effect_records"] == 2 and s["effect_misattributed"] == []
    # an effect record the regimes could not reveal, blamed on another effect: not top-1's, still counted
    key.append({"name": "e", "kind": "effect", "factors": f, "effect": "confinement", "magnitude": 0.6, "revealable": False})
    res["e"] = {"verdict": "attributed", "effect": "prestress", "factors": f, "interval": inside}
    s = score(key, res)
    assert s["effect_records"] == 3 and s["effect_misattributed"] == ["e"] and s["revealable_effect_cases"] == 1


def test_seeds_are_pooled_record_by_record_with_exact_binomial_intervals(tmp_path):
    """Two finished seeds (and an unfinished one and a kept-aside folder, both left out): the pooled
    counts are the records' together, not a mean of the seeds' rates; each rate carries its
    Clopper-Pearson interval (2 of 3: 0.094-0.992; 0 of 2: 0-0.842)."""
    from inverse.runs.pooled import pooled
    f = {"cohesion": 0.8, "friction": 1.2, "ft": 1.0}
    inside = {p: [0.9 * v, 1.1 * v] for p, v in f.items()}
    rec = lambda verdict, effect=None, iv=inside, u_iv=None: {"verdict": verdict, "effect": effect, "factors": f, "interval": iv,  # noqa: E731
                                                              "magnitude_interval": u_iv}
    seeds = {"7": ([{"name": "a", "kind": "effect", "factors": f, "effect": "eccentricity", "magnitude": 0.8, "revealable": True},
                    {"name": "b", "kind": "parameters_only", "factors": f, "effect": None}],
                   {"a": rec("attributed", "eccentricity", u_iv=[0.7, 0.9]), "b": rec("no gap")}),
             "8": ([{"name": "c", "kind": "effect", "factors": f, "effect": "prestress", "magnitude": 0.7, "revealable": True},
                    {"name": "d", "kind": "effect", "factors": f, "effect": "prestress", "magnitude": 0.9, "revealable": True},
                    {"name": "e", "kind": "parameters_only", "factors": f, "effect": None}],
                   {"c": rec("unexplained"), "d": rec("attributed", "prestress", u_iv=[0.5, 0.6]),
                    "e": rec("no gap", iv={**inside, "ft": [1.2, 1.3]})}),
             "9": ([], {}), "8.old": ([], {})}
    for name, (key, res) in seeds.items():
        (tmp_path / name / "answers").mkdir(parents=True)
        (tmp_path / name / "answers" / "key.json").write_text(json.dumps(key))
        (tmp_path / name / "results.json").write_text(json.dumps(res))
        if name in ("7", "8", "8.old"):
            (tmp_path / name / "scores.json").write_text(json.dumps({"code": "0123456789abcdef"} if name == "7" else {}))
    p = pooled(tmp_path, log=[])
    assert [s["seed"] for s in p["seeds"]] == [7, 8] and p["cases"] == 5
    (g,) = p["groups"]   # neither states a method version: one group, development
    assert (g["method_version"], g["split"], g["seeds"]) == ("not recorded", "development", [7, 8])
    p["pooled"] = g["pooled"]
    top1, cover, par = (p["pooled"][q] for q in ("top1", "parameter_coverage", "parameter_only_attributed"))
    assert (top1["k"], top1["n"]) == (2, 3) and top1["interval_95"] == pytest.approx([0.0943, 0.9916], abs=1e-4)
    assert (cover["k"], cover["n"]) == (14, 15)
    assert (par["k"], par["n"]) == (0, 2) and par["interval_95"] == pytest.approx([0.0, 0.8419], abs=1e-4)
    assert (p["pooled"]["effect_misattributed"]["k"], p["pooled"]["effect_misattributed"]["n"]) == (0, 3)
    assert (p["pooled"]["magnitude_coverage"]["k"], p["pooled"]["magnitude_coverage"]["n"]) == (1, 2)   # d's 0.9 is outside 0.5-0.6
    md = (tmp_path / "pooled.md").read_text()
    assert "2 of 3 = 0.67 (0.09-0.99)" in md and "| 7 | 0123456 | not recorded | development |" in md
    assert "| 8 | not recorded |" in md
    from materials.errors import ConfigError
    with pytest.raises(ConfigError, match="scores.json"):   # nothing finished yet: said, not an empty table
        pooled(tmp_path / "9", log=[])
    (tmp_path / "8" / "results.json").write_text("{")   # a damaged seed folder: named, not a traceback
    with pytest.raises(ConfigError, match="8/results.json"):
        pooled(tmp_path, log=[])


def test_a_record_the_determination_refused_is_scored_apart_not_as_a_coverage_miss():
    f = {"cohesion": 0.8, "friction": 1.2, "ft": 1.0}
    nan = {p: [float("nan")] * 2 for p in f}
    key = [{"name": "a", "kind": "parameters_only", "factors": f, "effect": None},
           {"name": "b", "kind": "effect", "factors": f, "effect": "confinement", "revealable": False}]
    res = {"a": {"verdict": "no gap", "effect": None, "factors": f, "interval": {p: [0.9 * v, 1.1 * v] for p, v in f.items()}},
           "b": {"verdict": "not determined: record b, field friction.value: ...", "effect": None,
                 "factors": {p: float("nan") for p in f}, "interval": nan, "interval_with_unrevealed": nan}}
    s = score(key, res)
    assert s["parameter_coverage"] == 1.0 and s["cases_all_parameters_covered"] == 1.0
    assert s["not_determined"] == {"effect": ["b"]} and s["coverage_by_kind"].keys() == {"parameters_only"}


def test_a_factor_held_for_a_target_out_of_reach_is_listed_apart_not_counted_as_covered():
    f = {"cohesion": 0.8, "friction": 1.2, "ft": 1.0}
    bounds = {p: [0.5, 2.0] for p in f}   # a held factor's interval: it covers any truth inside the bounds
    key = [{"name": "a", "kind": "effect", "factors": f, "effect": "confinement", "revealable": False}]
    res = {"a": {"verdict": "unexplained", "effect": None, "factors": {**f, "friction": 1.0}, "targets_held": {"mu": "friction"},
                 "interval": {**bounds, "cohesion": [0.85, 0.95]}, "interval_with_unrevealed": {**bounds, "cohesion": [0.85, 0.95]}}}
    s = score(key, res)
    assert s["factors_held"] == ["a friction"]
    assert s["parameter_coverage"] == 0.5 and s["cases_all_parameters_covered"] == 0.0   # cohesion missed, ft covered
    assert s["coverage_by_kind"]["effect"]["factors"] == 2
    assert np.isclose(s["median_log_width_with_unrevealed"], np.median([np.log(0.95 / 0.85), np.log(4.0)]))
    assert s["median_abs_log_error"]["friction"] is None and s["median_abs_log_error"]["ft"] == 0.0


def test_an_effects_change_of_the_targets_is_a_ratio_of_means_with_its_paired_spread():
    """A friction series flattened below 0 (confinement at u = 1: mu -0.026, -0.020, -0.187,
    -0.016 against 0.839, 0.787, 0.681, 0.694) keeps its sign in the ratio; the log change only
    approximates it to first order where the ratio is not positive."""
    from inverse.numbers.confounding import effect_on_targets, log_ratio
    without = {"peak_tau": [4.0, 4.4], "mu": [0.8, 0.7], "ft": [2.0, 2.0]}
    R, sd = effect_on_targets({"peak_tau": [6.0, 6.6], "mu": [-0.05, 0.01], "ft": [2.0, 2.0]}, without)
    assert R == pytest.approx([1.5, -0.02 / 0.75, 1.0])
    assert sd == pytest.approx([np.std([2.0, 2.2], ddof=1), np.std([-0.85, -0.69], ddof=1), 0.0])
    assert log_ratio(R) == pytest.approx([np.log(1.5), -0.02 / 0.75 - 1.0, 0.0])


def test_a_truth_of_n_specimens_keeps_its_drawn_seed_first_and_adds_distinct_ones():
    from inverse.runs.truths import truth_seeds
    a = {"seed": 123456, "noise_seed": 99}
    assert truth_seeds(a, 1) == [123456]   # a record of one specimen is the one drawn
    three = truth_seeds(a, 3)
    assert three[0] == 123456 and len(set(three)) == 3 and truth_seeds(a, 3) == three
    assert truth_seeds(a, 5)[:3] == three   # more specimens add seeds, they do not redraw them


def test_the_power_paragraph_states_the_rules_top1_beside_its_ceiling():
    em = {"null_cases": 100, "null_attributed": 2, "revealable": 327, "top1": 0.743, "top1_ceiling": 0.823,
          "withheld_unexplained": 0.612, "magnitude_coverage": 0.934}
    s = {"power_at_base_set": {"noise_rel": 0.02, "specimens": {"1": {"from_magnitude": {"e1": 0.46, "e2": None},
                                                                      "emulated": em}}}}
    text = "\n".join(power_markdown(s))
    assert "top-1 0.74 over 327 revealable, against a ceiling of 0.82" in text
    assert "| e1 | 0.46 |" in text and "| e2 | - |" in text
    assert "a library without their effect: 'unexplained' in 0.61" in text
    assert "true magnitude is inside its 95 % interval: 0.93" in text
    old = {**em}
    del old["top1_ceiling"], old["withheld_unexplained"], old["magnitude_coverage"]   # a folder written before they existed still renders
    s["power_at_base_set"]["specimens"]["1"]["emulated"] = old
    assert "against a ceiling of -" in "\n".join(power_markdown(s))


def _stub_pipeline(sigs, mean, sd, J_q, S_q, b_spread=0.1, prior_sd=0.3):
    """A Pipeline on a two-regime library stub (a, b; four paired seeds), the base set's targets all
    1, J_f 0, factors bounded to [0.05, 5]: what diagnose reads, no simulation."""

    class Library:
        base_seeds = [1, 2, 3, 4]
        case_of = staticmethod(lambda mat, seed, series: [seed])
        run = staticmethod(lambda runs, label: None)
        features_of = staticmethod(lambda run: {"a": 10.0 + 0.1 * (run[0] - 2.5), "b": 5.0 + b_spread * (run[0] - 2.5)})
        model = staticmethod(lambda feats: (mean, sd, sigs))
        limits = staticmethod(lambda feats, noise, n: vd.default_limits(len(feats), len(sigs)))

    return pipeline(base={"cohesion": 5.4, "friction": 0.43, "ft": 2.65}, lib=Library(), feats=["a", "b"],
                    J_f=np.zeros((2, 3)), J_q=J_q, diag_cfg={"sensitivity": {"magnitudes": [1.0]}},
                    det_cfg={"bounds": [0.05, 5.0], "tolerance": {"peak_tau": 0.05, "mu": 0.05, "ft": 0.05}},  # determine.json
                    S_q=S_q, cfg={"effect_magnitudes": [1.0], "factor_prior_sd": prior_sd, "confirm_hypotheses": 0,
                                  "confirm_refinements": 0},
                    base_macro={q: [1.0] for q in ("peak_tau", "mu", "ft")})


def test_a_record_without_one_regime_is_diagnosed_on_the_others():
    """A synthetic record leaves out a regime its truth run did not have (no crack before the peak,
    no pre-peak height): the pipeline compares the rest instead of failing on the missing name."""
    mean, sd = np.array([10.0, 5.0]), np.array([0.1, 0.1])
    sigs = {"moves_a": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]]),
            "moves_b": sg.signature([0.0, 1.0], [mean, mean + [0.0, 4.0]])}
    pl = _stub_pipeline(sigs, mean, sd, np.eye(3), {e: [(0.0, np.ones(3), np.zeros(3)), (1.0, np.ones(3), np.zeros(3))] for e in sigs},
                        b_spread=0.0)
    r = {"logk": np.zeros(3), "sim": {q: {"mean": 1.0} for q in ("peak_tau", "mu", "ft")}, "sd_q": [0.05] * 3, "held": {}}
    d, _, _ = pl.diagnose({"name": "r", "values": {"a": 12.0}, "noise": {}}, r, np.ones(3))
    assert d["verdict"] == "attributed" and d["effect"] == "moves_a" and d["magnitude"] == pytest.approx(0.5, abs=0.05)


def test_a_regime_from_fewer_specimens_than_the_record_scatters_as_their_mean():
    """A record of 3 specimens whose regime b came from 1 (a band the others did not form): the
    diagnosis reads b's scatter as one specimen's, a's as three's (the model's mean of 4 runs in both)."""
    mean, sd = np.array([10.0, 5.0]), np.array([0.1, 0.1])
    sigs = {"moves_a": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]])}
    pl = _stub_pipeline(sigs, mean, sd, np.eye(3), {"moves_a": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.ones(3), np.zeros(3))]},
                        b_spread=0.0)
    r = {"logk": np.zeros(3), "sim": {q: {"mean": 1.0} for q in ("peak_tau", "mu", "ft")}, "sd_q": [0.05] * 3, "held": {}}
    rec = {"name": "r", "values": {"a": 10.0, "b": 5.0}, "noise": {}, "specimens": 3}
    all3 = pl.diagnose(rec, r, np.ones(3))[0]["scatter"]
    one_b = pl.diagnose({**rec, "specimens_of": {"b": 1}}, r, np.ones(3))[0]["scatter"]
    assert one_b[0] == pytest.approx(all3[0]) and one_b[2:] == pytest.approx(all3[2:])
    assert one_b[1] / all3[1] == pytest.approx(np.sqrt((1 + 1 / 4) / (1 / 3 + 1 / 4)))


def _no_gap_record(monkeypatch, J_q, sd_logq, dof, band, out_of_reach=False, **search):
    """run_record on a stub whose search stops at the base set (targets all 1; with a target out of
    reach if out_of_reach) and whose regimes show no gap, each effect's shift of the factors the log
    band (lo, hi). -> (its result, the unexplained flags unrevealed_band was called with)."""
    from inverse.numbers import confounding as cf
    from inverse.numbers import determination as det
    sim = {q: {"mean": 1.0} for q in det.QUANTITIES}
    monkeypatch.setattr(pipe.experiments, "targets_of", lambda rec: ({q: 1.0 for q in det.QUANTITIES}, {q: 0.01 for q in det.QUANTITIES}))
    monkeypatch.setattr(pipe.detr, "search", lambda *a, **k: {
        "logk": np.zeros(3), "sim": sim, "sd_logq": sd_logq, "dof": dof, "unmet": ["mu"] if out_of_reach else [],
        "within": not out_of_reach, "out_of_reach": out_of_reach, "held": {}, "history": [], **search})
    pl = pipeline(J_q=J_q, det_cfg={"bounds": [0.01, 100.0]})   # wide: the interval is not cut at a bound here
    model = cf.bounded_model([], np.zeros((0, 3)), J_q, np.zeros(3), np.ones(3), np.zeros(3), sd_logq, pl.det_cfg.bounds)
    pl.diagnose = lambda rec, *a: ({"verdict": "no gap", "effect": None, "magnitude": None, "confidence": 0.0, "gaps": [],
                                    "limits": {}, "baseline_mean": [], "scatter": [], "features": []}, {}, model)
    called = []
    pl.unrevealed_band = lambda verdict, sigs, model, unexplained=False: called.append(unexplained) or band
    r, _ = pl.run_record({"name": "r", "specimens": 3})
    return r, called


def test_the_interval_of_a_record_goes_through_the_jacobian_that_made_its_step(monkeypatch):
    """The record's factors are the search's point moved onto its targets through the base set's
    J_q; their interval is the targets' scatter through that same J_q, not the search's own
    (Broyden-updated) one, whose sensitivities can be far larger than J_q's (record 13-01: friction
    [0.263, 0.545] through the search's J, the truth 1.076; [0.069, 2.065] through J_q)."""
    from inverse.numbers import determination as det
    sd_logq, dof = [0.03, 0.15, 0.02], 3
    J_q = np.array([[0.8, 0.1, 0.2], [0.2, 0.3, -0.4], [0.0, 0.0, 1.0]])   # mu barely follows the friction factor
    J_search = np.array([[0.8, 0.1, 0.2], [0.2, 1.5, -0.4], [0.0, 0.0, 1.0]])
    lo_s, hi_s, _ = det.intervals(J_search, np.zeros(3), sd_logq, dof)
    r, _ = _no_gap_record(monkeypatch, J_q, sd_logq, dof, (np.zeros(3), np.zeros(3)), lo=lo_s, hi=hi_s)
    lo, hi, _ = det.intervals(J_q, np.zeros(3), sd_logq, dof)
    for j, p in enumerate(det.PARAMETERS):
        assert r["interval"][p] == pytest.approx([lo[j], hi[j]])
    assert r["interval"]["friction"][1] > 2 * hi_s[1]   # the search's J would have made it far too narrow


def test_an_unexplained_record_gives_its_factors_the_interval_over_every_effect(monkeypatch):
    """A record whose slope is out of reach and whose regimes show no gap is 'unexplained': some
    effect is in its targets, so its factors' interval is the one widened by every effect's shift
    (here +-0.5 in log), not the one conditional on no effect; a record that is met stays 'no gap'
    with the conditional interval."""
    from inverse.numbers import determination as det
    sd_logq, dof, J_q = [0.03, 0.15, 0.02], 3, np.eye(3)
    lo, hi, _ = det.intervals(J_q, np.zeros(3), sd_logq, dof)
    for out_of_reach, verdict in ((False, "no gap"), (True, "unexplained")):
        r, called = _no_gap_record(monkeypatch, J_q, sd_logq, dof, (np.full(3, -0.5), np.full(3, 0.5)), out_of_reach)
        assert r["verdict"] == verdict and called == [out_of_reach]
        for j, p in enumerate(det.PARAMETERS):
            assert r["interval_with_unrevealed"][p] == pytest.approx([lo[j] * np.exp(-0.5), hi[j] * np.exp(0.5)])
            assert r["interval"][p] == pytest.approx(r["interval_with_unrevealed"][p] if out_of_reach else [lo[j], hi[j]])


def _attributed_record(monkeypatch, confirmation=()):
    """run_record on a stub whose diagnosis attributes effect e at u 0.5 (interval [0.3, 0.7]; the
    effect's change of the log targets S u, J_q fixed) with these confirmation rows. -> (the
    record's result, u -> the emulated log factors, their interval half-widths)."""
    from inverse.numbers import confounding as cf
    from inverse.numbers import determination as det
    sd_logq, dof = [0.03, 0.05, 0.02], 3
    J_q = np.array([[0.8, 0.1, 0.2], [0.2, 0.3, -0.4], [0.0, 0.0, 1.0]])
    S = np.array([-0.3, -2.0, 0.0])   # the effect's change of the log targets at u = 1
    sim = {q: {"mean": 1.0} for q in det.QUANTITIES}
    monkeypatch.setattr(pipe.experiments, "targets_of", lambda rec: ({q: 1.0 for q in det.QUANTITIES}, {q: 0.01 for q in det.QUANTITIES}))
    monkeypatch.setattr(pipe.detr, "search", lambda *a, **k: {
        "logk": np.zeros(3), "sim": sim, "sd_logq": sd_logq, "dof": dof, "unmet": [],
        "within": True, "out_of_reach": False, "held": {}, "history": []})
    pl = pipeline(J_q=J_q, det_cfg={"bounds": [1e-4, 1e4]},   # wide: no factor here is held at a bound
                  S_q={"e": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.exp(S), np.zeros(3))]})
    model = cf.bounded_model([], np.zeros((0, 3)), J_q, np.zeros(3), np.ones(3), np.zeros(3), sd_logq, pl.det_cfg.bounds)
    pl.diagnose = lambda rec, *a: ({"verdict": "attributed", "effect": "e", "magnitude": 0.5, "magnitude_interval": (0.3, 0.7),
                                    "confidence": 1.0, "gaps": ["a"], "limits": {}, "baseline_mean": [], "scatter": [],
                                    "features": ["a"], "confirmation": list(confirmation)}, {}, model)
    pl.unrevealed_band = lambda verdict, sigs, model, unexplained=False: (np.zeros(3), np.zeros(3))
    r, _ = pl.run_record({"name": "r", "specimens": 3})
    _, _, sd = det.intervals(J_q, np.zeros(3), sd_logq, dof)
    return r, lambda u: -np.linalg.solve(J_q, u * S), 3.182446 * sd   # Student's 97.5 % quantile, 3 dof


def test_an_attributed_records_interval_carries_the_uncertainty_of_its_magnitude(monkeypatch):
    """An effect attributed at u 0.5 with a magnitude interval [0.3, 0.7]: the factors are solved with
    its change of the targets at 0.5 taken out, and their interval reaches the factors solved at
    either end, widened by the targets' scatter (record 13-04: plate friction found at 0.93, true
    0.99, where mu's log change is 2 per unit magnitude)."""
    from inverse.numbers import determination as det
    r, at, half = _attributed_record(monkeypatch)   # the ratio log-linear in u between positive ones
    for j, p in enumerate(det.PARAMETERS):
        assert r["factors"][p] == pytest.approx(np.exp(at(0.5)[j]))
        ends = sorted([at(0.3)[j], at(0.7)[j]])
        assert r["interval"][p] == pytest.approx([np.exp(ends[0] - half[j]), np.exp(ends[1] + half[j])], rel=1e-6)
    assert np.log(r["interval"]["friction"][1] / r["interval"]["friction"][0]) > 2 * half[1] + 1.0   # the magnitude's share


def test_an_attributed_effect_simulated_gives_the_factors_its_target_checks_settled_on(monkeypatch):
    """The same record, with the attributed effect simulated at u 0.4 and its target checks settled on
    log factors k_s = (0.3, -0.5, 0.1): the record's factors (at u 0.5) and their interval (over u
    in [0.3, 0.7]) follow the secant from the determination's factors at u = 0 (here 0) to k_s,
    k_s u / 0.4, not the emulation's curve; a simulated other effect changes nothing."""
    from inverse.numbers import determination as det
    k_s = np.array([0.3, -0.5, 0.1])
    row = {"effect": "e", "magnitude": 0.4, "factors": dict(zip(det.PARAMETERS, np.exp(k_s)))}
    plain, at, half = _attributed_record(monkeypatch, [{**row, "effect": "other"}])
    r, _, _ = _attributed_record(monkeypatch, [row, {**row, "effect": "other", "factors": dict(zip(det.PARAMETERS, [9.0] * 3))}])
    for j, p in enumerate(det.PARAMETERS):
        assert plain["factors"][p] == pytest.approx(np.exp(at(0.5)[j]))
        assert r["factors"][p] == pytest.approx(np.exp(k_s[j] * 0.5 / 0.4))
        ends = sorted([k_s[j] * 0.3 / 0.4, k_s[j] * 0.7 / 0.4])
        assert r["interval"][p] == pytest.approx([np.exp(ends[0] - half[j]), np.exp(ends[1] + half[j])], rel=1e-6)


def test_an_unexplained_record_widens_its_factors_by_every_effect_at_every_magnitude():
    """Effect e moves regime a by 10 u (a gap from u = 0.3 at scatter 1) and log peak by 0.5 u, so a
    truth with it has log k_cohesion shifted by -0.5 u. In a record with no gap, e can only sit below
    u 0.3 (shift >= -0.15); in an unexplained record a gap shows that no effect fits, so e at any
    magnitude may be in the factors (down to -0.5)."""
    pl = pipeline(feats=["a"], S_q={"e": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.exp([0.5, 0.0, 0.0]), np.zeros(3))]})
    sigs = {"e": sg.signature([0.0, 1.0], [np.zeros(1), np.array([10.0])])}
    model = lambda R, S_f: (None, None, -np.log(R))   # noqa: E731  J_q = 1: the factors absorb the targets' change
    verdict = {"effect": None, "baseline_mean": [0.0], "scatter": [1.0], "limits": vd.default_limits(1, 1)}
    u0 = vd.revealable_from(sigs["e"], np.zeros(1), np.ones(1), verdict["limits"])
    lo, hi = pl.unrevealed_band(verdict, sigs, model)
    assert 0.2 < u0 < 0.4 and lo[0] == pytest.approx(-0.5 * u0, abs=0.03) and hi[0] == 0.0
    lo, hi = pl.unrevealed_band(verdict, sigs, model, unexplained=True)
    assert lo[0] == pytest.approx(-0.5) and list(lo[1:]) == [0.0, 0.0]


def test_an_interval_stops_at_the_determinations_bounds():
    """A factor the record does not determine (record 14-02: a friction slope of 0.04, its friction
    interval through J_q [1e-10, 4.6e9]) is reported over the range the search covers, the bounds."""
    from inverse.numbers.confounding import within_bounds
    iv = within_bounds(np.log([0.5, 1e-10, 1.1]), np.log([2.0, 4.6e9, 30.0]), [0.05, 5.0])
    want = {"cohesion": [0.5, 2.0], "friction": [0.05, 5.0], "ft": [1.1, 5.0]}
    assert set(iv) == set(want) and all(iv[p] == pytest.approx(want[p]) for p in want)


def test_an_effects_ratio_is_log_linear_between_positive_magnitudes_and_linear_through_a_negative_one():
    """Prestress's friction slope (ratios 0.56 at u 0.5, 0.062 at 1) and confinement's (0.109 at
    0.5, -0.083 at 1): between 0.5 and 1 at 0.75 the first is sqrt(0.56 * 0.062), the second the mean."""
    one, zero = np.ones(3), np.zeros(3)
    pl = pipeline(S_q={"prestress": [(0.0, one, zero), (0.5, np.array([1.0, 0.56, 1.0]), zero + 0.1),
                                     (1.0, np.array([1.0, 0.062, 1.0]), zero + 0.3)],
                       "confinement": [(0.0, one, zero), (1.0, np.array([1.0, -0.083, 1.0]), zero),
                                       (0.5, np.array([1.0, 0.109, 1.0]), zero)]})
    R, sd = pl.s_q("prestress", 0.75)
    assert R[1] == pytest.approx(np.sqrt(0.56 * 0.062)) and sd == pytest.approx(zero + 0.2)
    assert pl.s_q("prestress", 0.25)[0][1] == pytest.approx(np.sqrt(0.56))
    assert pl.s_q("confinement", 0.75)[0][1] == pytest.approx(0.013)
    assert pl.s_q("confinement", 0.0)[0] == pytest.approx(one) and pl.s_q("prestress", 1.0)[0][1] == pytest.approx(0.062)


def test_an_effects_ratio_is_read_where_the_tests_specimen_realizes_its_magnitude():
    """Eccentricity's targets measured at u 0.5, 0.75, 0.875 and 1 on 5 mm disks, where 0.875 and 1
    are one geometry and u 0.77 is that of 0.75 (effects.realized_magnitude): the ratio at 0.77 is
    the one at 0.75, at 0.9 the mean of 0.875's and 1's, and the prior's nodes carry the steps."""
    from inverse.runs import effects
    d = json.loads((ROOT / "configs" / "specimen.json").read_text())
    spec = {**{k: v for k, v in d.items() if not k.startswith("_")}, "radius": 5.0}
    r = effects.realized_magnitude("eccentricity", spec)
    one, zero = np.ones(3), np.zeros(3)
    pl = pipeline(realized={"eccentricity": ([], r)},
                  S_q={"eccentricity": [(0.0, one, zero), (0.5, np.array([1.27, 0.67, 1.0]), zero),
                                        (0.75, np.array([1.35, 0.94, 1.0]), zero),
                                        (0.875, np.array([1.5, 1.0, 1.0]), zero + 0.2),
                                        (1.0, np.array([1.6, 1.1, 1.0]), zero + 0.4)]})
    assert pl.s_q("eccentricity", 0.77)[0] == pytest.approx([1.35, 0.94, 1.0])
    R, sd = pl.s_q("eccentricity", 0.9)
    assert R == pytest.approx([1.55, 1.05, 1.0]) and sd == pytest.approx(zero + 0.3)
    assert set(r.knots) <= set(pl.q_nodes("eccentricity")) and 0.875 in pl.q_nodes("eccentricity")
    assert pl.s_q("eccentricity", 0.74)[0][0] < 1.35   # the step before 0.75 (at 0.7436) is not yet taken


def test_a_friction_slope_beyond_any_factor_is_a_gap_that_the_effect_flattening_it_explains():
    """The record's regimes are the model's, its friction slope 0.05 against a model whose lowest,
    friction factor at its bound 0.05, is e^(0.3 log 0.05) = 0.41: a gap in the target itself, named
    'mu', and attributed to the effect that takes the slope to 0.1 of its value (not to the one that
    moves a regime)."""
    mean, sd = np.array([10.0, 5.0]), np.array([0.1, 0.1])
    sigs = {"moves_a": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]]), "flattens": sg.signature([0.0, 1.0], [mean, mean])}

    pl = _stub_pipeline(sigs, mean, sd, np.diag([1.0, 0.3, 1.0]),
                        {"moves_a": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.ones(3), np.zeros(3))],
                         "flattens": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.array([1.0, 0.1, 1.0]), np.zeros(3))]})
    r = {"logk": np.array([0.0, np.log(0.05), 0.0]), "sim": {"peak_tau": {"mean": 1.0}, "mu": {"mean": 0.05 ** 0.3},
                                                            "ft": {"mean": 1.0}}, "sd_q": [0.02, 0.02, 0.02], "held": {"mu": "friction"}}   # as the search leaves it out
    rec = {"name": "r", "values": {"a": 10.0, "b": 5.0}, "noise": {}}
    d, _, _ = pl.diagnose(rec, r, np.array([1.0, 0.05, 1.0]))
    assert d["verdict"] == "attributed" and d["effect"] == "flattens" and "mu" in d["gaps"]
    z_mu = (0.05 - d["baseline_mean"][3]) / d["scatter"][3]
    assert z_mu == pytest.approx((0.05 - 0.05 ** 0.3) / 0.02, rel=1e-3)
    # 0.1^u e^(0.3 k_friction) = 0.05 with k_friction inside the bounds (e^(0.3 k) in [0.41, 1.62]) needs u >= 0.92
    assert 0.9 <= d["magnitude"] <= 1.0


def test_a_friction_slope_of_0_inside_the_scatter_is_a_gap_only_an_effect_moving_it_explains():
    """Record 15-04's case: a slope of 0 (below every simulated one) against a model's 1 whose seed
    scatter 0.4 puts it at z -2.5, inside the limit; the regimes are the model's. It is a gap in the
    slope, attributed to the effect that flattens it, not to one that leaves it (whose fit at u 0
    keeps z -2.5 there). A slope of 0.05, as far inside, is no gap: only <= 0 is beyond the model."""
    mean, sd = np.array([10.0, 5.0]), np.array([0.1, 0.1])
    sigs = {"moves_a": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]]), "flattens": sg.signature([0.0, 1.0], [mean, mean])}
    pl = _stub_pipeline(sigs, mean, sd, np.diag([1.0, 0.3, 1.0]),
                        {"moves_a": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.ones(3), np.zeros(3))],
                         "flattens": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.array([1.0, 0.0, 1.0]), np.zeros(3))]})
    r = {"logk": np.zeros(3), "sim": {q: {"mean": 1.0} for q in ("peak_tau", "mu", "ft")}, "sd_q": [0.02, 0.4, 0.02],
         "held": {"mu": "friction"}}   # as the search leaves a slope <= 0 out
    rec = {"name": "r", "values": {"a": 10.0, "b": 5.0}, "noise": {}}
    d, _, _ = pl.diagnose(rec, r, np.array([1.0, 0.0, 1.0]))
    assert (0.0 - d["baseline_mean"][3]) / d["scatter"][3] == pytest.approx(-2.5)
    assert d["verdict"] == "attributed" and d["effect"] == "flattens" and d["gaps"] == ["mu"] and d["known_gaps"] == ["mu"]
    assert d["magnitude"] > 0.5
    assert not next(h for h in d["ranking"] if h["effect"] == "moves_a")["explains"]
    assert pl.diagnose(rec, r, np.array([1.0, 0.05, 1.0]))[0]["verdict"] == "no gap"


def test_of_two_effects_that_explain_alike_the_one_needing_factors_near_the_base_set_is_attributed():
    """Two effects move regime a alike (+4 and +4.1 at u = 1; the record's a is 12.05); the first
    also moves b by 0.05, a small misfit, and leaves the targets alone; the second halves the friction
    slope at u = 1, so the record (targets at the base set's) needs a friction factor of 0.5^-u with it,
    e^0.35 near u 0.5: penalty (0.35 / 0.3)^2 = 1.3 under a prior sd of 0.3. With that prior the
    first is attributed; with a prior sd of 5 (penalty 0.005) the second, by its better fit. Either
    way the verdict is an attribution."""
    mean, sd = np.array([10.0, 5.0]), np.array([0.1, 0.1])
    sigs = {"keeps": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.05]]),
            "halves_mu": sg.signature([0.0, 1.0], [mean, mean + [4.1, 0.0]])}

    def verdict(prior_sd):
        pl = _stub_pipeline(sigs, mean, sd, np.eye(3),
                            {"keeps": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.ones(3), np.zeros(3))],
                             "halves_mu": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.array([1.0, 0.5, 1.0]), np.zeros(3))]},
                            prior_sd=prior_sd)
        r = {"logk": np.zeros(3), "sim": {q: {"mean": 1.0} for q in ("peak_tau", "mu", "ft")}, "sd_q": [0.02] * 3, "held": {}}
        return pl.diagnose({"name": "r", "values": {"a": 12.05, "b": 5.0}, "noise": {}}, r, np.ones(3))[0]
    near, flat = verdict(0.3), verdict(5.0)
    assert near["verdict"] == flat["verdict"] == "attributed"
    assert near["effect"] == "keeps" and flat["effect"] == "halves_mu"
    assert near["magnitude"] == pytest.approx(2.05 / 4.0, abs=0.02)
    w = {r["effect"]: r["loss"] for r in near["ranking"]}
    assert w["halves_mu"] - w["keeps"] == pytest.approx((np.log(2 ** 0.5) / 0.3) ** 2, abs=0.4)


def _simulating_pipeline(sigs, a_simulated, ran, confirm):
    """The two-regime stub whose effects, simulated, give regime a the value a_simulated[effect]
    (b stays 5.0), logging what runs in `ran`."""
    mean, sd = np.array([10.0, 5.0]), np.array([0.1, 0.1])
    flat = [(0.0, np.ones(3), np.zeros(3)), (1.0, np.ones(3), np.zeros(3))]
    pl = _stub_pipeline(sigs, mean, sd, np.eye(3), {e: flat for e in sigs}, b_spread=0.0)
    pl.cfg = pl.cfg.replace(confirm_hypotheses=confirm)
    pl.lib.add_effect = lambda run, e, u: [(run[0], e)]
    base_features = pl.lib.features_of
    pl.lib.features_of = lambda run: {"a": a_simulated[run[0][1]], "b": 5.0} if isinstance(run[0], tuple) else base_features(run)
    pl.lib.run = lambda runs, label: ran.extend(r[0][1] for r in runs if isinstance(r[0], tuple))

    class Tests:
        @staticmethod
        def run(mats, label, effect):
            ran.append(f"targets {effect[0]}")
            return [{q: [1.0] * 4 for q in ("peak_tau", "mu", "ft")}]
    pl.tests = Tests()
    return pl


def _verdict(pl, a):
    r = {"logk": np.zeros(3), "sim": {q: {"mean": 1.0} for q in ("peak_tau", "mu", "ft")}, "sd_q": [0.02] * 3, "held": {}}
    return pl.diagnose({"name": "r", "values": {"a": a, "b": 5.0}, "noise": {}}, r, np.ones(3))[0]


def test_the_choice_among_explaining_effects_is_made_on_their_simulations():
    """Two effects explain a record (regime a at 12.05): the emulation fits 'emulated' better (+4.1
    at u = 1 against +4.0 and a small miss of b). Simulated at their fitted magnitudes, 'emulated'
    gives a = 11.0 (its change at these factors is not the base set's) and 'simulated' gives the
    record's 12.05: with confirm_hypotheses 2 'simulated' is attributed, each hypothesis run on the
    library's seeds and the determination's targets once; with 0 the emulation's choice stands and
    nothing is simulated; a record without a gap is never simulated. The verdict is an attribution
    either way."""
    mean = np.array([10.0, 5.0])
    sigs = {"simulated": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.05]]),
            "emulated": sg.signature([0.0, 1.0], [mean, mean + [4.1, 0.0]])}
    with_effect, ran = {"simulated": 12.05, "emulated": 11.0}, []
    one = _verdict(_simulating_pipeline(sigs, with_effect, ran, 0), 12.05)
    assert one["verdict"] == "attributed" and one["effect"] == "emulated" and ran == []
    two = _verdict(_simulating_pipeline(sigs, with_effect, ran, 2), 12.05)
    assert two["verdict"] == "attributed" and two["effect"] == "simulated" and two["emulated_choice"] == "emulated"
    assert sorted(ran) == sorted(["simulated"] * 4 + ["emulated"] * 4 + ["targets simulated", "targets emulated"])
    rows = {h["effect"]: h for h in two["confirmation"]}
    # at the simulated point itself the loss is the simulation's misfit
    assert rows["emulated"]["simulated_loss"] - rows["simulated"]["simulated_loss"] == pytest.approx(
        at.t_nll((12.05 - 11.0) / two["scatter"][0]), abs=0.1)
    assert rows["simulated"]["loss"] < rows["emulated"]["loss"]
    assert two["magnitude"] == pytest.approx(2.05 / 4.0, abs=0.02)
    # the confidence: the attributed one's Akaike weight among the explaining simulated ones ('emulated',
    # corrected through its 11.0 at u 0.5, refits near u 1 and still explains: about an even weight)
    losses = np.array(sorted(h["loss"] for h in two["confirmation"] if h["explains"]))
    w = np.exp(-0.5 * (losses - losses[0]))
    assert len(losses) == 2 and two["confidence"] == pytest.approx(w[0] / w.sum())
    assert rows["emulated"]["corrected_magnitude"] > 0.9
    ran.clear()
    assert _verdict(_simulating_pipeline(sigs, with_effect, ran, 2), 10.0)["verdict"] == "no gap" and ran == []


def test_the_explaining_effects_are_simulated_before_a_better_fitting_one_that_does_not_explain(monkeypatch):
    """Record 14-00 (truth prestress) ranked eccentricity first by the emulated loss (14.22) though it
    did not explain (largest z 3.31), then confinement and prestress (14.40 and 15.97, both
    explaining). Here 'fits' explains regime a = 12.05 and 'misses' (moving b only) cannot; its
    loss made the lowest, one hypothesis simulated is 'fits', and two simulate both."""
    mean = np.array([10.0, 5.0])
    sigs = {"fits": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]]),
            "misses": sg.signature([0.0, 1.0], [mean, mean + [0.0, 4.0]])}
    decide = vd.decide

    def misses_made_best(*a, **k):
        d = decide(*a, **k)
        best = min(h["loss"] for h in d["ranking"])
        for h in d["ranking"]:
            if h["effect"] == "misses":
                assert not h["explains"]
                h["loss"] = best - 5.0
        return d
    monkeypatch.setattr(pipe.vd, "decide", misses_made_best)
    for n, simulated in ((1, ["fits"]), (2, ["fits", "misses"])):
        ran = []
        d = _verdict(_simulating_pipeline(sigs, {"fits": 12.05, "misses": 10.0}, ran, n), 12.05)
        assert [h["effect"] for h in d["confirmation"]] == simulated
        assert d["verdict"] == "attributed" and d["effect"] == "fits"


def test_an_effect_the_emulation_keeps_from_explaining_is_attributed_once_its_simulation_shows_it_does():
    """The record's a is 12.05 (baseline 10). Emulated, 'true' moves a by only +1 at u = 1, so it
    cannot explain and the record is 'unexplained' without simulations; simulated at its fitted
    magnitude (1.0) it gives a = 14.0, so its signature corrected through that point is +4 u and the
    refit finds u = 2.05 / 4. 'false' explains by its emulation (+4.1 at u = 1, fitted at 0.5) but
    simulated there moves a by 0.5 only: corrected, +1 u, it reaches 11 at most and no longer explains. So with 2 hypotheses simulated 'true' is
    attributed near u 0.51; with 'false' alone in the library the record is 'unexplained'."""
    mean = np.array([10.0, 5.0])
    true = sg.signature([0.0, 1.0], [mean, mean + [1.0, 0.0]])
    false = sg.signature([0.0, 1.0], [mean, mean + [4.1, 0.0]])
    with_effect, ran = {"true": 14.0, "false": 10.5}, []
    assert _verdict(_simulating_pipeline({"true": true}, with_effect, ran, 0), 12.05)["verdict"] == "unexplained"
    d = _verdict(_simulating_pipeline({"true": true, "false": false}, with_effect, ran, 2), 12.05)
    assert d["emulated_choice"] == "false" and d["verdict"] == "attributed" and d["effect"] == "true"
    # the effects named beside it are those the simulated check found explaining, not the emulation's
    assert set(d["alike"]) <= {h["effect"] for h in d["confirmation"] if h["explains"]} - {"true"}
    assert d["magnitude"] == pytest.approx(2.05 / 4.0, abs=0.02)
    lo, hi = d["magnitude_interval"]
    assert lo < 2.05 / 4.0 < hi < 0.7
    only_false = _verdict(_simulating_pipeline({"false": false}, with_effect, ran, 2), 12.05)
    assert only_false["emulated_verdict"] == "attributed" and only_false["verdict"] == "unexplained"
    assert only_false["effect"] is None and not only_false["confirmation"][0]["explains"]


def test_a_hypothesis_whose_factors_the_emulation_gets_wrong_is_judged_at_the_factors_its_target_checks_settle_on():
    """An effect subtracts 0.6 u from the friction slope (the base set's 1 to 0.4 at u = 1, a ratio
    of 0.4 to the emulation), adds 0.5 u times the friction factor to the peak (a boost through
    friction, as confinement's) and moves regime a by +4 u. The record: cohesion and friction
    factors 0.8 with the effect at 1, so peak 1.2, slope 0.2, a = 14. The emulation meets them with
    cohesion 1.2 / 1.5 = 0.8 and friction 0.2 / 0.4 = 0.5, where the simulated slope is
    0.5 - 0.6 = -0.1, 15 sd off, and the peak 1.05: without a refinement the record is
    'unexplained'. Stepped on the checks' targets (the effect's change of them a shift, linear in
    the log factors through the base set and each check), the factors reach the truth's within a
    few checks, the regimes are simulated there and the effect is attributed at u 1."""
    mean = np.array([10.0, 5.0])
    sig = {"subtracts": sg.signature([0.0, 1.0], [mean, mean + [4.0, 0.0]])}
    ran = []
    pl = _simulating_pipeline(sig, {"subtracts": 14.0}, ran, 1)
    pl.S_q = {"subtracts": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.array([1.5, 0.4, 1.0]), np.zeros(3))]}

    class Tests:   # the true map, in factors of the base set's targets (all 1)
        @staticmethod
        def run(mats, label, effect):
            ran.append(f"targets {effect[0]}")
            c, f, t = mats[0]["cohesion"] / 5.4, mats[0]["friction"] / 0.43, mats[0]["ft"] / 2.65
            q = {"peak_tau": c + 0.5 * effect[1] * f, "mu": f - 0.6 * effect[1], "ft": t}
            checked.append(q)
            return [{k: [v] * 4 for k, v in q.items()}]
    checked = []
    pl.tests = Tests()
    record = {"name": "r", "values": {"a": 14.0, "b": 5.0}, "noise": {}}
    r = {"logk": np.zeros(3), "sim": {q: {"mean": 1.0} for q in ("peak_tau", "mu", "ft")}, "sd_q": [0.02] * 3, "held": {}}
    q_rec = np.array([1.2, 0.2, 1.0])
    pl.cfg = pl.cfg.replace(confirm_refinements=0)
    assert pl.diagnose(record, r, q_rec)[0]["verdict"] == "unexplained"
    pl.cfg = pl.cfg.replace(confirm_refinements=4)
    d = pl.diagnose(record, r, q_rec)[0]
    assert d["verdict"] == "attributed" and d["effect"] == "subtracts"
    (row,) = d["confirmation"]
    assert 2 <= row["target_checks"] <= 5
    assert row["factors"]["cohesion"] == pytest.approx(0.8, rel=0.01) and row["factors"]["friction"] == pytest.approx(0.8, rel=0.01)
    assert d["magnitude"] == pytest.approx(1.0, abs=0.02)
    # the checks stop at the first one that meets the targets within the determination's tolerances
    met = [abs(q["peak_tau"] / 1.2 - 1) <= 0.05 and abs(q["mu"] - 0.2) <= 0.05 and abs(q["ft"] - 1) <= 0.05
           for q in checked[-row["target_checks"]:]]
    assert met[-1] and not any(met[:-1])
    checked.clear()
    pl.det_cfg = pl.det_cfg.replace(tolerance={"peak_tau": 0.2, "mu": 0.35, "ft": 0.05})   # the emulation's point (1.05, -0.1) meets these
    (row,) = pl.diagnose(record, r, q_rec)[0]["confirmation"]
    assert row["target_checks"] == 1 and len(checked) == 1


def test_an_emulated_record_weighs_each_hypothesis_by_the_factors_it_would_need():
    """At the base set with no offsets, a record of effect e at u 0.5 (friction slope's log change
    -1 at u = 1, J_q = I) is determined at k_d = (0, -0.5, 0); effect e at 0.5 then needs the base
    set's factors (penalty 0), at u = 1 a friction factor of e^0.5 (penalty (0.5 / 0.3)^2), and an
    effect that leaves the targets alone needs k_d at every u."""

    class Library:
        names = ["e", "other"]
    pl = pipeline(lib=Library(), J_q=np.eye(3),
                  cfg={"factor_prior_sd": 0.3, "offsets": {p: [1.0, 1.0] for p in ("cohesion", "friction", "ft")}},
                  S_q={"e": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.exp([0.0, -1.0, 0.0]), np.zeros(3))],
                       "other": [(0.0, np.ones(3), np.zeros(3)), (1.0, np.ones(3), np.zeros(3))]})
    pr = base_set_power.emulated_prior(pl, np.random.default_rng(0))("e", 0.5)
    assert pr["e"](0.5) == pytest.approx(0.0, abs=1e-12) and pr["e"](1.0) == pytest.approx((0.5 / 0.3) ** 2)
    assert pr["other"](0.0) == pytest.approx(pr["other"](1.0)) == pytest.approx((0.5 / 0.3) ** 2)


def test_the_scores_table_names_the_emulations_choice_where_the_simulations_chose_another():
    from inverse.pages.confounded_tables import scores_markdown
    iv = {p: [0.9, 1.1] for p in ("cohesion", "friction", "ft")}
    case = {"name": "c-00", "kind": "effect", "factors": {p: 1.0 for p in iv}, "effect": "prestress", "magnitude": 0.76,
            "revealable": True, "verdict": "attributed", "found": "prestress", "found_magnitude": 0.82,
            "found_magnitude_interval": [0.7, 0.9], "emulated_choice": "confinement", "determined": {p: 1.0 for p in iv},
            "interval": iv, "interval_with_unrevealed": iv}
    s = {"seed": 1, "cases": 2, "wall_time_s": 1.0, "features": ["a"], "parameter_coverage": 1.0,
         "parameter_coverage_with_unrevealed": 1.0, "median_log_width_with_unrevealed": 0.1, "cases_all_parameters_covered": 1.0,
         "top1_accuracy": 1.0, "revealable_effect_cases": 1, "null_false_attributions": 0, "null_cases": 0,
         "parameter_only_false_attributions": 0, "parameter_only_cases": 0, "without_determination_false": 0,
         "per_case": [case, {**case, "name": "c-01", "emulated_choice": "prestress"},
                      {**case, "name": "c-02", "verdict": "unexplained", "found": None, "found_magnitude": None}]}
    rows = [r for r in scores_markdown(s).splitlines() if r.startswith("| c-0")]
    assert "prestress (0.82; 95 %: 0.70-0.90; emulated: confinement)" in rows[0]
    assert "emulated" not in rows[1]
    assert "| - (emulated: confinement) |" in rows[2]   # attributed by the emulation, explained by no simulation
    assert "Effects simulated" not in scores_markdown(s)
    s["per_case"][2]["confirmation"] = [{"effect": "confinement", "magnitude": 0.75, "target_checks": 3,
                                         "factors": {"cohesion": 0.659, "friction": 1.109, "ft": 1.322}, "emulated_loss": 41.1,
                                         "simulated_loss": 21.8, "loss": 21.8, "corrected_magnitude": 0.75,
                                         "max_residual_z": 5.94, "explains": False}]
    (row,) = [r for r in scores_markdown(s).splitlines() if r.startswith("| c-02 | confinement")]
    assert row == "| c-02 | confinement | 0.75 | 3 | 0.659 / 1.109 / 1.322 | 41.1 / 21.8 / 21.8 (0.75) | 5.94 | False |"


def test_seeds_of_other_method_versions_are_pooled_apart_test_and_development_too(tmp_path):
    """Seed 1 ran version a as a test seed, seed 2 version a as a development seed, seed 3 version
    b: three groups, none mixing versions or splits; the log says which seed is which."""
    from inverse.runs.pooled import pooled
    f = {"cohesion": 1.0, "friction": 1.0, "ft": 1.0}
    for seed, version in ((1, "a"), (2, "a"), (3, "b")):
        d = tmp_path / str(seed)
        (d / "answers").mkdir(parents=True)
        (d / "answers" / "key.json").write_text(json.dumps([{"name": f"{seed}", "kind": "null", "factors": f, "effect": None}]))
        (d / "results.json").write_text(json.dumps({f"{seed}": {"verdict": "attributed" if seed == 3 else "no gap",
                                                               "effect": "prestress" if seed == 3 else None, "factors": f,
                                                               "interval": {p: [0.9, 1.1] for p in f}}}))
        (d / "scores.json").write_text(json.dumps({"method_version": version}))
    log = [{"seed": "1", "method_version": "a", "split": "test"}, {"seed": "2", "method_version": "a", "split": "development"}]
    groups = {(g["method_version"], g["split"]): g for g in pooled(tmp_path, log=log)["groups"]}
    assert {k: g["seeds"] for k, g in groups.items()} == {("a", "test"): [1], ("a", "development"): [2],
                                                          ("b", "development"): [3]}
    assert groups[("b", "development")]["pooled"]["null_attributed"]["k"] == 1
    assert groups[("a", "test")]["pooled"]["null_attributed"]["k"] == 0
    assert "Method version a, test seeds 1" in (tmp_path / "pooled.md").read_text()


def test_a_log_row_whose_method_version_is_not_its_commits_is_named(tmp_path):
    """validation/log.csv: the row's method version must be its commit's (inverse.method_version.at_commit)."""
    from inverse import method_version as mv
    from inverse import validation_log as vl
    from materials.errors import ConfigError
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    counts = {q: (0, 1) for q in vl.COUNTS}
    good = vl.row_of(counts, 5, mv.at_commit(head), head, "test", "make validate-confounded SEED=5 N=1", "2026-12-23", 1, 0, 10.0)
    log = tmp_path / "log.csv"
    vl.append(good, log)
    assert vl.read(log)[0]["split"] == "test"
    vl.append({**good, "seed": 6, "method_version": "0123456789ab"}, log)
    with pytest.raises(ConfigError) as e:
        vl.read(log)
    assert e.value.field == "row 3: method_version" and "log.csv" in str(e.value.source)
    log.write_text(log.read_text().replace(",test,", ",tested,", 1))
    with pytest.raises(ConfigError) as e:
        vl.read(log, check_history=False)
    assert e.value.field == "row 2: split"


def test_the_method_version_ignores_docstrings_and_notes_but_not_code():
    from inverse import method_version as mv
    src = {p: (ROOT / p).read_text() for p in mv.METHOD_FILES}
    v = mv.version_of(src.__getitem__)
    doc = {**src, "inverse/numbers/verdicts.py": src["inverse/numbers/verdicts.py"].replace('"""', '"""A note. ', 1)}
    note = json.loads(src["configs/determine.json"])
    notes = {**src, "configs/determine.json": json.dumps({**note, "_notes": {"x": "y"}})}
    code = {**src, "inverse/numbers/verdicts.py": src["inverse/numbers/verdicts.py"] + "\nZ_EXTRA = 1\n"}
    conf = {**src, "configs/determine.json": json.dumps({**note, "log_step": 0.3})}
    assert mv.version_of(doc.__getitem__) == mv.version_of(notes.__getitem__) == v
    assert len({v, mv.version_of(code.__getitem__), mv.version_of(conf.__getitem__)}) == 3


def test_a_seed_read_before_the_log_or_under_another_version_is_never_a_test_seed():
    from inverse import validation_log as vl
    rows = [{"seed": "120", "method_version": "old"}]
    assert vl.split_for(121, "new", True, rows) == "test"
    assert vl.split_for(120, "new", True, rows) == "development"    # its records shaped the version after "old"
    assert vl.split_for(120, "old", True, rows) == "test"           # more records of the same version
    assert vl.split_for(vl.SEEDS_READ_BEFORE_THE_LOG - 1, "new", True, []) == "development"
    assert vl.split_for(121, "new", False, rows) == "development"   # a working tree that is not HEAD's


def test_the_committed_scores_page_is_what_the_log_gives():
    """validation/scores.md: the log pooled by method version and split; stale when the log or the
    method changed without `make validate-confounded-pooled`."""
    from inverse import method_version as mv
    from inverse import validation_log as vl
    want = vl.page(vl.read(), mv.method_version())
    assert (ROOT / "validation" / vl.PAGE).read_text() == want, "run make validate-confounded-pooled"


def test_the_scores_page_pools_a_versions_seeds_and_keeps_versions_apart(tmp_path):
    from inverse import validation_log as vl
    base = {c: "0" for c in vl.COLUMNS}
    rows = [{**base, "method_version": "v1", "split": "test", "seed": "100", "records": "6", "revealable": "2",
             "top1_k": "2", "top1_n": "2", "factor_coverage_k": "9", "factor_coverage_n": "10"},
            {**base, "method_version": "v1", "split": "test", "seed": "101", "records": "6", "revealable": "1",
             "top1_k": "0", "top1_n": "1", "factor_coverage_k": "10", "factor_coverage_n": "10"},
            {**base, "method_version": "v0", "split": "test", "seed": "99", "records": "6", "top1_n": "3", "top1_k": "3"}]
    g = vl.pooled_rows(rows)
    assert g[("v1", "test")]["top1"] == [2, 3] and g[("v1", "test")]["parameter_coverage"] == [19, 20]
    assert g[("v1", "test")]["seeds"] == [100, 101] and g[("v0", "test")]["top1"] == [3, 3]
    text = vl.page(rows, "v1")
    assert "(test seeds: 100, 101; revealable effect records: 3)" in text
    assert "| revealable effect records attributed to their effect (top-1) | 2 of 3 | 0.67 | 0.09 - 0.99 | >= 0.9 |" in text
    assert text.index("`v1`, test") < text.index("`v0`, test")   # this tree's version first
    assert "none yet" in vl.page(rows, "v2")


def test_a_commit_is_read_with_its_own_list_of_method_files():
    """Adding a file to METHOD_FILES makes a new version without moving an earlier commit's: the
    frozen version of the log's first test seeds is what its commit's own list gives."""
    from inverse import method_version as mv
    assert mv.files_of((ROOT / "inverse/method_version.py").read_text()) == mv.METHOD_FILES
    assert "configs/specimen.json" in mv.METHOD_FILES
    assert mv.at_commit("919bb31") == "b311bd17d8d5"   # its list lacked the specimen
    with pytest.raises(LookupError):
        mv.files_of("X = 1\n")
