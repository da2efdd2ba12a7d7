"""The package's layers, read from the source: only yade_scripts/model imports YADE, postprocess and
materials never import yade_scripts, the reference never imports the engine."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
YADE_IMPORT = re.compile(r"^\s*(from yade\b|import yade\b|.*yadeenv\.load\(\))", re.M)


def modules(folder):
    return [p for p in (ROOT / folder).rglob("*.py")]


def test_only_the_model_drives_yade():
    outside = [str(p.relative_to(ROOT)) for folder in ("yade_scripts", "postprocess", "materials", "inverse")
               for p in modules(folder) if "model" not in p.relative_to(ROOT).parts and YADE_IMPORT.search(p.read_text())]
    assert outside == []
    inside = [p.name for p in modules("yade_scripts/model") if YADE_IMPORT.search(p.read_text())]
    assert {"law.py", "scene.py", "shear_test.py"} <= set(inside)


def test_postprocess_and_materials_never_import_the_runner_or_the_inverse_tools():
    bad = [str(p.relative_to(ROOT)) for folder in ("postprocess", "materials") for p in modules(folder)
           if re.search(r"^\s*(from|import) (yade_scripts|inverse)\b", p.read_text(), re.M)]
    assert bad == []


def test_the_runner_never_imports_the_inverse_tools():
    bad = [str(p.relative_to(ROOT)) for p in modules("yade_scripts") if re.search(r"^\s*(from|import) inverse\b", p.read_text(), re.M)]
    assert bad == []


def test_the_inverse_numbers_are_pure():
    """inverse/numbers: numpy, SciPy, the standard library, materials' errors and each other; no
    runs, no result files, no YADE."""
    allowed = ("numpy", "scipy", "itertools", "collections", "math", "materials.errors", "inverse.numbers")
    found = {}
    for p in modules("inverse/numbers"):
        for a, b in re.findall(r"^\s*(?:from ([\w.]+) import|import ([\w.]+))", p.read_text(), re.M):
            if not (a or b).startswith(allowed):
                found.setdefault(p.name, []).append(a or b)
    assert found == {}


def test_the_reference_shares_only_table1_names_with_the_engine():
    text = (ROOT / "postprocess/reference_law.py").read_text()
    imports = {a or b for a, b in re.findall(r"^(?:from ([\w.]+) import|import ([\w.]+))", text, re.M)}
    assert imports <= {"numpy", "materials.table1"}, imports


def test_the_model_imports_what_the_readme_says():
    """README, code layout: yade_scripts/model imports materials, YADE, yade_scripts' cases,
    study_cases, specimen, loading and geometry, postprocess' results_io, reference_law, paraview and energy_balance."""
    allowed = {"yade_scripts.cases", "yade_scripts.study_cases", "yade_scripts.specimen", "yade_scripts.loading", "yade_scripts.geometry",
               "postprocess.results_io", "postprocess.reference_law", "postprocess.paraview", "postprocess.energy_balance",
               "postprocess"}
    found = set()
    for p in modules("yade_scripts/model"):
        for a, b in re.findall(r"^\s*(?:from ([\w.]+) import|import ([\w.]+))", p.read_text(), re.M):
            m = a or b
            if m.startswith(("yade_scripts", "postprocess")) and not m.startswith("yade_scripts.model"):
                found.add(m)
    assert found <= allowed, found - allowed


def test_no_validation_record_or_run_log_in_product_code_configs_or_the_model():
    """History goes into commit bodies and the validation log: no validation record id (seed-index,
    such as 14-02) or 'seeds 14-18' in the package's code, configs or MODEL.md."""
    pattern = re.compile(r"\b\d{1,2}-0\d\b(?!-)|\bseeds \d{1,2}-\d{1,2}\b")
    files = [p for folder in ("materials", "yade_scripts", "postprocess", "inverse", "configs") for p in (ROOT / folder).rglob("*")
             if p.suffix in (".py", ".json", ".md") and "determined" not in p.parts and "experiments" not in p.parts]
    found = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in files for m in pattern.finditer(p.read_text())]
    assert found == []


def test_the_inverse_tools_read_configs_as_typed_objects():
    """A config crosses the inverse tools' modules as the typed object its loader made
    (materials.schema.typed): no module looks a field up in a raw config dict."""
    raw = [f"{p.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}" for p in modules("inverse")
           for text in [p.read_text()] for m in re.finditer(r"\b\w*cfg\[\"|\b\w*cfg\.get\(", text)]
    assert raw == []
