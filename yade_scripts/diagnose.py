"""Sim-to-real gap diagnosis: `make diagnose` (the paper) and `make validate-diagnosis` (blind).

  /usr/bin/python3 -m yade_scripts.diagnose paper [configs/diagnosis.json]
  /usr/bin/python3 -m yade_scripts.diagnose validate SEED N [configs/diagnosis-validation.json]

Both build the effect library's signatures from sensitivity runs (yade_scripts.diagnosis_library),
run on the Dask sweep runner and reused by config hash; the blind validation is
yade_scripts.diagnosis_blind; the numbers are computed by postprocess.diagnosis."""
import argparse
import sys
import time

from materials.errors import ConfigError
from postprocess import diagnosis as dg
from postprocess.experiments import load_record
from postprocess.results_io import RESULTS, write_json
from yade_scripts.cases import ROOT, full_size_radius
from yade_scripts.study import FolderBusy, WorkersNotReady
from yade_scripts.diagnosis_blind import validate
from yade_scripts.diagnosis_library import PAPER_SCHEMA, RUNS, Library, diagnose_record, load_config, study_peak


def paper(cfg_path="configs/diagnosis.json"):
    t0 = time.time()
    cfg, (spec, loading) = load_config(ROOT / cfg_path, PAPER_SCHEMA)
    out = RESULTS / "diagnosis"
    results = []
    for name in cfg["records"]:
        rec = load_record(name)
        lib = Library(cfg, {**spec, "lateral_stress": rec["sigma_n"]}, loading, rec["material_set"], RUNS).build()
        r = diagnose_record(lib, rec)
        r["study_peak_tau"] = study_peak(rec["material_set"], rec["sigma_n"])
        results.append(r)
    summary = {"records": results, "combined": dg.combined_z(results) if len(results) > 1 else [],
               "specimen": {"radius_mm": spec["radius"], "reduced": spec["radius"] > full_size_radius()}, "features": cfg["features"],
               "wall_time_s": time.time() - t0}
    write_json(out / "summary.json", summary)
    from postprocess.diagnosis_report import write_paper_report
    write_paper_report(out, summary)
    print(f"diagnosis: {out / 'report.html'} ({time.time() - t0:.0f} s)")
    return 0




def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.diagnose", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("paper", help="the paper's records against the model (make diagnose)")
    p.add_argument("config", nargs="?", default="configs/diagnosis.json")
    v = sub.add_parser("validate", help="blind validation on synthetic records (make validate-diagnosis)")
    v.add_argument("seed", type=int, help="seed of the draws (an integer >= 0)")
    v.add_argument("n", type=int, help="number of synthetic records (an integer >= 1)")
    v.add_argument("config", nargs="?", default="configs/diagnosis-validation.json")
    args = ap.parse_args(argv)
    try:
        if args.command == "paper":
            return paper(args.config)
        if args.seed < 0:
            raise ConfigError("make validate-diagnosis", "SEED", "an integer >= 0", args.seed)
        return validate(args.seed, args.n, args.config)
    except (ConfigError, FolderBusy, WorkersNotReady) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
