"""Two disks joined by one pore link (optionally a steel link too), driven along a scripted path of
relative displacements; records what YADE's Table 1 composition did at every step."""
import numpy as np

from yade_scripts.model import yadeenv
from yade_scripts.model.scene import Assembly
from yade_scripts.model.law import SteelLink, scalar_forces

yade = yadeenv.load()
from yade import O, Vector3  # noqa: E402


def drive(lp, path, steel=None, sweep_interval=1, fracture_energy=0.0, setup=None):
    """path: array [steps, 2] of increments (du_n opening > 0, du_t) of disk 1 relative to disk 0.

    Returns dict of per-step arrays: D, ds, L (kinematics the law saw), Fn, Fs, state, and the
    steel force; plus the event list and the law's diagnostics (false breaks undone, ...).
    fracture_energy (J/m2) and setup (Table1Law's per-link arrays) switch mechanisms on."""
    R = lp.L0 / 2.0
    xy = np.array([[0.0, 0.0], [lp.L0, 0.0]])
    steel_links = [SteelLink(0, 1, lp.L0, **steel)] if steel else None
    a = Assembly(xy, R, lp, interaction_range=1.2, sweep_interval=sweep_interval, steel=steel_links,
                 link_setup=(lambda links: setup) if setup else None, fracture_energy=fracture_energy)
    for b in O.bodies:
        b.state.blockedDOFs = "xyzXYZ"  # kinematic: moves with the velocity we set
    rec = {k: [] for k in ("iter", "D", "ds", "L", "Fn", "Fs", "state", "steel_force")}
    for du_n, du_t in np.asarray(path, float):
        O.bodies[1].state.vel = Vector3(du_n / O.dt, du_t / O.dt, 0.0)
        rec["iter"].append(O.iter)
        d_before = O.bodies[1].state.pos - O.bodies[0].state.pos  # what the engines see this step
        O.step()
        i = O.interactions[0, 1]
        if i is not None and i.isReal:
            g = i.geom
            n = g.normal
            rec["D"].append(g.penetrationDepth - i.phys.initD)
            rec["ds"].append(g.shearInc.dot(Vector3(-n[1], n[0], 0.0)))
            rec["L"].append(g.refR1 + g.refR2 - g.penetrationDepth)
            fn, fs = scalar_forces(i)
        else:  # link erased (separated): kinematics from the positions
            rec["D"].append(lp.L0 - d_before.norm())
            rec["ds"].append(0.0)
            rec["L"].append(d_before.norm())
            fn, fs = 0.0, 0.0
        rec["Fn"].append(fn)
        rec["Fs"].append(fs)
        rec["state"].append(a.law.state[0])
        rec["steel_force"].append(steel_links[0].last_force if steel_links and not steel_links[0].broken else 0.0)
    out = {k: np.asarray(v) for k, v in rec.items()}
    out["events"] = list(a.law.events)
    out["diagnostics"] = a.law.diagnostics()
    return out


def ramp(total_n, total_t, steps):
    """A straight path segment: `steps` equal increments adding up to (total_n, total_t)."""
    return np.tile([total_n / steps, total_t / steps], (steps, 1))
