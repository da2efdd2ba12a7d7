"""Blind validation of the diagnosis: synthetic records drawn from the simulator with a hidden
effect (library, out-of-library or none), the answer key written after the records, the
diagnosis run without it, and the scores (inverse.numbers.blind_scores)."""
import json
import time

import numpy as np

from inverse import method_version
from inverse.numbers import emulation as em
from inverse.numbers import gaps as gp
from inverse.numbers import verdicts as vd
from inverse.numbers.blind_scores import score, scores_markdown
from inverse.runs import effects
from inverse.runs.diagnosis_config import VALIDATION_SCHEMA, load_config
from inverse.runs.library import CALIBRATION_SEED, Library, diagnose_record, runs_root
from inverse.runs.side_by_side import side_by_side
from materials.errors import ConfigError
from postprocess.experiments import VALUE_RANGES, load_record
from postprocess.features import INDICATORS, feature_of
from postprocess.results_io import results_root, write_atomic, write_json
from yade_scripts.cases import ROOT, full_size_radius
from yade_scripts.study import shared_sweeps

CRACK_SEQUENCE_NOISE = 0.3   # rms error of an observed yes or no (a crack sequence, where a specimen failed): the paper records' stated noise
EMULATED_DRAWS = 200         # emulated records per effect for the rule's ceiling (no simulation)


def stated_noise(feature, value, noise_rel):
    """The noise a synthetic record states for a regime: an observed yes or no's rms misreading, else
    noise_rel of the value."""
    return CRACK_SEQUENCE_NOISE if feature_of(feature) in INDICATORS else noise_rel * max(abs(value), 1e-9)


def draw_experiments(cfg, lib, seed, n):
    """N synthetic experiments: (case, answer). The answer key never goes where the diagnosis reads.
    Every effect, library or not, is drawn over its whole range (u uniform on [0, 1]): the scorer,
    not the draw, decides from the data whether a case could be revealed."""
    rng = np.random.default_rng(seed)
    ool = effects.names(lib.lib, "out_of_library")
    least = 1 if n >= 3 else 0   # from N = 3 on, at least one null and one out-of-library case
    n_ool = max(least, int(round(cfg.fractions["out_of_library"] * n)))
    n_null = max(least, int(round(cfg.fractions["null"] * n)))
    kinds = (["null"] * n_null + ["out_of_library"] * n_ool + ["library"] * max(n - n_null - n_ool, 0))[:n]
    rng.shuffle(kinds)
    lo_noise, hi_noise = cfg.noise_rel
    drawn = []
    for i, kind in enumerate(kinds):
        effect = None if kind == "null" else str(rng.choice(lib.names if kind == "library" else ool))
        u = float(rng.uniform(0.0, 1.0)) if effect else 0.0
        sim_seed = int(rng.integers(10 ** 5, 10 ** 6))   # never one of the library's seeds
        case = lib.with_effect(effect, u, sim_seed, "synthetic")
        drawn.append((case, {"name": f"blind-{seed}-{i:02d}", "kind": kind, "effect": effect, "magnitude": u,
                             "seed": sim_seed, "noise_rel": float(rng.uniform(lo_noise, hi_noise)),
                             "noise_seed": int(rng.integers(2 ** 31))}))
    return drawn


def revealable(answer, verdict, lib, true_features):
    """Could the data reveal this case (judged with the record's own limits and scatter, not the
    verdict)? A library effect: its noise-free signature at the true magnitude; an out-of-library
    one: the synthetic run's features before noise; a null case: never."""
    if answer["kind"] == "null":
        return False
    feats = verdict["features"]
    mean, s = np.array(verdict["baseline_mean"]), np.array(verdict["scatter"])
    if answer["kind"] == "library":
        _, _, sigs = lib.model(feats)
        m = sigs[answer["effect"]](answer["magnitude"])[0]
    else:
        m = np.array([true_features.get(f, np.nan) for f in feats], float)
        m = gp.missing_as(m, mean)
    return bool(vd.revealable(m, s, mean, verdict["limits"]))


def rule_ceiling(lib, noise_rel):
    """What the verdict rule, and the best any rule reading these regimes, name right on emulated
    one-specimen records at this noise (emulation: normal scatter about the library's signatures).
    A top-1 target above the ceiling can be met only by regimes or records that tell the effects
    apart, not by a rule."""
    mean, sd, sigs = lib.model(lib.features)
    noise = np.array([stated_noise(f, m, noise_rel) for f, m in zip(lib.features, mean)])
    s = gp.scatter(mean, sd, noise, 1, len(lib.base_seeds))
    limits = lib.limits(lib.features, noise.tolist(), 1)
    e = em.emulated_verdicts(sigs, mean, s, noise, limits, lib.features, np.random.default_rng(CALIBRATION_SEED),
                             EMULATED_DRAWS)
    return {"noise_rel": noise_rel, **{k: e[k] for k in ("revealable", "top1", "top1_ceiling", "null_cases", "null_attributed")}}


