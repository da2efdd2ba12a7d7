"""Every field of every input file, set to a value of the wrong kind, and an unknown key at every
level: the file's loader either accepts the value or raises a ConfigError that names that file (never
another exception, never only a nested file's name). An unknown key is always refused. The
mutations are generated from the real files, so a field added later is covered too."""
import copy
import json
from pathlib import Path

import pytest

from inverse.runs import confounded as conf
from inverse.runs import determination_config as dcfg
from inverse.runs import effects, signature_check
from inverse.runs import diagnosis_config as dcf
from materials import numerics, params
from materials.errors import ConfigError
from postprocess.experiments import load_record
from yade_scripts import resolution
from yade_scripts.cases import ROOT
from yade_scripts.study_cases import resolve_study
from yade_scripts.loading import validate_loading
from yade_scripts.specimen import load_specimen

WRONG = ["x", -1e9, 1e9, None, [], {}, True, 0]
TYPO = "zz_typo"


def _patched(attr):
    """A loader of a package data file that params reads from a module path."""
    def load(path, monkeypatch):
        monkeypatch.setattr(params, attr, Path(path))
        if attr == "CALIBRATION_FILE":
            return [params.calibration_factors(a) for a in ("hex", "disordered-0.1")]
        return resolve_study(ROOT / "configs/study.json")   # reads the facts and the assumptions
    return load


def _plain(f):
    return lambda path, monkeypatch: f(path)


LOADERS = {
    "configs/study.json": _plain(resolve_study), "configs/study-quick.json": _plain(resolve_study),
    "configs/determine.json": _plain(dcfg.load_config),
    "configs/confounded-validation.json": _plain(conf.load_config),
    "configs/diagnosis.json": _plain(lambda p: dcf.load_config(p, dcf.PAPER_SCHEMA)),
    "configs/diagnosis-validation.json": _plain(lambda p: dcf.load_config(p, dcf.VALIDATION_SCHEMA)),
    "configs/diagnosis-validation-setup.json": _plain(lambda p: dcf.load_config(p, dcf.VALIDATION_SCHEMA)),
    "configs/resolution.json": _plain(resolution.load_config), "configs/resolution-sn2.json": _plain(resolution.load_config),
    "configs/resolution-tension.json": _plain(resolution.load_config),
    "configs/signature-check.json": _plain(signature_check.load_config),
    "configs/specimen.json": _plain(load_specimen),
    "configs/loading.json": _plain(lambda p: validate_loading(json.loads(Path(p).read_text()), p)),
    "materials/experiments/paper-wc0.6.json": _plain(load_record),
    "materials/effects.json": _plain(lambda p: effects.library(Path(p))),
    "materials/numerics.json": _plain(lambda p: numerics.load(Path(p))),
    "materials/calibration_factors.json": _patched("CALIBRATION_FILE"),
    "materials/paper.json": _patched("PAPER_FILE"),
    "materials/assumed.json": _patched("ASSUMED_FILE"),
}


def field_paths(d, at=()):
    """Every field's path (into the first two items of a list), comments ('_' keys) left out."""
    items = d.items() if isinstance(d, dict) else enumerate(d[:2]) if isinstance(d, list) else ()
    for k, v in items:
        if isinstance(k, str) and k.startswith("_"):
            continue
        yield at + (k,)
        yield from field_paths(v, at + (k,))


def mutations(base):
    yield (TYPO,), 1
    for p in field_paths(base):
        for v in WRONG:
            yield p, v
        node = base
        for k in p:
            node = node[k]
        if isinstance(node, dict):
            yield p + (TYPO,), 1


def _set(d, path, v):
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = v


@pytest.mark.parametrize("name", list(LOADERS))
def test_every_mutated_field_is_accepted_or_named_in_its_file(tmp_path, monkeypatch, name):
    base = json.loads((ROOT / name).read_text())
    target = tmp_path / f"mutated-{Path(name).name}"
    wrong = []
    for path, v in mutations(base):
        d = copy.deepcopy(base)
        _set(d, path, v)
        target.write_text(json.dumps(d))
        with monkeypatch.context() as m:
            try:
                LOADERS[name](str(target), m)
            except ConfigError as e:
                if str(target) not in str(e):
                    wrong.append((path, v, f"names another file: {e}"))
                continue
            except Exception as e:   # noqa: BLE001 - any other exception is the defect looked for
                wrong.append((path, v, f"{type(e).__name__}: {e}"))
                continue
        if path[-1] == TYPO:
            wrong.append((path, v, "unknown key accepted"))
    assert wrong == [], "\n".join(map(str, wrong[:20]))
