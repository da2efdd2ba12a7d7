"""make ship-runs: build the runs every record of a confounded validation starts from (the effect
library, the parameter steps, the base set's tests with and without each effect), then ship
them by case hash into materials/shipped-runs/ (inverse.runs.shipped_runs), so that a clean
clone's validation simulates only its records.

  /usr/bin/python3 -m inverse.ship_runs [configs/confounded-validation.json]"""
import argparse
import sys

from inverse.runs import shipped_runs
from inverse.runs.confounded import load_config
from inverse.runs.pipeline import Pipeline
from materials.errors import ConfigError
from postprocess.results_io import ROOT
from yade_scripts.study import FolderBusy, WorkersNotReady


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m inverse.ship_runs", description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/confounded-validation.json")
    a = ap.parse_args(argv)
    try:
        cfg, (det_cfg, det_base), (diag_cfg, diag_base) = load_config(a.config)
        Pipeline.of_configs(cfg, det_cfg, det_base, diag_cfg, diag_base).sensitivities()
    except (ConfigError, FolderBusy, WorkersNotReady, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for f in shipped_runs.FOLDERS:
        print(f"{shipped_runs.file_of(f).relative_to(ROOT)}: {shipped_runs.ship(f)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
