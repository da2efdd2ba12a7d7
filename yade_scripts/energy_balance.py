"""The energy balance of whole shear cases: the work the plate and the edge forces do against
what the specimen holds (kinetic, elastic) and what it loses (global damping, link dashpots,
friction, cracks, bars), from the start of loading to the end of the run, each term read on its
own (yade_scripts/model/energy.py).

  /usr/bin/python3 -m yade_scripts.energy_balance [configs/energy-balance.json]

Writes results/<name>/summary.json, summary.md and energy.png; the cases run on the study's sweep
runner (results/<name>/runs/, reused by config hash: a stopped run resumes)."""
import argparse
import sys

from materials import params
from materials.errors import ConfigError
from materials.schema import anything, integer, map_of, nullable, number, optional, safe_name, text
from postprocess.energy_balance import figure, markdown, read_rows, summary as energy_summary
from postprocess.results_io import results_root, write_summary
from yade_scripts.cases import OVERRIDES, make_case
from yade_scripts.material_effect import read_with_base
from yade_scripts.study import sweep_command

SCHEMA = {
    "name": safe_name, "specimen": text(), "loading": text(),
    "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "material_set": text(),
    "variants": map_of(safe_name, map_of(text(), anything)),   # material fields set on top of the set
    "seed": integer(0, 2 ** 32 - 1),
    "energy_interval": integer(1, 10 ** 6),   # steps between the balance's rows
    "tolerance": number(0.0, 0.5, lo_open=True),   # |residual| / work in that closes the balance
    "workers": integer(1, 64), "scheduler": optional(nullable(text())),
}


def load_config(path):
    """The config and one case per variant: every field checked before any run."""
    src = str(path)
    cfg, spec, loading, base = read_with_base(path, SCHEMA)
    if spec.get("plate_friction") is not None:
        raise ConfigError(src, "specimen_overrides.plate_friction", "null: the balance covers glued plates only",
                          spec["plate_friction"])
    cases = {}
    for name, change in cfg["variants"].items():
        mat = params.MaterialSet.from_dict({**base, **change, "name": f"{base['name']}-{name}" if change else base["name"]},
                                           f"{src} (variants.{name})")
        cases[name] = make_case(cfg["name"], "energy-balance", mat.to_dict(), {**spec, "seed": cfg["seed"]},
                                {**loading, "energy_interval": cfg["energy_interval"]})
    return cfg, cases


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.energy_balance", description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/energy-balance.json")
    a = ap.parse_args(argv)
    try:
        cfg, cases = load_config(a.config)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = results_root() / cfg["name"]
    runs = out / "runs"
    rc = sweep_command(list(cases.values()), runs, cfg["workers"], cfg.get("scheduler"), cfg["name"])
    if rc:
        return rc
    rows = {name: read_rows(runs / c["case_id"] / "energy.csv") for name, c in cases.items()}
    variants = {}
    for name, r in rows.items():
        s = energy_summary(r)
        variants[name] = {**s, "case_id": cases[name]["case_id"], "change": cfg["variants"][name],
                          "closes": bool(abs(s["residual"]) <= cfg["tolerance"])}
    summary = {"name": cfg["name"], "material_set": cfg["material_set"], "seed": cfg["seed"],
               "radius_mm": next(iter(cases.values()))["specimen"]["radius"],
               "tolerance": cfg["tolerance"], "variants": variants}
    figure(rows, out / "energy.png")
    print(write_summary(out, summary, markdown(summary)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
