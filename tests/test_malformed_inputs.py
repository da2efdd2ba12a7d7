"""A corpus of malformed inputs: every one stops before any run with a ConfigError that names the
file and the field (pure Python, no YADE). The corpus is generated from the real configs, so a
field added to a schema is covered by the same rules."""
import json

import pytest

from inverse.runs import effects
from inverse.runs import diagnosis_config as diagnose
from materials import params, schema
from materials.errors import ConfigError
from postprocess.experiments import load_record
from yade_scripts.cases import ROOT
from yade_scripts.study_cases import resolve_study
from yade_scripts.loading import SCHEMA as LOADING_SCHEMA
from yade_scripts.specimen import SpecimenConfig

STUDY = json.loads((ROOT / "configs/study.json").read_text())
RECORD = json.loads((ROOT / "materials/experiments/paper-wc0.6.json").read_text())
MATERIAL = params.paper_set("0.6", "test").to_dict()
BAD_VALUES = ["x", None, "NaN", "Infinity", -1e300, 1e300, True, [1.0]]   # "NaN"/"Infinity": written as JSON constants


def _dump(d):
    """JSON text in which the strings 'NaN' and 'Infinity' become the bare constants a careless editor writes."""
    return json.dumps(d).replace('"NaN"', "NaN").replace('"Infinity"', "Infinity")


def _numeric(fields, sample):
    return [f for f in fields if isinstance(sample.get(f), (int, float)) and not isinstance(sample.get(f), bool)]


def study_cases():
    """(label, study dict) pairs, each with one thing wrong."""
    spec = json.loads((ROOT / "configs/specimen.json").read_text())
    load = json.loads((ROOT / "configs/loading.json").read_text())
    out = []
    for f in _numeric(SpecimenConfig.SCHEMA, spec):
        for v in BAD_VALUES:
            out.append((f"specimen.{f}={v!r}", {"specimen_overrides": {f: v}}, f))
    for f in _numeric(LOADING_SCHEMA, load):
        for v in BAD_VALUES:
            out.append((f"loading.{f}={v!r}", {"loading_overrides": {f: v}}, f))
    for f in ("history_interval", "max_steps", "preload_steps"):
        out.append((f"loading.{f}=2.5", {"loading_overrides": {f: 2.5}}, f))
    out += [
        ("misspelled top key", {"specimen_overides": {"radius": 5.0}}, "specimen_overides"),
        ("misspelled specimen key", {"specimen_overrides": {"radiuss": 5.0}}, "radiuss"),
        ("misspelled loading key", {"loading_overrides": {"plate_velocty": 5.0}}, "plate_velocty"),
        ("name escapes", {"name": "../../../escape"}, "name"),
        ("name with slash", {"name": "a/b"}, "name"),
        ("no material sets", {"material_sets": []}, "material_sets"),
        ("unknown paper set", {"material_sets": ["wc0.5-test"]}, "material_sets[0]"),
        ("repeated set", {"material_sets": ["wc0.6-test", "wc0.6-test"]}, "material_sets"),
        ("workers 0", {"workers": 0}, "workers"), ("workers text", {"workers": "2"}, "workers"),
        ("workers 2.5", {"workers": 2.5}, "workers"),
        ("friction kind", {"friction_series": {"material_kind": "exp", "lateral_stress": [1.0]}}, "friction_series.material_kind"),
        ("friction stress", {"friction_series": {"material_kind": "test", "lateral_stress": [-1.0]}}, "friction_series.lateral_stress[0]"),
        ("friction extra", {"friction_series": {"material_kind": "test", "lateral_stress": [1.0], "x": 1}}, "friction_series.x"),
        ("rate factor", {"rate_check": {"material_set": "wc0.6-test", "velocity_factor": 2.0}}, "rate_check.velocity_factor"),
        ("rate set", {"rate_check": {"material_set": "wc0.7-test", "velocity_factor": 0.5}}, "rate_check.material_set"),
        ("seed negative", {"specimen_overrides": {"seed": -1}}, "seed"),
        ("seed float", {"specimen_overrides": {"seed": 1.5}}, "seed"),
        ("bar rows", {"specimen_overrides": {"bar_rows": [1.5]}}, "bar_rows[0]"),
        ("gauge centre", {"specimen_overrides": {"gauge_center": [100.0]}}, "gauge_center"),
        ("gauge outside", {"specimen_overrides": {"gauge_center": [100.0, 900.0]}}, "gauge_center"),
        ("disorder without calibration", {"specimen_overrides": {"packing_disorder": 0.2}}, "packing_disorder"),
        ("eccentricity too large", {"specimen_overrides": {"eccentricity": 80.0}}, "eccentricity"),
        ("plane above top", {"specimen_overrides": {"shear_part_top": 50.0}}, "shear_part_top"),
        ("specimen path", {"specimen": "configs/nope.json"}, "path"),
        ("plate friction negative", {"specimen_overrides": {"plate_friction": -0.2}}, "plate_friction"),
        ("plate friction text", {"specimen_overrides": {"plate_friction": "rough"}}, "plate_friction"),
        ("loading path", {"loading": "configs/nope.json"}, "path"),
        ("determined set of no record", {"determined_sets": ["paper-wc0.6", "paper-wc06"]}, "determined_sets[1]"),
    ]
    return out


