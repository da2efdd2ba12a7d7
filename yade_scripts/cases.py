"""Expand a study config into fully resolved cases, each named by a hash of itself. Pure Python."""
import hashlib
import json
from pathlib import Path

from materials import params
from materials.errors import ConfigError, require_fields, require_number
from yade_scripts.loading import validate_loading
from yade_scripts.specimen import load_specimen

ROOT = Path(__file__).resolve().parent.parent
STUDY_FIELDS = ("name", "specimen", "loading", "material_sets", "friction_series", "workers", "scheduler")


def _strip(d):
    return {k: v for k, v in d.items() if not k.startswith("_")}


def _read(path, source):
    p = ROOT / path if not Path(path).is_absolute() else Path(path)
    try:
        return _strip(json.loads(p.read_text()))
    except (OSError, json.JSONDecodeError) as e:
        raise ConfigError(source, "path", f"a readable JSON file ({e})", str(path)) from None


# Bumped when a code change alters what a case computes, so cached runs of the old code are not reused.
# 2: a slot narrower than the row pitch cuts the nearest row (5 mm disks had an uncut lower slot).
# 3: every shear break judged by Table 1 with its own step's Fn (false JCFpm breaks undone).
MODEL_VERSION = 3


def case_key(case):
    body = {k: v for k, v in case.items() if k not in ("case_id", "study")}
    body["model_version"] = MODEL_VERSION
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:10]


def make_case(study_name, series, material, specimen, loading):
    """A resolved case dict, named by its material set, lateral stress and a hash of itself."""
    d = specimen.get("packing_disorder", 0.0)
    c = {"study": study_name, "series": series, "material": dict(material), "specimen": dict(specimen),
         "loading": dict(loading), "assembly": "hex" if d == 0 else f"disordered-{d:g}"}
    c["case_id"] = f"{material['name']}-sn{specimen['lateral_stress']:g}-{case_key(c)}"
    return c


def read_base(cfg, src):
    """Specimen and loading of a study-like config (paths + overrides), validated."""
    spec = {**_read(cfg["specimen"], src), **cfg.get("specimen_overrides", {})}
    load_specimen(spec, f"{src} (specimen {cfg['specimen']} + overrides)")
    loading = {**_read(cfg["loading"], src), **cfg.get("loading_overrides", {})}
    validate_loading(loading, f"{src} (loading {cfg['loading']} + overrides)")
    return spec, loading


def resolve_study(path):
    """Validated study -> (study dict, list of cases). Any bad field stops here, before any run."""
    src = str(path)
    study = _read(path, src)
    for f in STUDY_FIELDS:
        if f not in study:
            raise ConfigError(src, f, "present (missing)")
    if not isinstance(study["name"], str) or not study["name"].replace("-", "").isalnum():
        raise ConfigError(src, "name", "a plain name (letters, digits, '-')", study["name"])
    require_number(src, "workers", study["workers"], 1, 64)
    spec, loading = read_base(study, src)
    if not isinstance(study["material_sets"], list) or not study["material_sets"]:
        raise ConfigError(src, "material_sets", "a non-empty list of set names like 'wc0.6-test'")
    mats = [params.material_set(m) for m in study["material_sets"]]
    cases = []

    def add(mat, lateral, series, load=loading):
        cases.append(make_case(study["name"], series, mat.to_dict(), {**spec, "lateral_stress": lateral}, load))

    for m in mats:
        add(m, spec["lateral_stress"], "table2")
    fs = study["friction_series"]
    if fs:
        if fs.get("material_kind") not in params.SET_KINDS:
            raise ConfigError(src, "friction_series.material_kind", f"one of {params.SET_KINDS}", fs.get("material_kind"))
        levels = fs.get("lateral_stress")
        if not isinstance(levels, list) or not levels:
            raise ConfigError(src, "friction_series.lateral_stress", "a non-empty list of stresses >= 0 N/mm2")
        for lv in levels:
            require_number(src, "friction_series.lateral_stress", lv, 0.0, 20.0)
        for wc in params.WC_VALUES:
            for lv in levels:
                add(params.paper_set(wc, fs["material_kind"]), float(lv), "friction")
    rc = study.get("rate_check")
    if rc:   # quasi-static proof: the same case at a lower plate velocity
        require_fields(f"{src} (rate_check)", rc, ("material_set", "velocity_factor"))
        require_number(src, "rate_check.velocity_factor", rc["velocity_factor"], 0.05, 1.0, lo_open=False)
        m = params.material_set(rc["material_set"])
        slow = {**loading, "plate_velocity": loading["plate_velocity"] * rc["velocity_factor"],
                "max_steps": int(loading["max_steps"] / rc["velocity_factor"])}
        add(m, spec["lateral_stress"], "rate_check", slow)
    return study, cases
