"""Determination of the link parameters from a record, and the blind prediction of another.

  /usr/bin/python3 -m yade_scripts.determine determine RECORD [configs/determine.json]
  /usr/bin/python3 -m yade_scripts.determine predict FROM TO [configs/determine.json]

`determine` finds the factors on the record's own material set (cohesion, friction, ft) for
which the simulated one-plane shear strength at sigma_n = 0, the friction series' slope and the
direct tension strength, each a mean over the config's seeds, meet the record
(postprocess.determination): a search on a reduced specimen, then checks at full size from its
answer (`refine`); writes results/determine/<record>/summary.json, index.html,
material.json (the determined set, which a study can run) and material-r<radius>.json (the set
each stage determined on its disks). `predict` maps FROM's determined
set onto TO through Eqs. 1 and 4 and TO's f'c, E and nu only (none of TO's measured C, mu or ft),
simulates TO at the determination's final resolution and compares:
results/predict/<from>-to-<to>/summary.json.
Every simulation runs on the study's sweep runner and is reused by config hash: a stopped
determination resumes without redoing finished runs."""
import argparse
import hashlib
import json
import shutil
import sys
import time

import numpy as np

from materials import numerics, params, strength
from materials.errors import ConfigError
from materials.schema import SAFE_NAME, check_fields, integer, list_of, nullable, number, obj, optional, text
from postprocess import determination as det
from postprocess.determination import targets_of
from postprocess.experiments import load_record
from postprocess.results_io import SHIPPED, determination_summary, git_commit, results_root, move_aside, write_json
from yade_scripts import effects
from yade_scripts.cases import MODEL_VERSION, OVERRIDES, TENSION_BLOCK, as_test, make_case, read_base, read_config, tension_case
from yade_scripts.study import FolderBusy, WorkersNotReady, run_sweep

SEED = integer(0, 2 ** 32 - 1)
SCHEMA = {
    "name": text(), "specimen": text(), "loading": text(), "specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
    "seeds": list_of(SEED, 4, 20, distinct=True),               # every target is a mean over these
    "lateral_stress": list_of(number(0.0, 20.0, lo_open=True), 1, 5, distinct=True),   # the friction series besides 0
    "tension": TENSION_BLOCK,
    "log_step": number(0.01, 1.0),                              # one-at-a-time step of log k for the Jacobian
    "bounds": list_of(number(0.01, 100.0), 2, 2),               # of every factor
    "tolerance": obj({"peak_tau": number(0.0, 1.0, lo_open=True), "mu": number(0.0, 1.0, lo_open=True),
                      "ft": number(0.0, 1.0, lo_open=True)}),   # relative (mu: absolute)
    "max_log_step": number(0.01, 2.0),                          # largest change of log k per check
    "max_iterations": integer(1, 10), "workers": integer(1, 64), "scheduler": optional(nullable(text())),
    # where the search makes its Jacobian: factors on the record's set (1 each when absent)
    "start_factors": optional(nullable(obj({p: number(0.01, 100.0) for p in det.PARAMETERS})), None),
    # checks on a finer specimen from the coarse one's answer: the determined set holds at that resolution
    "refine": optional(nullable(obj({"specimen_overrides": OVERRIDES, "loading_overrides": OVERRIDES,
                                     "max_iterations": integer(1, 10),
                                     "seeds": optional(list_of(SEED, 4, 20, distinct=True), None),
                                     # a check runs these first of its seeds; too small a chance to meet there skips the rest
                                     "screen_seeds": optional(nullable(integer(2, 19)), None),
                                     # ... and the rest only when the first give it at least this chance to meet
                                     "screen_chance": optional(nullable(number(0.0, 1.0, lo_open=True, hi_open=True)), None),
                                     # the finer specimen's value over the coarse one's at one set: aims the first check
                                     "resolution_ratio": optional(nullable(obj({q: number(0.1, 10.0) for q in det.QUANTITIES})),
                                                                  None)})), None),
}
def runs_root():
    """<record>/ and predict-<record>/: the simulations, reused by config hash."""
    return results_root() / "determine-runs"