@pytest.mark.parametrize("label, over, field", study_cases(), ids=lambda x: x if isinstance(x, str) else "")
def test_bad_study_input_names_file_and_field(tmp_path, label, over, field):
    d = json.loads(json.dumps(STUDY))
    for k, v in over.items():
        d[k] = {**d.get(k, {}), **v} if k.endswith("_overrides") else v
    p = tmp_path / "study.json"
    p.write_text(_dump(d))
    with pytest.raises(ConfigError) as e:
        resolve_study(p)
    assert e.value.field == field or e.value.field.split(".")[-1] == field.split(".")[-1], str(e.value)
    assert "study.json" in e.value.source, str(e.value)


def material_cases():
    out = [(f"{f}={v!r}", {f: v}, f) for f in _numeric(params.MaterialSet.SCHEMA, MATERIAL) for v in BAD_VALUES[:6]]
    out += [("nu above 1/3", {"nu": 0.4}, "nu"), ("unknown key", {"youngs": 1.0}, "youngs"),
            ("name escapes", {"name": "../../x"}, "name"), ("no wc", {"wc": ""}, "wc")]
    # the mechanisms: a magnitude out of range, or a parameter the mechanism needs left out
    agg = {"volume_fraction": 0.3, "diameter": [10.0, 20.0], "stiffness_ratio": 2.0, "strength_ratio": 1.5, "itz_factor": 0.5}
    for f, bad in (("fracture_energy", [-0.1, 2.0, "x", None, "NaN"]), ("precracked_fraction", [-0.1, 0.9, "x", "Infinity"])):
        out += [(f"{f}={v!r}", {f: v}, f) for v in bad]
    for k in agg:
        out.append((f"aggregates without {k}", {"aggregates": {j: v for j, v in agg.items() if j != k}}, f"aggregates.{k}"))
    out += [("aggregates fraction 0.9", {"aggregates": {**agg, "volume_fraction": 0.9}}, "aggregates.volume_fraction"),
            ("aggregates diameters reversed", {"aggregates": {**agg, "diameter": [20.0, 10.0]}}, "aggregates.diameter"),
            ("aggregates itz 0", {"aggregates": {**agg, "itz_factor": 0.0}}, "aggregates.itz_factor"),
            ("aggregates unknown key", {"aggregates": {**agg, "grading": 1}}, "aggregates.grading"),
            ("aggregates a number", {"aggregates": 0.3}, "aggregates")]
    return out


@pytest.mark.parametrize("label, over, field", material_cases())
def test_bad_material_file_names_file_and_field(tmp_path, label, over, field):
    p = tmp_path / "mine.json"
    p.write_text(_dump({**MATERIAL, **over}))
    with pytest.raises(ConfigError) as e:
        params.material_set(str(p))
    assert e.value.field == field and "mine.json" in e.value.source, str(e.value)


def test_material_whose_separation_is_inside_the_cut_off_stops_before_the_run(tmp_path):
    p = tmp_path / "mine.json"
    p.write_text(json.dumps({**MATERIAL, "name": "mine", "tensile_strain": 1e-6}))
    d = {**STUDY, "material_sets": [str(p)], "friction_series": None, "rate_check": None, "setup_series": None}
    s = tmp_path / "study.json"
    s.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        resolve_study(s)
    assert e.value.field == "L_ut", str(e.value)


def record_cases():
    out = []
    for q in ("peak_tau", "bending_first", "onset_tau@sn2"):
        for v in BAD_VALUES[:6]:
            out.append((f"{q}.value={v!r}", {q: {"value": v, "noise": 0.1}}, f"measured.{q}.value"))
        out.append((f"{q} noise 0", {q: {"value": 1.0, "noise": 0.0}}, f"measured.{q}.noise"))
        out.append((f"{q} noise < 0", {q: {"value": 1.0, "noise": -0.1}}, f"measured.{q}.noise"))
        out.append((f"{q} no noise", {q: {"value": 1.0}}, f"measured.{q}.noise"))
        out.append((f"{q} misspelled noise", {q: {"value": 1.0, "noise_rell": 0.1}}, f"measured.{q}.noise_rell"))
    out += [("unknown quantity", {"peak": {"value": 1.0, "noise": 0.1}}, "measured.peak"),
            ("unknown feature on a further specimen", {"onset@sn2": {"value": 1.0, "noise": 0.1}}, "measured.onset@sn2"),
            ("empty label", {"onset_tau@": {"value": 1.0, "noise": 0.1}}, "measured.onset_tau@"),
            ("a path for a label", {"onset_tau@../x": {"value": 1.0, "noise": 0.1}}, "measured.onset_tau@../x"),
            ("a fraction on a further specimen above 1", {"outside_fraction@sn2": {"value": 1.5, "noise": 0.1}},
             "measured.outside_fraction@sn2.value"),
            ("bad ref", {"fc": {"ref": "concrete/0.6/nope"}}, "measured.fc.ref"),
            ("a noise wider than every fraction", {"bending_first": {"value": 1.0, "noise": 1e9}}, "measured.bending_first.noise"),
            ("a friction noise past its range", {"friction": {"value": 0.43, "noise": 6.0}}, "measured.friction.noise")]
    return out


