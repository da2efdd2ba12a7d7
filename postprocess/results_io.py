"""Small helpers for writing results safely: atomic writes, never a silent overwrite."""
import json
import os
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "materials" / "determined"   # the determinations and predictions that come with the package


def results_root():
    """The results folder: DEFA_RESULTS as the environment says now, else results/ of the package."""
    return Path(os.environ.get("DEFA_RESULTS", ROOT / "results")).resolve()


def determination_summary(kind, name):
    """A determination's (kind "determine", name the record) or a blind prediction's (kind "predict",
    name "<from>-to-<to>") summary: the user's own under results/<kind>/<name>/, else the one shipped
    in materials/determined/<kind>/<name>.json. -> (path, dict), or (None, None) where neither exists."""
    for p in (results_root() / kind / name / "summary.json", SHIPPED / kind / f"{name}.json"):
        if p.exists():
            return p, json.loads(p.read_text())
    return None, None


def git_commit():
    """The package's commit, where it is a git checkout (None otherwise): which code made a result."""
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip() or None
    except OSError:
        return None


def write_atomic(path, text):
    """Write through a temporary file and rename, so a crash never leaves half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_json(path, data):
    write_atomic(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def write_result(path, data, volatile=()):
    """Write a derived result (JSON data, or text); an earlier result there that differs, apart from the
    volatile keys of a JSON result (a wall time), is moved aside first and named, never overwritten.
    -> the kept earlier path, or None."""
    path = Path(path)
    text = data if isinstance(data, str) else json.dumps(data, indent=2, sort_keys=True) + "\n"
    kept = None
    if path.exists() and _comparable(path.read_text(), isinstance(data, str), volatile) != \
            _comparable(text, isinstance(data, str), volatile):
        kept = move_aside(path, ", which differs,")
    write_atomic(path, text)
    return kept


def _comparable(text, is_text, volatile):
    if is_text:
        return text
    try:
        d = json.loads(text)
    except json.JSONDecodeError:
        return text
    return {k: v for k, v in d.items() if k not in volatile} if isinstance(d, dict) else d


def write_summary(folder, summary, page):
    """A command's result: summary.json and its page summary.md in `folder` (write_result's rules).
    -> the page."""
    write_result(Path(folder) / "summary.json", summary)
    write_result(Path(folder) / "summary.md", page)
    return page


def move_aside(path, why=""):
    """Keep an existing result: rename it with a timestamp instead of overwriting it, and say so."""
    path = Path(path)
    if path.exists():
        stamp = time.strftime("%Y%m%d-%H%M%S")
        dest = path.with_name(f"{path.name}.old-{stamp}")
        n = 1
        while dest.exists():
            dest = path.with_name(f"{path.name}.old-{stamp}-{n}")
            n += 1
        path.rename(dest)
        print(f"kept the earlier {path.name}{why} as {dest}", flush=True)
        return dest
    return None
