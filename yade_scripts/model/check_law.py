"""make check-law: YADE's Table 1 composition against the numpy reference on a small specimen.

Every pore link's kinematics (D, shear increment, length) and YADE's forces and states are
recorded at every step; postprocess.reference_law replays the kinematics independently. Writes
results/check-law/summary.json (events, events_by_mode, mode_agreement, step_agreement,
snapshot_violations) and the recorded arrays (links.npz)."""
import argparse
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from materials import mechanisms, numerics, params, schema
from materials.errors import ConfigError
from materials.schema import integer, map_of, text
from materials.table1 import ALL_MODES, CRACKED, INTACT, SEPARATED
from postprocess import reference_law as ref
from postprocess.results_io import results_root, write_result
from yade_scripts.model import yadeenv
from yade_scripts.cases import DEFAULT_BASE, read_base
from yade_scripts.model.law import real_interaction, scalar_forces
from yade_scripts.model.shear_test import ShearTest, steel_values

yade = yadeenv.load()
from yade import O, Vector3  # noqa: E402


def body_state():
    """Positions [bodies, 2], rotations [bodies], velocities [bodies, 2] and spins of every disk now."""
    st = [b.state for b in O.bodies]
    return (np.array([[x.pos[0], x.pos[1]] for x in st]), np.array([x.rot()[2] for x in st]),
            np.array([[x.vel[0], x.vel[1]] for x in st]), np.array([x.angVel[2] for x in st]))


def record(st, steps):
    """Every link's kinematics and forces as YADE had them at each step, and every disk's
    position and rotation before each step (for the outside replay)."""
    law, links = st.a.law, st.a.law.links
    n = len(links)
    D, ds, L, Fn, Fs, S = (np.zeros((steps, n)) for _ in range(6))
    it = np.zeros(steps, int)
    radii = [O.bodies[a].shape.radius + O.bodies[b].shape.radius for a, b in links]
    xy0, th0, v0, w0 = body_state()
    xy, th = [xy0 - v0 * O.dt], [th0 - w0 * O.dt]   # one step back: what the first step's velocities imply
    steel_f = np.zeros((steps, len(law.steel)))
    dash = st.a.dashpots
    dash_fn, dash_fs = (np.zeros((steps, n if dash else 0)) for _ in range(2))
    for k in range(steps):
        p, r, _, _ = body_state()
        xy.append(p)
        th.append(r)
        pre = [np.hypot(*(p[b] - p[a])) for a, b in links]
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
        steel_f[k] = [0.0 if sl.broken else sl.last_force for sl in law.steel]
        if dash:
            dash_fn[k], dash_fs[k] = dash.last_fn, dash.last_fs
    return {"iter": it, "D": D, "ds": ds, "L": L, "Fn": Fn, "Fs": Fs, "state": S,
            "xy": np.array(xy), "theta": np.array(th), "steel_force": steel_f,
            "dashpot_Fn": dash_fn, "dashpot_Fs": dash_fs}


def check_steel(rec, law, st):
    """Each steel link against the reference's bar law on lengths rebuilt from the positions, with
    its stiffness and strengths from the assumed steel (materials/assumed.json)."""
    if not law.steel:
        return {"steel_links": 0}
    xy = rec["xy"][1:]   # positions each step saw; the engine applies the bar after the interaction loop, same step
    bar = steel_values(st.case)
    area = np.pi * (bar["bar_diameter"] * 1e-3) ** 2 / 4
    fy, eu = bar["yield_strength"] * params.MPA * area, bar["ultimate_strain"]
    worst, ev_ok, n_ev, modes = 0.0, True, 0, Counter()
    for j, sl in enumerate(law.steel):
        a, b = sl.a, sl.b
        L0 = np.hypot(*(st.geo.xy[b] - st.geo.xy[a]))
        k = bar["E"] * params.MPA * area / L0 * st.spec.steel_stiffness_factor
        L = np.hypot(*(xy[:, b] - xy[:, a]).T)
        f, ev = ref.steel_replay(L, L0, k, fy, eu)
        worst = max(worst, float(np.max(np.abs(f - rec["steel_force"][:, j])) / fy))
        y_ev = sorted((e["step"], e["mode"]) for e in law.events
                      if e["link_class"] == "steel" and (e["id1"], e["id2"]) == (sl.a, sl.b))
        ev_ok &= y_ev == [(int(rec["iter"][e["step"]]), e["mode"]) for e in ev]
        n_ev += len(ev)
        modes.update(e["mode"] for e in ev)
    return {"steel_links": len(law.steel), "steel_events": n_ev, "steel_events_by_mode": dict(modes),
            "steel_events_agree": bool(ev_ok), "max_steel_force_difference_rel": worst}