@pytest.mark.parametrize("label, measured, field", record_cases())
def test_bad_record_names_file_and_field(tmp_path, label, measured, field):
    p = tmp_path / "mine.json"
    p.write_text(_dump({**RECORD, "name": "mine", "measured": {**RECORD["measured"], **measured}}))
    with pytest.raises(ConfigError) as e:
        load_record(p)
    assert e.value.field == field and "mine.json" in e.value.source, str(e.value)


@pytest.mark.parametrize("over, field", [
    ({"name": "../x"}, "name"), ({"sigma_n": -1}, "sigma_n"), ({"material_set": "wc0.5-test"}, "material_set"),
    ({"measurd": {}}, "measurd"), ({"curves": [{"file": "../c.csv", "x": "gamma", "y": "tau", "noise_rel": 0.1}]}, "curves[0].file"),
    ({"curves": [{"file": "c.csv", "x": "slip", "y": "tau", "noise_rel": 0.1}]}, "curves[0].x"),
])
def test_bad_record_top_fields(tmp_path, over, field):
    p = tmp_path / "mine.json"
    p.write_text(_dump({**RECORD, **over}))
    with pytest.raises(ConfigError) as e:
        load_record(p)
    assert e.value.field == field, str(e.value)


def test_unknown_record_name_is_named():
    with pytest.raises(ConfigError) as e:
        load_record("paper-wc0.7")
    assert e.value.field == "name" and "paper-wc0.7" in str(e.value)


DIAG = json.loads((ROOT / "configs/diagnosis.json").read_text())
VALID = json.loads((ROOT / "configs/diagnosis-validation.json").read_text())


@pytest.mark.parametrize("base, over, field", [
    (DIAG, {"seeds": [1]}, "seeds"), (DIAG, {"seeds": [1, 1]}, "seeds"), (DIAG, {"seeds": [1, -2]}, "seeds[1]"),
    (DIAG, {"seeds": [1, 2.5]}, "seeds[1]"), (DIAG, {"baseline_seeds": [11]}, "baseline_seeds"),
    (DIAG, {"sensitivity": {"magnitudes": [0.0]}}, "sensitivity.magnitudes[0]"),
    (DIAG, {"sensitivity": {"magnitude": [0.5]}}, "sensitivity.magnitude"),
    (DIAG, {"records": ["paper-wc0.6", "nope"]}, "records[1]"), (DIAG, {"record": ["x"]}, "record"),
    (DIAG, {"workers": 0}, "workers"),
    (VALID, {"noise_rel": [0.03, 0.01]}, "noise_rel"), (VALID, {"noise_rell": [0.01, 0.03]}, "noise_rell"),
    (VALID, {"noise_rel": [0.0, 0.03]}, "noise_rel[0]"), (VALID, {"noise_rel": [0.01]}, "noise_rel"),
    (VALID, {"fractions": {"out_of_library": 0.7, "null": 0.6}}, "fractions"),
    (VALID, {"fractions": {"out_of_library": 0.1}}, "fractions.null"),
    (VALID, {"material_set": "wc0.5-eq"}, "material_set"),
    (VALID, {"effects": ["prestress", "prestres"]}, "effects[1]"), (VALID, {"effects": []}, "effects"),
    (VALID, {"effects": ["prestress+prestress"]}, "effects[0]"),
    (DIAG, {"features": ["peak_tau", "peak_strength"]}, "features[1]"), (DIAG, {"features": []}, "features"),
    (DIAG, {"heldout_seeds": [11, 99]}, "heldout_seeds"), (DIAG, {"heldout_seeds": []}, "heldout_seeds"),
    (VALID, {"heldout_seeds": [15]}, "heldout_seeds"),
    (DIAG, {"full_size": {"specimen_overrides": {"radius": 0.0}, "seeds": [1, 2]}}, "radius"),
    (DIAG, {"full_size": {"specimen_overrides": {}, "seeds": [1]}}, "full_size.seeds"),
    (DIAG, {"full_size": {"specimen_override": {}, "seeds": [1, 2]}}, "full_size.specimen_override"),
    (VALID, {"further_specimens": [{"specimen_overrides": {"radius": 4.0}, "features": ["peak_tau"]}]},
     "further_specimens[0].features"),   # compared on the main specimen already
    (VALID, {"further_specimens": [{"specimen_overrides": {"radius": -4.0}, "features": ["residual"]}]}, "radius"),
    (VALID, {"further_specimens": [{"specimen_overrides": {}, "features": ["residual"], "seeds": [1]}]},
     "further_specimens[0].seeds"),
    (VALID, {"further_specimens": [{"specimen_overrides": {}, "features": ["residual"]},
                                   {"specimen_overrides": {}, "features": ["residual", "band_angle"]}]},
     "further_specimens[1].features"),
    (VALID, {"further_specimens": [{"label": "sn/2", "specimen_overrides": {"lateral_stress": 2.0}, "features": ["onset_tau"]}]},
     "further_specimens[0].label"),
    (VALID, {"further_specimens": [{"label": "sn2", "specimen_overrides": {}, "features": ["residual"]},
                                   {"label": "sn2", "specimen_overrides": {}, "features": ["residual"]}]},
     "further_specimens[1].features"),   # the same label twice: the same regime names
])
def test_bad_diagnosis_config_names_file_and_field(tmp_path, base, over, field):
    p = tmp_path / "diag.json"
    p.write_text(_dump({**base, **over}))
    fields = diagnose.PAPER_SCHEMA if "records" in base else diagnose.VALIDATION_SCHEMA
    with pytest.raises(ConfigError) as e:
        diagnose.load_config(p, fields)
    assert e.value.field == field, str(e.value)


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["effects"]["eccentricity"].update(target="specimen"), "effects.eccentricity.target"),
    (lambda d: d["effects"]["eccentricity"].update(factor=2.0), "effects.eccentricity"),
    (lambda d: d["effects"]["eccentricity"].update(scale="cubic"), "effects.eccentricity.scale"),
    (lambda d: d["effects"]["eccentricity"].update(mechansim="x"), "effects.eccentricity.mechansim"),
    (lambda d: d["effects"]["eccentricity"].update(realized_as="plate_ofset"), "effects.eccentricity.realized_as"),
    (lambda d: d["effects"]["precracking"].update(realized_as="plate_offset"), "effects.precracking.realized_as"),   # no specimen field
    (lambda d: d.update(draw_min=2.0), "draw_min"),
    (lambda d: d["effects"]["meso_structure"]["with"].update(aggregate={"diameter": [8.0, 16.0]}), "effects.meso_structure.with.aggregate"),
    (lambda d: d["effects"]["meso_structure"]["with"].update(aggregates=0.4), "effects.meso_structure.with.aggregates"),
    (lambda d: d["effects"]["plate_friction"].update(baseline=0.0), "effects.plate_friction.baseline"),   # log scale
    (lambda d: d["effects"]["eccentricity"].update(alternative=80.0), "effects.eccentricity"),   # beyond the specimen
    (lambda d: d["effects"]["meso_structure"].update(alternative=0.9), "effects.meso_structure"),   # more grains than fit
])
def test_bad_effect_library_names_the_field(tmp_path, edit, field):
    d = json.loads(effects.LIBRARY.read_text())
    edit(d)
    p = tmp_path / "effects.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        effects.library(p)
    assert e.value.field == field, str(e.value)


