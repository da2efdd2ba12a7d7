"""The confounded validation's records run side by side give what one after the other gives: each
record's result under its own name, a refused record's verdict in its place, the scores of the
whole key; and the pipelines run while one cluster is shared. The pipeline is a stand-in (no YADE):
what is checked is the orchestration."""
import json
import time
import types

import numpy as np
import pytest

from inverse import validation_log
from inverse.numbers import determination as det
from inverse.runs import confounded
from materials.errors import ConfigError
from yade_scripts import study

FINISH_ORDER = []


class StandIn:
    """A pipeline whose records finish in the reverse of their order; the third is refused."""

    def __init__(self):
        self.lib = types.SimpleNamespace(names=["prestress", "reinforcement"], specimens=[({"radius": 5.0}, None, None)],
                                         cfg=types.SimpleNamespace(workers=1, scheduler=None))
        self.feats = ["plate_cracking"]

    def sensitivities(self):
        return self

    def run_record(self, rec):
        i = int(rec["name"][-2:])
        assert study._SHARED, "a record's sweeps run on the shared cluster"
        time.sleep(0.05 * (6 - i))
        FINISH_ORDER.append(i)
        if i == 2:
            raise ConfigError(rec["name"], "measured.peak_tau", "a target the determination can meet", -1.0)
        effect = rec["effect"]
        f = dict(zip(det.PARAMETERS, [1.0 + 0.01 * i] * 3))
        return ({"record": rec["name"], "verdict": "attributed" if effect else "no gap", "effect": effect,
                 "magnitude": rec["magnitude"] if effect else None, "confidence": 1.0, "gaps": [],
                 "factors": f, "interval": {p: [0.5, 2.0] for p in det.PARAMETERS},
                 "interval_with_unrevealed": {p: [0.5, 2.0] for p in det.PARAMETERS},
                 "magnitude_interval": [0.0, 1.0] if effect else None,
                 "scatter": [1.0], "baseline_mean": [0.0], "limits": {}},
                {e: (lambda u: (np.array([u]),)) for e in self.lib.names})


def power(pl, noise, k):
    return {"from_magnitude": {}, "emulated": {"top1": None, "top1_ceiling": None, "revealable": 0, "null_attributed": 0,
                                               "null_cases": 0, "withheld_unexplained": None, "magnitude_coverage": None}}


def truth(pl, a, folder, specimens):
    """The stand-in's record: the truth in the open (the stand-in pipeline reads it; the real one cannot)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{a['name']}.json").write_text(json.dumps({"name": a["name"], "effect": a["effect"], "magnitude": a["magnitude"]}))


def test_records_side_by_side_each_under_its_name(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(confounded.Pipeline, "of_configs", classmethod(lambda cls, *a: StandIn()))
    monkeypatch.setattr(confounded, "truth_record", truth)
    monkeypatch.setattr(confounded.base_set_power, "at_base_set", power)
    monkeypatch.setattr(confounded, "load_record", lambda p: json.loads(p.read_text()))
    monkeypatch.setattr(confounded, "diagnose_record", lambda lib, rec, rerun: {"verdict": "no gap", "effect": None})
    monkeypatch.setattr(confounded.vd, "revealable", lambda *a: True)
    monkeypatch.setattr(confounded, "results_root", lambda: tmp_path)
    rows = []
    monkeypatch.setattr(validation_log, "read", lambda **kw: [])
    monkeypatch.setattr(validation_log, "append", lambda row: rows.append(row))
    monkeypatch.setattr(confounded, "pooled", lambda root: {"groups": []})
    FINISH_ORDER.clear()
    assert confounded.validate(901, 6) == 0
    assert FINISH_ORDER[0] > FINISH_ORDER[-1]   # they ran at once: the later ones finished first
    out = tmp_path / "confounded-validation" / "901"
    key = json.loads((out / "answers" / "key.json").read_text())
    results = json.loads((out / "results.json").read_text())
    assert list(results) == sorted(a["name"] for a in key)   # every record, in order
    for a in key:
        r = results[a["name"]]
        i = int(a["name"][-2:])
        if i == 2:
            assert r["verdict"].startswith("not determined") and "measured.peak_tau" in r["verdict"]
        else:   # its own result, not another record's
            assert r["effect"] == a["effect"] and r["factors"]["cohesion"] == pytest.approx(1.0 + 0.01 * i)
    s = json.loads((out / "scores.json").read_text())
    assert s["cases"] == 6 and s["records_usage"]["runs"] == 0 and "cores" in s["machine"]
    assert [c["verdict"] for c in s["per_case"]] == [results[a["name"]]["verdict"] for a in key]
    assert len(rows) == 1 and not study._SHARED   # the cluster is closed with the validation
    assert "truths and records: 0 runs" in capsys.readouterr().out