def check_dashpots(rec, r, law, dash, links, radii):
    """The engine's dashpot forces against the reference's, from the recorded positions and
    rotations (their differences are the velocities each step saw) and the reference's own states."""
    if dash is None:
        return {"dashpots": False}
    L = np.hypot(*(rec["xy"][1:, links[:, 1]] - rec["xy"][1:, links[:, 0]]).transpose(2, 0, 1))
    on = (r["state"] == INTACT) | ((r["state"] == CRACKED) & (L <= np.asarray(law.L0)))
    fn, fs = ref.dashpot_forces(rec["xy"], rec["theta"], links, radii, dash.cn, dash.cs, on, O.dt)
    scale = max(float(np.max(np.abs(rec["dashpot_Fn"]))), float(np.max(np.abs(rec["dashpot_Fs"]))), 1e-300)
    diff = np.maximum(np.abs(fn - rec["dashpot_Fn"]), np.abs(fs - rec["dashpot_Fs"]))
    return {"dashpots": True, "max_dashpot_force_rel": scale / max(law.lp.T, law.lp.C),
            "max_dashpot_force_difference_rel": float(diff.max() / scale),
            "dashpot_link_steps_on": int(on.sum()), "dashpot_link_steps": int(on.size)}


def contact_factor(radius, links, radii):
    """A new contact's stiffness over the link's (YADE's Ip2: 2 R1 R2 / ((R1 + R2) R))."""
    r1, r2 = radii[links[:, 0]], radii[links[:, 1]]
    return 2 * r1 * r2 / ((r1 + r2) * radius)


def compare(rec, r, law, steps_of):
    """Events, steps and forces of YADE against one replay of the reference."""
    y_ev = {(law.index.get((e["id1"], e["id2"]), -1), e["mode"] != "separation"): e
            for e in law.events if e["link_class"] == "concrete"}
    r_ev = {(e["link"], e["mode"] != "separation"): e for e in r["events"]}
    keys = set(y_ev) | set(r_ev)
    both = [k for k in keys if k in y_ev and k in r_ev]
    scale = max(law.lp.T, law.lp.C)
    mismatches = sorted(({"link": k[0], "yade_mode": y_ev[k]["mode"], "reference_mode": r_ev[k]["mode"],
                          "yade_step": y_ev[k]["step"], "reference_step": r_ev[k]["step"]}
                         for k in both if (y_ev[k]["mode"], y_ev[k]["step"]) != (r_ev[k]["mode"], r_ev[k]["step"])),
                        key=lambda m: m["reference_step"])
    # the forces each event was judged with (a tension cut-off: Fn only, see yade_scripts.model.law.EVENT_FIELDS)
    ev_dF = [max(abs(y_ev[k]["Fn"] - r_ev[k]["Fn"]),
                 0.0 if y_ev[k]["Fs"] is None else abs(y_ev[k]["Fs"] - r_ev[k]["Fs"])) / scale
             for k in both if y_ev[k]["step"] == r_ev[k]["step"]]
    dF = np.maximum(np.abs(r["Fn"] - rec["Fn"]), np.abs(r["Fs"] - rec["Fs"]))
    worst_step, worst_link = np.unravel_index(int(np.argmax(dF)), dF.shape)
    return {"events_reference": len(r_ev), "events_by_mode_reference": dict(Counter(e["mode"] for e in r_ev.values())),
            "mode_agreement": sum(y_ev[k]["mode"] == r_ev[k]["mode"] for k in both) / len(keys) if keys else 1.0,
            "step_agreement": sum(y_ev[k]["step"] == r_ev[k]["step"] for k in both) / len(keys) if keys else 1.0,
            "events_only_in_yade": len(set(y_ev) - set(r_ev)), "events_only_in_reference": len(set(r_ev) - set(y_ev)),
            "max_force_difference_rel": float(dF.max() / scale),
            "max_force_difference_at": {"step": int(steps_of[worst_step]), "link": int(worst_link)},
            "max_event_force_difference_rel": max(ev_dF, default=0.0), "mismatches": mismatches}