def test_aggregates_the_specimen_cannot_hold_stop_before_the_run(tmp_path):
    p = tmp_path / "coarse.json"
    p.write_text(json.dumps({**MATERIAL, "name": "coarse", "aggregates": {
        "volume_fraction": 0.55, "diameter": [90.0, 100.0], "stiffness_ratio": 2.0, "strength_ratio": 1.0, "itz_factor": 0.5}}))
    d = {**json.loads(json.dumps(STUDY)), "material_sets": [str(p)], "determined_sets": [], "setup_series": None}
    q = tmp_path / "study.json"
    q.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        resolve_study(q)
    assert e.value.field == "aggregates.volume_fraction" and "study.json" in e.value.source, str(e.value)


@pytest.mark.parametrize("over, field", [({"radii": [5.0]}, "radii"), ({"radii": [5.0, 0.1]}, "radii[1]"),
                                         ({"tolerance_rel": -1}, "tolerance_rel"), ({"seed": [1, 2]}, "seed"),
                                         ({"material_set": "wc0.5-test"}, "material_set"),
                                         ({"radii": [5.0, 40.0]}, "radii[1]")])
def test_bad_resolution_config_names_the_field(tmp_path, over, field):
    from yade_scripts.resolution import load_config
    d = {**json.loads((ROOT / "configs/resolution.json").read_text()), **over}
    p = tmp_path / "res.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        load_config(p)
    assert e.value.field == field, str(e.value)


@pytest.mark.parametrize("over, field", [({"sweep_interval": 0}, "sweep_interval"), ({"sweep_interval": 2.5}, "sweep_interval"),
                                         ({"unwatch_fraction": 1.0}, "unwatch_fraction"), ({"unwatch": 0.5}, "unwatch"),
                                         ({"sweep_interval": "NaN"}, "sweep_interval")])
def test_bad_numerics_file_names_the_field(tmp_path, over, field):
    from materials import numerics
    p = tmp_path / "numerics.json"
    p.write_text(_dump({**json.loads(numerics.FILE.read_text()), **over}))
    with pytest.raises(ConfigError) as e:
        numerics.load(p)
    assert e.value.field == field and "numerics.json" in e.value.source, str(e.value)


