"""The determinations shipped in materials/determined/ (the sets a fresh clone's study runs) are
current: made by this model version from these configs, they meet their records at full size, and
the predictions between them start from them. No YADE: their summaries are read."""
import json

import pytest

from inverse.runs.determination_config import determination_key, load_config
from materials import params
from postprocess.experiments import load_record
from postprocess.results_io import SHIPPED
from yade_scripts.cases import MODEL_VERSION, ROOT, full_size_radius

RECORDS = json.loads((ROOT / "configs/study.json").read_text())["determined_sets"]
REFRESH = ("refresh them: make determine RECORD={r} for each record, make predict FROM=... TO=... both ways, "
           "then make ship-determinations")


def shipped(record):
    p = SHIPPED / "determine" / f"{record}.json"
    assert p.exists(), f"{p} missing; " + REFRESH.format(r=record)
    return json.loads(p.read_text())


@pytest.mark.parametrize("record", RECORDS)
def test_a_shipped_determination_is_of_this_model_and_config(record):
    s = shipped(record)
    now = {"model_version": MODEL_VERSION, "config_key": determination_key(record, load_config("configs/determine.json"))}
    assert {k: s["provenance"][k] for k in now} == now, \
        f"the shipped determination of {record} is stale; " + REFRESH.format(r=record)


@pytest.mark.parametrize("record", RECORDS)
def test_a_shipped_determination_meets_its_record_at_full_size(record):
    """The determination's own tolerances: peak tau and ft relative, mu absolute."""
    s, rec = shipped(record), load_record(record)
    cfg, _ = load_config("configs/determine.json")
    tol = cfg.tolerance
    assert s["verdict"] == "determined" and s["specimen"]["radius_mm"] == full_size_radius()
    assert len(s["specimen"]["seeds"]) >= 8
    sim, v = s["simulated"], rec["values"]
    assert abs(sim["peak_tau"]["mean"] / v["peak_tau"] - 1) <= tol["peak_tau"]
    assert abs(sim["ft"]["mean"] / v["ft"] - 1) <= tol["ft"]
    assert abs(sim["mu"]["mean"] - v["friction"]) <= tol["mu"]
    params.MaterialSet.within(s["material_set"], "shipped")   # a set the study can run
    for p, q in s["parameters"].items():   # the answer inside its own interval
        assert q["lo"] <= q["value"] <= q["hi"], p


@pytest.mark.parametrize("src, dst", [(a, b) for a in RECORDS for b in RECORDS if a != b])
def test_a_shipped_prediction_starts_from_the_shipped_determination(src, dst):
    p = SHIPPED / "predict" / f"{src}-to-{dst}.json"
    assert p.exists(), f"{p} missing; " + REFRESH.format(r=src)
    pred = json.loads(p.read_text())
    assert pred["provenance"]["from_config_key"] == shipped(src)["provenance"]["config_key"], \
        f"{p.name} was predicted from another determination; " + REFRESH.format(r=src)
    assert pred["provenance"]["model_version"] == MODEL_VERSION and pred["radius_mm"] == full_size_radius()