def write_blind_record(folder, features, answer, material_set, sigma_n, measured_extra=None, specimens=None, specimens_of=None):
    """The experiment as a user would record it: measured values with noise, no hint of the cause
    (measured_extra: further measured entries, already noisy; specimens: how many it averages;
    specimens_of: {feature: how many of them have it}, where fewer)."""
    rng = np.random.default_rng(answer["noise_seed"])
    measured = {}
    for f, v in features.items():
        if np.isnan(v):   # not measured; its draw is still taken, so the others' noise does not depend on it
            rng.standard_normal()
            continue
        if feature_of(f) in INDICATORS:   # misread with probability noise^2: the stated noise is its rms error
            seen = 1.0 - v if rng.random() < CRACK_SEQUENCE_NOISE ** 2 else v
            measured[f] = {"value": seen, "noise": stated_noise(f, v, answer["noise_rel"]),
                           "how": "observed crack sequence" if feature_of(f) == "bending_first" else f"observed {f}"}
            continue
        sd = stated_noise(f, v, answer["noise_rel"])
        lo, hi = VALUE_RANGES[feature_of(f)]   # a measurement stays a possible value (a fraction in [0, 1], ...)
        measured[f] = {"value": float(np.clip(v + sd * rng.standard_normal(), lo, hi)), "noise": sd,
                       "how": "synthetic measurement"}
    measured.update(measured_extra or {})
    for f, k in (specimens_of or {}).items():
        if f in measured:
            measured[f]["specimens"] = int(k)
    rec = {"name": answer["name"], "specimen": "configs/specimen.json", "material_set": material_set,
           "sigma_n": sigma_n, "measured": measured, "curves": []}
    if specimens is not None:
        rec["specimens"] = specimens
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{answer['name']}.json"
    p.write_text(json.dumps(rec, indent=2))
    return p


def validate(seed, n, cfg_path="configs/diagnosis-validation.json"):
    t0 = time.time()
    cfg, (spec, loading) = load_config(ROOT / cfg_path, VALIDATION_SCHEMA)
    if n < 1:
        raise ConfigError("make validate-diagnosis", "N", "an integer >= 1", n)
    top = results_root() / cfg.name   # each validation config its own folder
    out = top / str(seed)
    if (out / "scores.json").exists():
        raise SystemExit(f"{out / 'scores.json'} exists: a finished validation is never overwritten "
                         f"(move it aside to redo it)")
    runs = runs_root()
    lib = Library(cfg, spec, loading, cfg.material_set, runs, effect_names=cfg.effects).build()
    out.mkdir(parents=True, exist_ok=True)
    drawn = draw_experiments(cfg, lib, seed, n)
    lib.run([c for c, _ in drawn], "synthetic experiments")
    for case, ans in drawn:
        measured = {f: v for f, v in lib.features_of(case).items() if f in lib.features}   # what the diagnosis compares
        write_blind_record(out / "experiments", measured, ans, lib.mat["name"], spec["lateral_stress"])
    write_json(out / "answers" / "key.json", [a for _, a in drawn])   # written after, read only by the scorer
    recs = [load_record(p) for p in sorted((out / "experiments").glob("*.json"))]   # blind: records only
    with shared_sweeps(cfg.workers, cfg.scheduler):   # the records' reruns side by side: no core idles at a batch's end
        verdicts = dict(zip([r["name"] for r in recs], side_by_side(lambda rec: diagnose_record(lib, rec), recs)))
    write_json(out / "diagnosis.json", verdicts)
    key = json.loads((out / "answers" / "key.json").read_text())
    cases = {a["name"]: c for c, a in drawn}
    for k in key:   # the truth's regimes judged by the data alone
        k["revealable"] = revealable(k, verdicts[k["name"]], lib, lib.features_of(cases[k["name"]]))
    write_json(out / "answers" / "key.json", key)
    scores = {**score(key, verdicts), "seed": seed, "method_version": method_version.method_version(),
              "emulated": rule_ceiling(lib, float(np.mean(cfg.noise_rel))),
              "wall_time_s": time.time() - t0,
              "features": lib.features, "specimen": {"radius_mm": spec["radius"], "reduced": spec["radius"] > full_size_radius()},
              "limits": {k: verdicts[key[0]["name"]]["limits"].get(k) for k in ("z_feature", "nll_baseline", "lr",
                                                                                "chi2_explains", "loo_top1")} if key else {},
              "per_case": [{**k, "verdict": verdicts[k["name"]]["verdict"], "found": verdicts[k["name"]]["effect"],
                            "found_magnitude": verdicts[k["name"]]["magnitude"],
                            "confidence": verdicts[k["name"]]["confidence"], "gaps": verdicts[k["name"]]["gaps"],
                            "shrink": verdicts[k["name"]].get("shrink")} for k in key]}
    write_json(out / "scores.json", scores)
    write_atomic(out / "scores.md", scores_markdown(scores))
    print(json.dumps({k: scores[k] for k in ("cases", "top1_accuracy", "missed_gaps", "false_gaps",
                                             "null_false_attributions", "out_of_library_false_attributions",
                                             "out_of_library_unexplained_fraction", "median_shrink", "wall_time_s")}))
    return 0