def test_the_corpus_is_large():
    n = len(study_cases()) + len(material_cases()) + len(record_cases()) + 6 + 17 + 5 + 2
    assert n >= 150, n


def test_unknown_key_suggests_the_near_one():
    with pytest.raises(ConfigError) as e:
        schema.check_fields({"noise_rell": 1}, {"noise_rel": schema.number()}, "x.json")
    assert "did you mean 'noise_rel'" in str(e.value)


def _cli(*args, env=None):
    import os
    import subprocess
    e = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.run(["/usr/bin/python3", "-m", *args], capture_output=True, text=True, cwd=ROOT, env=e, timeout=120)


@pytest.mark.parametrize("over", [{"specimen_overides": {}}, {"workers": "two"}, {"loading_overrides": {"max_steps": 2.5}}])
def test_study_command_gives_one_line_no_traceback(tmp_path, over):
    p = tmp_path / "study.json"
    p.write_text(json.dumps({**STUDY, **over}))
    r = _cli("yade_scripts.study", str(p), "--no-report", env={"DEFA_RESULTS": str(tmp_path / "results")})
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "results").exists()     # nothing written before the input was whole


@pytest.mark.parametrize("args", [("inverse.determine", "determine", "paper-wc0.6"),
                                  ("yade_scripts.study", "configs/study-quick.json", "--no-report"),
                                  ("yade_scripts.resolution", "configs/resolution.json")])
def test_a_results_folder_that_cannot_be_made_is_one_line(tmp_path, args):
    """DEFA_RESULTS under a plain file: the command says so in one line, with no run started."""
    (tmp_path / "file").write_text("")
    r = _cli(*args, env={"DEFA_RESULTS": str(tmp_path / "file" / "results")})
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "Traceback" not in r.stderr, r.stderr
    assert str(tmp_path / "file") in r.stderr


@pytest.mark.parametrize("module", ["materials.strength", "postprocess.report", "postprocess.materials_table",
                                    "yade_scripts.study"])
def test_help_has_no_side_effects(tmp_path, module):
    r = _cli(module, "--help", env={"DEFA_RESULTS": str(tmp_path / "results")})
    assert r.returncode == 0 and "usage:" in r.stdout and not (tmp_path / "results").exists(), r.stderr


CONF = json.loads((ROOT / "configs/confounded-validation.json").read_text())


@pytest.mark.parametrize("over, field", [
    ({"offsets": {"cohesion": [1.1, 1.3], "friction": [0.8, 1.2], "ft": [0.8, 1.2]}}, "offsets.cohesion"),   # 1 not inside
    ({"offsets": {"cohesion": [0.8, 1.2], "friction": [0.8, 1.2]}}, "offsets"),                              # ft missing
    ({"offsets": {**CONF["offsets"], "kn": [0.8, 1.2]}}, "offsets"),                                          # unknown key
    ({"fractions": {"null": 0.7, "parameters_only": 0.5}}, "fractions"),
    ({"noise_rel": [0.05, 0.01]}, "noise_rel"),
    ({"effect_magnitudes": [0.0]}, "effect_magnitudes"),
    ({"determine": "configs/nothing.json"}, "determine"),
    ({"diagnosis": "configs/nothing.json"}, "diagnosis"),
    ({"magnitudes": [1.0]}, "magnitudes"),                                                                    # misspelt
    ({"specimens": 0}, "specimens"),
    ({"specimens": 2.5}, "specimens"),
    ({"factor_prior_sd": 0.0}, "factor_prior_sd"),
    ({"confirm_hypotheses": 9}, "confirm_hypotheses"),
    ({"confirm_refinements": -1}, "confirm_refinements"),
    ({"diagnosis_overrides": {"further_specimens": [{"specimen_overrides": {"radius": 4.0}, "features": ["onset_tau"]}]}},
     "further_specimens[0].features"),   # compared on the main specimen already
    ({"diagnosis_overrides": {"seed": [1, 2]}}, "seed"),
])
def test_bad_confounded_config_names_file_and_field(tmp_path, over, field):
    from inverse.runs.confounded import load_config
    p = tmp_path / "conf.json"
    p.write_text(json.dumps({**CONF, **over}))
    with pytest.raises(ConfigError) as e:
        load_config(p)
    assert field in str(e.value)


def test_a_confounded_validation_folder_resumes_only_with_its_own_configs(tmp_path):
    """A stopped validation resumes; the same seed with another config (here its noise) is refused,
    naming the config and the changed field, before any run, and the folder keeps its first configs."""
    from inverse.runs.confounded import claim_folder
    configs = {"confounded": CONF, "determine": DET, "diagnosis": VALID}
    claim_folder(tmp_path, "conf.json", configs)
    claim_folder(tmp_path, "conf.json", json.loads(json.dumps(configs)))   # a resume
    with pytest.raises(ConfigError) as e:
        claim_folder(tmp_path, "other.json", {**configs, "confounded": {**CONF, "noise_rel": [0.02, 0.04]}})
    assert e.value.source == "other.json" and e.value.field == "confounded.noise_rel", str(e.value)
    assert json.loads((tmp_path / "configs.json").read_text())["confounded"]["noise_rel"] == CONF["noise_rel"]