def load_config(path):
    src = str(path)
    cfg = check_fields(read_config(path, src), SCHEMA, src)
    if not cfg["bounds"][0] < 1.0 < cfg["bounds"][1]:
        raise ConfigError(src, "bounds", "[low, high] with low < 1 < high (factors on the record's set)", cfg["bounds"])
    lo, hi = cfg["bounds"]
    for p, k in (cfg.get("start_factors") or {}).items():
        if not lo <= k <= hi:
            raise ConfigError(src, f"start_factors.{p}", f"within the bounds [{lo}, {hi}]", k)
    base = read_base(cfg, src)
    stage, _ = final_stage(cfg, base, src)   # a bad refine specimen or loading is named before any run
    if stage.get("screen_seeds") and stage["screen_seeds"] >= len(stage["seeds"]):
        raise ConfigError(src, "refine.screen_seeds", f"fewer than the refine stage's {len(stage['seeds'])} seeds",
                          stage["screen_seeds"])
    if stage.get("screen_seeds") and stage["screen_chance"] is None:
        raise ConfigError(src, "refine.screen_chance", "present with screen_seeds: a number in (0, 1), the least chance "
                          "of meeting every target for which a screened check runs its other seeds")
    return cfg, base


def final_stage(cfg, base, src):
    """The config and (specimen, loading) of the determination's last stage, the one the determined
    set is meant for: the refine stage's (its seeds, checks, specimen and loading), or the search's own."""
    ref = cfg.get("refine")
    if not ref:
        return cfg, base
    over = {"specimen_overrides": {**cfg["specimen_overrides"], **ref["specimen_overrides"]},
            "loading_overrides": {**cfg["loading_overrides"], **ref["loading_overrides"]}}
    return ({**cfg, "seeds": ref.get("seeds") or cfg["seeds"], "max_iterations": ref["max_iterations"],
             "screen_seeds": ref.get("screen_seeds"), "screen_chance": ref.get("screen_chance"),
             "resolution_ratio": ref.get("resolution_ratio")},
            read_base({**cfg, **over}, f"{src} (refine)"))


def determination_key(record, cfg_path="configs/determine.json"):
    """A hash of what a determination's answer rests on besides the code: its config (without the
    cluster's size) with both stages' specimen and loading resolved, the law's numerics, the record
    and the set it starts from. A shipped determination whose key differs is stale."""
    cfg, base = load_config(cfg_path)
    _, final = final_stage(cfg, base, cfg_path)
    rec = load_record(record)
    body = {"config": {k: v for k, v in cfg.items() if k not in ("workers", "scheduler")}, "search": base,
            "final": final, "numerics": numerics.load(), "record": {k: v for k, v in rec.items() if k != "path"},
            "base_set": params.material_set(rec["material_set"]).to_dict()}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:12]


def provenance(record, cfg_path):
    """What a shipped determination must still match: the model version and the config's key."""
    return {"model_version": MODEL_VERSION, "config_key": determination_key(record, cfg_path),
            "config": str(cfg_path), "commit": git_commit(), "date": time.strftime("%Y-%m-%d")}


