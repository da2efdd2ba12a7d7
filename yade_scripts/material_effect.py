"""One change of the material set (a mechanism switched on, such as the links' dashpots) measured
on every regime: the same specimen over the same seeds with and without it, at each plate speed
factor, each regime's change in standard errors of a difference of seed means.

  /usr/bin/python3 -m yade_scripts.material_effect [configs/dashpot-effect.json]

Writes results/<name>/summary.json and summary.md; the cases run on the study's sweep runner
(results/<name>/runs/, reused by config hash: a stopped run resumes)."""
import argparse
import sys

from materials import params
from materials.errors import ConfigError
from materials.schema import anything, check_fields, integer, list_of, map_of, nullable, number, optional, safe_name, text
from postprocess.features import case_features
from postprocess.resolution_summary import effect_markdown, set_ups_against
from postprocess.results_io import results_root, write_summary
from yade_scripts.cases import OVERRIDES, at_rate, make_case, read_base, read_config
from yade_scripts.study import sweep_command

SCHEMA = {
    "name": safe_name, "specimen": text(), "loading": text(),
    "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "material_set": text(),
    "change": map_of(text(), anything),   # material fields set on top of the set (params.MaterialSet.SCHEMA)
    "seeds": list_of(integer(0, 2 ** 32 - 1), 2, 50, distinct=True),
    "velocity_factors": list_of(number(0.1, 10.0), 1, 6, distinct=True),   # on the loading's plate velocity
    # a change beyond seed scatter matters when it is also at least this share of the regime's level
    "tolerance_rel": number(0.0, 0.5),
    "workers": integer(1, 64), "scheduler": optional(nullable(text())),
}


def read_with_base(path, schema):
    """A config of a specimen, a loading and a material set (`schema` checks its fields): the config,
    its specimen and loading, and the set as a dict; any bad field named with the file."""
    src = str(path)
    cfg = check_fields(read_config(path, src), schema, src)
    spec, loading = read_base(cfg, src)
    try:
        base = params.material_set(cfg["material_set"]).to_dict()
    except ConfigError as e:
        raise ConfigError(src, "material_set", f"a usable material set ({e})", cfg["material_set"]) from None
    return cfg, spec, loading, base


def load_config(path):
    """The config, its specimen and loading, and both material sets (without and with the change):
    every field checked before any run."""
    src = str(path)
    cfg, spec, loading, base = read_with_base(path, SCHEMA)
    changed = {**base, **cfg["change"], "name": f"{base['name']}-{cfg['name']}"}
    mat = params.MaterialSet.from_dict(changed, f"{src} (change)")
    if not mat.mechanisms:
        raise ConfigError(src, "change", "material fields that change the set (a mechanism's, e.g. dashpot_ratio > 0)",
                          cfg["change"])
    return cfg, spec, loading, base, mat.to_dict()


def cases(cfg, spec, loading, material):
    """speed factor -> the cases over the seeds."""
    return {f: [make_case(cfg["name"], "material-effect", material, {**spec, "seed": s}, at_rate(loading, f))
                for s in cfg["seeds"]] for f in cfg["velocity_factors"]}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.material_effect", description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/dashpot-effect.json")
    a = ap.parse_args(argv)
    try:
        cfg, spec, loading, base, changed = load_config(a.config)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = results_root() / cfg["name"]
    runs = out / "runs"
    without, with_it = cases(cfg, spec, loading, base), cases(cfg, spec, loading, changed)
    rc = sweep_command([c for g in (*without.values(), *with_it.values()) for c in g], runs, cfg["workers"],
                       cfg.get("scheduler"), cfg["name"])
    if rc:
        return rc
    rows = {f: [case_features(runs / c["case_id"]) for c in g] for f, g in without.items()}
    changed_rows = {f: [case_features(runs / c["case_id"]) for c in g] for f, g in with_it.items()}
    by_speed = set_ups_against(rows, {"change": changed_rows}, {"change": cfg["change"]})["change"]["radii"]
    for t in by_speed.values():
        for c in t["features"].values():
            c["change_rel"] = None if not c["own_mean"] or c["mean"] is None else (c["mean"] - c["own_mean"]) / abs(c["own_mean"])
            c["matters"] = bool(c["differs"] and c["change_rel"] is not None and abs(c["change_rel"]) >= cfg["tolerance_rel"])
        t["matter"] = [f for f, c in t["features"].items() if c["matters"]]
    differs = sorted(f for f in cfg["velocity_factors"] if by_speed[f"{f:g}"]["differ"])
    matters = sorted(f for f in cfg["velocity_factors"] if by_speed[f"{f:g}"]["matter"])
    summary = {"name": cfg["name"], "material_set": cfg["material_set"], "change": cfg["change"], "seeds": cfg["seeds"],
               "radius_mm": spec["radius"], "tolerance_rel": cfg["tolerance_rel"], "by_speed": by_speed,
               "first_speed_that_differs": differs[0] if differs else None,
               "first_speed_that_matters": matters[0] if matters else None}
    print(write_summary(out, summary, effect_markdown(summary)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
