"""Determination of the link parameters from a record: a search on a reduced specimen, then checks
at full size from its answer; writes results/determine/<record>/."""
import time

import numpy as np

from inverse.numbers import determination as det
from inverse.runs.determination_config import final_stage, load_config, provenance, runs_root
from inverse.runs.simulated_tests import Tests, scaled
from materials import params
from materials.errors import ConfigError
from postprocess.experiments import load_record, targets_of
from postprocess.results_io import move_aside, results_root, write_json


def search(tests, base, target, noise, cfg, name, label, effect=None, specimens=None, start=None, origin=None):
    """The factors on `base` for which the simulated tests (with `effect`, (name, u), if given)
    meet `target`: Gauss-Newton on a Jacobian from one-at-a-time steps at the start point (log
    factors `origin`, 0 if None), a trust region, Broyden updates beyond seed noise, at most cfg.max_iterations
    checks. Every run is reused by hash, so the Jacobian at one base set and effect is made once
    for all records. `start` = (log k, J, log q), from a search on a cheaper specimen: its answer,
    Jacobian and log means there. The first check is that point; with cfg.resolution_ratio (this
    specimen's value over the cheaper one's), one step from it, on its Jacobian and means, to the
    target over that ratio: the cheaper answer only met the target within the tolerance, and the
    finer specimen differs by about that ratio.
    With cfg.screen_seeds = n, a check (but the last) runs its first n seeds first and stops
    there when they give the mean over all seeds less than cfg.screen_chance of meeting every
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
        J, prev = jacobian_at(tests, base, lk, cfg.log_step, name, label, effect)
    else:
        (lk, J, logq_c), prev = (np.asarray(v, float) for v in start), None
        ratio = cfg.resolution_ratio
    held = det.out_of_reach(J, mean_log(prev) if prev is not None else logq_c, lk, target, cfg.tolerance, cfg.bounds)
    if held:
        print(f"{label}: out of reach on the Jacobian, left out: " + ", ".join(
            f"{q} {target[q]:.3f} ({p} held at its start factor {np.exp(lk[det.PARAMETERS.index(p)]):.3f})"
            for q, p in held.items()), flush=True)
    screen = sorted(tests.cfg.seeds)[:cfg.screen_seeds] if cfg.screen_seeds else []
    history, checked = [], []   # every check; (misfit, its place in history, ...) of those over all seeds

    def keep(check, point, sim, at_bound, missed=(), chances=None):
        fit = det.misfit({q: sim[q]["mean"] for q in det.QUANTITIES}, target, cfg.tolerance)
        history.append({"iteration": check, "factors": dict(zip(det.PARAMETERS, np.exp(point).tolist())),
                        "simulated": {q: sim[q]["mean"] for q in det.QUANTITIES}, "misfit": fit, "at_bound": at_bound,
                        "seeds": sim["peak_tau"]["n"], "screened_out": list(missed), "chances_to_meet": chances})
        print(f"{label}: check {check}{' (the Jacobian centre)' if check == 0 else ''}: " + ", ".join(
            f"{q} {sim[q]['mean']:.3f} (target {target[q]:.3f})" for q in det.QUANTITIES)
            + (f"; too unlikely to meet on its first {len(screen)} seeds ({', '.join(missed)}), the rest not run"
               if missed else ""),
            flush=True)
        if not missed:
            checked.append((max(abs(f["error"]) / cfg.tolerance[q] for q, f in fit.items() if q not in held),
                            len(history) - 1, point, sim, fit, at_bound))
        return not missed and all(f["within"] for q, f in fit.items() if q not in held)

    # the Jacobian's centre ran every seed, as a check does: check 0, and the answer when it meets the target
    met = start is None and keep(0, lk, det.summary(prev), [])
    for it in range(0 if met else cfg.max_iterations):
        if prev is None and ratio is None:
            new_lk, at_bound = lk, []   # the cheaper specimen's answer, checked as it is
        else:   # from the last check; or from the cheaper answer, aimed at the target over the expected ratio
            logq, aim = (mean_log(prev), logq_t) if prev is not None else \
                (logq_c, logq_t - np.log([ratio[q] for q in det.QUANTITIES]))
            new_lk, at_bound, _ = det.solve(J, logq, lk, aim, cfg.bounds, held)
            new_lk = lk + det.capped(new_lk - lk, cfg.max_log_step)   # a trust region: the response is not linear
        mat, missed, chances = scaled(base, new_lk, name), [], None
        if screen and it < cfg.max_iterations - 1:
            (m,) = positive(tests.run([mat], f"{label}: check {it + 1}, first {len(screen)} seeds", effect, screen), label)
            chances = {q: c for q, c in det.chances_to_meet(m, target, cfg.tolerance, len(tests.cfg.seeds)).items()
                       if q not in held}
            missed = det.screened_out(chances, cfg.screen_chance)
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
    solved, _, _ = det.solve(J, np.log([sim[q]["mean"] for q in det.QUANTITIES]), lk, logq_t, cfg.bounds, held)
    dof = min(sim[q]["n"] for q in det.QUANTITIES) - 1   # scatter from these seeds
    lo, hi, _ = det.intervals(J, solved, sd_logq, dof=dof, held=held, bounds=cfg.bounds)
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
    loaded = load_config(cfg_path)   # read once: the key of the provenance is made from it too
    cfg, (spec, loading) = loaded
    rec = load_record(record)
    target, noise = targets_of(rec)
    base = params.material_set(rec["material_set"]).to_dict()
    out = results_root() / "determine" / rec["name"]
    folder = runs_root() / rec["name"]   # one folder per record: records may run at once
    name = f"det-{rec['name']}"
    tests = Tests(cfg, spec, loading, folder)
    origin = np.log([cfg.start_factors[p] for p in det.PARAMETERS]) if cfg.start_factors else None
    r = search(tests, base, target, noise, cfg, name, f"determine {rec['name']} ({spec['radius']:g} mm)",
               specimens=rec.get("specimens"), origin=origin)
    stages = [stage_record(spec, r, tests)]
    per_radius = {spec["radius"]: scaled(base, r["logk"], name)}
    if cfg.refine:   # the coarse answer and its Jacobian start the checks on the finer specimen
        fine_cfg, (spec, fine_loading) = final_stage(cfg, (spec, loading), cfg_path)
        fine = Tests(fine_cfg, spec, fine_loading, folder)
        r = search(fine, base, target, noise, fine_cfg, name, f"determine {rec['name']} ({spec['radius']:g} mm)",
                   specimens=rec.get("specimens"), start=(r["logk"], r["J"], np.log([r["sim"][q]["mean"] for q in det.QUANTITIES])))
        stages.append(stage_record(spec, r, fine))
        per_radius[spec["radius"]] = scaled(base, r["logk"], name)
    runs = sum(st["runs"] for st in stages)
    lk, sim, J, lo, hi = (r[k] for k in ("logk", "sim", "J", "lo", "hi"))
    fin = scaled(base, lk, name)
    verdict = verdict_of(r, rec["path"], cfg.bounds)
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
        "specimen": {"radius_mm": spec["radius"], "seeds": stages[-1]["seeds"], "lateral_stress": cfg.lateral_stress,
                     "tension_block_mm": cfg.tension},
        "runs": runs, "wall_s": time.time() - t0,
        "runs_used": sum(st["runs_used"] for st in stages), "cpu_s": sum(st["cpu_s"] for st in stages),
        "provenance": provenance(rec["name"], loaded, cfg_path),
    }
    move_aside(out)   # a finished determination is kept, never overwritten
    write_json(out / "summary.json", summary)
    write_json(out / "material.json", material_file(fin))
    for radius, mat in per_radius.items():   # a diagnosis on a reduced specimen runs the set determined on it
        write_json(out / set_file_name(radius), material_file(mat))
    from inverse.pages.determination import write_report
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
            "seeds": tests.cfg.seeds, "within": r["within"], "runs": tests.runs, "runs_used": len(tests.used),
            "cpu_s": tests.cpu_s, "resolution_ratio": r["resolution_ratio"], "held": r["held"]}
