"""Validation with confounding: synthetic records whose truth has link-parameter offsets and a
hidden library effect (or none), run through the blind pipeline (inverse.runs.pipeline).

  /usr/bin/python3 -m inverse.diagnose confounded SEED N [configs/confounded-validation.json]
writes results/confounded-validation/<SEED>/ (records, answer key, verdicts, scores.json, scores.md)."""
import json
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from inverse import method_version, validation_log
from inverse.numbers import determination as det
from inverse.numbers import verdicts as vd
from inverse.numbers.confounded_scores import NOT_DETERMINED, counts_of, score, share
from inverse.pages.confounded_tables import scores_markdown
from inverse.runs import base_set_power
from inverse.runs import determination_config as dcfg
from inverse.runs.diagnosis_config import VALIDATION_SCHEMA
from inverse.runs.diagnosis_config import load_config as load_diagnosis_config
from inverse.runs.library import diagnose_record
from inverse.runs.pipeline import Pipeline, compared_after_determination
from inverse.runs.pooled import pooled
from inverse.runs.side_by_side import side_by_side
from inverse.runs.truths import draw_cases, truth_record
from materials.errors import ConfigError
from materials.schema import anything, check_fields, integer, list_of, map_of, number, obj, optional, text, typed
from postprocess.experiments import load_record
from postprocess.results_io import git_commit, results_root, write_atomic, write_json
from yade_scripts.cases import ROOT, read_config
from yade_scripts.study import machine, shared_sweeps

FACTOR_RANGE = list_of(number(0.05, 20.0), 2, 2)
SCHEMA = {
    "name": text(), "determine": text(), "diagnosis": text(),
    # truth: each link parameter times a factor drawn log-uniform in its range
    "offsets": obj({p: FACTOR_RANGE for p in det.PARAMETERS}),
    "fractions": obj({"null": number(0.0, 1.0), "parameters_only": number(0.0, 1.0)}),   # the rest: offsets + an effect
    "noise_rel": list_of(number(0.0, 0.5, lo_open=True), 2, 2),
    "effect_magnitudes": list_of(number(0.0, 1.0, lo_open=True), 1, 5, distinct=True),    # where S_q is measured
    "max_checks": integer(1, 10),   # of each record's determination (the determine config's max_iterations otherwise)
    "specimens": integer(1, 20),    # a synthetic record is the mean of this many specimens (a test series)
    "factor_prior_sd": number(0.01, 5.0),   # how far a record's link factors sit from the base set's (log, 1 sd)
    "confirm_hypotheses": integer(0, 8),   # effects simulated where a gap shows, the verdict made on their corrected signatures (0: the emulation's)
    "confirm_refinements": integer(0, 4),   # further checks of such an effect's targets, its factors stepped to meet them
    # fields of the diagnosis config replaced for this validation (its further_specimens: the regimes
    # left after determination on the specimens that have them at full size)
    "diagnosis_overrides": optional(map_of(text(), anything), {}),
}


ConfoundedConfig = typed("ConfoundedConfig", SCHEMA)


def load_config(path):
    """The validation's config, its determination's and its diagnosis' (each typed, with its
    specimen and loading), checked before any run."""
    src = str(path)
    cfg = ConfoundedConfig.of(check_fields(read_config(path, src), SCHEMA, src))
    for p, (lo, hi) in cfg.offsets.items():
        if not lo <= 1.0 <= hi:
            raise ConfigError(src, f"offsets.{p}", "[low, high] with low <= 1 <= high", [lo, hi])
    if sum(cfg.fractions.values()) > 1.0:
        raise ConfigError(src, "fractions", "null + parameters_only <= 1", cfg.fractions)
    if cfg.noise_rel[0] > cfg.noise_rel[1]:
        raise ConfigError(src, "noise_rel", "[low, high] with low <= high", cfg.noise_rel)
    for field, what in (("determine", "a determine config"), ("diagnosis", "a diagnosis validation config")):
        if not (ROOT / getattr(cfg, field)).is_file():   # a nested config's own bad fields are named in that file
            raise ConfigError(src, field, f"the path of {what} (JSON, from the package root)", getattr(cfg, field))
    det_cfg, det_base = dcfg.load_config(cfg.determine)
    det_cfg = det_cfg.replace(max_iterations=cfg.max_checks)
    diag_cfg, diag_base = load_diagnosis_config(ROOT / cfg.diagnosis, VALIDATION_SCHEMA,
                                                (cfg.diagnosis_overrides, f"{src} diagnosis_overrides"))
    feats = compared_after_determination(diag_cfg)
    if not feats:
        raise ConfigError(src, "diagnosis", "a diagnosis config that compares a regime besides the determination's targets",
                          cfg.diagnosis)
    return cfg, (det_cfg, det_base), (diag_cfg, diag_base)


