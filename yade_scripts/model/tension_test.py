"""Direct tension test on the same assembly as the shear test: a block of the specimen's lattice,
bottom row held, top row pulled up at the plate velocity; ft = peak force / (width x thickness).

Usage: /usr/bin/python3 -m yade_scripts.model.tension_test CASE.json OUT_DIR (a resolved case whose
`tension` entry gives the block's width and height in mm; yade_scripts.cases.tension_case makes them).
Writes run.json (peak stress `ft` in Pa, completed) and history.csv (step, displacement m,
stress Pa, events). A block with `bar_columns` (fractions of its width) is a reinforced tie: vertical
bars held with the bottom and top rows carry the load once the concrete has cracked, until they yield
and break; it runs until every bar has broken and writes bars.npz, each step's bar ends and forces
(postprocess.bar_replay)."""
import csv
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from materials import mechanisms, numerics, params
from materials.seeds import stream
from yade_scripts.model import yadeenv
from yade_scripts.geometry import column_bars, disordered_lattice
from yade_scripts.loading import validate_loading
from yade_scripts.model.law import SteelLink
from yade_scripts.model.scene import Assembly
from yade_scripts.model.shear_test import steel_links
from yade_scripts.specimen import MM, load_specimen

yade = yadeenv.load()
from yade import O, Vector3  # noqa: E402

HISTORY_EVERY = 50   # steps between history rows: the test is short


def run(case, out):
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    spec = load_specimen(case["specimen"], "case specimen")
    loading = validate_loading(case["loading"], "case loading")
    mat = params.MaterialSet.from_dict(case["material"], "case material")
    W, H = case["tension"]["width"] * MM, case["tension"]["height"] * MM
    R, t = spec.radius * MM, spec.thickness * MM
    lp = params.link_params(mat, R, t, spec.assembly)
    xy, radii = disordered_lattice(W, H, R, spec.packing_disorder, stream(spec.seed, "packing"))
    setup, _ = mechanisms.link_setup(mat, spec.strength_cov, spec.seed, xy, W, H)
    num = numerics.check(case["numerics"], "case numerics")
    columns = case["tension"].get("bar_columns", [])   # a reinforced tie's bars; none in a plain block
    bars = steel_links(column_bars(xy, R, columns, spec.bar_link_span), xy, case, spec.steel_stiffness_factor)
    a = Assembly(xy, R, lp, spec.interaction_range, setup, num["sweep_interval"], loading["damping"],
                 loading["dt_safety"], [SteelLink(*b) for b in bars], radii=radii,
                 fracture_energy=mat.fracture_energy * 1e3,   # N/mm -> J/m2
                 numerics=num, dashpot_ratio=mat.dashpot_ratio)
    if bars:
        a.law.steel_trace = []
    y = a.xy[:, 1]
    bottom, top = np.flatnonzero(y < y.min() + 0.5 * R), np.flatnonzero(y > y.max() - 0.5 * R)
    if bars:   # each bar's ends are held with the rows, as a machine grips a bar
        low, high = bar_ends([b[:2] for b in bars], y)
        bottom, top = np.union1d(bottom, low).astype(int), np.union1d(top, high).astype(int)
    v = loading["plate_velocity"] * MM
    for k in bottom:
        O.bodies[a.ids[k]].state.blockedDOFs = "xyzXYZ"
    for k in top:
        O.bodies[a.ids[k]].state.blockedDOFs = "xyzXYZ"
        O.bodies[a.ids[k]].state.vel = Vector3(0, v, 0)
    width = np.ptp(a.xy[:, 0]) + 2 * R
    peak, disp, rows, last_print = 0.0, 0.0, [], time.time()
    while disp < loading["max_displacement"] * MM:
        O.run(HISTORY_EVERY, True)
        disp += v * HISTORY_EVERY * O.dt
        stress = -sum(O.forces.f(a.ids[k])[1] for k in top) / (width * t)   # the links pull the top row down
        rows.append({"step": O.iter, "displacement": disp, "stress": stress, "events": len(a.law.events)})
        peak = max(peak, stress)
        if time.time() - last_print > 5:   # a reinforced tie runs for minutes
            last_print = time.time()
            print(f"  [{case['case_id']}] step {O.iter:7d} disp {disp / MM:.4f} mm  stress {stress / 1e6:6.3f} N/mm2  "
                  f"peak {peak / 1e6:6.3f}  events {len(a.law.events)}  {time.time() - t0:5.0f} s", flush=True)
        if a.law.events and stress < loading["stop_fraction"] * peak and not carried_by_bars(a.law, len(columns)):
            break
    with open(out / "history.csv", "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    info = {"case": case, "completed": True, "test": "tension", "ft": peak, "steps": O.iter, "disks": len(xy),
            "links": len(a.links), "width": width, "wall_time_s": time.time() - t0,
            "peak_tau": peak, "events_by_mode": a.law.counts(), "steel_links": len(bars),
            "reached_max_displacement": disp >= loading["max_displacement"] * MM}
    if bars:
        write_bars(out / "bars.npz", a.law, bars, width * t)
    (out / "run.json").write_text(json.dumps(info, indent=2, default=float))
    return info


def bar_ends(pairs, y):
    """Each bar's end disks, below and above the block's middle: the anchors of one segment only."""
    seen = Counter(k for p in pairs for k in p)
    ends = [k for k, n in seen.items() if n == 1]
    mid = 0.5 * (y.min() + y.max())
    return [k for k in ends if y[k] < mid], [k for k in ends if y[k] >= mid]


def carried_by_bars(law, columns):
    """Whether some bar still holds the block together: fewer broken segments than bars (each bar
    is one chain of segments, so one broken segment frees it; a bar breaks once)."""
    return sum(s.broken for s in law.steel) < columns


def write_bars(path, law, bars, area):
    """Each step's bar ends and forces, each segment's law, the steel events and the block's section
    (m2): what postprocess.bar_replay replays."""
    trace = np.array(law.steel_trace)
    n = len(bars)
    ev = [e for e in law.events if e["link_class"] == "steel"]
    index = {(b[0], b[1]): j for j, b in enumerate(bars)}
    np.savez_compressed(path, iter=trace[:, 0].astype(np.int64), ends=trace[:, 1:1 + 4 * n].reshape(-1, n, 4),
                        force=trace[:, 1 + 4 * n:], links=np.array([b[:2] for b in bars]),
                        L0=np.array([b[2] for b in bars]), k=np.array([b[3] for b in bars]),
                        f_yield=np.array([b[4] for b in bars]), strain_ult=np.array([b[5] for b in bars]),
                        event_step=np.array([e["step"] for e in ev], np.int64),
                        event_link=np.array([index[(e["id1"], e["id2"])] for e in ev], np.int64),
                        event_mode=np.array([e["mode"] for e in ev]), section=area)


def main(argv=None):
    from yade_scripts.cases import case_command
    return case_command(argv, "yade_scripts.model.tension_test", __doc__.split("\n\n")[0], run,
                        lambda info: f"ft {info['ft'] / 1e6:.3f} N/mm2")


if __name__ == "__main__":
    sys.exit(main())
