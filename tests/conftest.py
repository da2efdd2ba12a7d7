import os
import sys
from pathlib import Path

# YADE in the tests runs one OpenMP thread, as every case does (yade_scripts/model/__init__.py);
# set before any test module imports numpy or scipy, which can load OpenMP first
os.environ.setdefault("OMP_NUM_THREADS", "1")

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


@pytest.fixture
def results_dir(tmp_path, monkeypatch):
    """Each test writes results into its own folder, never into the user's results/."""
    monkeypatch.setenv("DEFA_RESULTS", str(tmp_path / "results"))
    return tmp_path / "results"


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "yade" in item.nodeid.split("::")[0] or item.get_closest_marker("yade"):
            item.add_marker(pytest.mark.yade)


@pytest.fixture(autouse=True)
def _work_in_tmp(tmp_path, monkeypatch):
    """YADE's JCFpm writes its crack file into the working folder: keep it out of the repo."""
    monkeypatch.chdir(tmp_path)