def claim_folder(out, cfg_path, configs):
    """The folder of one validation: resumed only with the configs it was started with (a stopped
    run resumes; another config would mix its records with the first one's)."""
    configs = json.loads(json.dumps(configs, sort_keys=True))
    p = out / "configs.json"
    old = json.loads(p.read_text()) if p.exists() else configs
    if old != configs:
        changed = sorted(f"{k}.{f}" for k in configs for f in set(configs[k]) | set(old.get(k, {}))
                         if configs[k].get(f) != old.get(k, {}).get(f))
        raise ConfigError(cfg_path, ", ".join(changed), f"as when {out} was started ({p}; move that folder aside to start "
                          "another validation with this seed)")
    write_json(p, configs)


def power_at_base_set(pl, cfg):
    """What the regimes can reveal after determination at the base set, before any record (emulated,
    no run): for one specimen and for the config's."""
    noise_mid = float(np.mean(cfg.noise_rel))
    power_base = {"noise_rel": noise_mid, "specimens": {}}
    for k in sorted({1, cfg.specimens}):   # minutes of emulation with no run to report: say what it is doing
        print(f"emulating records of {k} specimen(s) at the base set ({base_set_power.EMULATED_DRAWS} per effect, "
              f"no simulation) ...", flush=True)
        power_base["specimens"][str(k)] = base_set_power.at_base_set(pl, noise_mid, k)
    for k, v in power_base["specimens"].items():
        print(f"after determination at the base set, {k} specimen(s): shows from magnitude "
              f"{json.dumps({e: None if u is None else round(u, 2) for e, u in v['from_magnitude'].items()})}; "
              f"emulated records: top-1 {share(v['emulated']['top1'])} (ceiling {share(v['emulated']['top1_ceiling'])}) over "
              f"{v['emulated']['revealable']} revealable, "
              f"{v['emulated']['null_attributed']} of {v['emulated']['null_cases']} null attributed, "
              f"withheld effects 'unexplained' {share(v['emulated']['withheld_unexplained'])}, "
              f"true magnitude inside its interval {share(v['emulated']['magnitude_coverage'])}", flush=True)
    return power_base


def not_determined(rec, e):
    """The result of a record the determination cannot take (e: why)."""
    nan = float("nan")
    return {"record": rec["name"], "verdict": f"{NOT_DETERMINED}: {e}", "effect": None,
            "magnitude": None, "confidence": 0.0, "gaps": [],
            "factors": {q: nan for q in det.PARAMETERS},
            "interval": {q: [nan, nan] for q in det.PARAMETERS},
            "interval_with_unrevealed": {q: [nan, nan] for q in det.PARAMETERS}}


