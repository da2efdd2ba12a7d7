"""End to end on a tiny specimen: study config -> cases -> YADE runs -> figures and report whose
numbers match history.csv; reuse of finished cases; bad study configs stop before any run."""
import json
import re

import meshio
import numpy as np
import pandas as pd
import pytest

pytest.importorskip("yade_scripts.model.yadeenv").load()


def tiny_study(tmp_path, **over):
    study = {"name": "e2e", "specimen": "configs/specimen.json", "loading": "configs/loading.json",
             "specimen_overrides": {"radius": 10.0, "gauge_length": 60.0, "bar_link_span": 2},
             "loading_overrides": {"max_steps": 3000, "history_interval": 100, "plate_velocity": 100.0,
                                   "fast_factor": 1.0, "history_interval_cracking": 50,
                                   "vtk_interval": 1000},
             "material_sets": ["wc0.6-test"], "friction_series": {"material_kind": "test", "lateral_stress": [2.0]},
             "workers": 1, "scheduler": None}
    study.update(over)
    p = tmp_path / "study.json"
    p.write_text(json.dumps(study))
    return p


def test_study_runs_reports_and_reuses(tmp_path, results_dir, capsys):
    from yade_scripts import study
    p = tiny_study(tmp_path)
    assert study.main([str(p)]) == 0
    cases = [d for d in (results_dir / "e2e").iterdir() if d.is_dir()]
    assert len(cases) == 3  # the set itself, and the friction series for both w/c
    summary = json.loads((results_dir / "report-e2e" / "summary.json").read_text())
    for d in cases:
        run = json.loads((d / "run.json").read_text())
        h = pd.read_csv(d / "history.csv")
        assert run["completed"] and len(h) > 5
        steps = {}
        for name in ("disks", "links", "cracks"):   # one series each, at the same steps, the last one included
            listed = re.findall(r'file="([^"]+)"', (d / "vtk" / f"{name}.pvd").read_text())
            steps[name] = [int(f.split("-")[1].split(".")[0]) for f in listed]
            for f in listed:
                meshio.read(d / "vtk" / f)   # each file of the series is readable
        assert steps["disks"] == steps["links"] and steps["disks"][-1] == run["steps"]
        assert set(steps["cracks"]) <= set(steps["disks"]) and steps["cracks"][-1] == run["steps"]   # from the first crack
        links = meshio.read(d / "vtk" / f"links-{run['steps']}.vtu")
        assert {"Fn", "Fs", "state", "mode", "link_class"} <= set(links.cell_data)
        disks = meshio.read(d / "vtk" / f"disks-{run['steps']}.vtu")
        snap = np.load(d / "snapshots" / "post_peak.npz")
        assert disks.point_data["displacement"][:, :2] == pytest.approx(snap["xy"] - snap["xy0"])
        assert summary["cases"][run["case"]["case_id"]]["peak_tau"] == pytest.approx(h.tau.max() / 1e6)
    assert (results_dir / "report-e2e" / "index.html").exists()
    assert list((results_dir / "report-e2e" / "figures").glob("photoelastic_*.png"))
    capsys.readouterr()
    assert study.main([str(p), "--no-report"]) == 0
    assert "3 cases, 0 to run (3 finished before, reused)" in capsys.readouterr().out


def test_the_set_up_series_runs_without_bars_and_prestress_and_is_reported(tmp_path, results_dir):
    """The paper's preliminary set-up (no bars, no post-tension) beside its own: the changed case
    has no steel links and no prestress, and the report shows both crack patterns with the paper's
    words for each and counts their cracks by part."""
    from yade_scripts import study
    p = tiny_study(tmp_path, friction_series=None,
                   setup_series={"material_set": "wc0.6-test", "set_ups": {"neither": {"prestress": 0.0, "bar_rows": []}}})
    assert study.main([str(p)]) == 0
    runs = {json.loads((d / "run.json").read_text())["case"]["series"]: json.loads((d / "run.json").read_text())
            for d in (results_dir / "e2e").iterdir() if d.is_dir()}
    assert runs["setup"]["steel_links"] == 0 and runs["table2"]["steel_links"] > 0
    assert runs["setup"]["case"]["specimen"]["prestress"] == 0.0
    md = (results_dir / "report-e2e" / "index.md").read_text()
    part = md.split("## The paper's set-up taken apart")[1].split("\n## ")[0]
    for r in runs.values():
        assert f"crack_pattern_{r['case']['case_id']}" in part
    assert "upper and lower parts failed" in part and "the paper's set-up" in part
    assert (results_dir / "report-e2e" / "figures" / "crack_parts.png").exists()


@pytest.mark.parametrize("over,field", [({"material_sets": ["wc0.7-test"]}, "material_sets[0]"),
                                        ({"specimen_overrides": {"radius": -1}}, "radius"),
                                        ({"loading_overrides": {"damping": 2}}, "damping"),
                                        ({"specimen_overrides": {"interaction_range": 0.8}}, "interaction_range")])
def test_bad_study_stops_before_running(tmp_path, results_dir, over, field, capsys):
    from yade_scripts import study
    p = tiny_study(tmp_path, **over)
    assert study.main([str(p)]) == 2
    err = capsys.readouterr().err
    assert f"'{field}'" in err and "must be" in err
    assert not (results_dir / "e2e").exists()


def test_the_reinforced_tie_runs_and_its_bars_are_replayed_in_the_report(tmp_path, results_dir):
    """The study's reinforced tie: a tension case with bars, not read as its set's ft, whose report
    section states the closed-form plateau and the outside replay's verdict."""
    from yade_scripts import study
    p = tiny_study(tmp_path, friction_series=None,
                   reinforced_tension={"material_set": "wc0.6-test", "width": 60.0, "height": 120.0, "bar_columns": [0.5],
                                       "loading_overrides": {"max_displacement": 0.3}})
    assert study.main([str(p)]) == 0
    tie = next(d for d in (results_dir / "e2e").iterdir() if (d / "bars.npz").exists())
    run = json.loads((tie / "run.json").read_text())
    assert run["case"]["series"] == "reinforced_tension" and run["steel_links"] > 0
    md = (results_dir / "report-e2e" / "index.md").read_text()
    part = md.split("## Bars that carry the load: a reinforced tie")[1].split("\n## ")[0]
    assert "agree with the reference on every step" in part and "![reinforced_tie]" in part
    assert "Direct tension tests" not in md   # the tie is not a set's ft