class Tests:
    """The simulated tests of one material set over the seeds: shear at sigma_n = 0 and at the
    friction series' stresses, and direct tension."""

    def __init__(self, cfg, spec, loading, runs_dir):
        self.cfg, self.spec, self.loading, self.dir = cfg, spec, loading, runs_dir
        self.runs = 0                    # simulations this invocation ran
        self.used, self.cpu_s = set(), 0.0   # every simulation the answer rests on (reused ones too), their run time

    def cases(self, mat, effect=None, seeds=None):
        """The cases of one material set over `seeds` (the config's if None); effect (name, u):
        every case with it (materials/effects.json)."""
        out = []
        for seed in seeds or self.cfg["seeds"]:
            sp = {**self.spec, "seed": seed}
            for sn in [0.0] + list(self.cfg["lateral_stress"]):
                c = make_case(self.cfg["name"], "determine", mat, {**sp, "lateral_stress": sn}, self.loading)
                c["series_sigma_n"] = sn   # its place in the friction series, whatever an effect does to the specimen
                out.append(c)
            out.append(tension_case(make_case(self.cfg["name"], "tension", mat, {**sp, "lateral_stress": 0.0}, self.loading),
                                    self.cfg["tension"]))
        if effect:
            out = [with_effect(c, *effect) for c in out]
        return out

    def run(self, mats, label, effect=None, seeds=None):
        """Per-seed macro values of each material set (dicts, in seed order), running what is not
        finished; over `seeds` (the config's if None)."""
        groups = [self.cases(m, effect, seeds) for m in mats]
        results, todo = run_sweep([c for g in groups for c in g], self.dir, self.cfg["workers"], self.cfg.get("scheduler"),
                                  label=label)
        self.runs += len(todo)
        bad = [r["case_id"] for r in results if r["status"] == "failed"]
        if bad:
            raise RuntimeError(f"{len(bad)} simulation(s) failed: {bad[:3]} (see {self.dir}/<case>/log.txt)")
        return [self.macro(g) for g in groups]

    def macro(self, group):
        shear, tension = {}, {}
        for c in group:
            r = json.loads((self.dir / c["case_id"] / "run.json").read_text())
            if c["case_id"] not in self.used:
                self.used.add(c["case_id"])
                self.cpu_s += r["wall_time_s"]
            seed = c["specimen"]["seed"]
            if c.get("test") == "tension":
                tension[seed] = r["ft"] / params.MPA
            else:
                sn = c.get("series_sigma_n", c["specimen"]["lateral_stress"])
                shear.setdefault(seed, {})[float(sn)] = r["peak_tau"] / params.MPA
        return det.per_seed_macro(shear, tension)


def with_effect(case, name, u):
    """A determination case with effect `name` at magnitude u, named by its new hash."""
    c = effects.apply(case, name, u)
    out = as_test(make_case(c["study"], c["series"], c["material"], c["specimen"], c["loading"]), case.get("tension"))
    if "series_sigma_n" in case:
        out["series_sigma_n"] = case["series_sigma_n"]
    out["effect"] = {"name": name, "magnitude": u}
    return out


def scaled(mat, logk, name):
    """The material set with each parameter multiplied by its factor exp(logk)."""
    m = dict(mat)
    for p, lk in zip(det.PARAMETERS, logk):
        m[p] = mat[p] * float(np.exp(lk))
    m["name"] = name
    return m


