"""A resolved case: how it is made from a material set, a specimen and a loading, named by a hash
of itself, and checked before YADE starts. Pure Python; a study config's expansion into cases is
yade_scripts/study_cases.py (kept apart: a verdict reads cases, not the study's fields)."""
import hashlib
import json
from pathlib import Path

from materials import mechanisms, numerics, params, schema
from materials.errors import ConfigError
from materials.schema import map_of, number, obj, optional, text
from yade_scripts.loading import validate_loading
from yade_scripts.specimen import MM, load_specimen

ROOT = Path(__file__).resolve().parent.parent


OVERRIDES = optional(map_of(text(), schema.anything), {})   # checked with the file they override
TENSION_BLOCK = obj({"width": number(10.0, 1000.0), "height": number(10.0, 1000.0)})   # mm, a direct tension test's block


def read_config(path, source):
    """A JSON config by path (relative to the package root or absolute), '_' keys dropped."""
    p = Path(path) if Path(path).is_absolute() else ROOT / path
    if not p.is_file():
        raise ConfigError(source, "path", "an existing JSON file", str(path))
    d = schema.read_json(p)
    if not isinstance(d, dict):
        raise ConfigError(str(path), "(top level)", "a JSON object of the config's fields", type(d).__name__)
    return {k: v for k, v in d.items() if not k.startswith("_")}


# Bumped when a code change alters what a case computes, so cached runs of the old code are not reused.
# 2: a slot narrower than the row pitch cuts the nearest row (5 mm disks had an uncut lower slot).
# 3: every shear break judged by Table 1 with its own step's Fn (false JCFpm breaks undone).
# 4: the time step from the lattice's exact largest eigenfrequency (2.26x the Gershgorin bound's step).
MODEL_VERSION = 4


def case_key(case):
    body = {k: v for k, v in case.items() if k not in ("case_id", "study")}
    body["model_version"] = MODEL_VERSION
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:10]


def make_case(study_name, series, material, specimen, loading):
    """A resolved case dict, named by its material set, lateral stress and a hash of itself; the
    law's numerics come from their one file (materials/numerics.json)."""
    c = {"study": study_name, "series": series, "material": dict(material), "specimen": dict(specimen),
         "loading": dict(loading), "numerics": numerics.load(),
         "assembly": params.assembly_name(specimen.get("packing_disorder", 0.0))}
    c["case_id"] = f"{material['name']}-sn{specimen['lateral_stress']:g}-{case_key(c)}"
    return c



def tension_case(case, block):
    """The case as a direct tension test of a block (width and height in mm) cut from its specimen,
    named by a hash that includes the test and the block (another block is another run)."""
    c = {k: v for k, v in case.items() if k != "case_id"}
    c.update(test="tension", tension=dict(block))
    c["case_id"] = f"{c['material']['name']}-tension-{case_key(c)}"
    return c


def as_test(case, tension_block):
    """The case as a shear test (no block) or a direct tension test of the block."""
    return tension_case(case, tension_block) if tension_block else case


# The study's specimen and loading: the full-size case that a config without its own starts from.
DEFAULT_BASE = {"specimen": "configs/specimen.json", "loading": "configs/loading.json"}


def full_size_radius():
    """The disk radius (mm) of the study's specimen, the full size every reduced one is measured against."""
    return read_config(DEFAULT_BASE["specimen"], DEFAULT_BASE["specimen"])["radius"]


def read_base(cfg, src):
    """Specimen and loading of a study-like config (paths + overrides), validated."""
    spec = {**read_config(cfg["specimen"], src), **cfg.get("specimen_overrides", {})}
    load_specimen(spec, f"{src} (specimen {cfg['specimen']} + specimen_overrides)")
    loading = {**read_config(cfg["loading"], src), **cfg.get("loading_overrides", {})}
    validate_loading(loading, f"{src} (loading {cfg['loading']} + loading_overrides)")
    return spec, loading


def set_up_specimen(spec, over, src, where):
    """The specimen with a set-up's changes (fields of its config only), checked before any run."""
    bad = sorted(set(over) - set(spec))
    if bad:
        raise ConfigError(src, f"{where}.{bad[0]}", "a field of the specimen config", bad[0])
    changed = {**spec, **over}
    load_specimen(changed, f"{src} ({where})")
    return changed


def check_case(case, source):
    """What a case needs before YADE starts: its specimen, loading and material, the calibration
    entry of its packing and link parameters Table 1 accepts (L_ut beyond the tension cut-off)."""
    spec = load_specimen(case["specimen"], f"{source} (case {case['case_id']}: specimen)")
    validate_loading(case["loading"], f"{source} (case {case['case_id']}: loading)")
    numerics.check(case["numerics"], f"{source} (case {case['case_id']}: numerics)")
    mat = params.MaterialSet.from_dict(case["material"], f"{source} (case {case['case_id']}: material)")
    try:
        params.calibration_factors(spec.assembly)
    except ConfigError as e:
        raise ConfigError(source, "packing_disorder", f"a packing with a stiffness calibration ({e}; "
                          f"fit one: python3 -m yade_scripts.model.calibrate --fit {spec.assembly})", spec.packing_disorder) from None
    params.link_params(mat, spec.radius * MM, spec.thickness * MM, spec.assembly)
    params.assumed_facts()   # the steel bar's stated values, read inside the run
    mechanisms.check_aggregates(mat, spec.width * MM, spec.height * MM, spec.seed,
                                f"{source} (case {case['case_id']}: material)")
    return case


def at_rate(loading, factor):
    """The loading at `factor` x the plate velocity, with the same plate travel."""
    return {**loading, "plate_velocity": loading["plate_velocity"] * factor,
            "max_steps": int(loading["max_steps"] / factor) + 1}


def case_command(argv, module, doc, run_one, done):
    """The command line of one case process (shear test, tension test): read and check the case,
    run it in its folder, print one line; bad input or an unwritable folder gives one error line,
    no traceback."""
    import argparse
    import sys

    from yade_scripts.model.yadeenv import working_folder
    ap = argparse.ArgumentParser(prog=f"python3 -m {module}", description=doc)
    ap.add_argument("case", metavar="CASE.json", help="a fully resolved case (yade_scripts/cases.py)")
    ap.add_argument("out", metavar="OUT_DIR", help="the case folder to write")
    args = ap.parse_args(argv)
    try:
        rc = working_folder(args.out, module, [Path(args.case).resolve(), Path(args.out).resolve()])
        if rc is not None:
            return rc
        case = schema.read_json(args.case)
        if not isinstance(case, dict) or not {"case_id", "specimen", "loading", "material", "numerics"} <= set(case):
            raise ConfigError(args.case, "<root>", "a resolved case with case_id, specimen, loading, material and numerics")
        check_case(case, args.case)
        info = run_one(case, args.out)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: {e.filename or args.out}: {e.strerror or e}", file=sys.stderr)
        return 3
    print(f"  [{case['case_id']}] done: {done(info)} in {info['wall_time_s']:.0f} s")
    return 0