SCHEMA = {"specimen_overrides": map_of(text(), schema.anything), "loading_overrides": map_of(text(), schema.anything),
          "material_set": text(), "snapshot_every": integer(1, 10 ** 6),
          # each mechanism (materials/mechanisms.py) checked in a run of its own: name -> material fields it sets
          "mechanisms": schema.optional(map_of(schema.safe_name, map_of(text(), schema.anything)), {}),
          # a run whose bars yield and break: the plain material with these steel values (materials/assumed.json's otherwise)
          "bars": schema.optional(schema.nullable(schema.obj({"yield_strength": schema.number(1.0, 2000.0),
                                                              "ultimate_strain": schema.number(1e-4, 0.5)})), None)}


MODE_CODES = {m: j for j, m in enumerate(ALL_MODES)}


def links_file(rec, law, links, radii, st):
    """The arrays an outside replay needs (format in the README, "links.npz")."""
    ev = [e for e in law.events if e["link_class"] == "concrete"]
    return {**rec, "links": links, "radii": radii, "xy_bond": st.geo.xy, "dt": O.dt,
            "kn": np.array(law.kn), "ks": np.array(law.ks), "mu": law.lp.mu, "T": np.array(law.T), "C": np.array(law.C),
            "precracked": np.array(sorted(law.precracked), int), "aggregates": st.aggregates,
            "fracture_energy": law.fracture_energy,
            "L0": np.array(law.L0), "L_ut": np.array(law.L_ut),
            "material": json.dumps(st.case["material"]), "specimen": json.dumps(st.case["specimen"]),
            "event_step": np.array([e["step"] for e in ev], int),
            "event_link": np.array([law.index[(e["id1"], e["id2"])] for e in ev], int),
            "event_mode": np.array([MODE_CODES[e["mode"]] for e in ev], int), "mode_names": np.array(ALL_MODES),
            "event_Fn": np.array([e["Fn"] for e in ev], float),
            "event_Fs": np.array([np.nan if e["Fs"] is None else e["Fs"] for e in ev], float)}


def outside_parameters(st, links):
    """Every link's parameters as an outsider rebuilds them: from the material set, the seed and
    the aggregate circles, with the reference's own rules (not the engine's arrays)."""
    lp = params.link_params(st.mat, st.geo.radius, st.spec.thickness * 1e-3, st.spec.assembly)
    n = len(links)
    T, C = ref.link_strengths(lp.T, lp.C, n, st.spec.strength_cov, st.spec.seed)
    kn, ks = np.full(n, lp.kn), np.full(n, lp.ks)
    if st.mat.aggregates:
        kn, ks, T, C = ref.meso_link_parameters(st.geo.xy, links, st.aggregates, st.mat.aggregates, kn, ks, T, C)
    L0 = np.hypot(*(st.geo.xy[links[:, 1]] - st.geo.xy[links[:, 0]]).T)
    state0 = np.where(ref.precracked_links(n, st.mat.precracked_fraction, st.spec.seed), CRACKED, INTACT)
    w_c = 2.0 * st.mat.fracture_energy * 1e3 * lp.area / T   # N/mm -> J/m2
    return {"kn": kn, "ks": ks, "T": T, "C": C, "mu": lp.mu, "L_ut": L0 + (lp.L_ut - lp.L0), "state0": state0,
            "w_c": w_c}