def search(tests, base, target, noise, cfg, name, label, effect=None, specimens=None, start=None, origin=None):
    """The factors on `base` for which the simulated tests (with `effect`, (name, u), if given)
    meet `target`: Gauss-Newton on a Jacobian from one-at-a-time steps at the start point (log
    factors `origin`, 0 if None), a trust region, Broyden updates beyond seed noise, at most cfg['max_iterations']
    checks. Every run is reused by hash, so the Jacobian at one base set and effect is made once
    for all records. `start` = (log k, J, log q), from a search on a cheaper specimen: its answer,
    Jacobian and log means there. The first check is that point; with cfg['resolution_ratio'] (this
    specimen's value over the cheaper one's), one step from it, on its Jacobian and means, to the
    target over that ratio: the cheaper answer only met the target within the tolerance, and the
    finer specimen differs by about that ratio.
    With cfg['screen_seeds'] = n, a check (but the last) runs its first n seeds first and stops
    there when they give the mean over all seeds less than cfg['screen_chance'] of meeting every
    target (det.chances_to_meet): such a point only steers the next step, it is never the answer.

    Returns the checked point nearest the record, its simulated values and misfit, and 95 %
    intervals (seed scatter of the simulated means and the record's noise, through the Jacobian)
    around the surrogate's solution from that point. A record that states how many specimens its
    values are the mean of (`specimens`) also carries their scatter: the simulated seeds' sd / sqrt(n).
    A target that no factor within the bounds brings inside its tolerance on the start's Jacobian
    (det.out_of_reach) is left out of the search, its parameter held at the start (`held`): the
    other targets are met without trading them for a smaller miss of it."""
    logq_t = np.log([max(target[q], 1e-300) for q in det.QUANTITIES])   # a target <= 0 is never fitted (held)
    ratio, resolution = None, None   # the configured ratio; what the first check measured of it
    if start is None:
        lk = np.zeros(len(det.PARAMETERS)) if origin is None else np.asarray(origin, float)
        J, prev = jacobian_at(tests, base, lk, cfg["log_step"], name, label, effect)
    else:
        (lk, J, logq_c), prev = (np.asarray(v, float) for v in start), None
        ratio = cfg.get("resolution_ratio")
    held = det.out_of_reach(J, mean_log(prev) if prev is not None else logq_c, lk, target, cfg["tolerance"], cfg["bounds"])
    if held:
        print(f"{label}: out of reach on the Jacobian, left out: " + ", ".join(
            f"{q} {target[q]:.3f} ({p} held at its start factor {np.exp(lk[det.PARAMETERS.index(p)]):.3f})"
            for q, p in held.items()), flush=True)
    screen = sorted(tests.cfg["seeds"])[:cfg["screen_seeds"]] if cfg.get("screen_seeds") else []
    history, checked = [], []   # every check; (misfit, its place in history, ...) of those over all seeds

    def keep(check, point, sim, at_bound, missed=(), chances=None):
        fit = det.misfit({q: sim[q]["mean"] for q in det.QUANTITIES}, target, cfg["tolerance"])
        history.append({"iteration": check, "factors": dict(zip(det.PARAMETERS, np.exp(point).tolist())),
                        "simulated": {q: sim[q]["mean"] for q in det.QUANTITIES}, "misfit": fit, "at_bound": at_bound,
                        "seeds": sim["peak_tau"]["n"], "screened_out": list(missed), "chances_to_meet": chances})
        print(f"{label}: check {check}{' (the Jacobian centre)' if check == 0 else ''}: " + ", ".join(
            f"{q} {sim[q]['mean']:.3f} (target {target[q]:.3f})" for q in det.QUANTITIES)
            + (f"; too unlikely to meet on its first {len(screen)} seeds ({', '.join(missed)}), the rest not run"
               if missed else ""),
            flush=True)
        if not missed:
            checked.append((max(abs(f["error"]) / cfg["tolerance"][q] for q, f in fit.items() if q not in held),
                            len(history) - 1, point, sim, fit, at_bound))
        return not missed and all(f["within"] for q, f in fit.items() if q not in held)

    # the Jacobian's centre ran every seed, as a check does: check 0, and the answer when it meets the target
    met = start is None and keep(0, lk, det.summary(prev), [])
    for it in range(0 if met else cfg["max_iterations"]):
        if prev is None and ratio is None:
            new_lk, at_bound = lk, []   # the cheaper specimen's answer, checked as it is
        else:   # from the last check; or from the cheaper answer, aimed at the target over the expected ratio
            logq, aim = (mean_log(prev), logq_t) if prev is not None else \
                (logq_c, logq_t - np.log([ratio[q] for q in det.QUANTITIES]))
            new_lk, at_bound, _ = det.solve(J, logq, lk, aim, cfg["bounds"], held)
            new_lk = lk + det.capped(new_lk - lk, cfg["max_log_step"])   # a trust region: the response is not linear
        mat, missed, chances = scaled(base, new_lk, name), [], None
        if screen and it < cfg["max_iterations"] - 1:
            (m,) = positive(tests.run([mat], f"{label}: check {it + 1}, first {len(screen)} seeds", effect, screen), label)
            chances = {q: c for q, c in det.chances_to_meet(m, target, cfg["tolerance"], len(tests.cfg["seeds"])).items()
                       if q not in held}
            missed = det.screened_out(chances, cfg["screen_chance"])
            print(f"{label}: check {it + 1}, first {len(screen)} seeds: " + ", ".join(
                f"{q} {np.mean(m[q]):.3f} (chance to meet {chances[q]:.2f})" for q in chances)
                + ("" if missed else ", so the rest run"), flush=True)
        if not missed:
            (m,) = positive(tests.run([mat], f"{label}: check {it + 1}", effect), label)
        sim = det.summary(m)
        if start is not None and it == 0:   # this specimen's means over the cheaper one's surrogate there
            coarse = np.exp(logq_c + J @ (new_lk - lk))   # lk is still the cheaper answer here
            resolution = {"assumed": ratio, "measured": {q: sim[q]["mean"] / c for q, c in zip(det.QUANTITIES, coarse)},
                          "seeds": sim["peak_tau"]["n"]}
        met = keep(it + 1, new_lk, sim, at_bound, missed, chances)
        if prev is not None:   # a secant needs two points on this specimen: over the seeds both ran (paired)
            n = min(len(prev["peak_tau"]), len(m["peak_tau"]))
            J = det.broyden(J, new_lk - lk, mean_log(m, n) - mean_log(prev, n), det.paired_log_se(m, prev, n))
        prev, lk = m, new_lk
        if met:
            break   # a bound met by the surrogate is not yet a verdict: the next check, after the secant update, decides
    _, best, lk, sim, fit, at_bound = min(checked, key=lambda c: c[0])   # the checked point nearest the record (history[best])
    # interval: seed scatter of the simulated means and the record's noise, both relative (log), around
    # the point the surrogate reaches from the chosen check (the check itself misses by up to the tolerance).
    # The record's own scatter (the simulated seeds' sd over its specimens) is relative to the record's
    # value, as its noise is: both are scatter of log(record), which a missed target far below the
    # simulated mean (an effect that flattens the friction series) makes much larger
    own = (lambda q: sim[q]["sd"] / np.sqrt(specimens)) if specimens else (lambda q: 0.0)   # absolute
    sd_q = [np.linalg.norm([sim[q]["sd_of_mean"], noise[q], own(q)]) for q in det.QUANTITIES]
    # the same in log: a target <= 0 has none (it is held, and informs no interval)
    sd_logq = [np.linalg.norm([sim[q]["sd_of_mean"] / sim[q]["mean"], noise[q] / target[q], own(q) / target[q]])
               if target[q] > 0 else np.inf for q in det.QUANTITIES]
    solved, _, _ = det.solve(J, np.log([sim[q]["mean"] for q in det.QUANTITIES]), lk, logq_t, cfg["bounds"], held)
    dof = min(sim[q]["n"] for q in det.QUANTITIES) - 1   # scatter from these seeds
    lo, hi, _ = det.intervals(J, solved, sd_logq, dof=dof, held=held, bounds=cfg["bounds"])
    unmet = [q for q, f in fit.items() if not f["within"]]
    return {"logk": lk, "sim": sim, "fit": fit, "at_bound": at_bound, "J": J, "lo": lo, "hi": hi,
            "sd_logq": sd_logq, "dof": dof,   # the targets' scatter, for an interval through another Jacobian
            "sd_q": sd_q,
            "history": history, "best": best, "within": not unmet, "unmet": unmet, "resolution_ratio": resolution,
            "held": held,   # targets left out as out of reach on the Jacobian: {quantity: the parameter held at its start}
            # left out, or missed with a factor at its bound: no parameter in range reaches it (missed within the bounds, the search only stopped)
            "out_of_reach": bool(held) or bool(unmet and at_bound)}