@pytest.mark.parametrize("field, value", [("ft", 0.0), ("peak_tau", 0.0), ("ft", None), ("peak_tau", None), ("friction", None)])
def test_determination_target_missing_or_not_positive_names_record_and_field(tmp_path, field, value):
    """A record the determination cannot fit (a target absent, or a strength <= 0: it fits
    logarithms) stops before any run, naming the record and the field. A friction slope of 0 is a
    measurement, out of reach of the model (tests/test_determination.py)."""
    from postprocess.experiments import targets_of
    rec = json.loads(json.dumps(RECORD))
    if value is None:
        rec["measured"].pop(field)
    else:
        rec["measured"][field] = {"value": value, "noise": 0.05}
    p = tmp_path / "mine.json"
    p.write_text(json.dumps(rec))
    with pytest.raises(ConfigError) as e:
        targets_of(load_record(p))
    assert "mine.json" in str(e.value) and f"measured.{field}" in str(e.value)


DET = json.loads((ROOT / "configs/determine.json").read_text())


@pytest.mark.parametrize("over, field", [
    ({"refine": {"specimen_overrides": {"radius": -1.0}, "max_iterations": 3}}, "radius"),
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iters": 3}}, "refine.max_iters"),     # misspelt
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 0}}, "refine.max_iterations"),
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "seeds": [1, 2, 3]}}, "refine.seeds"),
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "seeds": [1, 2, 3, 4], "screen_seeds": 4}},
     "refine.screen_seeds"),                                                                          # not fewer than the seeds
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "screen_seeds": 1}}, "refine.screen_seeds"),
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "seeds": [1, 2, 3, 4, 5], "screen_seeds": 4}},
     "refine.screen_chance"),                                                                         # screening needs it
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "screen_seeds": 2, "screen_chance": 1.0}},
     "refine.screen_chance"),                                                                         # (0, 1): 1 screens all
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "screen_seeds": 2, "screen_chance": "half"}},
     "refine.screen_chance"),
    ({"bounds": [1.2, 5.0]}, "bounds"),
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "loading_overrides": {"stop_fraction": 1.5}}},
     "stop_fraction"),                                                                                # the refine stage's loading
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2, "loading_overrides": {"stop_fractoin": 0.9}}},
     "stop_fractoin"),
    ({"start_factors": {"cohesion": 9.0, "friction": 0.6, "ft": 1.3}}, "start_factors.cohesion"),   # outside the bounds
    ({"start_factors": {"cohesion": 1.3, "friction": 0.6}}, "start_factors"),                        # one missing
    ({"start_factors": {"cohesion": 1.3, "friction": 0.6, "ft": 1.3, "fc": 1.0}}, "start_factors"),   # an unknown one
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2,
                 "resolution_ratio": {"peak_tau": 0.93, "mu": 1.0, "ft": -1.0}}}, "refine.resolution_ratio.ft"),
    ({"refine": {"specimen_overrides": {"radius": 2.5}, "max_iterations": 2,
                 "resolution_ratio": {"peak": 0.93, "mu": 1.0, "ft": 1.0}}}, "refine.resolution_ratio"),  # misspelt
])
def test_bad_determination_config_names_file_and_field(tmp_path, over, field):
    """The refine stage's specimen is checked with the rest, before the coarse search runs."""
    from inverse.runs.determination_config import load_config
    p = tmp_path / "det.json"
    p.write_text(json.dumps({**DET, **over}))
    with pytest.raises(ConfigError) as e:
        load_config(p)
    assert field in str(e.value) and "det.json" in str(e.value)


SIGCHECK = json.loads((ROOT / "configs/signature-check.json").read_text())


@pytest.mark.parametrize("over, field", [
    ({"effects": [{"effect": "tension_softenning", "magnitude": 1.0}]}, "effects[0].effect"),
    ({"effects": [{"effect": "eccentricity", "magnitude": 0.0}]}, "effects[0].magnitude"),
    ({"effects": [{"effect": "eccentricity", "magnitude": 1.0, "u": 1}]}, "effects[0].u"),
    ({"full_size": {"specimen_overrides": {"radius": -1.0}}}, "radius"),
    ({"seeds": [11]}, "seeds"), ({"confounded": "configs/none.json"}, "confounded"), ({"tolerance": 0.05}, "tolerance"),
])
def test_bad_signature_check_config_names_file_and_field(tmp_path, over, field):
    from inverse.runs.signature_check import load_config
    p = tmp_path / "sig.json"
    p.write_text(json.dumps({**SIGCHECK, **over}))
    with pytest.raises(ConfigError) as e:
        load_config(p)
    assert e.value.field == field and "sig.json" in e.value.source, str(e.value)