def check_case(case, cfg, out, tag):
    """One recorded run of the small specimen against the reference, both ways; its summary."""
    st = ShearTest(case, out)
    st.build()
    st.start_loading()   # preload_steps = 0: full edge forces at once, so every step from zero is recorded
    steps = int(case["loading"]["max_steps"])
    print(f"check-law [{tag}]: {len(st.geo.xy)} disks, {len(st.a.links)} links, {steps} steps recorded", flush=True)
    rec = record(st, steps)
    law = st.a.law
    links = np.array(law.links)
    radii = np.array([b.shape.radius for b in O.bodies])
    cf = contact_factor(law.lp.L0 / 2, links, radii)
    y_ev = [e for e in law.events if e["link_class"] == "concrete"]
    w_c_engine = mechanisms.bridging_length(np.array(law.T), law.lp.area, law.fracture_energy)
    state0 = np.full(len(links), INTACT)
    state0[law.precracked] = CRACKED
    # 1. the reference on YADE's own link kinematics and parameters
    # a re-contact has Ip2's stiffness, the material's (the mortar's), whatever the link's own was
    replay = ref.replay(rec["D"], rec["ds"], rec["L"], law.kn, law.ks, law.T, law.C, law.lp.mu,
                        [l0 + law.lp.L_ut - law.lp.L0 for l0 in law.L0], state0=state0, steps=rec["iter"],
                        contact_factor=cf * law.lp.kn / np.array(law.kn), w_c=w_c_engine)
    engine = compare(rec, replay, law, rec["iter"])
    # 2. the outside replay: kinematics from positions and rotations, parameters from the material set and the seed
    kin = ref.link_kinematics(rec["xy"], rec["theta"], links, radii, st.geo.xy)
    p = outside_parameters(st, links)
    outside = compare(rec, ref.replay(kin["D"], kin["ds"], kin["L"], p["kn"], p["ks"], p["T"], p["C"], p["mu"], p["L_ut"],
                                      state0=p["state0"], steps=rec["iter"], contact_factor=cf * law.lp.kn / p["kn"],
                                      overlap=kin["overlap"],
                                      w_c=p["w_c"]), law, rec["iter"])
    outside["parameters_equal_engine"] = bool(all(np.allclose(p[k], getattr(law, k), rtol=1e-12) for k in ("T", "C", "kn", "ks"))
                                              and (p["state0"] == state0).all())
    bonded = rec["state"] != SEPARATED      # where YADE's interaction is the link itself
    outside["max_ds_difference_rel"] = float(np.max(np.abs(kin["ds"] - rec["ds"])[bonded]) * law.lp.ks / max(law.lp.T, law.lp.C))
    # intact links breaking Table 1 in sampled snapshots (YADE's own forces)
    viol = 0
    for k in range(0, steps, int(cfg["snapshot_every"])):
        intact = rec["state"][k] == INTACT
        fn, fs = rec["Fn"][k], np.abs(rec["Fs"][k])
        cap = np.where(fn >= 0, np.asarray(law.C) + law.lp.mu * fn, np.asarray(law.C))
        viol += int(np.sum(intact & ((fs > cap * (1 + 1e-9)) | (-fn > np.asarray(law.T) * (1 + 1e-9)))))
    # shear breaks whose mode is not the row of the sign of Fn recorded at their step (independent of the law's own books)
    row = {int(s_): j for j, s_ in enumerate(rec["iter"])}
    lag = sum(1 for e in y_ev if e["mode"] in ("crack_slide", "crack_separation")
              and (rec["D"][row[e["step"]], law.index[(e["id1"], e["id2"])]] >= 0) != (e["mode"] == "crack_slide"))
    summary = {"events": len(y_ev), "events_by_mode": dict(Counter(e["mode"] for e in y_ev)), **engine,
               "outside_replay": outside, "steel": check_steel(rec, law, st),
               "dashpots": check_dashpots(rec, replay, law, st.a.dashpots, links, radii), "snapshot_violations": viol, "switch_lag_breaks": lag, **law.diagnostics(),
               "sweep_interval": case["numerics"]["sweep_interval"], "material": case["material"],
               "disks": len(st.geo.xy), "links": len(law.links), "steps": steps,
               "note": "once one link breaks at another step than in the reference, the neighbours' kinematics "
                       "(recorded from YADE) differ from what the reference would produce, so one early "
                       "difference shows as several"}
    np.savez_compressed(out / ("links.npz" if tag == "plain" else f"links-{tag}.npz"), **links_file(rec, law, links, radii, st))
    print(f"  [{tag}] " + json.dumps({k: summary[k] for k in ("events", "mode_agreement", "step_agreement", "snapshot_violations",
                                                             "max_force_difference_rel", "switch_lag_breaks")}))
    if summary["steel"].get("steel_events"):
        print(f"  [{tag}] steel: " + json.dumps({k: summary["steel"][k] for k in ("steel_events_by_mode", "steel_events_agree",
                                                                               "max_steel_force_difference_rel")}))
    if summary["dashpots"]["dashpots"]:
        print(f"  [{tag}] dashpots: " + json.dumps({k: summary["dashpots"][k] for k in ("max_dashpot_force_rel",
                                                                                   "max_dashpot_force_difference_rel")}))
    print(f"  [{tag}] outside replay: " + json.dumps({k: outside[k] for k in ("mode_agreement", "step_agreement",
                                                                             "max_force_difference_rel", "parameters_equal_engine")}))
    return summary