def jacobian_at(tests, base, lk, d, name, label, effect=None):
    """d log q / d log k at the log factors lk, from one-at-a-time steps of d on paired seeds, and
    the macro values at lk."""
    steps = [scaled(base, lk + d * np.eye(len(lk))[j], name) for j in range(len(lk))]
    center, *moved = positive(tests.run([scaled(base, lk, name)] + steps, f"{label}: Jacobian", effect), label)
    return det.jacobian(center, dict(zip(det.PARAMETERS, moved)), d), center


def mean_log(macro, n=None):
    """log of each quantity's mean over the seeds (the first n, in seed order, if given)."""
    return np.log([np.mean(macro[q][:n]) for q in det.QUANTITIES])


def positive(macros, label):
    """The simulated macro values, each > 0 in every seed (the determination works on logarithms)."""
    for m in macros:
        for q in det.QUANTITIES:
            if not np.all(np.asarray(m[q]) > 0):
                raise ConfigError(label, f"simulated {q}", "> 0 in every seed (the determination fits logarithms; "
                                  "a friction series needs a specimen whose peak grows with the lateral stress)",
                                  [round(float(v), 4) for v in m[q]])
    return macros


def determine(record, cfg_path="configs/determine.json"):
    t0 = time.time()
    cfg, (spec, loading) = load_config(cfg_path)
    rec = load_record(record)
    target, noise = targets_of(rec)
    base = params.material_set(rec["material_set"]).to_dict()
    out = results_root() / "determine" / rec["name"]
    folder = runs_root() / rec["name"]   # one folder per record: records may run at once
    name = f"det-{rec['name']}"
    tests = Tests(cfg, spec, loading, folder)
    origin = np.log([cfg["start_factors"][p] for p in det.PARAMETERS]) if cfg.get("start_factors") else None
    r = search(tests, base, target, noise, cfg, name, f"determine {rec['name']} ({spec['radius']:g} mm)",
               specimens=rec.get("specimens"), origin=origin)
    stages = [stage_record(spec, r, tests)]
    per_radius = {spec["radius"]: scaled(base, r["logk"], name)}
    if cfg["refine"]:   # the coarse answer and its Jacobian start the checks on the finer specimen
        fine_cfg, (spec, fine_loading) = final_stage(cfg, (spec, loading), cfg_path)
        fine = Tests(fine_cfg, spec, fine_loading, folder)
        r = search(fine, base, target, noise, fine_cfg, name, f"determine {rec['name']} ({spec['radius']:g} mm)",
                   specimens=rec.get("specimens"), start=(r["logk"], r["J"], np.log([r["sim"][q]["mean"] for q in det.QUANTITIES])))
        stages.append(stage_record(spec, r, fine))
        per_radius[spec["radius"]] = scaled(base, r["logk"], name)
    runs = sum(st["runs"] for st in stages)
    lk, sim, J, lo, hi = (r[k] for k in ("logk", "sim", "J", "lo", "hi"))
    fin = scaled(base, lk, name)
    verdict = verdict_of(r, rec["path"], cfg["bounds"])
    summary = {
        "record": rec["name"], "verdict": verdict,
        "targets": target, "noise": noise,
        "simulated": {q: {"mean": sim[q]["mean"], "sd": sim[q]["sd"], "n": sim[q]["n"]} for q in det.QUANTITIES},
        "parameters": {p: {"value": fin[p], "lo": base[p] * float(lo[j]), "hi": base[p] * float(hi[j]),
                           "factor": float(np.exp(lk[j])), "unit": "-" if p == "friction" else "N/mm2",
                           "determined": p not in r["held"].values()}
                       for j, p in enumerate(det.PARAMETERS)},
        "strength_cov": {"value": spec["strength_cov"], "determined": False,
                         "why": "three means cannot tell the scatter of link strengths from their level"},
        "jacobian": {"rows": list(det.QUANTITIES), "columns": list(det.PARAMETERS), "d_log_q_d_log_k": J.tolist()},
        "iterations": r["history"], "chosen_iteration": r["history"][r["best"]]["iteration"], "stages": stages, "material_set": fin, "base_set": base,
        "specimen": {"radius_mm": spec["radius"], "seeds": stages[-1]["seeds"], "lateral_stress": cfg["lateral_stress"],
                     "tension_block_mm": cfg["tension"]},
        "runs": runs, "wall_s": time.time() - t0,
        "runs_used": sum(st["runs_used"] for st in stages), "cpu_s": sum(st["cpu_s"] for st in stages),
        "provenance": provenance(rec["name"], cfg_path),
    }
    move_aside(out)   # a finished determination is kept, never overwritten
    write_json(out / "summary.json", summary)
    write_json(out / "material.json", material_file(fin))
    for radius, mat in per_radius.items():   # a diagnosis on a reduced specimen runs the set determined on it
        write_json(out / set_file_name(radius), material_file(mat))
    from postprocess.determination_report import write_report
    write_report(out, summary)
    print(f"determine {rec['name']}: {verdict}; {out / 'summary.json'} ({runs} runs now, {summary['wall_s']:.0f} s; "
          f"the answer rests on {summary['runs_used']} runs, {summary['cpu_s'] / 60:.0f} core-min)")
    return summary


