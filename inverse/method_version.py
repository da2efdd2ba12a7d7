"""The method version: a hash of what decides a determination's or a diagnosis's verdict, the
code (its syntax tree without docstrings, so a comment or docstring edit is the same method) and
the configs (without their `_` notes), with the simulation model's version. A score counts as a
test of a method only on records drawn after its version was committed (validation/README.md)."""
import ast
import hashlib
import json
import subprocess

from postprocess.results_io import ROOT

METHOD_FILES = (
    "inverse/numbers/gaps.py", "inverse/numbers/signatures.py", "inverse/numbers/attribution.py",
    "inverse/numbers/verdicts.py", "inverse/numbers/emulation.py", "inverse/numbers/confounding.py",
    "inverse/numbers/determination.py", "inverse/numbers/blind_scores.py", "inverse/numbers/confounded_scores.py",
    "inverse/numbers/joined.py",
    "inverse/runs/effects.py", "inverse/runs/library.py", "inverse/runs/blind.py", "inverse/runs/pipeline.py",
    "inverse/runs/truths.py", "inverse/runs/confounded.py", "inverse/runs/determination_config.py",
    "inverse/runs/simulated_tests.py", "inverse/runs/determination.py", "inverse/runs/prediction.py",
    "inverse/runs/confirmation.py", "inverse/runs/base_set_power.py", "inverse/runs/diagnosis_config.py",
    "inverse/runs/shipped_runs.py",
    "inverse/diagnose.py", "inverse/determine.py",
    "postprocess/features.py", "postprocess/experiments.py", "yade_scripts/cases.py",
    "configs/diagnosis.json", "configs/diagnosis-validation.json", "configs/diagnosis-validation-setup.json",
    "configs/confounded-validation.json",
    "configs/determine.json", "materials/effects.json",
    # the simulated specimen, its loading and the assumed steel: every run a verdict reads is made with them
    "configs/specimen.json", "configs/loading.json", "materials/assumed.json",
)


def canonical(path, text):
    """What of a file decides the method: a Python module's tree without docstrings, a JSON
    config's fields without its `_` notes."""
    if path.endswith(".json"):
        d = json.loads(text)
        return json.dumps({k: v for k, v in d.items() if not k.startswith("_")}, sort_keys=True)
    tree = ast.parse(text)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and \
                isinstance(getattr(body[0], "value", None), ast.Constant) and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree)


def version_of(read, files=METHOD_FILES):
    """The hash (12 hex digits) of the method files as read(path) gives their text."""
    h = hashlib.sha256()
    for path in files:
        h.update(path.encode() + b"\0" + canonical(path, read(path)).encode() + b"\0")
    return h.hexdigest()[:12]


def method_version():
    """The method version of the working tree."""
    return version_of(lambda path: (ROOT / path).read_text())


def at_commit(commit):
    """The method version of a commit of this repository; None where it lacks a method file or
    git cannot show it."""
    def read(path):
        p = subprocess.run(["git", "show", f"{commit}:{path}"], capture_output=True, text=True, cwd=ROOT)
        if p.returncode != 0:
            raise LookupError(path)
        return p.stdout
    try:
        return version_of(read, files_of(read(__name__.replace(".", "/") + ".py")))
    except (LookupError, OSError, SyntaxError, ValueError):   # JSONDecodeError is a ValueError
        return None


def files_of(source):
    """The METHOD_FILES a version of this module lists: a commit's method version is read with
    that commit's own list, so adding a file to it leaves the earlier versions as they were."""
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "METHOD_FILES" for t in node.targets):
            return ast.literal_eval(node.value)
    raise LookupError("METHOD_FILES")
