"""Finished runs shipped with the package, by case hash: what the diagnosis reads of each run that
every record starts from (the library's baseline and sensitivity runs, the parameter steps, the
targets at the base set with and without each effect), so that a clean clone does not simulate them
again. A run's own folder, where it has finished, always wins. The shipped file is used only while
the model version and postprocess/features.py are the ones it was made with.
make ship-runs (inverse.ship_runs) builds them and writes materials/shipped-runs/<folder>.json.gz
from the finished runs under results/."""
import gzip
import hashlib
import json
from functools import lru_cache

from inverse.method_version import canonical
from materials import params
from postprocess.features import case_features
from postprocess.results_io import ROOT, results_root
from yade_scripts.cases import MODEL_VERSION
from yade_scripts.study import case_done

SHIPPED_RUNS = ROOT / "materials" / "shipped-runs"
FEATURES_CODE = "postprocess/features.py"
RUN_FIELDS = ("test", "peak_tau", "ft", "wall_time_s")   # what a simulated test's macro values read of run.json
# The runs no record chose: the library's own series, and the tests of a validation's base set
LIBRARY_SERIES = ("baseline", "sensitivity", "parameter-step")
BASE_SET_PREFIX = "conf-"
FOLDERS = ("diagnosis-runs", "determine-runs/confounded")


def code_version():
    """What a shipped file must have been made with: the model version and the features' code."""
    text = canonical(FEATURES_CODE, (ROOT / FEATURES_CODE).read_text())
    return {"model_version": MODEL_VERSION, "features_code": hashlib.sha256(text.encode()).hexdigest()[:12]}


def file_of(folder):
    return SHIPPED_RUNS / f"{folder.replace('/', '--')}.json.gz"


@lru_cache(maxsize=None)
def shipped(folder):
    """case_id -> {"case", "features", "run"} shipped for results/<folder>; {} where none is, or where it
    was made with another model or features' code (tests/test_shipped_runs.py says so)."""
    p = file_of(folder)
    if not p.is_file():
        return {}
    d = json.loads(gzip.decompress(p.read_bytes()))
    return d["cases"] if d["made_with"] == code_version() else {}


def folder_name(runs_dir):
    """The runs folder as named under the results folder ('diagnosis-runs', 'determine-runs/confounded')."""
    try:
        return runs_dir.resolve().relative_to(results_root()).as_posix()
    except ValueError:
        return None


def entry(runs_dir, case):
    """The shipped entry of a case that has not finished in its own folder; None otherwise."""
    if case_done(runs_dir / case["case_id"]):
        return None
    name = folder_name(runs_dir)
    return shipped(name).get(case["case_id"]) if name else None


def to_run(runs_dir, cases):
    """The cases that neither finished in their folder nor are shipped."""
    return [c for c in cases if entry(runs_dir, c) is None]


def features(runs_dir, case):
    """A run's features: from its folder, else shipped."""
    e = entry(runs_dir, case)
    return dict(e["features"]) if e else case_features(runs_dir / case["case_id"])


def run_values(runs_dir, case):
    """A run's run.json values that the tests read (RUN_FIELDS): from its folder, else shipped."""
    e = entry(runs_dir, case)
    return dict(e["run"]) if e else json.loads((runs_dir / case["case_id"] / "run.json").read_text())


def chosen_by_no_record(case):
    """A library run, or a test of a validation's base set (named conf-<material set>; a record's
    own tests carry its name after that)."""
    name = case["material"]["name"]
    return case.get("series") in LIBRARY_SERIES or \
        name in {BASE_SET_PREFIX + s.name for s in params.all_paper_sets()}


def ship(folder):
    """Write the shipped file of results/<folder> from its finished runs that no record chose."""
    root = results_root() / folder
    cases = {}
    for d in sorted(root.iterdir()) if root.is_dir() else []:
        if not case_done(d):
            continue
        run = json.loads((d / "run.json").read_text())
        if not chosen_by_no_record(run["case"]):
            continue
        cases[d.name] = {"case": run["case"], "features": case_features(d),
                         "run": {k: run[k] for k in RUN_FIELDS if k in run}}
    body = json.dumps({"made_with": code_version(), "cases": cases}, sort_keys=True).encode()
    SHIPPED_RUNS.mkdir(parents=True, exist_ok=True)
    tmp = file_of(folder).with_suffix(".tmp")   # through a temporary file: a crash leaves the old one
    tmp.write_bytes(gzip.compress(body, mtime=0))
    tmp.replace(file_of(folder))
    return len(cases)