def verdict_of(r, path, bounds):
    """'determined', 'not converged', or which targets of the record at `path` no factor within the
    bounds reaches (left out of the search with a parameter held, or missed at a bound) and which are met."""
    if r["within"]:
        return "determined"
    if not r["out_of_reach"]:
        return "not converged"
    why = {q: f"{p} held at its start factor, not determined" for q, p in r["held"].items()}
    for q in r["unmet"]:
        why.setdefault(q, f"missed with {', '.join(r['at_bound'])} at a bound" if r["at_bound"] else "not converged")
    met = [q for q in det.QUANTITIES if q not in why]
    return (f"unreachable within the bounds {bounds}: " + "; ".join(f"{q} ({w})" for q, w in why.items())
            + f" of {path}; met: {', '.join(met) or 'none'}")


def set_file_name(radius):
    """The file of the set determined on disks of this radius (mm), beside material.json (the final one)."""
    return f"material-r{radius:g}.json"


def material_file(mat):
    """The determined set as a material file holds it (a mechanism off is left out, as in the sets)."""
    return params.MaterialSet.within(mat, "determined set").to_dict()


def stage_record(spec, r, tests):
    """One specimen's part of a determination: its checks, the one chosen, the simulations run now,
    those it used (reused ones too) and their summed run time (one core each)."""
    return {"radius_mm": spec["radius"], "iterations": r["history"], "chosen_iteration": r["history"][r["best"]]["iteration"],
            "seeds": tests.cfg["seeds"], "within": r["within"], "runs": tests.runs, "runs_used": len(tests.used),
            "cpu_s": tests.cpu_s, "resolution_ratio": r["resolution_ratio"], "held": r["held"]}


