"""A reinforced tie in YADE: once the concrete has cracked through, its bar carries the load at the
closed-form yield force, then breaks, and the outside replay of its recorded bar ends agrees."""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from materials import params
from postprocess import bar_replay
from postprocess.reinforced_tie import plateau_reached
from yade_scripts.cases import make_case, read_base, tension_case

ROOT = Path(__file__).resolve().parent.parent


def test_a_bar_yields_at_its_closed_form_force_then_breaks(tmp_path):
    spec, loading = read_base({"specimen": "configs/specimen.json", "loading": "configs/loading.json"}, "test")
    loading.update(plate_velocity=40.0, max_displacement=0.5)
    case = tension_case(make_case("test", "reinforced_tension", params.named_set("wc0.6-test", "test", "m").to_dict(),
                                  {**spec, "lateral_stress": 0.0}, loading),
                        {"width": 50.0, "height": 100.0, "bar_columns": [0.5]})
    case["steel"] = {"ultimate_strain": 0.005}   # a short plastic stretch: rupture within a few thousand steps
    p = tmp_path / "case.json"
    p.write_text(json.dumps(case))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    r = subprocess.run(["/usr/bin/python3", "-m", "yade_scripts.model.tension_test", str(p), str(tmp_path / "out")],
                       env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    run = json.loads((tmp_path / "out/run.json").read_text())
    assert run["events_by_mode"]["steel_yield"] >= 1 and run["events_by_mode"]["steel_rupture"] == 1, run["events_by_mode"]
    assert not run["reached_max_displacement"]   # it stopped because the bar broke
    bars = tmp_path / "out/bars.npz"
    rep = bar_replay.replay(bars)
    assert rep["events_agree"] and rep["max_force_difference_rel"] < 1e-9, rep
    d = np.load(bars)
    hist = pd.read_csv(tmp_path / "out/history.csv")
    reached, rows = plateau_reached(hist, sorted(zip(d["event_step"].tolist(), d["event_mode"].tolist())))
    closed = bar_replay.yield_plateau(bars, 1)
    assert rows >= 5 and reached == pytest.approx(closed, rel=0.01)   # 78.5 mm2 x 400 N/mm2 over 50 x 100 mm2
    assert hist["stress"].iloc[-1] < 0.05 * closed                     # nothing holds the block once it broke