def load_config(path):
    """The config, its specimen and loading, and the material of each run (plain, then one per
    mechanism): every field checked before any run."""
    cfg = schema.load(path, SCHEMA)
    spec, loading = read_base({**DEFAULT_BASE, **cfg}, path)
    base = params.named_set(cfg["material_set"], path, "material_set").to_dict()
    cases = {"plain": base}
    for name, fields in cfg["mechanisms"].items():
        mat = {**base, **fields, "name": f"{base['name']}-{name}"}
        where = f"{path} (mechanisms.{name})"
        mechanisms.check_aggregates(params.MaterialSet.from_dict(mat, where), spec["width"] * 1e-3, spec["height"] * 1e-3,
                                    spec["seed"], where)
        cases[name] = mat
    if cfg["bars"] and not spec["bar_rows"]:
        raise ConfigError(path, "bars", "absent: the specimen has no bar rows (specimen_overrides.bar_rows)", cfg["bars"])
    if cfg["bars"]:   # a bar that breaks before it yields never reaches the plastic row
        eps_y = cfg["bars"]["yield_strength"] / steel_values({})["E"]
        if cfg["bars"]["ultimate_strain"] <= eps_y:
            raise ConfigError(path, "bars.ultimate_strain", f"above the yield strain {eps_y:.3g} (yield_strength / E)",
                              cfg["bars"]["ultimate_strain"])
    return cfg, spec, loading, cases


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.model.check_law", description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", default="configs/check-law.json", help="check-law config (default: %(default)s)")
    args = ap.parse_args(argv)
    out = results_root() / "check-law"
    rc = yadeenv.working_folder(out, "yade_scripts.model.check_law", [Path(args.config).resolve()])
    if rc is not None:
        return rc
    try:
        cfg, spec, loading, cases = load_config(args.config)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    runs = {tag: ({}, mat) for tag, mat in cases.items()}
    if cfg["bars"]:
        runs["bars"] = ({"steel": cfg["bars"]}, cases["plain"])
    summaries = {tag: check_case({"case_id": f"check-law-{tag}", "specimen": spec, "loading": loading, "material": mat,
                                  "numerics": numerics.load(), **extra},
                                 cfg, out, tag) for tag, (extra, mat) in runs.items()}
    summary = {**summaries.pop("plain"), "bars": summaries.pop("bars", None), "mechanisms": summaries}
    write_result(out / "summary.json", summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