def eq_mapping(summary):
    """What FROM's determination learnt, as factors on the Eq. values of its own f'c."""
    s, base = summary["material_set"], summary["base_set"]
    ft_eq = strength.ft_direct_tension(base["fc"])
    return {"cohesion": s["cohesion"] / strength.cohesion(ft_eq, base["fc"]), "ft": s["ft"] / ft_eq,
            "friction": s["friction"]}


def predict(src, dst, cfg_path="configs/determine.json"):
    t0 = time.time()
    cfg, (spec, loading) = load_config(cfg_path)
    try:
        rec = load_record(dst)
    except ConfigError as e:
        raise ConfigError("make predict", "TO", f"a readable record ({e})", dst) from None
    if not isinstance(src, str) or not SAFE_NAME.match(src):   # FROM names a folder of results/determine/
        raise ConfigError("make predict", "FROM", "the name of a determined record", src)
    if src == rec["name"]:
        raise ConfigError("make predict", "TO", "another record than FROM (a record predicted from its own determination is not blind)", dst)
    p, from_summary = determination_summary("determine", src)
    if p is None:
        raise ConfigError("make predict", "FROM", f"a determined record (run: make determine RECORD={src})", src)
    learnt = eq_mapping(from_summary)
    measured, _ = targets_of(rec)
    to_base = params.material_set(rec["material_set"]).to_dict()
    fc = rec["values"].get("fc", to_base["fc"])
    ft_eq = strength.ft_direct_tension(fc)
    mat = {**to_base, "name": f"pred-{src}-to-{rec['name']}", "fc": fc,
           "E": rec["values"]["E"] * 1e4 if "E" in rec["values"] else to_base["E"],   # records give E in 1e4 N/mm2 (Table 2)
           "nu": rec["values"].get("nu", to_base["nu"]),
           "cohesion": learnt["cohesion"] * strength.cohesion(ft_eq, fc), "ft": learnt["ft"] * ft_eq,
           "friction": learnt["friction"]}
    stage_cfg, (spec, stage_loading) = final_stage(cfg, (spec, loading), cfg_path)
    tests = Tests(stage_cfg, spec, stage_loading, runs_root() / f"predict-{rec['name']}")
    (m,) = tests.run([mat], f"predict {src} -> {rec['name']}")
    sim = det.summary(m)
    out = results_root() / "predict" / f"{src}-to-{rec['name']}"
    move_aside(out)   # a finished prediction is kept, never overwritten
    summary = {"from": src, "to": rec["name"], "learnt_factors_on_eq_values": learnt, "material_set": mat,
               "uses_of_to": "f'c, E and nu of the record; tensile strain and density of its set; none of its C, mu or ft",
               "predicted": {q: {"mean": sim[q]["mean"], "sd": sim[q]["sd"]} for q in det.QUANTITIES},
               "measured": measured,
               "error_rel": {q: sim[q]["mean"] / measured[q] - 1.0 for q in det.QUANTITIES},
               "radius_mm": spec["radius"], "seeds": stage_cfg["seeds"], "runs": tests.runs, "wall_s": time.time() - t0,
               "determination": str(p), "provenance": {**provenance(rec["name"], cfg_path),
                                                       "from_config_key": from_summary.get("provenance", {}).get("config_key")}}
    write_json(out / "summary.json", summary)
    print(f"predict {src} -> {rec['name']}: " + ", ".join(
        f"{q} {sim[q]['mean']:.3f} vs {measured[q]:.3f} ({100 * summary['error_rel'][q]:+.1f} %)" for q in det.QUANTITIES))
    return summary


