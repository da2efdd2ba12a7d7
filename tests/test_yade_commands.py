"""Every command the Makefile runs from this package is a command: it answers --help with its
usage and writes nothing (a module that lost its main would exit 0 silently and do nothing)."""
import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODULES = sorted(set(re.findall(r"\$\(PY\) -m ((?:yade_scripts|postprocess|materials|inverse)[\w.]*)",
                                (ROOT / "Makefile").read_text())))


def test_the_makefile_names_the_package_commands():
    assert {"yade_scripts.study", "yade_scripts.model.calibrate", "yade_scripts.model.check_law", "inverse.diagnose",
            "inverse.determine"} <= set(MODULES)


@pytest.mark.parametrize("module", MODULES)
def test_every_make_command_answers_help(tmp_path, module):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "DEFA_RESULTS": str(tmp_path / "results")}
    r = subprocess.run(["/usr/bin/python3", "-m", module, "--help"], env=env, cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and "usage:" in r.stdout, (module, r.stdout[-500:], r.stderr[-500:])
    assert not (tmp_path / "results").exists()