def _edited_facts(tmp_path, monkeypatch, which, edit):
    """params reading a copy of paper.json or assumed.json with one edit."""
    attr = {"paper": "PAPER_FILE", "assumed": "ASSUMED_FILE"}[which]
    d = json.loads(getattr(params, attr).read_text())
    edit(d)
    p = tmp_path / f"{which}.json"
    p.write_text(_dump(d))
    monkeypatch.setattr(params, attr, p)
    return p


@pytest.mark.parametrize("which, edit, field", [
    ("assumed", lambda d: d["steel"]["bar_diameter"].update(value=-10.0), "steel.bar_diameter.value"),
    ("assumed", lambda d: d["steel"]["bar_diameter"].update(value="10 mm"), "steel.bar_diameter.value"),
    ("assumed", lambda d: d["steel"]["ultimate_strain"].update(value="NaN"), "steel.ultimate_strain.value"),
    ("assumed", lambda d: d["steel"]["yield_strength"].update(value=600.0), "steel.yield_strength.value"),   # above the paper's 500
    ("assumed", lambda d: d["steel"].update(bar_diamter={"value": 12.0, "why": "x"}), "steel.bar_diamter"),
    ("assumed", lambda d: d["concrete_density"].update(value=23.0), "concrete_density.value"),
    ("assumed", lambda d: d["steel"].pop("E"), "steel.E"),
    ("paper", lambda d: d["concrete"]["0.6"]["nu"].update(value=0.6), "concrete.0.6.nu.value"),
    ("paper", lambda d: d["concrete"]["0.9"]["cohesion_test"].update(value=0.0), "concrete.0.9.cohesion_test.value"),
    ("paper", lambda d: d["concrete"]["0.6"].update(fck={"value": 30.0, "source": "x"}), "concrete.0.6.fck"),
    ("paper", lambda d: d["concrete"].pop("0.9"), "concrete"),
])
def test_bad_stated_facts_stop_the_study_before_any_run(tmp_path, monkeypatch, which, edit, field):
    """The paper's facts and our stated assumptions are inputs too: a bad edit is named at resolve time."""
    p = _edited_facts(tmp_path, monkeypatch, which, edit)
    with pytest.raises(ConfigError) as e:
        resolve_study(ROOT / "configs/study.json")
    assert f"{p}: field '{field}'" in str(e.value), str(e.value)


@pytest.mark.parametrize("src, dst, field", [
    ("paper-wc0.6", "paper-wc0.6", "TO"),      # its own determination: not blind
    ("paper-wc0.6", "paper-wc06", "TO"),       # misspelt: named before the missing determination is
    ("../paper-wc0.6", "paper-wc0.9", "FROM"),  # a path out of results/determine/
    ("paper-wc0.6", "paper-wc0.9", "FROM"),    # not determined in this results folder, none shipped
])
def test_bad_prediction_arguments_name_the_make_variable(tmp_path, monkeypatch, src, dst, field):
    from inverse.runs.prediction import predict
    from postprocess import results_io
    monkeypatch.setenv("DEFA_RESULTS", str(tmp_path))
    monkeypatch.setattr(results_io, "SHIPPED", tmp_path / "no-shipped-determinations")
    with pytest.raises(ConfigError) as e:
        predict(src, dst)
    assert e.value.source == "make predict" and e.value.field == field, str(e.value)
    assert not (tmp_path / "predict").exists()


def test_a_set_determined_from_a_record_file_outside_the_package_is_run(tmp_path, monkeypatch):
    """determined_sets names records of materials/experiments/ or any record `make determine` has a folder for."""
    monkeypatch.setenv("DEFA_RESULTS", str(tmp_path))
    (tmp_path / "determine" / "mine").mkdir(parents=True)
    (tmp_path / "determine" / "mine" / "summary.json").write_text(json.dumps({"material_set": {**MATERIAL, "name": "det-mine"}}))
    p = tmp_path / "study.json"
    p.write_text(json.dumps({**STUDY, "determined_sets": ["mine"]}))
    _, cases = resolve_study(p)
    assert any(c["material"]["name"] == "det-mine" for c in cases)


def test_a_checked_file_is_read_again_when_its_content_changes_and_an_error_is_raised_each_time(tmp_path):
    """schema.once_per_content keys on the file's bytes: two edits within one clock tick (same mtime)
    are both seen, a later read gets its own copy, and a bad file is refused on every read."""
    import os
    p, calls = tmp_path / "facts.json", []

    def checked(path):
        calls.append(path)
        return schema.load(path, {"v": schema.number(0.0, 1.0)})

    p.write_text('{"v": 0.5}')
    first = schema.once_per_content(checked, p)
    first["v"] = 99.0   # a caller's change does not reach the next reader
    assert schema.once_per_content(checked, p) == {"v": 0.5} and len(calls) == 1
    stamp = p.stat().st_mtime_ns
    p.write_text('{"v": 0.7}')
    os.utime(p, ns=(stamp, stamp))
    assert schema.once_per_content(checked, p) == {"v": 0.7} and len(calls) == 2
    p.write_text('{"v": 7}')
    for _ in range(2):
        with pytest.raises(ConfigError) as e:
            schema.once_per_content(checked, p)
        assert e.value.field == "v" and str(p) in e.value.source
    assert len(calls) == 4


