"""Expand a study config into fully resolved cases, each named by a hash of itself. Pure Python."""
import hashlib
import json
from pathlib import Path

from materials import mechanisms, numerics, params, schema
from materials.errors import ConfigError
from materials.schema import integer, list_of, map_of, nullable, number, obj, optional, text
from postprocess.experiments import RECORDS, load_record, targets_of
from postprocess.results_io import determination_summary, results_root
from yade_scripts.loading import validate_loading
from yade_scripts.specimen import MM, load_specimen

ROOT = Path(__file__).resolve().parent.parent


OVERRIDES = optional(map_of(text(), schema.anything), {})   # checked with the file they override
TENSION_BLOCK = obj({"width": number(10.0, 1000.0), "height": number(10.0, 1000.0)})   # mm, a direct tension test's block
STUDY_SCHEMA = {
    "name": schema.safe_name,
    "specimen": text(), "loading": text(),             # config paths, relative to the package root
    "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "material_sets": list_of(text(), 1, 50, distinct=True),
    "friction_series": nullable(obj({"material_kind": text(params.SET_KINDS),
                                     "lateral_stress": list_of(number(0.0, 20.0), 1, 20, distinct=True),
                                     "loading_overrides": OVERRIDES})),   # its cases' own (it needs their peaks only)
    "rate_check": optional(nullable(obj({"material_set": text(), "velocity_factor": number(0.05, 1.0)}))),
    "rate_convergence": optional(nullable(obj({"material_set": text(),
                                               "velocity_factors": list_of(number(0.1, 10.0), 1, 6, distinct=True)}))),
    "determined_sets": optional(list_of(schema.safe_name, 0, 20, distinct=True), []),   # records: run their determined set
    "tension": optional(nullable(TENSION_BLOCK), None),   # a direct tension test of every material set: its ft
    # the paper's set-up taken apart: one set at sigma_n 0 with each named change of the specimen (the set-up
    # itself is its table2 case)
    "setup_series": optional(nullable(obj({"material_set": text(), "set_ups": map_of(schema.safe_name, map_of(text(), schema.anything))})), None),
    # a reinforced tie: a block of one set in direct tension with vertical bars (fractions of its width),
    # run until they yield and break, its bars replayed against the reference's bar law
    "reinforced_tension": optional(nullable(obj({
        "material_set": text(), "width": number(10.0, 1000.0), "height": number(10.0, 1000.0),
        "bar_columns": list_of(number(0.0, 1.0, lo_open=True, hi_open=True), 1, 10, distinct=True),
        "loading_overrides": OVERRIDES})), None),
    "workers": integer(1, 64),
    "scheduler": nullable(text()),
}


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


def resolve_study(path):
    """Validated study -> (study dict, list of cases). Any bad field stops here, before any run."""
    src = str(path)
    study = schema.check_fields(read_config(path, src), STUDY_SCHEMA, src)
    spec, loading = read_base(study, src)
    mats = [params.named_set(m, src, f"material_sets[{j}]") for j, m in enumerate(study["material_sets"])]
    study["notes"] = []
    known = sorted(q.stem for q in RECORDS.glob("*.json"))
    study["determined_from"] = {}
    for j, rec in enumerate(study["determined_sets"]):   # the user's own determination, else the shipped one
        p, summary = determination_summary("determine", rec)
        if rec not in known and p is None:   # a misspelt record would only ever say "no determination yet"
            raise ConfigError(src, f"determined_sets[{j}]", f"a record of materials/experiments/ ({', '.join(known)}) "
                              f"or one determined in {results_root() / 'determine'}", rec)
        if p is None:
            try:   # a record make determine would refuse is named now, not after the study's runs
                targets_of(load_record(rec))
            except ConfigError as e:
                raise ConfigError(src, f"determined_sets[{j}]", f"a record make determine accepts ({e})", rec) from None
            study["notes"].append(f"determined_sets: no determination of {rec} yet (make determine RECORD={rec}); not run")
            continue
        mats.append(params.MaterialSet.within(summary["material_set"], f"{p} (material_set)"))
        study["determined_from"][rec] = str(p)
        study["notes"].append(f"determined_sets: {rec} from {p}")
    names = [m.name for m in mats]
    if len(set(names)) < len(names):   # a case id starts with its set's name
        raise ConfigError(src, "material_sets", "sets of distinct names", next(n for n in names if names.count(n) > 1))
    cases = []

    def add(mat, lateral, series, load=loading):
        cases.append(make_case(study["name"], series, mat.to_dict(), {**spec, "lateral_stress": lateral}, load))

    for m in mats:
        add(m, spec["lateral_stress"], "table2")
        if study.get("tension"):
            cases.append(tension_case(make_case(study["name"], "tension", m.to_dict(), {**spec, "lateral_stress": 0.0},
                                                loading), study["tension"]))
    fs = study["friction_series"]
    if fs:
        fs_load = {**loading, **fs["loading_overrides"]}
        validate_loading(fs_load, f"{src} (friction_series.loading_overrides)")
        for wc in params.WC_VALUES:
            for lv in fs["lateral_stress"]:
                add(params.paper_set(wc, fs["material_kind"]), float(lv), "friction", fs_load)
    rc = study.get("rate_check")
    if rc:   # quasi-static proof: the same case at a lower plate velocity
        m = params.named_set(rc["material_set"], src, "rate_check.material_set")
        add(m, spec["lateral_stress"], "rate_check", at_rate(loading, rc["velocity_factor"]))
    conv = study.get("rate_convergence")
    if conv:   # the same case at other plate velocities: how fast it may go and stay quasi-static
        m = params.named_set(conv["material_set"], src, "rate_convergence.material_set")
        for f in conv["velocity_factors"]:
            add(m, spec["lateral_stress"], "rate_convergence", at_rate(loading, f))
    ss = study.get("setup_series")
    if ss:   # what the paper's prestress and bars do (Section 4: its preliminary tests lacked them)
        m = params.named_set(ss["material_set"], src, "setup_series.material_set")
        if m.name not in [x.name for x in mats]:
            raise ConfigError(src, "setup_series.material_set", "one of material_sets (its table2 case is the paper's set-up)", m.name)
        for name, over in ss["set_ups"].items():
            cases.append(make_case(study["name"], "setup", m.to_dict(),
                                   set_up_specimen(spec, over, src, f"setup_series.set_ups.{name}"), loading))
    rt = study.get("reinforced_tension")
    if rt:   # the bars carrying the load (in the shear test they stay elastic, with or without prestress)
        m = params.named_set(rt["material_set"], src, "reinforced_tension.material_set")
        rt_load = {**loading, **rt["loading_overrides"]}
        validate_loading(rt_load, f"{src} (reinforced_tension.loading_overrides)")
        block = {k: rt[k] for k in ("width", "height", "bar_columns")}
        cases.append(tension_case(make_case(study["name"], "reinforced_tension", m.to_dict(),
                                            {**spec, "lateral_stress": 0.0}, rt_load), block))
    ids = [c["case_id"] for c in cases]
    if len(set(ids)) != len(ids):
        raise ConfigError(src, "material_sets", "sets that give distinct cases (two cases are the same)", ids)
    return study, [check_case(c, src) for c in cases]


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