def validate(seed, n, cfg_path="configs/confounded-validation.json"):
    t0 = time.time()
    version = method_version.method_version()   # the method that runs: a test of it only where committed
    committed = version == method_version.at_commit("HEAD")
    cfg, (det_cfg, det_base), (diag_cfg, diag_base) = load_config(cfg_path)
    if n < 1:
        raise ConfigError("make validate-confounded", "N", "an integer >= 1", n)
    out = results_root() / "confounded-validation" / str(seed)
    if (out / "scores.json").exists():
        raise SystemExit(f"{out / 'scores.json'} exists: a finished validation is never overwritten (move it aside to redo it)")
    claim_folder(out, cfg_path, {k: c.as_dict() for k, c in (("confounded", cfg), ("determine", det_cfg), ("diagnosis", diag_cfg))})
    pl = Pipeline.of_configs(cfg, det_cfg, det_base, diag_cfg, diag_base).sensitivities()
    key = draw_cases(cfg, pl.lib.names, seed, n)
    # the records side by side on one cluster: each one's runs come in small batches with fitting between
    t_records = time.time()
    with shared_sweeps(pl.lib.cfg.workers, pl.lib.cfg.scheduler) as usage:
        with ThreadPoolExecutor(max_workers=1) as emulation:   # no run: beside the truths' runs
            power = emulation.submit(power_at_base_set, pl, cfg)
            side_by_side(lambda a: truth_record(pl, a, out / "experiments", cfg.specimens), key)
            power_base = power.result()
        write_json(out / "power_at_base_set.json", power_base)
        write_json(out / "answers" / "key.json", key)   # read only by the scorer, after the verdicts
        recs = [load_record(p) for p in sorted((out / "experiments").glob("*.json"))]   # blind: records only
        results, sigs_of, written = {}, {}, threading.Lock()

        def one(rec):
            try:
                res, sigs = pl.run_record(rec)
            except ConfigError as e:   # a record the determination cannot take: its verdict, not the end of the run
                res, sigs = not_determined(rec, e), None
            with written:
                results[rec["name"]], sigs_of[rec["name"]] = res, sigs
                write_json(out / "results.json", dict(sorted(results.items())))
        side_by_side(one, recs)
        results = dict(sorted(results.items()))
    usage["wall_s"] = time.time() - t_records
    print(f"truths and records: {usage['runs']} runs, {usage['run_s'] / 60:.0f} core-min in {usage['wall_s'] / 60:.0f} min on "
          f"{usage['workers']} workers ({usage['run_s'] / max(usage['wall_s'] * usage['workers'], 1e-9):.0%} busy)", flush=True)
    without = 0   # contrast: the same records diagnosed on the base set, no determination
    for a in key:
        r = results[a["name"]]
        if a["effect"] and sigs_of[a["name"]] is None:
            a["revealable"] = False
        elif a["effect"]:   # revealable: the truth's projected signature shows a gap by the verdict rule
            m = sigs_of[a["name"]][a["effect"]](a["magnitude"])[0]
            a["revealable"] = bool(vd.revealable(m, np.array(r["scatter"]), np.array(r["baseline_mean"]), r["limits"]))
        else:
            d = diagnose_record(pl.lib, load_record(out / "experiments" / f"{a['name']}.json"), rerun=False)
            a["without_determination"] = d["verdict"] + (f" ({d['effect']})" if d["effect"] else "")
            without += d["verdict"] == "attributed"
    write_json(out / "answers" / "key.json", key)
    s = {**score(key, results), "seed": seed, "code": git_commit(), "method_version": version, "method_committed": committed,
         "wall_time_s": time.time() - t0, "records_usage": usage, "machine": machine(), "features": pl.feats,
         "specimens": cfg.specimens, "power_at_base_set": power_base,
         "without_determination_false": without, "offsets": cfg.offsets,
         "specimen": {"radius_mm": diag_base[0]["radius"], "radii_mm": [sp["radius"] for sp, _, _ in pl.lib.specimens]},
         "per_case": [{**a, "verdict": results[a["name"]]["verdict"], "found": results[a["name"]]["effect"],
                       "method_version": version,
                       "found_magnitude": results[a["name"]]["magnitude"],
                       "found_magnitude_interval": results[a["name"]].get("magnitude_interval"),
                       "emulated_choice": results[a["name"]].get("emulated_choice"),
                       "confirmation": results[a["name"]].get("confirmation", []),
                       "determined": results[a["name"]]["factors"],
                       "interval": results[a["name"]]["interval"], "gaps": results[a["name"]]["gaps"],
                       "interval_with_unrevealed": results[a["name"]]["interval_with_unrevealed"],
                       "targets_not_met": results[a["name"]].get("targets_not_met", []),
                       "targets_held": results[a["name"]].get("targets_held", {})} for a in key]}
    write_json(out / "scores.json", s)
    write_atomic(out / "scores.md", scores_markdown(s))
    rows = validation_log.read(check_history=False)   # the package's log, whatever the results folder
    validation_log.append(validation_log.row_of(
        counts_of(s), seed, version, git_commit(), validation_log.split_for(seed, version, committed, rows),
        f"make validate-confounded SEED={seed} N={n}", time.strftime("%Y-%m-%d"), len(key),
        s["revealable_effect_cases"], s["wall_time_s"]))
    print(json.dumps({k: s[k] for k in ("cases", "parameter_coverage", "parameter_coverage_with_unrevealed", "top1_accuracy", "revealable_effect_cases",
                                         "null_false_attributions", "parameter_only_false_attributions",
                                         "without_determination_false", "wall_time_s")}))
    for g in pooled(out.parent)["groups"]:
        print(f"pooled, method version {g['method_version']}, {g['split']} seeds {', '.join(map(str, g['seeds']))}: "
              + ", ".join(f"{q} {v['k']} of {v['n']}" for q, v in g["pooled"].items()))
    print(f"({out.parent / 'pooled.md'})")
    return 0
