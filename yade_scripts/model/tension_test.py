"""Direct tension test on the same assembly as the shear test: a block of the specimen's lattice,
bottom row held, top row pulled up at the plate velocity; ft = peak force / (width x thickness).

Usage: /usr/bin/python3 -m yade_scripts.model.tension_test CASE.json OUT_DIR (a resolved case whose
`tension` entry gives the block's width and height in mm; yade_scripts.cases.tension_case makes them).
Writes run.json (peak stress `ft` in Pa, completed) and history.csv (step, displacement m,
stress Pa, events)."""
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from materials import mechanisms, numerics, params
from materials.seeds import stream
from yade_scripts.model import yadeenv
from yade_scripts.geometry import disordered_lattice
from yade_scripts.loading import validate_loading
from yade_scripts.model.scene import Assembly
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
    a = Assembly(xy, R, lp, spec.interaction_range, setup, num["sweep_interval"], loading["damping"],
                 loading["dt_safety"], radii=radii, fracture_energy=mat.fracture_energy * 1e3,   # N/mm -> J/m2
                 numerics=num, dashpot_ratio=mat.dashpot_ratio)
    y = a.xy[:, 1]
    bottom, top = np.flatnonzero(y < y.min() + 0.5 * R), np.flatnonzero(y > y.max() - 0.5 * R)
    v = loading["plate_velocity"] * MM
    for k in bottom:
        O.bodies[a.ids[k]].state.blockedDOFs = "xyzXYZ"
    for k in top:
        O.bodies[a.ids[k]].state.blockedDOFs = "xyzXYZ"
        O.bodies[a.ids[k]].state.vel = Vector3(0, v, 0)
    width = np.ptp(a.xy[:, 0]) + 2 * R
    peak, disp, rows = 0.0, 0.0, []
    while disp < loading["max_displacement"] * MM:
        O.run(HISTORY_EVERY, True)
        disp += v * HISTORY_EVERY * O.dt
        stress = -sum(O.forces.f(a.ids[k])[1] for k in top) / (width * t)   # the links pull the top row down
        rows.append({"step": O.iter, "displacement": disp, "stress": stress, "events": len(a.law.events)})
        peak = max(peak, stress)
        if a.law.events and stress < loading["stop_fraction"] * peak:
            break
    with open(out / "history.csv", "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    info = {"case": case, "completed": True, "test": "tension", "ft": peak, "steps": O.iter, "disks": len(xy),
            "links": len(a.links), "width": width, "wall_time_s": time.time() - t0,
            "peak_tau": peak, "events_by_mode": a.law.counts()}
    (out / "run.json").write_text(json.dumps(info, indent=2, default=float))
    return info


def main(argv=None):
    from yade_scripts.cases import case_command
    return case_command(argv, "yade_scripts.model.tension_test", __doc__.split("\n\n")[0], run,
                        lambda info: f"ft {info['ft'] / 1e6:.3f} N/mm2")


if __name__ == "__main__":
    sys.exit(main())
