"""The shipped runs (materials/shipped-runs/) stand in for a run folder only where that folder has
not finished, only while they are of this model and features' code, and a shipped run simulated
again gives what was shipped."""
import gzip
import json

import pytest

from inverse.runs import shipped_runs as sr
from yade_scripts.cases import MODEL_VERSION

REFRESH = ("stale: simulate the runs again (make validate-confounded SEED=<int> N=1 builds them) and "
           "make ship-runs")


def shipped_files():
    return sorted(sr.SHIPPED_RUNS.glob("*.json.gz"))


@pytest.mark.parametrize("path", shipped_files(), ids=lambda p: p.name)
def test_a_shipped_file_is_of_this_model_and_features_code(path):
    d = json.loads(gzip.decompress(path.read_bytes()))
    assert d["made_with"] == sr.code_version(), f"{path.name}: " + REFRESH
    assert d["cases"], f"{path.name} ships no run"


def test_the_shipped_files_cover_the_diagnosis_library_and_the_base_set_tests():
    assert {p.name for p in shipped_files()} == {sr.file_of(f).name for f in sr.FOLDERS}


@pytest.fixture
def shipped_here(tmp_path, monkeypatch):
    """A results folder and a shipped file of one run, 'wc0.6-test-sn0-aaaa', in tmp_path."""
    results = tmp_path / "results"
    monkeypatch.setenv("DEFA_RESULTS", str(results))
    monkeypatch.setattr(sr, "SHIPPED_RUNS", tmp_path / "shipped")
    sr.shipped.cache_clear()
    (tmp_path / "shipped").mkdir()
    body = {"made_with": sr.code_version(),
            "cases": {"wc0.6-test-sn0-aaaa": {"features": {"peak_tau": 5.0}, "run": {"peak_tau": 5e6}}}}
    sr.file_of("diagnosis-runs").write_bytes(gzip.compress(json.dumps(body).encode()))
    yield results / "diagnosis-runs"
    sr.shipped.cache_clear()


def test_a_shipped_run_is_read_where_its_folder_has_not_finished(shipped_here):
    runs = shipped_here
    (runs / "wc0.6-test-sn0-aaaa").mkdir(parents=True)   # started, never finished
    case, other = {"case_id": "wc0.6-test-sn0-aaaa"}, {"case_id": "wc0.6-test-sn0-bbbb"}
    assert sr.to_run(runs, [case, other]) == [other]
    assert sr.features(runs, case) == {"peak_tau": 5.0}
    assert sr.run_values(runs, case) == {"peak_tau": 5e6}


def test_a_finished_folder_wins_over_the_shipped_run(shipped_here):
    f = shipped_here / "wc0.6-test-sn0-aaaa"
    f.mkdir(parents=True)
    (f / "run.json").write_text(json.dumps({"completed": True, "peak_tau": 6e6}))
    case = {"case_id": "wc0.6-test-sn0-aaaa"}
    assert sr.entry(shipped_here, case) is None
    assert sr.run_values(shipped_here, case)["peak_tau"] == 6e6


def test_a_shipped_file_of_another_model_version_is_not_used(shipped_here, monkeypatch):
    monkeypatch.setattr(sr, "MODEL_VERSION", MODEL_VERSION + 1)
    sr.shipped.cache_clear()
    assert sr.to_run(shipped_here, [{"case_id": "wc0.6-test-sn0-aaaa"}]) == [{"case_id": "wc0.6-test-sn0-aaaa"}]


def test_a_folder_outside_the_results_is_never_read_as_shipped(shipped_here, tmp_path):
    case = {"case_id": "wc0.6-test-sn0-aaaa"}
    assert sr.entry(tmp_path / "elsewhere" / "diagnosis-runs", case) is None


@pytest.mark.yade
def test_a_shipped_tension_run_simulated_again_gives_what_was_shipped(tmp_path):
    """The cheapest shipped runs (direct tension, a few seconds each) run again from their case."""
    from yade_scripts.study import run_case
    cases = sr.shipped("determine-runs/confounded")
    tension = sorted(k for k in cases if "-tension-" in k)
    assert tension, "no tension run shipped for determine-runs/confounded"
    shipped = cases[tension[0]]
    out = tmp_path / tension[0]
    run_case(shipped["case"], str(out))
    assert sr.case_features(out) == shipped["features"]
    run = json.loads((out / "run.json").read_text())
    assert {k: run[k] for k in shipped["run"] if k != "wall_time_s"} == \
        {k: v for k, v in shipped["run"].items() if k != "wall_time_s"}