def ship(records, cfg_path="configs/determine.json"):
    """Copy the user's finished determinations of `records` and the predictions between them into
    materials/determined/, the sets a fresh clone's study runs; each must be current (its model
    version and config key those of now) and determined."""
    todo = []
    for rec in records:
        p = results_root() / "determine" / rec / "summary.json"
        if not p.exists():
            raise ConfigError("make ship-determinations", "RECORDS", f"determined records (run: make determine RECORD={rec})", rec)
        s = json.loads(p.read_text())
        want = {"model_version": MODEL_VERSION, "config_key": determination_key(rec, cfg_path)}
        have = {k: s.get("provenance", {}).get(k) for k in want}
        if have != want or s["verdict"] != "determined":
            raise ConfigError(str(p), "provenance", f"a determination of the current model and config ({want}) that "
                              f"met its record (rerun: make determine RECORD={rec})", {**have, "verdict": s["verdict"]})
        todo.append((p, SHIPPED / "determine" / f"{rec}.json"))
        for dst in records:
            q = results_root() / "predict" / f"{rec}-to-{dst}" / "summary.json"
            if dst != rec and q.exists():
                ps = json.loads(q.read_text())
                if ps.get("provenance", {}).get("from_config_key") != want["config_key"]:
                    raise ConfigError(str(q), "provenance.from_config_key", f"a prediction from the shipped determination "
                                      f"(rerun: make predict FROM={rec} TO={dst})", ps.get("provenance"))
                todo.append((q, SHIPPED / "predict" / f"{rec}-to-{dst}.json"))
    for src, dst in todo:
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
        print(f"shipped {src} -> {dst}")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.determine", description=__doc__.split("\n\n")[0])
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
