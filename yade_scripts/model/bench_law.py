"""Benchmark: ms per step of the Table 1 composition against plain JCFpm on the same specimen,
at several sizes and packings, and the law's share of one whole full-size case.

Blocks of steps alternate between the two engine lists in one process (the machines are noisy),
and the median of each is reported. The whole case (elastic, cracking and post-peak) runs the
study's first case at full size and reads YADE's per-engine timing (run.json: time_shares).
Writes results/bench/law.json."""
import argparse
import statistics
import sys
import time
from pathlib import Path

from materials import numerics, params, schema
from materials.schema import integer, list_of, map_of, nullable, number, obj, optional, safe_name, text
from postprocess.results_io import results_root, move_aside, write_result
from yade_scripts.model import yadeenv
from yade_scripts.cases import DEFAULT_BASE, read_config
from yade_scripts.study_cases import resolve_study
from yade_scripts.model.shear_test import ShearTest

yade = yadeenv.load()
from yade import O, NewtonIntegrator, PyRunner  # noqa: E402

from yade_scripts.model import law  # noqa: E402

FULL_SIZE_DISKS = 2686   # the default specimen (configs/specimen.json) has this many disks
SCHEMA = {
    "packings": list_of(obj({"disks": integer(100, 10 ** 6), "packing_disorder": optional(number(0.0, 0.25), 0.0)}), 1, 20),
    "reference_disks": integer(100, 10 ** 6), "steps_per_block": integer(1, 10 ** 6), "blocks": integer(1, 100),
    "preload_steps": integer(0, 10 ** 7), "material_set": text(), "whole_case_study": optional(nullable(text())),
    # each mechanism's cost (materials/mechanisms.py): name -> the material fields that switch it on, timed
    # once cracking is under way (mechanism_events concrete events), when its links are there to visit
    "mechanisms": optional(map_of(safe_name, map_of(text(), schema.anything)), {}),
    "mechanism_disks": optional(integer(100, 10 ** 6), 3000), "mechanism_events": optional(integer(1, 10 ** 6), 200),
    "mechanism_max_steps": optional(integer(1, 10 ** 7), 200000),
}


def measure(packing, cfg, material=None, until_events=0, tag=""):
    """ms per step with the Table 1 runners and without (plain JCFpm), alternating blocks, after
    preload_steps of loading (or, with until_events, once the law has logged that many events)."""
    n_disks, disorder = packing["disks"], packing.get("packing_disorder", 0.0)
    spec = read_config(DEFAULT_BASE["specimen"], "bench")
    spec.update(radius=spec["radius"] * (FULL_SIZE_DISKS / n_disks) ** 0.5, bar_rows=[], packing_disorder=disorder)
    loading = read_config(DEFAULT_BASE["loading"], "bench")
    name = f"bench-{n_disks}" + (f"-disordered-{disorder:g}" if disorder else "") + (f"-{tag}" if tag else "")
    case = {"case_id": name, "specimen": spec, "loading": loading, "numerics": numerics.load(),
            "material": material or params.material_set(cfg["material_set"]).to_dict()}
    st = ShearTest(case, results_root() / "bench" / name)
    st.build()
    st.start_loading()
    O.run(cfg["preload_steps"], True)   # load the specimen so the law has work to do
    while until_events and len(st.a.law.events) < until_events and O.iter < cfg["mechanism_max_steps"]:
        O.run(500, True)
    full = list(O.engines)
    plain = [e for e in full if not e.label.startswith("table1")]
    lists = [(full, []), (plain, [])]
    if st.a.dashpots:   # the least any per-step Python pass over the disks costs: read a velocity, add a force
        law.RUNNERS["floor"] = python_floor([O.bodies[i].state for i in st.a.ids], st.a.ids)
        k = next(j for j, e in enumerate(plain) if isinstance(e, NewtonIntegrator))
        lists.append((plain[:k] + [PyRunner(command=law.runner_command("floor"), iterPeriod=1, label="floor")] + plain[k:], []))
    for _ in range(cfg["blocks"]):
        for engines, acc in lists:
            O.engines = engines
            s = time.perf_counter()
            O.run(cfg["steps_per_block"], True)
            acc.append((time.perf_counter() - s) / cfg["steps_per_block"] * 1e3)
    O.engines = full
    (_, t1), (_, t0) = lists[:2]
    m1, m0 = statistics.median(t1), statistics.median(t0)
    r = {"disks": len(st.geo.xy), "packing_disorder": disorder, "links": len(st.a.links),
         "ms_per_step_table1": m1, "ms_per_step_plain": m0, "ratio": m1 / m0, "blocks_table1": t1, "blocks_plain": t0,
         "events_when_timed": len(st.a.law.events), "step_when_timed": O.iter, "law_diagnostics": st.a.law.diagnostics()}
    print(f"bench-law {r['disks']:6d} disks (disorder {disorder:g}{', ' + tag if tag else ''}): table1 {m1:.3f} ms/step, plain JCFpm "
          f"{m0:.3f} ms/step, ratio {r['ratio']:.3f}", flush=True)
    if len(lists) > 2:
        r["ms_per_step_python_floor"] = statistics.median(lists[2][1])
        r["python_floor_ratio"] = r["ms_per_step_python_floor"] / m0
        print(f"bench-law   the same disks, plain JCFpm + a bare Python pass (3 reads, 2 writes per disk): "
              f"{r['ms_per_step_python_floor']:.3f} ms/step, ratio {r['python_floor_ratio']:.3f}", flush=True)
    return r


