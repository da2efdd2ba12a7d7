"""Determination of the link parameters from a record, and the blind prediction of another.

  /usr/bin/python3 -m inverse.determine determine RECORD [configs/determine.json]
  /usr/bin/python3 -m inverse.determine predict FROM TO [configs/determine.json]

`determine` finds the factors on the record's own material set (cohesion, friction, ft) for
which the simulated one-plane shear strength at sigma_n = 0, the friction series' slope and the
direct tension strength, each a mean over the config's seeds, meet the record
(inverse.numbers.determination): a search on a reduced specimen, then checks at full size from its
answer (`refine`); writes results/determine/<record>/summary.json, index.html,
material.json (the determined set, which a study can run) and material-r<radius>.json (the set
each stage determined on its disks). `predict` maps FROM's determined
set onto TO through Eqs. 1 and 4 and TO's f'c, E and nu only (none of TO's measured C, mu or ft),
simulates TO at the determination's final resolution and compares:
results/predict/<from>-to-<to>/summary.json.
Every simulation runs on the study's sweep runner and is reused by config hash: a stopped
determination resumes without redoing finished runs."""
import argparse
import sys

from inverse.runs.determination import determine
from inverse.runs.prediction import predict, ship
from materials.errors import ConfigError
from yade_scripts.study import FolderBusy, WorkersNotReady


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m inverse.determine", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("determine", help="link parameters from a record (make determine RECORD=...)")
    d.add_argument("record")
    d.add_argument("config", nargs="?", default="configs/determine.json")
    p = sub.add_parser("predict", help="predict a record from another's determination (make predict FROM=... TO=...)")
    p.add_argument("src", metavar="FROM")
    p.add_argument("dst", metavar="TO")
    p.add_argument("config", nargs="?", default="configs/determine.json")
    sh = sub.add_parser("ship", help="copy current determinations and their predictions into materials/determined/")
    sh.add_argument("records", nargs="+")
    sh.add_argument("--config", default="configs/determine.json")
    a = ap.parse_args(argv)
    try:
        if a.command == "ship":
            ship(a.records, a.config)
            return 0
        if a.command == "determine":
            s = determine(a.record, a.config)
            return 0 if s["verdict"] == "determined" else 3
        predict(a.src, a.dst, a.config)
        return 0
    except (ConfigError, FolderBusy, WorkersNotReady, OSError) as e:   # OSError: results folder not writable, disk full
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
