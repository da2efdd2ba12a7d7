"""Study configs resolve into cases before anything runs (pure Python, no YADE)."""
import json

import pytest

from materials.errors import ConfigError
from yade_scripts.cases import ROOT, resolve_study


def test_default_study_cases(results_dir):   # no determination in an empty results folder
    study, cases = resolve_study(ROOT / "configs/study.json")
    series = [c["series"] for c in cases]
    assert series.count("table2") == 4 and series.count("friction") == 6 and series.count("rate_check") == 1
    assert series.count("rate_convergence") == 2
    fast = next(c for c in cases if c["series"] == "table2" and c["material"]["name"] == "wc0.6-test")
    slow = next(c for c in cases if c["series"] == "rate_check")
    f = json.loads((ROOT / "configs/study.json").read_text())["rate_check"]["velocity_factor"]
    assert slow["loading"]["plate_velocity"] == pytest.approx(f * fast["loading"]["plate_velocity"])
    assert slow["loading"]["max_steps"] >= fast["loading"]["max_steps"] / f - 1   # same plate travel
    assert len({c["case_id"] for c in cases}) == len(cases)


@pytest.mark.parametrize("over, field", [
    ({"rate_check": {"material_set": "wc0.6-test", "velocity_factor": 2.0}}, "rate_check.velocity_factor"),
    ({"rate_check": {"material_set": "wc0.6-test"}}, "rate_check.velocity_factor"),
    ({"specimen_overides": {"radius": 5.0}}, "specimen_overides"),
    ({"specimen_overrides": {"radiuss": 5.0}}, "radiuss"),
    ({"loading_overrides": {"max_steps": 1e300}}, "max_steps"),
    ({"loading_overrides": {"history_interval": 2.5}}, "history_interval"),
    ({"specimen_overrides": {"seed": -1}}, "seed"),
    ({"specimen_overrides": {"packing_disorder": 0.2}}, "packing_disorder"),     # no calibration entry for it
    ({"name": "../../../escape"}, "name"),
    ({"material_sets": ["wc0.5-test"]}, "material_sets[0]"),
    ({"workers": 0}, "workers"),
    ({"loading_overrides": {"preload_ke_ratio": 0.0}}, "preload_ke_ratio"),
    ({"loading_overrides": {"vtk_interval": -5}}, "vtk_interval"),
    ({"specimen_overrides": {"packing_disorder": 0.5}}, "packing_disorder"),
])
def test_bad_study_fields_stop_before_any_run(tmp_path, over, field):
    d = json.loads((ROOT / "configs/study.json").read_text())
    for k, v in over.items():
        d[k] = {**d.get(k, {}), **v} if k.endswith("_overrides") else v
    p = tmp_path / "study.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        resolve_study(p)
    assert e.value.field == field


def test_determined_sets_join_the_study_where_they_exist(results_dir):
    from materials import params
    _, before = resolve_study(ROOT / "configs/study.json")
    d = results_dir / "determine" / "paper-wc0.6"
    d.mkdir(parents=True)
    (d / "material.json").write_text(json.dumps({**params.paper_set("0.6", "test").to_dict(), "name": "det-paper-wc0.6",
                                                 "cohesion": 6.0}))
    study, after = resolve_study(ROOT / "configs/study.json")
    new = [c for c in after if c["material"]["name"] == "det-paper-wc0.6"]
    assert len(after) == len(before) + 1 and new[0]["material"]["cohesion"] == 6.0
    assert any("paper-wc0.9" in n for n in study["notes"])     # the other record has no determination yet


def test_report_lists_each_determination_and_prediction_from_its_summary(results_dir):
    """The study report's determination table is read from the summaries, per quantity, with the
    difference computed (here +4 % and -10 %)."""
    from postprocess.report import determination_rows
    d = results_dir / "determine" / "paper-wc0.6"
    d.mkdir(parents=True)
    sim = {"peak_tau": {"mean": 5.616, "sd": 0.2, "n": 4}, "mu": {"mean": 0.45, "sd": 0.05, "n": 4},
           "ft": {"mean": 2.65, "sd": 0.1, "n": 4}}
    (d / "summary.json").write_text(json.dumps({"simulated": sim, "targets": {"peak_tau": 5.4, "mu": 0.43, "ft": 2.65},
                                                "specimen": {"radius_mm": 2.5}, "verdict": "determined"}))
    p = results_dir / "predict" / "paper-wc0.6-to-paper-wc0.9"
    p.mkdir(parents=True)
    (p / "summary.json").write_text(json.dumps({"predicted": {"peak_tau": {"mean": 3.69, "sd": 0.1}},
                                                "measured": {"peak_tau": 4.1}, "error_rel": {"peak_tau": -0.1},
                                                "radius_mm": 2.5}))
    det, pred = determination_rows(["paper-wc0.6", "paper-wc0.9"])
    peak = next(r for r in det if r["quantity"] == "peak_tau")
    assert len(det) == 3 and peak["difference_pct"] == pytest.approx(4.0) and peak["radius_mm"] == 2.5
    assert [(r["from"], r["to"], r["error_pct"]) for r in pred] == [("paper-wc0.6", "paper-wc0.9", pytest.approx(-10.0))]


def test_diagnosis_takes_the_set_determined_on_its_own_disks(results_dir):
    from yade_scripts.diagnose import determined_set
    d = results_dir / "determine" / "paper-wc0.6"
    d.mkdir(parents=True)
    assert determined_set("paper-wc0.6", 5.0) == d / "material.json" and not determined_set("paper-wc0.6", 5.0).exists()
    for f in ("material.json", "material-r5.json", "material-r2.5.json"):
        (d / f).write_text("{}")
    assert determined_set("paper-wc0.6", 5.0).name == "material-r5.json"
    assert determined_set("paper-wc0.6", 2.5).name == "material-r2.5.json"
    assert determined_set("paper-wc0.6", 4.0).name == "material.json"
