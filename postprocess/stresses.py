"""Stresses from a snapshot's link forces: the force a link puts on its disks, the Love-Weber
stress of each disk and the principal difference photoelasticity shows, the load carried across
the shear plane, and what the tau-gamma slope compares at the rosette. Pure numpy."""
import numpy as np

from materials import params

MPA = params.MPA


def link_force_on_second(Fn, Fs, n):
    """The force (N) a link puts on its second disk, n the unit vector from the first to the second:
    Fn > 0 (compression) pushes it away along n, Fs along t = (-ny, nx). The links crossing a cut
    then carry the plate load across it (tests/test_report_fit.py)."""
    t = np.column_stack([-n[:, 1], n[:, 0]])
    return np.asarray(Fn)[:, None] * n + np.asarray(Fs)[:, None] * t


def disk_stress(s, thickness):
    """Per-disk Love-Weber stress from the pore-link forces (Pa, tension > 0): sigma_i = -sum f x l / (2 V_i),
    f the force on a link's second disk, l the branch vector from its first."""
    xy, L = s["xy"], s["links"]
    n = len(xy)
    R = float(s["radius"])
    V = 2 * np.sqrt(3) * R ** 2 * thickness  # Voronoi cell of the lattice times t
    l = xy[L[:, 1]] - xy[L[:, 0]]
    dist = np.linalg.norm(l, axis=1)
    nrm = l / dist[:, None]
    f = link_force_on_second(s["Fn"], s["Fs"], nrm)
    sig = np.zeros((n, 2, 2))
    contrib = -np.einsum("ki,kj->kij", f, l) / (2 * V)
    np.add.at(sig, L[:, 0], contrib)
    np.add.at(sig, L[:, 1], contrib)
    return sig


def plane_traction(s, spec, y_lo, y_hi):
    """The downward force (N) that the links crossing the shear plane between heights y_lo and y_hi
    (m) put on the block right of the plane, which the support holds: the load plate's force where
    the cut spans the whole height."""
    xy, L, xs = s["xy"], s["links"], spec["shear_plane_x"] * 1e-3
    a, b = xy[L[:, 0]], xy[L[:, 1]]
    mid = 0.5 * (a[:, 1] + b[:, 1])
    cross = ((a[:, 0] - xs) * (b[:, 0] - xs) < 0) & (mid > y_lo) & (mid < y_hi)
    l = b - a
    f = link_force_on_second(s["Fn"], s["Fs"], l / np.linalg.norm(l, axis=1)[:, None])
    side = np.where(a[:, 0] < xs, 1.0, -1.0)   # on the disk right of the plane
    return -float((side[cross] * f[cross, 1]).sum())


def stiffness_reading(c, snap="first_crack"):
    """What the tau-gamma slope compares, read at a snapshot before cracking spreads: the nominal
    tau = P / A; the share of P the links crossing the shear part carry across the plane (the rest
    crosses the plane's line in the upper and lower parts); the shear stress on the plane over the
    rosette's length; the rosette's gamma and the affine gamma of the disks within its circle (a
    least-squares gradient); the set's E / 2(1 + nu). None where the snapshot is missing."""
    s = c.snap(snap)
    if s is None or not s["tau"]:
        return None
    spec = c.case["specimen"]
    t, mm = spec["thickness"] * 1e-3, 1e-3
    cy, half = spec["gauge_center"][1] * mm, 0.5 * spec["gauge_length"] * mm
    P = float(s["load"])
    share = plane_traction(s, spec, spec["shear_part_bottom"] * mm, spec["shear_part_top"] * mm) / P
    tau_gauge = plane_traction(s, spec, cy - half, cy + half) / (2 * half * t)
    centre = np.asarray(spec["gauge_center"]) * mm
    inside = np.linalg.norm(s["xy0"] - centre, axis=1) <= half
    x, u = s["xy0"][inside] - centre, s["xy"][inside] - s["xy0"][inside]
    grad = np.linalg.lstsq(np.column_stack([x, np.ones(len(x))]), u, rcond=None)[0][:2].T   # du_i / dx_j
    gamma_affine = abs(float(grad[0, 1] + grad[1, 0]))
    gamma_rosette = abs(float(np.interp(int(s["step"]), c.hist.step, c.hist.gamma)))
    tau_nominal = abs(float(s["tau"]))
    return {"case": c.id, "snapshot": snap, "gauge_length_mm": spec["gauge_length"], "tau_nominal": tau_nominal / MPA,
            "shear_part_share": share,
            "tau_at_gauge": tau_gauge / MPA, "gamma_rosette_1e-6": gamma_rosette * 1e6,
            "gamma_affine_1e-6": gamma_affine * 1e6, "G_elastic": c.mat["E"] / (2 * (1 + c.mat["nu"])),
            "G_nominal_rosette": tau_nominal / gamma_rosette / MPA, "G_gauge_affine": tau_gauge / gamma_affine / MPA}


def principal_difference(c):
    """sigma1 - sigma2 per disk at the peak (Pa), and which disks carry it: not the loaded edge
    disks (their applied forces are not link forces) and not the disks with a cracked link."""
    s = c.snap("peak")
    sig = disk_stress(s, c.case["specimen"]["thickness"] * 1e-3)
    diff = np.sqrt((sig[:, 0, 0] - sig[:, 1, 1]) ** 2 + 4 * sig[:, 0, 1] ** 2)
    xy = s["xy0"]
    R = float(s["radius"])
    inner = (xy[:, 0] > xy[:, 0].min() + 0.5 * R) & (xy[:, 0] < xy[:, 0].max() - 0.5 * R) & \
            (xy[:, 1] > xy[:, 1].min() + 0.5 * R) & (xy[:, 1] < xy[:, 1].max() - 0.5 * R)
    cracked = np.zeros(len(xy), bool)
    cracked[s["links"][s["state"] > 0].ravel()] = True
    return diff, inner & ~cracked
