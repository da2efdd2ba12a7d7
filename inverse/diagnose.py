"""Sim-to-real gap diagnosis: `make diagnose` (the paper) and `make validate-diagnosis` (blind).

  /usr/bin/python3 -m inverse.diagnose paper [configs/diagnosis.json]
  /usr/bin/python3 -m inverse.diagnose validate SEED N [configs/diagnosis-validation.json]
  /usr/bin/python3 -m inverse.diagnose confounded SEED N [configs/confounded-validation.json]
  /usr/bin/python3 -m inverse.diagnose pooled   (the finished confounded validations' scores together)

`paper` diagnoses each record against the model with its determined parameters where `make
determine` has run (results/determine/<record>/: the set determined on the diagnosis' own disks,
material-r<radius>.json, else the final material.json), and reports per regime what those
parameters absorbed against the record's own set; otherwise against the record's own set.
Both build the effect library's signatures from sensitivity runs (inverse.runs.library),
run on the Dask sweep runner and reused by config hash; the blind validation is
inverse.runs.blind, the one with parameter offsets and determination in the loop
inverse.runs.confounded; the numbers are computed in inverse.numbers."""
import argparse
import sys
import time

import numpy as np

from inverse import method_version
from inverse.numbers import blind_scores as dsc
from inverse.numbers import gaps as gp
from inverse.pages import confounded_tables as ctab
from inverse.runs import confounded as conf
from inverse.runs import effects
from inverse.runs import pooled as pool
from inverse.runs.blind import validate
from inverse.runs.determination import set_file_name
from inverse.runs.diagnosis_config import PAPER_SCHEMA, compared_features, full_size_specimen, load_config
from inverse.runs.library import (Library, diagnose_record, full_size_check, runs_root, study_peak,
                                  with_full_size)
from materials.errors import ConfigError
from postprocess.experiments import load_record, withheld_of
from postprocess.features import FEATURES
from postprocess.results_io import results_root, write_result
from yade_scripts.cases import ROOT, full_size_radius
from yade_scripts.study import FolderBusy, WorkersNotReady


def paper(cfg_path="configs/diagnosis.json", records=None):
    """Each of the config's records (or `records`: names or .json paths, from the command line)
    against the model and the effect library."""
    t0 = time.time()
    cfg, (spec, loading) = load_config(ROOT / cfg_path, PAPER_SCHEMA,
                                       ({"records": records}, "RECORDS of the command line") if records else None)
    out = results_root() / "diagnosis"
    full_spec = full_size_specimen(cfg, cfg_path) if cfg.full_size else None
    recs = [load_record(given) for given in cfg.records]
    reduced = [any(f in compared_features(cfg) for f in rec["values"]) for rec in recs]   # compared on this specimen
    for j, (rec, here) in enumerate(zip(recs, reduced)):   # a regime some specimen compares, before any run
        at_full_size = cfg.full_size and cfg.full_size["effects"] and any(f in FEATURES for f in rec["values"])
        if not here and not at_full_size:
            raise ConfigError(cfg_path, f"records[{j}]", "a record with a regime the config compares "
                              f"({compared_features(cfg)}), or full_size.effects to compare the others at full size",
                              sorted(rec["values"]))
    results = []
    for rec, here in zip(recs, reduced):
        name = rec["name"]
        spec_r = {**spec, "lateral_stress": rec["sigma_n"]}
        det_file = determined_set(name, spec["radius"])
        if not here:
            r = {"record": name, "features": [], "verdict": "no gap", "gaps": [], "not_compared": list(rec["values"]),
                 "absorbed": None, "material_set": rec["material_set"]}   # all at full size (below)
        elif det_file.exists():   # the determined model: its parameters absorb what they can; the rest is model form
            lib = Library(cfg, spec_r, loading, str(det_file), runs_root()).build()
            r = diagnose_record(lib, rec)
            r["absorbed"] = absorbed_by_parameters(cfg, spec_r, loading, rec, lib, r)
        else:
            lib = Library(cfg, spec_r, loading, rec["material_set"], runs_root()).build()
            r = diagnose_record(lib, rec)
            r["absorbed"] = None
        if r["features"]:
            r["material_set"] = lib.mat["name"]
            # the study's full-size case runs the record's own set: a like-for-like check of the reduced
            # specimen only when that is the baseline here (a determined set's peak differs by its parameters)
            r["study_peak_tau"] = study_peak(rec["material_set"], rec["sigma_n"]) if r["material_set"] == rec["material_set"] else None
        if full_spec:   # what this specimen cannot compare, at full size
            full_det = determined_set(name, full_spec["radius"])
            full = full_size_check(cfg, {**full_spec, "lateral_stress": rec["sigma_n"]}, loading, rec,
                                   str(full_det) if full_det.exists() else rec["material_set"], runs_root(),
                                   diagnose=not r["features"])
            if full and full["diagnosis"] and not r["features"]:   # nothing compared here: the full-size verdict is the record's
                r = {**full["diagnosis"], "absorbed": None, "material_set": full["material_set"], "study_peak_tau": None,
                     "verdict_at_full_size": True, "full_size": full}
            else:
                r = with_full_size(r, full)
        results.append(r)
    version = method_version.method_version()
    for r in results:   # every verdict names the method that made it
        r["method_version"] = version
    score_withheld(cfg.records, results)
    summary = {"records": results, "method_version": version, "combined": gp.combined_z(results) if len(results) > 1 else [],
               "specimen": {"radius_mm": spec["radius"], "reduced": spec["radius"] > full_size_radius()}, "features": compared_features(cfg),
               "wall_time_s": time.time() - t0}
    write_result(out / "summary.json", summary, volatile=("wall_time_s",))
    from inverse.pages.diagnosis import write_paper_report
    write_paper_report(out, summary)
    print(f"diagnosis: {out / 'report.html'} ({time.time() - t0:.0f} s)")
    return 0




