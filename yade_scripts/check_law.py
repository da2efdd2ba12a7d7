"""make check-law: YADE's Table 1 composition against the numpy reference on a small specimen.

Every pore link's kinematics (D, shear increment, length) and YADE's forces and states are
recorded at every step; postprocess.reference_law replays the kinematics independently. Writes
results/check-law/summary.json (events, events_by_mode, mode_agreement, step_agreement,
snapshot_violations) and the recorded arrays (links.npz)."""
import argparse
import json
import os
import sys
from collections import Counter

import numpy as np

from materials import params, schema
from materials.schema import integer, map_of, text
from materials.table1 import INTACT
from postprocess import reference_law as ref
from postprocess.results_io import RESULTS, write_json
from yade_scripts import yadeenv
from yade_scripts.cases import read_base
from yade_scripts.law import real_interaction, scalar_forces
from yade_scripts.shear_test import ShearTest

yade = yadeenv.load()
from yade import O, Vector3  # noqa: E402


def record(st, steps):
    law, links = st.a.law, st.a.law.links
    n = len(links)
    D, ds, L, Fn, Fs, S = (np.zeros((steps, n)) for _ in range(6))
    it = np.zeros(steps, int)
    radii = [O.bodies[a].shape.radius + O.bodies[b].shape.radius for a, b in links]
    for k in range(steps):
        pre = [(O.bodies[b].state.pos - O.bodies[a].state.pos).norm() for a, b in links]
        it[k] = O.iter
        O.step()
        for j, (a, b) in enumerate(links):
            i = real_interaction(a, b)
            if i is not None:
                g = i.geom
                nrm = g.normal
                D[k, j] = g.penetrationDepth - i.phys.initD
                ds[k, j] = g.shearInc.dot(Vector3(-nrm[1], nrm[0], 0.0))
                L[k, j] = g.refR1 + g.refR2 - g.penetrationDepth
                Fn[k, j], Fs[k, j] = scalar_forces(i)
            else:   # no interaction: a separated pair that is not touching (its approach is negative)
                L[k, j] = pre[j]
                D[k, j] = radii[j] - pre[j]
        S[k] = law.state
    R = law.lp.L0 / 2
    cf = [2 * O.bodies[a].shape.radius * O.bodies[b].shape.radius / ((O.bodies[a].shape.radius + O.bodies[b].shape.radius) * R)
          for a, b in links]
    return {"iter": it, "D": D, "ds": ds, "L": L, "Fn": Fn, "Fs": Fs, "state": S, "contact_factor": np.array(cf)}


SCHEMA = {"specimen_overrides": map_of(text(), schema.anything), "loading_overrides": map_of(text(), schema.anything),
          "material_set": text(), "snapshot_every": integer(1, 10 ** 6)}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.check_law", description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", default="configs/check-law.json", help="check-law config (default: %(default)s)")
    args = ap.parse_args(argv)
    cfg = schema.load(args.config, SCHEMA)
    spec, loading = read_base({"specimen": "configs/specimen.json", "loading": "configs/loading.json", **cfg}, args.config)
    case = {"case_id": "check-law", "specimen": spec, "loading": loading,
            "material": params.material_set(cfg["material_set"]).to_dict()}
    out = RESULTS / "check-law"
    out.mkdir(parents=True, exist_ok=True)
    os.chdir(out)
    st = ShearTest(case, out)
    st.build()
    st.start_loading()   # preload_steps = 0: full edge forces at once, so every step from zero is recorded
    steps = int(loading["max_steps"])
    print(f"check-law: {len(st.geo.xy)} disks, {len(st.a.links)} links, {steps} steps recorded", flush=True)
    rec = record(st, steps)
    law = st.a.law
    r = ref.replay(rec["D"], rec["ds"], rec["L"], law.lp.kn, law.lp.ks, law.T, law.C, law.lp.mu, law.L_ut,
                   steps=rec["iter"], contact_factor=rec["contact_factor"])
    y_ev = {(law.index.get((e["id1"], e["id2"]), -1), e["mode"] != "separation"): e
            for e in law.events if e["link_class"] == "concrete"}
    r_ev = {(e["link"], e["mode"] != "separation"): e for e in r["events"]}
    keys = set(y_ev) | set(r_ev)
    both = [k for k in keys if k in y_ev and k in r_ev]
    mode_ok = sum(1 for k in both if y_ev[k]["mode"] == r_ev[k]["mode"])
    step_ok = sum(1 for k in both if y_ev[k]["step"] == r_ev[k]["step"])
    # intact links breaking Table 1 in sampled snapshots (YADE's own forces)
    viol = 0
    for k in range(0, steps, int(cfg["snapshot_every"])):
        intact = rec["state"][k] == INTACT
        fn, fs = rec["Fn"][k], np.abs(rec["Fs"][k])
        cap = np.where(fn >= 0, np.asarray(law.C) + law.lp.mu * fn, np.asarray(law.C))
        viol += int(np.sum(intact & ((fs > cap * (1 + 1e-9)) | (-fn > np.asarray(law.T) * (1 + 1e-9)))))
    # shear breaks whose mode is not the row of the sign of Fn recorded at their step (independent of the law's own books)
    row = {int(st): j for j, st in enumerate(rec["iter"])}
    lag = sum(1 for e in law.events if e["mode"] in ("crack_slide", "crack_separation")
              and (rec["D"][row[e["step"]], law.index[(e["id1"], e["id2"])]] >= 0) != (e["mode"] == "crack_slide"))
    scale = max(law.lp.T, law.lp.C)
    mismatches = sorted(({"link": k[0], "yade_mode": y_ev[k]["mode"], "reference_mode": r_ev[k]["mode"],
                          "yade_step": y_ev[k]["step"], "reference_step": r_ev[k]["step"]}
                         for k in both if (y_ev[k]["mode"], y_ev[k]["step"]) != (r_ev[k]["mode"], r_ev[k]["step"])),
                        key=lambda m: m["reference_step"])
    dF = np.maximum(np.abs(r["Fn"] - rec["Fn"]), np.abs(r["Fs"] - rec["Fs"]))
    worst_step, worst_link = np.unravel_index(int(np.argmax(dF)), dF.shape)
    summary = {"events": len(y_ev), "events_reference": len(r_ev), "events_by_mode": dict(Counter(e["mode"] for e in y_ev.values())),
               "events_by_mode_reference": dict(Counter(e["mode"] for e in r_ev.values())),
               "mode_agreement": mode_ok / len(keys) if keys else 1.0,
               "step_agreement": step_ok / len(keys) if keys else 1.0,
               "events_only_in_yade": len(set(y_ev) - set(r_ev)), "events_only_in_reference": len(set(r_ev) - set(y_ev)),
               "snapshot_violations": viol,
               "max_force_difference_rel": float(dF.max() / scale),
               "max_force_difference_at": {"step": int(rec["iter"][worst_step]), "link": int(worst_link)},
               "mismatches": mismatches, "switch_lag_breaks": lag, **law.diagnostics(),
               "sweep_interval": loading["sweep_interval"],
               "disks": len(st.geo.xy), "links": len(law.links), "steps": steps,
               "note": "once one link breaks at another step than in the reference, the neighbours' kinematics "
                       "(recorded from YADE) differ from what the reference would produce, so one early "
                       "difference shows as several"}
    write_json(out / "summary.json", summary)
    np.savez_compressed(out / "links.npz", **rec)
    print(json.dumps({k: summary[k] for k in ("events", "mode_agreement", "step_agreement", "snapshot_violations",
                                              "max_force_difference_rel")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
