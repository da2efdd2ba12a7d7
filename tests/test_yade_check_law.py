"""Assembly cross-check on a small specimen: YADE's Table 1 composition and the numpy reference
replaying the recorded kinematics reach the same events at the same steps (make check-law in small)."""
import json
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


import numpy as np
import pytest


@pytest.mark.parametrize("disorder", [0.0, 0.1])   # regular lattice, and random radii (links of unequal L0)
def test_assembly_events_agree_with_reference(tmp_path, disorder):
    cfg = json.loads((ROOT / "configs/check-law.json").read_text())
    cfg["specimen_overrides"].update({"radius": 20.0, "gauge_length": 80.0, "packing_disorder": disorder})
    # fast enough to break the specimen in a few thousand steps, at the study's sweep interval
    # (configs/loading.json). The 31-disk random packing fails in one burst, where links flip
    # between tension and compression from one step to the next: the friction switch must follow.
    # (configs/check-law.json steps the lattice at 0.35 of its exact critical step, the random packing
    # keeps 0.8 of its Gershgorin one: both give per-step shear increments below C / ks at these speeds)
    cfg["loading_overrides"].update({"max_steps": 5000 if disorder else 2500, "plate_velocity": 100.0 if disorder else 400.0})
    if disorder:
        cfg["loading_overrides"]["dt_safety"] = 0.8
    cfg["mechanisms"]["meso_structure"]["aggregates"].update(diameter=[80.0, 100.0], volume_fraction=0.25)   # grains of a few 40 mm disks
    p = tmp_path / "check.json"
    p.write_text(json.dumps(cfg))
    env = {**os.environ, "DEFA_RESULTS": str(tmp_path / "results"), "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    r = subprocess.run(["/usr/bin/python3", "-m", "yade_scripts.model.check_law", str(p)], env=env, cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads((tmp_path / "results/check-law/summary.json").read_text())
    assert s["events"] >= 10, s            # the specimen must actually fail, or the check says nothing
    assert {"tension_cutoff", "separation"} <= set(s["events_by_mode"]), s["events_by_mode"]
    assert s["events_only_in_yade"] == 0 and s["events_only_in_reference"] == 0, s
    assert s["switch_lag_breaks"] == 0, s
    assert s["other_row_breaks"] > 0, s     # the case does exercise the re-judged breaks
    assert s["mode_agreement"] == 1.0 and s["step_agreement"] == 1.0, s["mismatches"]
    assert s["snapshot_violations"] == 0
    # YADE turns the shear force with the contact by a first-order rotation (ScGeom::rotate), the
    # reference keeps a scalar in the exact tangent frame: |Fs| / (ks sum ds) drifts slowly with the
    # contact's rotation (measured: 2.7e-6 of the strength on the lattice, 7.4e-5 on the disordered
    # packing whose links turn more); a wrong Table 1 branch would be of order 1.
    assert s["max_force_difference_rel"] < 1e-3
    assert s["max_event_force_difference_rel"] < 1e-3     # events carry the forces judged at their step
    # the outside replay: kinematics from positions and rotations, strengths from the material set and the seed
    agrees_with_reference(s)
    m = s["mechanisms"]   # each mechanism on, in its own run: the same agreement, and the mechanism at work
    assert set(m) == {"tension_softening", "precracks", "meso_structure", "dashpots"}
    for name, sm in m.items():
        agrees_with_reference(sm)
    d = m["dashpots"]["dashpots"]   # the engine's dashpot forces against the reference's from the positions
    assert d["dashpots"] and d["max_dashpot_force_rel"] > 1e-3 and d["max_dashpot_force_difference_rel"] < 1e-6, d
    assert not s["dashpots"]["dashpots"]
    assert m["tension_softening"]["bridges_open"] + m["tension_softening"]["bridges_ended"] > 0
    assert m["precracks"]["precracked_links"] > 0
    zm = np.load(tmp_path / "results/check-law/links-meso_structure.npz")
    assert len(np.unique(np.round(zm["kn"] / zm["kn"].min(), 9))) == 2 and len(zm["aggregates"]) > 0
    st = s["steel"]   # the bars (configs/check-law.json) against the reference's bar law
    assert st["steel_links"] > 0 and st["steel_events_agree"] and st["max_steel_force_difference_rel"] < 1e-9, st
    b = s["bars"]     # the run whose weak bars yield and break: every steel event at the reference's step
    agrees_with_reference(b)
    assert {"steel_yield", "steel_rupture"} <= set(b["steel"]["steel_events_by_mode"]), b["steel"]
    assert b["steel"]["steel_events_agree"] and b["steel"]["max_steel_force_difference_rel"] < 1e-9, b["steel"]
    z = np.load(tmp_path / "results/check-law/links.npz")
    assert len(z["event_step"]) == s["events"] and z["links"].shape == (s["links"], 2)


def agrees_with_reference(s):
    assert s["mode_agreement"] == 1.0 and s["step_agreement"] == 1.0, s["mismatches"]
    assert s["events_only_in_yade"] == 0 and s["events_only_in_reference"] == 0 and s["switch_lag_breaks"] == 0, s
    assert s["snapshot_violations"] == 0 and s["max_force_difference_rel"] < 1e-3, s
    # every crack record judged at its step and matched to its link by its exact contact point
    assert s["unjudged_rows"] == 0 and s["inexact_matches"] == 0, s
    o = s["outside_replay"]   # kinematics from positions and rotations, parameters from the material set and the seed
    assert o["parameters_equal_engine"] and o["max_ds_difference_rel"] < 1e-9, o
    assert o["mode_agreement"] == 1.0 and o["step_agreement"] == 1.0 and o["max_force_difference_rel"] < 1e-3, o["mismatches"]
