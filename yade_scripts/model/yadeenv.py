"""Import YADE as a module from Debian's /usr/bin/python3 (its dist-packages link is broken)."""
import glob
import os
import subprocess
import sys
from pathlib import Path

YADE_VERSION_REQUIRED = "2023.02a"


def yade_py_dir():
    hits = sorted(glob.glob("/usr/lib/*/yade-double/py")) or sorted(glob.glob("/usr/lib/*/yade*/py"))
    if not hits:
        raise RuntimeError("YADE's py folder not found under /usr/lib/*/yade*/py: run `make setup` "
                           "(installs Debian's yade package)")
    return hits[0]


def load():
    """Return the yade module, importing it once; quiet about its banner."""
    if "yade" not in sys.modules:
        sys.path.insert(0, yade_py_dir())
    import yade  # noqa: E402
    import yade.config
    if yade.config.version != YADE_VERSION_REQUIRED:
        raise RuntimeError(f"YADE {YADE_VERSION_REQUIRED} required, found {yade.config.version}")
    return yade


def version():
    load()
    import yade.config
    return yade.config.version


def working_folder(folder, module, argv):
    """JCFpm writes its crack file into the process's working folder, so a YADE run works in its
    results folder. Returns None when this process already does; otherwise runs
    `python3 -m module argv` (absolute paths) in `folder` and returns its exit code."""
    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    if Path.cwd().resolve() == folder:
        return None
    root = str(Path(__file__).resolve().parents[2])   # the package root
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)}
    if env.get("DEFA_RESULTS"):   # a relative results folder means the caller's, not the child's
        env["DEFA_RESULTS"] = str(Path(env["DEFA_RESULTS"]).resolve())
    return subprocess.run([sys.executable, "-m", module, *map(str, argv)], cwd=folder, env=env).returncode
