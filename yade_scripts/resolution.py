"""Resolution study: every regime feature (postprocess.features) per disk radius, mean and seed
scatter, against the smallest radius (full size). A feature agrees with full size when its mean
is within max(one pooled seed sd, tolerance_rel of full size); a reduced specimen may compare only
the features that agree at its radius (postprocess.resolution_summary).

  /usr/bin/python3 -m yade_scripts.resolution [configs/resolution.json]

Writes results/<name>/summary.json and summary.md (the table); the cases run on the study's sweep runner
(results/<name>/runs/, reused by config hash: a stopped study resumes)."""
import argparse
import sys

from materials import params
from materials.errors import ConfigError
from materials.schema import anything, check_fields, integer, list_of, map_of, nullable, number, optional, safe_name, text
from postprocess.features import case_features
from postprocess.resolution_summary import markdown, set_ups_against, summarize
from postprocess.results_io import results_root, write_result
from yade_scripts.cases import OVERRIDES, TENSION_BLOCK, as_test, make_case, read_base, read_config, set_up_specimen
from yade_scripts.specimen import load_specimen
from yade_scripts.study import sweep_command

SCHEMA = {
    "name": safe_name, "specimen": text(), "loading": text(),
    "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "material_set": text(),
    "radii": list_of(number(0.5, 20.0), 2, 8, distinct=True),           # mm; the smallest is full size
    "seeds": list_of(integer(0, 2 ** 32 - 1), 2, 50, distinct=True),
    "tolerance_rel": number(0.0, 0.5),   # see postprocess.resolution_summary
    # a direct tension test of this block (width, height in mm) instead of the shear test: its own regimes
    "tension": optional(TENSION_BLOCK, None),
    # the specimen's set-up changed (name -> specimen fields), run over the same seeds at set_up_radii (the
    # full size if absent): which regimes tell the set-ups apart beyond seed scatter, and at which radius
    "set_ups": optional(map_of(safe_name, map_of(text(), anything)), {}),
    "set_up_radii": optional(nullable(list_of(number(0.5, 20.0), 1, 8, distinct=True)), None),
    "workers": integer(1, 64), "scheduler": optional(nullable(text())),
}


def load_config(path):
    src = str(path)
    cfg = check_fields(read_config(path, src), SCHEMA, src)
    spec, loading = read_base(cfg, src)
    for j, r in enumerate(cfg["radii"]):   # every radius must give a valid specimen, before any run
        load_specimen({**spec, "radius": r}, f"{src} (radii[{j}])")
    for r in cfg.get("set_up_radii") or []:
        if r not in cfg["radii"]:
            raise ConfigError(src, "set_up_radii", f"radii of the study ({cfg['radii']})", r)
    for name, over in cfg["set_ups"].items():
        set_up_specimen(spec, over, src, f"set_ups.{name}")
    try:
        mat = params.material_set(cfg["material_set"])
    except ConfigError as e:
        raise ConfigError(src, "material_set", f"a usable material set ({e})", cfg["material_set"]) from None
    return cfg, spec, loading, mat


def cases(cfg, spec, loading, mat, over=None, radii=None):
    """radius -> the cases over the seeds (shear tests, or tension tests of the config's block), of
    the specimen with `over` (a set-up) at `radii` (every radius of the config if None)."""
    return {r: [as_test(make_case(cfg["name"], "resolution", mat.to_dict(), {**spec, **(over or {}), "radius": r, "seed": s},
                                  loading), cfg.get("tension")) for s in cfg["seeds"]]
            for r in sorted(radii or cfg["radii"], reverse=True)}


def set_up_cases(cfg, spec, loading, mat):
    """set-up name -> radius -> its cases (set_up_radii, else full size only)."""
    radii = cfg.get("set_up_radii") or [min(cfg["radii"])]
    return {name: cases(cfg, spec, loading, mat, over, radii) for name, over in cfg["set_ups"].items()}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.resolution", description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/resolution.json")
    a = ap.parse_args(argv)
    try:
        cfg, spec, loading, mat = load_config(a.config)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = results_root() / cfg["name"]
    runs = out / "runs"
    by_radius = cases(cfg, spec, loading, mat)
    by_set_up = set_up_cases(cfg, spec, loading, mat)
    # coarse first: their answer comes in minutes, full size last; the set-ups after
    todo = [c for g in by_radius.values() for c in g] + [c for s in by_set_up.values() for g in s.values() for c in g]
    rc = sweep_command(todo, runs, cfg["workers"], cfg.get("scheduler"), "resolution study")
    if rc:
        return rc
    rows = {r: [case_features(runs / c["case_id"]) for c in g] for r, g in by_radius.items()}
    summary = summarize(rows, cfg, spec["lateral_stress"])
    if by_set_up:
        summary["set_ups"] = set_ups_against(rows, {n: {r: [case_features(runs / c["case_id"]) for c in g] for r, g in s.items()}
                                                     for n, s in by_set_up.items()}, cfg["set_ups"])
    write_result(out / "summary.json", summary)
    write_result(out / "summary.md", "\n".join(markdown(summary)) + "\n")
    print(f"resolution study: coarsest radius with the full-size regimes: {summary['chosen_radius']} mm "
          f"(full size {summary['full_radius']} mm); {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
