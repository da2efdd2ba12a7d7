"""Study configs resolve into cases before anything runs (pure Python, no YADE)."""
import json

import pytest

from materials.errors import ConfigError
from yade_scripts.cases import ROOT
from yade_scripts.study_cases import resolve_study


def test_default_study_cases(results_dir):   # no determination of the user's own: the shipped ones
    study, cases = resolve_study(ROOT / "configs/study.json")
    series = [c["series"] for c in cases]
    sets = 4 + len(study["determined_from"])
    assert series.count("table2") == sets and series.count("friction") == 6 and series.count("rate_check") == 1
    assert series.count("tension") == sets   # every set's ft, from the determination's own test
    assert study["tension"] == json.loads((ROOT / "configs/determine.json").read_text())["tension"]
    assert series.count("rate_convergence") == 2
    fast = next(c for c in cases if c["series"] == "table2" and c["material"]["name"] == "wc0.6-test")
    slow = next(c for c in cases if c["series"] == "rate_check")
    f = json.loads((ROOT / "configs/study.json").read_text())["rate_check"]["velocity_factor"]
    assert slow["loading"]["plate_velocity"] == pytest.approx(f * fast["loading"]["plate_velocity"])
    assert slow["loading"]["max_steps"] >= fast["loading"]["max_steps"] / f - 1   # same plate travel
    assert len({c["case_id"] for c in cases}) == len(cases)
    over = json.loads((ROOT / "configs/study.json").read_text())["friction_series"]["loading_overrides"]
    for c in cases:   # the friction series' own loading (its peaks only); every other case the study's
        want = over["stop_fraction"] if c["series"] == "friction" else fast["loading"]["stop_fraction"]
        assert c["loading"]["stop_fraction"] == want, c["case_id"]


TIE = {"material_set": "wc0.6-test", "width": 100.0, "height": 200.0, "bar_columns": [0.5]}