def score_withheld(records, results):
    """Each real record that withholds its set-up, scored once every verdict is made (the diagnosis
    never read it): the set-up's library effects and how the verdict names them."""
    lib = effects.library()["effects"]
    for given, r in zip(records, results):
        set_up = withheld_of(given)
        if set_up:
            truth = dsc.withheld_effects(set_up, lib)
            r["withheld"] = {"set_up": set_up, "effects": truth, "score": dsc.withheld_score(r, truth)}


def determined_set(record, radius):
    """The record's set determined on disks of this radius, else its final determined set (a path
    that may not exist: no determination yet)."""
    d = results_root() / "determine" / record
    own = d / set_file_name(radius)
    return own if own.exists() else d / "material.json"


def absorbed_by_parameters(cfg, spec, loading, rec, lib, r):
    """Per regime, the gap with the record's own (paper) set against the gap left with the
    determined set: what the determined parameters absorbed (Kennedy and O'Hagan's calibration),
    the rest being the model-form gap the effects are asked about. Baseline runs of the paper set only."""
    paper = Library(cfg, spec, loading, rec["material_set"], runs_root())
    base = [paper.base_case(s) for s in paper.base_seeds]
    paper.run(base, f"baseline of {rec['material_set']}")
    mean, _ = gp.mean_sd([paper.features_of(b) for b in base], r["features"])
    s = np.array(r["scatter"])
    out = []
    for j, f in enumerate(r["features"]):
        z_paper = (rec["values"][f] - mean[j]) / s[j]
        z_det = (rec["values"][f] - r["baseline_mean"][j]) / s[j]
        out.append({"feature": f, "paper_set": float(mean[j]), "determined_set": r["baseline_mean"][j],
                    "z_paper_set": float(z_paper), "z_determined_set": float(z_det),
                    "absorbed": float(abs(z_paper) - abs(z_det))})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m inverse.diagnose", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("paper", help="the paper's records against the model (make diagnose)")
    p.add_argument("config", nargs="?", default="configs/diagnosis.json")
    p.add_argument("--records", nargs="+", metavar="RECORD", help="records to diagnose instead of the config's: "
                   "names of materials/experiments/ or paths to your own .json records")
    v = sub.add_parser("validate", help="blind validation on synthetic records (make validate-diagnosis)")
    v.add_argument("seed", type=int, help="seed of the draws (an integer >= 0)")
    v.add_argument("n", type=int, help="number of synthetic records (an integer >= 1)")
    v.add_argument("config", nargs="?", default="configs/diagnosis-validation.json")
    c = sub.add_parser("confounded", help="validation with parameter offsets and hidden effects, determination in the loop "
                                          "(make validate-confounded)")
    c.add_argument("seed", type=int, help="seed of the draws (an integer >= 0)")
    c.add_argument("n", type=int, help="number of synthetic records (an integer >= 1)")
    c.add_argument("config", nargs="?", default="configs/confounded-validation.json")
    sub.add_parser("pooled", help="the finished confounded validations' scores together, with 95 %% intervals "
                                  "(make validate-confounded-pooled)")
    args = ap.parse_args(argv)
    try:
        if args.command == "paper":
            return paper(args.config, args.records)
        if args.command == "pooled":
            print(ctab.pooled_markdown(pool.pooled()))
            return 0
        if args.seed < 0:
            raise ConfigError(f"make validate-{'confounded' if args.command == 'confounded' else 'diagnosis'}", "SEED",
                              "an integer >= 0", args.seed)
        if args.command == "confounded":
            return conf.validate(args.seed, args.n, args.config)
        return validate(args.seed, args.n, args.config)
    except (ConfigError, FolderBusy, WorkersNotReady, OSError) as e:   # OSError: results folder not writable, disk full
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
