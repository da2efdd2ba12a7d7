"""A study config (configs/study*.json): its fields, and its expansion into the resolved cases
it runs. Pure Python; what a case is and how it is named lives in yade_scripts/cases.py."""
from materials import params, schema
from materials.errors import ConfigError
from materials.schema import integer, list_of, map_of, nullable, number, obj, optional, text
from postprocess.experiments import RECORDS, load_record, targets_of
from postprocess.results_io import determination_summary, results_root
from yade_scripts.cases import (OVERRIDES, TENSION_BLOCK, at_rate, check_case, make_case, read_base, read_config,
                                set_up_specimen, tension_case)
from yade_scripts.loading import validate_loading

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