@pytest.mark.parametrize("over, field", [
    ({"rate_check": {"material_set": "wc0.6-test", "velocity_factor": 2.0}}, "rate_check.velocity_factor"),
    ({"rate_check": {"material_set": "wc0.6-test"}}, "rate_check.velocity_factor"),
    ({"friction_series": {"material_kind": "test", "lateral_stress": [1.0], "loading_overrides": {"stop_fraction": 2.0}}},
     "stop_fraction"),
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
    # a set-up change must name a specimen field with a value it takes, on a set the study runs
    ({"setup_series": {"material_set": "wc0.6-test", "set_ups": {"x": {"pre_stress": 0.0}}}}, "setup_series.set_ups.x.pre_stress"),
    ({"setup_series": {"material_set": "wc0.6-test", "set_ups": {"x": {"prestress": -1.0}}}}, "prestress"),
    ({"setup_series": {"material_set": "wc0.5-test", "set_ups": {}}}, "setup_series.material_set"),
    ({"material_sets": ["wc0.9-test"], "setup_series": {"material_set": "wc0.6-test", "set_ups": {}}}, "setup_series.material_set"),
    ({"setup_series": {"material_set": "wc0.6-test", "set_ups": {"../x": {}}}}, "setup_series.set_ups.../x"),
    # the reinforced tie: bars inside the block, a set and a loading that exist
    ({"reinforced_tension": {**TIE, "bar_columns": [1.0]}}, "reinforced_tension.bar_columns[0]"),
    ({"reinforced_tension": {**TIE, "bar_columns": []}}, "reinforced_tension.bar_columns"),
    ({"reinforced_tension": {**TIE, "material_set": "wc0.5-test"}}, "reinforced_tension.material_set"),
    ({"reinforced_tension": {**TIE, "loading_overrides": {"max_displacement": -1.0}}}, "max_displacement"),
    ({"reinforced_tension": {**TIE, "bars": 1}}, "reinforced_tension.bars"),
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


def test_the_set_up_series_changes_only_the_named_specimen_fields(results_dir):
    """Each set-up is the set's sigma_n 0 case with its specimen changes; the paper's set-up itself
    is the table2 case, not run twice."""
    d = json.loads((ROOT / "configs/study.json").read_text())
    d["setup_series"] = {"material_set": "wc0.6-test", "set_ups": {"no_prestress": {"prestress": 0.0},
                                                                    "neither": {"prestress": 0.0, "bar_rows": []}}}
    p = results_dir.parent / "study.json"
    p.write_text(json.dumps(d))
    _, cases = resolve_study(p)
    base = next(c for c in cases if c["series"] == "table2" and c["material"]["name"] == "wc0.6-test")
    ups = [c for c in cases if c["series"] == "setup"]
    assert [(c["specimen"]["prestress"], c["specimen"]["bar_rows"]) for c in ups] == [(0.0, [0.5]), (0.0, [])]
    for c in ups:
        assert {k for k in base["specimen"] if c["specimen"][k] != base["specimen"][k]} <= {"prestress", "bar_rows"}
        assert c["material"] == base["material"] and c["loading"] == base["loading"] and c["case_id"] != base["case_id"]


def determination(results_dir, record, **material):
    """A determination's summary under results/determine/<record>/ whose set is the record's own with `material`."""
    from materials import params
    from postprocess.experiments import load_record
    d = results_dir / "determine" / record
    d.mkdir(parents=True)
    base = params.material_set(load_record(record)["material_set"]).to_dict()
    (d / "summary.json").write_text(json.dumps({"material_set": {**base, "name": f"det-{record}", "factor": 1.1, **material}}))
    return d / "summary.json"


def test_a_users_own_determination_runs_before_the_shipped_one(results_dir):
    from postprocess.results_io import SHIPPED
    study, before = resolve_study(ROOT / "configs/study.json")
    shipped = {r: SHIPPED / "determine" / f"{r}.json" for r in ("paper-wc0.6", "paper-wc0.9")}
    assert study["determined_from"] == {r: str(p) for r, p in shipped.items() if p.exists()}
    own = determination(results_dir, "paper-wc0.6", cohesion=6.0)
    study, after = resolve_study(ROOT / "configs/study.json")
    assert study["determined_from"]["paper-wc0.6"] == str(own)
    mine = [c for c in after if c["material"]["name"] == "det-paper-wc0.6"]
    assert {c["material"]["cohesion"] for c in mine} == {6.0} and len(mine) == 2   # its shear and its tension test
    assert len(after) == len(before) + (0 if shipped["paper-wc0.6"].exists() else 2)


def test_table2_rows_from_hand_made_runs_and_summaries():
    """Each model's value and verdict per quantity: a value within the record's noise (5 % in peak
    tau and ft, 0.05 in mu) meets, one outside does not; E within the calibration's 3 %."""
    from postprocess import paper_table
    det = {"simulated": {"peak_tau": {"mean": 5.616, "sd": 0.2}, "mu": {"mean": 0.50, "sd": 0.05},
                         "ft": {"mean": 2.65, "sd": 0.1}}, "material_set": {"tensile_strain": 4e-4}}
    pred = {"predicted": {"peak_tau": {"mean": 4.86, "sd": 0.1}, "mu": {"mean": 0.45, "sd": 0.05},
                          "ft": {"mean": 2.60, "sd": 0.1}}, "material_set": {"tensile_strain": 4e-4}}
    rows = paper_table.rows(["paper-wc0.6"], {"wc0.6-test": 4.2, "wc0.6-eq": 3.5}, {"wc0.6-test": 0.80},
                            {"wc0.6-test": 2.7, "wc0.6-eq": 2.0}, {"0.6": (2.60, 0.148)}, {"wc0.6-test": 400.0, "wc0.6-eq": 400.0},
                            {"paper-wc0.6": det}, {"paper-wc0.6": pred}, {"E_tolerance_pct": 3.0, "nu_tolerance": 0.02})
    by = {r["quantity"]: r for r in rows}
    assert set(by) == {"E", "nu", "peak_tau", "mu", "ft", "tensile_strain"}
    assert by["peak_tau"]["verdict"] == "met by determined"            # 5.616 is +4 %; 4.86 is -10 %
    assert by["mu"]["verdict"] == "met by predicted"                   # 0.80 and 0.50 are off by more than 0.05
    assert by["E"]["verdict"] == "met by table2, eq, determined, predicted"   # 2.60 is +2 % of 2.55
    assert by["ft"]["eq"] == 2.0 and by["ft"]["verdict"] == "met by table2, determined, predicted"
    assert by["mu"]["eq"] is None and by["tensile_strain"]["input"]
    names = {"paper-wc0.6": {"table2": "wc0.6-test", "eq": "wc0.6-eq", "determined": "det-paper-wc0.6",
                             "predicted": "pred-x"}}
    cmp = paper_table.comparison_rows(rows, names)
    peak = next(r for r in cmp if r["case"] == "det-paper-wc0.6" and r["quantity"] == "peak_tau")
    assert peak["difference_pct"] == pytest.approx(4.0) and peak["experiment"] == 5.4
    assert not any(r["quantity"] == "tensile_strain" for r in cmp)


def test_diagnosis_takes_the_set_determined_on_its_own_disks(results_dir):
    from inverse.diagnose import determined_set
    d = results_dir / "determine" / "paper-wc0.6"
    d.mkdir(parents=True)
    assert determined_set("paper-wc0.6", 5.0) == d / "material.json" and not determined_set("paper-wc0.6", 5.0).exists()
    for f in ("material.json", "material-r5.json", "material-r2.5.json"):
        (d / f).write_text("{}")
    assert determined_set("paper-wc0.6", 5.0).name == "material-r5.json"
    assert determined_set("paper-wc0.6", 2.5).name == "material-r2.5.json"
    assert determined_set("paper-wc0.6", 4.0).name == "material.json"


def test_the_reinforced_tie_is_a_tension_case_with_bars_and_its_own_loading():
    """The tie is a direct tension test of its block with bar columns and its loading overrides; the
    sets' own tension tests keep their blocks without bars (and their case ids)."""
    study, cases = resolve_study(ROOT / "configs/study.json")
    tie = [c for c in cases if c["series"] == "reinforced_tension"]
    plain = [c for c in cases if c["series"] == "tension"]
    assert len(tie) == 1 and tie[0]["test"] == "tension"
    assert tie[0]["tension"] == {k: study["reinforced_tension"][k] for k in ("width", "height", "bar_columns")}
    assert tie[0]["loading"]["plate_velocity"] == study["reinforced_tension"]["loading_overrides"]["plate_velocity"]
    assert plain and all("bar_columns" not in c["tension"] for c in plain)