@pytest.mark.parametrize("config", ["configs/study.json", "configs/specimen.json", "configs/loading.json",
                                    "configs/diagnosis.json", "configs/determine.json"])
def test_a_config_whose_top_level_is_a_list_is_named(tmp_path, config):
    from yade_scripts.cases import read_config
    p = tmp_path / "list.json"
    p.write_text(json.dumps([json.loads((ROOT / config).read_text())]))
    with pytest.raises(ConfigError) as e:
        read_config(p, "test")
    assert e.value.field == "(top level)" and "list.json" in e.value.source


def test_a_material_file_named_as_a_paper_set_with_other_values_is_refused(tmp_path):
    p = tmp_path / "mine.json"
    p.write_text(json.dumps({**MATERIAL, "cohesion": 9.0}))   # named wc0.6-test
    s = tmp_path / "study.json"
    s.write_text(json.dumps({**STUDY, "material_sets": ["wc0.6-test", str(p)]}))
    with pytest.raises(ConfigError) as e:
        resolve_study(s)
    assert e.value.field == "material_sets[1]" and "mine.json" in str(e.value) and "name" in str(e.value)
    p.write_text(json.dumps({**MATERIAL, "cohesion": 9.0, "name": "mine"}))
    p2 = tmp_path / "mine2.json"
    p2.write_text(json.dumps({**MATERIAL, "cohesion": 8.0, "name": "mine"}))
    s.write_text(json.dumps({**STUDY, "material_sets": [str(p), str(p2)]}))
    with pytest.raises(ConfigError) as e:   # two files, one name: their cases would share an id prefix
        resolve_study(s)
    assert e.value.field == "material_sets" and "mine" in str(e.value)


def test_a_curve_with_a_negative_shear_stress_is_refused(tmp_path):
    (tmp_path / "c.csv").write_text("gamma,tau\n0,0\n1e-4,-1.0\n2e-4,2.0\n")
    p = tmp_path / "mine.json"
    p.write_text(json.dumps({**RECORD, "curves": [{"file": "c.csv", "x": "gamma", "y": "tau", "noise_rel": 0.1}]}))
    with pytest.raises(ConfigError) as e:
        load_record(p)
    assert e.value.field == "tau" and "c.csv" in e.value.source


def test_a_record_whose_specimen_does_not_exist_is_refused(tmp_path):
    p = tmp_path / "mine.json"
    p.write_text(json.dumps({**RECORD, "specimen": "configs/no-such-specimen.json"}))
    with pytest.raises(ConfigError) as e:
        load_record(p)
    assert e.value.field == "specimen" and "mine.json" in e.value.source


@pytest.mark.parametrize("fc", ["1e308", "inf", "250"])
def test_strength_cli_refuses_an_fc_past_its_range(fc):
    import subprocess
    import sys
    p = subprocess.run([sys.executable, "-m", "materials.strength", fc], capture_output=True, text=True,
                       env={"PYTHONPATH": str(ROOT)})
    assert p.returncode == 2 and "FC" in p.stderr and p.stdout == ""


def test_a_users_record_is_diagnosed_by_path_and_a_bad_one_named(tmp_path):
    """make diagnose RECORDS=path/to/own.json: the record is read from its path before any run."""
    from inverse.runs.diagnosis_config import PAPER_SCHEMA, load_config
    own = tmp_path / "own.json"
    own.write_text(json.dumps({**RECORD, "name": "own"}))
    cfg, _ = load_config(ROOT / "configs/diagnosis.json", PAPER_SCHEMA, ({"records": [str(own)]}, "RECORDS"))
    assert cfg.records == [str(own)] and load_record(cfg.records[0])["name"] == "own"
    with pytest.raises(ConfigError) as e:
        load_config(ROOT / "configs/diagnosis.json", PAPER_SCHEMA, ({"records": [str(tmp_path / "none.json")]}, "RECORDS"))
    assert e.value.field == "records[0]" and "RECORDS" in e.value.source


def test_a_listed_record_make_determine_would_refuse_stops_the_study_before_any_run(tmp_path, monkeypatch):
    """determined_sets names a record at sigma_n 2 that has no determination yet: named now, not
    'no determination yet' and a refusal once the study's runs are done."""
    from postprocess import experiments
    from yade_scripts import study_cases
    recs = tmp_path / "experiments"
    recs.mkdir()
    (recs / "at-sn2.json").write_text(json.dumps({**RECORD, "name": "at-sn2", "sigma_n": 2.0}))
    monkeypatch.setattr(experiments, "RECORDS", recs)
    monkeypatch.setattr(study_cases, "RECORDS", recs)
    monkeypatch.setenv("DEFA_RESULTS", str(tmp_path / "results"))
    s = tmp_path / "study.json"
    s.write_text(json.dumps({**STUDY, "determined_sets": ["at-sn2"]}))
    with pytest.raises(ConfigError) as e:
        resolve_study(s)
    assert e.value.field == "determined_sets[0]" and "sigma_n" in str(e.value)