def python_floor(states, ids):
    """A pass with only the per-disk calls a dashpot pass cannot do without (velocity and spin in,
    force and torque out, here zero): no numpy, no link terms."""
    add_f, add_t = O.forces.addF, O.forces.addT

    def run():
        for s, i in zip(states, ids):
            v, w = s.vel, s.angVel
            v[0], v[1], w[2]
            add_f(i, (0.0, 0.0, 0.0))
            add_t(i, (0.0, 0.0, 0.0))
    return run


def whole_case(study_path):
    """The study's first case at full size, profiled: the share of its wall time in the law's Python runners."""
    _, cases = resolve_study(study_path)
    case = cases[0]
    out = results_root() / "bench" / "whole-case"
    move_aside(out)
    print(f"bench-law: whole case {case['case_id']} ({study_path}) ...", flush=True)
    info = ShearTest(case, out).run(progress=False)
    sh = info["time_shares"]
    print(f"bench-law whole case: {info['steps']} steps in {sh['wall_s']:.0f} s, law's Python share "
          f"{sh['law_python']:.3f}, recording {sh['recording']:.3f}", flush=True)
    return {"case_id": case["case_id"], "steps": info["steps"], "events": sum(info.get("events_by_mode", {}).values()),
            **sh, "law_diagnostics": {k: info[k] for k in ("other_row_breaks", "false_breaks_undone",
                                                             "ambiguous_trials", "max_watched_links")}}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.model.bench_law", description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", default="configs/bench-law.json", help="benchmark config (default: %(default)s)")
    args = ap.parse_args(argv)
    rc = yadeenv.working_folder(results_root() / "bench", "yade_scripts.model.bench_law", [Path(args.config).resolve()])
    if rc is not None:
        return rc
    cfg = schema.load(args.config, SCHEMA)
    base = params.material_set(cfg["material_set"]).to_dict()
    mats = {"none": base}
    for name, fields in cfg["mechanisms"].items():   # every material checked before any run
        mats[name] = {**base, **fields, "name": f"{base['name']}-{name}"}
        params.MaterialSet.from_dict(mats[name], f"{args.config} (mechanisms.{name})")
    runs = [measure(p, cfg) for p in cfg["packings"]]
    ref = min((r for r in runs if not r["packing_disorder"]), key=lambda r: abs(r["disks"] - cfg["reference_disks"]))
    out = {**{k: ref[k] for k in ("disks", "ms_per_step_table1", "ms_per_step_plain", "ratio")},
           "sizes": runs, "yade_threads": O.numThreads}
    if cfg["mechanisms"]:   # "none": the same regime without any mechanism, for comparison
        out["mechanisms"] = {name: measure({"disks": cfg["mechanism_disks"]}, cfg, m, cfg["mechanism_events"], name)
                             for name, m in mats.items()}
    if cfg.get("whole_case_study"):
        out["whole_case"] = whole_case(cfg["whole_case_study"])
    write_result(results_root() / "bench" / "law.json", out)
    print(f"wrote {results_root() / 'bench' / 'law.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
