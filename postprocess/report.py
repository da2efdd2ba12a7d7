"""Figures and the study report, computed from the case folders only (never from YADE).

Usage: /usr/bin/python3 -m postprocess.report STUDY_NAME  -> results/report/index.html and index.md
(the default study writes to results/report/, others to results/report-<name>/)."""
import html
import json
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from materials import params  # noqa: E402
from postprocess import features, paper_table  # noqa: E402
from postprocess.results_io import determination_summary, results_root, write_atomic  # noqa: E402

MODE_COLORS = {"crack_slide": "tab:blue", "crack_separation": "tab:orange", "tension_cutoff": "tab:red",
               "separation": "tab:purple", "steel_yield": "tab:green", "steel_rupture": "black"}
MPA = params.MPA


class Case:
    def __init__(self, folder):
        self.dir = Path(folder)
        self.run = json.loads((self.dir / "run.json").read_text())
        self.case = self.run["case"]
        self.id = self.case["case_id"]
        self.hist = pd.read_csv(self.dir / "history.csv")
        ev = self.dir / "events.csv"
        self.events = pd.read_csv(ev) if ev.exists() and ev.stat().st_size > 0 else pd.DataFrame()
        self.mat = self.case["material"]
        self.sigma_n = self.case["specimen"]["lateral_stress"]
        self.series = self.case.get("series", "table2")
        self._snaps = {}

    def snap(self, name):
        """A snapshot's arrays, read once (every figure and scale of the report asks for them)."""
        if name not in self._snaps:
            p = self.dir / "snapshots" / f"{name}.npz"
            self._snaps[name] = dict(np.load(p)) if p.exists() else None
        return self._snaps[name]

    @property
    def peak_tau(self):
        return float(self.hist["tau"].max()) / MPA

    def initial_shear_modulus(self):
        """Slope of tau against gamma below 30 % of the peak (N/mm2), as the diagnosis measures it."""
        return features.initial_stiffness(self.hist)


def load_cases(study):
    """The finished cases of the study's last run (study.json lists them: a folder of an earlier
    model version or config stays on disk, reused if asked for again, but is not reported)."""
    d = results_root() / study
    listed = d / "study.json"
    wanted = set(json.loads(listed.read_text())["cases"]) if listed.exists() else None
    cases = [Case(f) for f in sorted(d.iterdir()) if f.is_dir() and (f / "run.json").exists()
             and (wanted is None or f.name in wanted)
             and json.loads((f / "run.json").read_text()).get("completed")] if d.exists() else []
    if not cases:
        raise SystemExit(f"no finished cases under {d}: run `make study` first")
    return cases


def savefig(fig, out, name):
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return f"figures/{name}.png"


def specimen_outline(ax, spec):
    """Block outline, the two slots, the load and support plates and the shear plane (mm)."""
    W, H, xs = spec["width"], spec["height"], spec["shear_plane_x"]
    yb, yt, g, e, pw = spec["shear_part_bottom"], spec["shear_part_top"], spec["slot_width"], spec["eccentricity"], spec["plate_width"]
    ax.add_patch(plt.Rectangle((0, 0), W, H, fill=False, lw=0.8, color="k"))
    ax.add_patch(plt.Rectangle((xs, yt), W - xs, g, color="0.55", lw=0))            # slot from the right face
    ax.add_patch(plt.Rectangle((0, yb - g), xs, g, color="0.55", lw=0))             # slot from the left face
    ax.add_patch(plt.Rectangle((xs - e - pw, H), pw, 0.04 * H, color="0.2"))  # load plate
    ax.add_patch(plt.Rectangle((xs + e, -0.04 * H), pw, 0.04 * H, color="0.2"))  # support plate
    ax.plot([xs, xs], [yb, yt], "k--", lw=0.8)
    ax.text(xs - e - pw / 2, 1.05 * H, "load", ha="center", fontsize=7)
    ax.text(xs + e + pw / 2, -0.09 * H, "support", ha="center", fontsize=7)
    ax.set_xlim(-0.05 * W, 1.05 * W)
    ax.set_ylim(-0.12 * H, 1.1 * H)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def largest_displacement(cases, snap="post_peak"):
    """The largest disk displacement (m) of the compared cases in one snapshot."""
    return max(np.linalg.norm(c.snap(snap)["xy"] - c.snap(snap)["xy0"], axis=1).max() for c in cases)


def magnification(cases, snap="post_peak", fraction=0.05):
    """One displacement magnification for all compared cases: the largest displacement shows as
    `fraction` of the specimen height."""
    H = cases[0].case["specimen"]["height"] * 1e-3
    return fraction * H / max(largest_displacement(cases, snap), 1e-12)


def fig_failure_mode(c, out, mag, u_max):
    """The deformed specimen after the peak: magnification and colour scale (|u| up to u_max, m) shared by every case."""
    s = c.snap("post_peak")
    u = (s["xy"] - s["xy0"])
    fig, ax = plt.subplots(figsize=(5, 6))
    specimen_outline(ax, c.case["specimen"])
    p = (s["xy0"] + mag * u) * 1e3
    broken = s["state"] > 0
    sc = ax.scatter(p[:, 0], p[:, 1], s=2, c=np.linalg.norm(u, axis=1) * 1e3, cmap="viridis", vmin=0.0, vmax=u_max * 1e3)
    segs = [p[[a, b]] for a, b in s["links"][broken]]
    ax.add_collection(LineCollection(segs, colors="r", lw=0.8, label=f"cracked or separated links ({len(segs)})"))
    fig.colorbar(sc, ax=ax, label="|u| (mm), same scale for every case")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.1))
    ax.set_title(f"Failure mode after the peak, {c.id}\n(displacements x {mag:.0f}, same for every case)", fontsize=9)
    return savefig(fig, out, f"failure_mode_{c.id}")


CRACK_MODES = ("tension_cutoff", "crack_separation", "crack_slide")   # the breaks of intact links: the cracks


def fig_crack_pattern(c, out):
    """Each crack once, coloured by the Table 1 row that broke it; separations beyond L_ut apart."""
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 6))
    for a in (ax, ax2):
        specimen_outline(a, c.case["specimen"])
    ev = c.events
    if len(ev):
        modes = CRACK_MODES + ("steel_yield", "steel_rupture")
        cr = ev[ev["mode"].isin(modes)]
        counts = {m: int((cr["mode"] == m).sum()) for m in modes}
        for z, m in enumerate(sorted((m for m in modes if counts[m]), key=lambda m: -counts[m])):   # the rarest on top
            g = cr[cr["mode"] == m]
            ax.scatter(g.x * 1e3, g.y * 1e3, s=12 if m == "crack_slide" else 7, c=MODE_COLORS[m],
                       marker="D" if m == "crack_slide" else "o", label=f"{m} ({len(g)} cracks)", zorder=3 + z,
                       edgecolors="none")
        sep = ev[ev["mode"] == "separation"]
        ax2.scatter(sep.x * 1e3, sep.y * 1e3, s=5, c=MODE_COLORS["separation"], label=f"separation beyond L_ut ({len(sep)} links)")
        for a in (ax, ax2):
            a.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.1))
    ax.set_title(f"Cracks by Table 1 mode, {c.id}", fontsize=9)
    ax2.set_title("Cracked links that separated (after failure)", fontsize=9)
    return savefig(fig, out, f"crack_pattern_{c.id}")


def fig_forces(c, out, f_scale):
    """Link normal forces at the peak, line width proportional to |Fn| on one scale for all cases."""
    s = c.snap("peak")
    xy = s["xy"] * 1e3
    fig, ax = plt.subplots(figsize=(5, 6))
    specimen_outline(ax, c.case["specimen"])
    L, fn = s["links"], s["Fn"]
    for sign, col, lab in ((1, "tab:blue", "compression"), (-1, "tab:red", "tension")):
        sel = sign * fn > 0.02 * f_scale
        ax.add_collection(LineCollection([xy[[a, b]] for a, b in L[sel]], colors=col,
                                         linewidths=3.0 * np.abs(fn[sel]) / f_scale, label=lab))
    ax.plot([], [], color="k", lw=3.0, label=f"{f_scale / 1e3:.2f} kN")
    ax.legend(fontsize=7, loc="lower left", title="width ~ |Fn|", title_fontsize=7)
    ax.set_title(f"Link normal forces at the peak, {c.id}", fontsize=9)
    return savefig(fig, out, f"forces_{c.id}")


def fig_displacements(c, out, u_scale):
    """Disk displacements at the peak as arrows, one arrow scale for all cases."""
    s = c.snap("peak")
    u = (s["xy"] - s["xy0"]) * 1e3
    xy = s["xy0"] * 1e3
    H = c.case["specimen"]["height"]
    pick = grid_pick(xy, H / 25)   # one arrow per cell of a square grid: every-k-th disk stripes with the lattice rows
    fig, ax = plt.subplots(figsize=(5, 6))
    specimen_outline(ax, c.case["specimen"])
    scale = u_scale * 1e3 / (0.05 * H)   # the largest displacement of all cases draws 5 % of the height
    q = ax.quiver(xy[pick, 0], xy[pick, 1], u[pick, 0], u[pick, 1], np.linalg.norm(u[pick], axis=1),
                  cmap="plasma", scale_units="xy", angles="xy", scale=scale, width=0.006, headwidth=4, headlength=5)
    ax.quiverkey(q, 0.8, 1.02, u_scale * 1e3, f"{u_scale * 1e3:.3f} mm", labelpos="E", fontproperties={"size": 7})
    fig.colorbar(q, ax=ax, label="|u| (mm)")
    ax.set_title(f"Displacements at the peak, {c.id}", fontsize=9)
    return savefig(fig, out, f"displacements_{c.id}")


def link_force_on_second(Fn, Fs, n):
    """The force (N) a link puts on its second disk, n the unit vector from the first to the second:
    Fn > 0 (compression) pushes it away along n, Fs along t = (-ny, nx). The links crossing a cut
    then carry the plate load across it (tests/test_report_fit.py)."""
    t = np.column_stack([-n[:, 1], n[:, 0]])
    return np.asarray(Fn)[:, None] * n + np.asarray(Fs)[:, None] * t


def grid_pick(xy, cell):
    """The index of the disk nearest each occupied cell's centre of a square grid of this size."""
    key = np.floor(xy / cell).astype(int)
    d = np.linalg.norm(xy - (key + 0.5) * cell, axis=1)
    order = np.lexsort((d, key[:, 1], key[:, 0]))
    first = np.ones(len(order), bool)
    first[1:] = np.any(np.diff(key[order], axis=0) != 0, axis=1)
    return order[first]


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
    return {"case": c.id, "snapshot": snap, "tau_nominal": tau_nominal / MPA, "shear_part_share": share,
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


def fig_photoelastic(c, out, scale, fringes=8):
    """Isochromatic fringes sin^2(pi N), N = fringes x (sigma1 - sigma2) / scale, one scale for
    all cases (cf. the paper's photoelastic pictures); drawn only inside the material."""
    from scipy.interpolate import griddata
    from scipy.spatial import cKDTree
    s = c.snap("peak")
    diff, ok = principal_difference(c)
    xy = s["xy0"] * 1e3
    R = float(s["radius"]) * 1e3
    gx, gy = np.meshgrid(np.linspace(xy[:, 0].min(), xy[:, 0].max(), 300),
                         np.linspace(xy[:, 1].min(), xy[:, 1].max(), 450))
    d = griddata(xy[ok], diff[ok], (gx, gy), method="linear")
    near, _ = cKDTree(xy[ok]).query(np.column_stack([gx.ravel(), gy.ravel()]))
    d[(near > 1.2 * R).reshape(gx.shape)] = np.nan   # slots, cracks and edges stay blank
    fig, ax = plt.subplots(figsize=(5, 6))
    specimen_outline(ax, c.case["specimen"])
    img = np.ma.masked_invalid(np.sin(np.pi * fringes * d / scale) ** 2)
    ax.imshow(img, origin="lower", cmap="gray", extent=(gx.min(), gx.max(), gy.min(), gy.max()))
    ax.set_title(f"Isochromatic fringes of sigma1 - sigma2 at the peak, {c.id}\n(dark field, {fringes} fringes at "
                 f"{scale / MPA:.2f} N/mm2, the same for every case)", fontsize=8)
    return savefig(fig, out, f"photoelastic_{c.id}")


def fig_tau_gamma(cases, out):
    """Shear stress against the rosette's shear strain: the whole curve, and the pre-peak branch."""
    facts = params.paper_facts()["concrete"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5.5))
    colours = plt.get_cmap("tab10")
    for k, c in enumerate(cases):
        ip = int(c.hist.tau.idxmax())
        g, t = c.hist.gamma * 1e6, c.hist.tau / MPA
        ls = "-" if c.mat["wc"] == "0.6" else "--"
        a1.plot(g, t, ls, marker=".", ms=2.5, lw=1.0, color=colours(k), label=c.mat["name"])
        a1.plot(g[ip], t[ip], "o", ms=5, mfc="none", color=colours(k))
        a2.plot(g[: ip + 1], t[: ip + 1], ls, marker=".", ms=2.5, lw=1.0, color=colours(k))
    for wc, ls in (("0.6", "-"), ("0.9", "--")):
        if wc in facts:
            v = facts[wc]["shear_strength_test"]["value"]
            for a in (a1, a2):
                a.axhline(v, color="k", ls=ls, lw=1.2)
                a.annotate(f"measured C, w/c={wc}: {v:.2f}", (0.01, v), xycoords=("axes fraction", "data"),
                           xytext=(0, 3), textcoords="offset points", fontsize=8)
    for a, t in ((a1, "whole test (peak circled)"), (a2, "up to each case's peak")):
        a.set_xlabel("shear strain gamma at the gauge (1e-6)")
        a.set_ylabel("tau = P / A (N/mm2)")
        a.set_title(f"Shear stress against shear strain, {t} (cf. Fig. 9)", fontsize=10)
    fig.legend(*a1.get_legend_handles_labels(), loc="lower center", ncol=min(6, len(cases)), fontsize=8,
               bbox_to_anchor=(0.5, -0.06))
    return savefig(fig, out, "tau_gamma")


def friction_fit(cases, wc):
    # the series plus its sigma_n = 0 point, the Table 2 test-set case (not the half-rate rate_check case)
    pts = sorted({(c.sigma_n, c.peak_tau) for c in cases if c.mat["wc"] == wc and
                  (c.series == "friction" or (c.series == "table2" and c.mat["name"].endswith("test")))})
    if len({p[0] for p in pts}) < 2:
        return None
    sn, tp = np.array(pts).T
    mu, C = np.polyfit(sn, tp, 1)
    return {"C_macro": float(C), "mu_macro": float(mu), "sigma_n": sn.tolist(), "tau_peak": tp.tolist()}


def fig_friction(cases, out):
    facts = params.paper_facts()["concrete"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for wc, col in (("0.6", "tab:blue"), ("0.9", "tab:orange")):
        fit = friction_fit(cases, wc)
        if not fit:
            continue
        sn = np.array(fit["sigma_n"])
        ax.plot(sn, fit["tau_peak"], "o", color=col, label=f"simulation w/c={wc}")
        xs = np.linspace(0, sn.max() * 1.1, 10)
        ax.plot(xs, fit["C_macro"] + fit["mu_macro"] * xs, "-", color=col,
                label=f"fit C={fit['C_macro']:.2f}, mu={fit['mu_macro']:.2f}")
        c, m = facts[wc]["cohesion_test"]["value"], facts[wc]["friction"]["value"]
        ax.plot(xs, c + m * xs, "--", color=col, label=f"Table 2 C={c}, mu={m}")
    ax.set_xlabel("lateral stress sigma_n (N/mm2)")
    ax.set_ylabel("peak tau (N/mm2)")
    ax.legend(fontsize=7)
    ax.set_title("Peak shear stress against lateral compression")
    return savefig(fig, out, "friction_series")


def crack_sequence(c):
    """Steps of the first crack off the shear plane (left / right) and on it (postprocess.features)."""
    return features.crack_sequence(c.case["specimen"], c.events) if len(c.events) else {}


def fig_crack_sequence(c, out):
    """Where and when the cracks form: distance from the shear plane against plate displacement."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ev = c.events
    if len(ev):
        xs = c.case["specimen"]["shear_plane_x"] * 1e-3
        disp = np.interp(ev.step, c.hist.step, c.hist.displacement) * 1e3
        for m in CRACK_MODES:
            sel = (ev["mode"] == m).to_numpy()
            if sel.any():
                ax.scatter(disp[sel], (ev.x[sel] - xs) * 1e3, s=6, c=MODE_COLORS[m], label=f"{m} ({sel.sum()})")
        ax.legend(fontsize=7)
    ip = int(c.hist.tau.idxmax())
    ax.axvline(c.hist.displacement[ip] * 1e3, color="k", lw=0.6, ls=":", label="peak")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("plate displacement (mm)")
    ax.set_ylabel("x - x of the shear plane (mm)")
    ax.set_title(f"Crack sequence (peak dotted), {c.id}", fontsize=9)
    return savefig(fig, out, f"crack_sequence_{c.id}")


KE_FROM_PEAK_FRACTION = 0.1   # the plate starts at full speed: judge KE from 10 % of the peak displacement on


def kinetic_ratio_before_peak(c):
    """Largest kinetic / elastic energy between KE_FROM_PEAK_FRACTION of the peak displacement and the peak."""
    h = c.hist
    ip = int(h.tau.idxmax())
    d_peak = h.displacement[ip]
    sel = h.iloc[: ip + 1]
    sel = sel[(sel.displacement >= KE_FROM_PEAK_FRACTION * d_peak) & (sel.elastic_energy > 0)]
    return float((sel.kinetic_energy / sel.elastic_energy).max()) if len(sel) else float("nan")


def quasi_static(cases):
    """Each rate_check case against the Table 2 case it slows down."""
    out = {}
    for slow in (c for c in cases if c.series == "rate_check"):
        fast = next((c for c in cases if c.series == "table2" and c.mat["name"] == slow.mat["name"]
                     and c.sigma_n == slow.sigma_n), None)
        if fast is None:
            continue
        out[slow.mat["name"]] = {
            "velocity_mm_s": fast.case["loading"]["plate_velocity"], "velocity_slow_mm_s": slow.case["loading"]["plate_velocity"],
            "peak_tau": fast.peak_tau, "peak_tau_slow": slow.peak_tau,
            "peak_change_pct": pct(fast.peak_tau, slow.peak_tau),
            "ke_ratio_max_before_peak": kinetic_ratio_before_peak(fast),
            "ke_ratio_max_before_peak_slow": kinetic_ratio_before_peak(slow), "fast": fast, "slow": slow}
    return out


def case_label(c):
    """A case as a reader names it: set, series, lateral stress, plate velocity."""
    return (f"{c.mat['name']}, {c.series}, sigma_n {c.sigma_n:g}, {c.case['loading']['plate_velocity']:g} mm/s")


def fig_quasi_static(qs, cases, out):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5))
    for name, q in qs.items():
        for c, ls in ((q["fast"], "-"), (q["slow"], "--")):
            a1.plot(c.hist.gamma * 1e6, c.hist.tau / MPA, ls, label=f"{name}, {c.case['loading']['plate_velocity']:g} mm/s")
    colours = plt.get_cmap("tab20")
    for k, c in enumerate(cases):
        h = c.hist[c.hist.elastic_energy > 0]
        ls = ("-", "--", ":")[k // 20]
        a2.semilogy(h.displacement * 1e3, h.kinetic_energy / h.elastic_energy, ls, lw=0.9, color=colours(k % 20),
                    label=case_label(c))
        ip = int(c.hist.tau.idxmax())
        if c.hist.elastic_energy[ip] > 0:
            a2.plot(c.hist.displacement[ip] * 1e3, c.hist.kinetic_energy[ip] / c.hist.elastic_energy[ip], "o",
                    ms=4, color=colours(k % 20))
    a1.set_xlabel("gamma (1e-6)")
    a1.set_ylabel("tau (N/mm2)")
    a1.legend(fontsize=7)
    a1.set_title("Loading rate halved")
    a2.set_xlabel("plate displacement (mm)")
    a2.set_ylabel("kinetic / elastic energy")
    a2.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    a2.set_title("Kinetic against elastic energy (each peak a dot)")
    return savefig(fig, out, "quasi_static")


def pct(sim, ref):
    return 100.0 * (sim - ref) / ref


def case_row(c):
    """One row of the study's case table (units in the column names)."""
    r, h = c.run, c.hist
    ip = int(h.tau.idxmax())
    ev = r.get("events_by_mode", {})
    return {"case": c.id, "series": c.series, "material_set": c.mat["name"], "sigma_n_N/mm2": c.sigma_n,
            "plate_velocity_mm/s": c.case["loading"]["plate_velocity"], "peak_tau_N/mm2": c.peak_tau,
            "gamma_at_peak_1e-6": float(h.gamma[ip]) * 1e6, "displacement_at_peak_mm": float(h.displacement[ip]) * 1e3,
            "stop_reason": r["stop_reason"], "steps": r["steps"], "wall_time_s": r["wall_time_s"],
            "max_KE/E_el_before_peak": kinetic_ratio_before_peak(c),
            **{f"n_{m}": ev.get(m, 0) for m in CRACK_MODES + ("separation",)},
            "false_breaks_undone": r.get("false_breaks_undone", 0)}


def rate_convergence(cases):
    """Each set run at several plate velocities: peak and crack sequence against the half-rate run."""
    out = []
    for name in sorted({c.mat["name"] for c in cases if c.series in ("rate_convergence", "rate_check")}):
        runs = [c for c in cases if c.mat["name"] == name and c.sigma_n == 0 and
                c.series in ("table2", "rate_check", "rate_convergence")]
        v0 = next((c.case["loading"]["plate_velocity"] for c in runs if c.series == "table2"), None)
        if v0 is None:
            continue
        by_v = {c.case["loading"]["plate_velocity"]: c for c in runs}
        for v, c in sorted(by_v.items()):
            half = by_v.get(v / 2)
            seq, seq_h = crack_sequence(c), crack_sequence(half) if half else {}
            out.append({"set": name, "factor": v / v0, "velocity_mm/s": v, "peak_tau": c.peak_tau, "steps": c.run["steps"],
                        "initial_stiffness": c.initial_shear_modulus(),
                        "stiffness_change_vs_half_rate_pct": pct(c.initial_shear_modulus(), half.initial_shear_modulus())
                        if half else float("nan"),
                        "peak_change_vs_half_rate_pct": pct(c.peak_tau, half.peak_tau) if half else float("nan"),
                        "bending_first": seq.get("bending_before_shear"),
                        "same_sequence_as_half_rate": (seq.get("bending_before_shear") == seq_h.get("bending_before_shear"))
                        if half else None})
    return out


def elastic_of(assembly):
    """w/c -> (E in 1e4 N/mm2, nu) of the virtual compression test (make calibrate) on this packing,
    and the calibration's tolerances; ({}, None) where it has not run."""
    p = results_root() / "materials" / "calibration.json"
    if not p.exists():
        return {}, None
    cal = json.loads(p.read_text())
    return ({params.paper_set(wc, "test").wc: (r["E_measured"] / MPA / 1e4, r["nu_measured"])
             for wc in params.WC_VALUES for r in cal["cases"]
             if r["assembly"] == assembly and r["material_set"] == params.paper_set(wc, "test").name}, cal["spec"])


def table2(study_json, main, cases, tension):
    """The paper's Table 2 reproduced (postprocess.paper_table) from this study's cases and the
    determinations it ran -> (rows, comparison rows, {record: summary path}), ([], [], {}) without records."""
    records = study_json["study"].get("determined_sets", [])
    if not records or not main:
        return [], [], {}
    elastic, spec = elastic_of(main[0].case["assembly"])
    if spec is None:
        return [], [], {}
    sources, determined, predicted = {}, {}, {}
    for rec in records:
        p, s = determination_summary("determine", rec)
        if s:
            sources[rec], determined[rec] = str(p), s
        for other in records:
            q, ps = determination_summary("predict", f"{other}-to-{rec}")
            if other != rec and ps:
                sources[f"{other}-to-{rec}"], predicted[rec] = str(q), ps
    peak = {c.mat["name"]: c.peak_tau for c in main if c.sigma_n == 0}
    mu = {f"wc{wc}-test": f["mu_macro"] for wc in params.WC_VALUES if (f := friction_fit(cases, wc))}
    strain = {c.mat["name"]: c.mat["tensile_strain"] * 1e6 for c in main}
    rows = paper_table.rows(records, peak, mu, tension, elastic, strain, determined, predicted, spec)
    names = {}
    for rec in records:
        wc = params.material_set(paper_table.load_record(rec)["material_set"]).wc
        names[rec] = {"table2": f"wc{wc}-test", "eq": f"wc{wc}-eq", "determined": f"det-{rec}",
                      "predicted": predicted[rec]["material_set"]["name"] if rec in predicted else None}
    return rows, paper_table.comparison_rows(rows, names), sources


def table2_markdown(rows, sources):
    """Table 2 as the report's first table: one line per quantity, a column per model."""
    def val(r, m):
        v = r[m]
        if v is None or (isinstance(v, float) and np.isnan(v)):
            return "-"
        sd = r.get(f"{m}_sd")
        return f"{v:.3f}" + (f" ± {sd:.3f}" if sd else "")
    lines = ["| record | quantity | measured (noise) | Table 2 set | Eq. set | determined (seed mean ± sd) | "
             "predicted from the other w/c | verdict (within the record's noise) |", "|" + "---|" * 8]
    for r in rows:
        meas = "-" if r["measured"] is None else f"{r['measured']:.3f}" + (f" ({r['noise']:.3f})" if r["noise"] else "")
        lines.append(f"| {r['record']} | {r['label']} | {meas} | " + " | ".join(val(r, m) for m in paper_table.MODELS)
                     + f" | {r['verdict']} |")
    lines += ["", "Sources: " + "; ".join(f"`{k}`: `{Path(v).relative_to(results_root().parent) if Path(v).is_relative_to(results_root().parent) else v}`"
                                          for k, v in sources.items()) + "."]
    return lines


QUASI_STATIC_PCT = 2.0   # a rate is quasi-static when halving it moves the peak by less than this


def rate_remarks(rc):
    """What the rate series says, in words computed from it: per set, the peak and stiffness at each
    velocity against the study's own (factor 1), and the fastest rate still quasi-static."""
    out = []
    for name in sorted({r["set"] for r in rc}):
        rows = sorted((r for r in rc if r["set"] == name), key=lambda r: r["factor"])
        base = next((r for r in rows if r["factor"] == 1.0), None)
        if base is None:
            continue
        faster = [f"{r['factor']:g}x: peak {pct(r['peak_tau'], base['peak_tau']):+.1f} %, initial stiffness "
                  f"{pct(r['initial_stiffness'], base['initial_stiffness']):+.1f} %" for r in rows if r["factor"] > 1]
        ok = [r["factor"] for r in rows if abs(r["peak_change_vs_half_rate_pct"]) < QUASI_STATIC_PCT]
        out.append(f"* {name}, against the study's plate velocity ({base['velocity_mm/s']:g} mm/s): "
                   + ("; ".join(faster) or "no faster run") + ". "
                   + (f"The fastest run whose peak moves less than {QUASI_STATIC_PCT:g} % when its velocity is halved: "
                      f"{max(ok):g}x." if ok else f"No run's peak is within {QUASI_STATIC_PCT:g} % of the half-rate run's."))
    return out


def md_table(rows, cols, fmt=None):
    """A Markdown table of dict rows: header, separator, one line per row."""
    fmt = fmt or {}

    def cell(r, k):
        v = r[k]
        if v is None or (isinstance(v, float) and np.isnan(v)):
            return "-"
        return fmt[k].format(v) if k in fmt and isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)] + \
           ["| " + " | ".join(cell(r, k) for k in cols) + " |" for r in rows]


def to_html(md_lines, title):
    import markdown
    body = markdown.markdown("\n".join(md_lines), extensions=["tables"])
    return ("<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>" + html.escape(title) + "</title><style>"
            "body{font-family:sans-serif;max-width:1150px;margin:auto;padding:0 1em} table{border-collapse:collapse;"
            "margin:0.5em 0;font-size:90%} th,td{border:1px solid #ccc;padding:3px 6px;text-align:right} "
            "th{background:#eee} img{max-width:49%;margin:4px;vertical-align:top} "
            "img[alt=tau_gamma],img[alt=quasi_static],img[alt^=resolution]{max-width:100%} "
            ".wide{overflow-x:auto}</style></head><body>\n"
            + body + "\n</body></html>\n")


def build(study):
    cases = load_cases(study)
    tension = {c.mat["name"]: c.run["ft"] / MPA for c in cases if c.case.get("test") == "tension"}
    cases = [c for c in cases if c.case.get("test") != "tension"]
    out = results_root() / ("report" if study == "default" else f"report-{study}")
    figs = out / "figures"
    main = [c for c in cases if c.series == "table2"]
    facts = params.paper_facts()["concrete"]
    listed = results_root() / study / "study.json"
    study_json = json.loads(listed.read_text()) if listed.exists() else {"study": {}}
    t2, t2_rows, t2_sources = table2(study_json, main, cases, tension)
    rows, seq = [], {}
    for c in main:
        seq[c.id] = crack_sequence(c)
        wc = c.mat["wc"]
        if wc not in facts:    # a custom material set: no paper value to compare with
            continue
        G = c.mat["E"] / (2 * (1 + c.mat["nu"]))
        test_tau = facts[wc]["shear_strength_test"]["value"]
        Gs = c.initial_shear_modulus()
        rows.append({"case": c.mat["name"], "quantity": "peak tau (N/mm2)", "simulation": c.peak_tau,
                     "experiment": test_tau, "difference_pct": pct(c.peak_tau, test_tau)})
        rows.append({"case": c.mat["name"], "quantity": "initial shear stiffness (N/mm2)", "simulation": Gs,
                     "experiment": G, "difference_pct": pct(Gs, G)})
    for wc in sorted({c.mat["wc"] for c in cases} & set(facts)):
        fit = friction_fit(cases, wc)
        if fit:
            for q, key, ref in (("C_macro (N/mm2)", "C_macro", facts[wc]["cohesion_test"]["value"]),
                                ("mu_macro", "mu_macro", facts[wc]["friction"]["value"])):
                rows.append({"case": f"w/c={wc} friction series", "quantity": q, "simulation": fit[key],
                             "experiment": ref, "difference_pct": pct(fit[key], ref)})
    write_atomic(out / "comparison.csv", pd.DataFrame(t2_rows + rows).to_csv(index=False))
    table = [case_row(c) for c in cases]
    write_atomic(out / "cases.csv", pd.DataFrame(table).to_csv(index=False))
    qs = quasi_static(cases)
    rc = rate_convergence(cases)
    # one scale per quantity across the compared cases
    mag, u_max = magnification(main), largest_displacement(main)
    f_scale = max(np.abs(c.snap("peak")["Fn"]).max() for c in main)
    u_scale = max(np.abs(c.snap("peak")["xy"] - c.snap("peak")["xy0"]).max() for c in main)
    photo = max(np.percentile(d[ok], 99) for d, ok in (principal_difference(c) for c in main))
    qs_fig = fig_quasi_static(qs, cases, figs)
    sections = [("Shear stress - strain (Fig. 9)", [fig_tau_gamma(main, figs)]),
                ("Peak strength against lateral compression", [fig_friction(cases, figs)])]
    for c in main:
        sections.append((f"Case {c.id}", [fig_failure_mode(c, figs, mag, u_max), fig_crack_pattern(c, figs),
                                          fig_forces(c, figs, f_scale), fig_displacements(c, figs, u_scale),
                                          fig_photoelastic(c, figs, photo), fig_crack_sequence(c, figs)]))
    qs_json = {k: {f: v for f, v in q.items() if f not in ("fast", "slow")} for k, q in qs.items()}
    write_atomic(out / "summary.json", json.dumps({"table2": t2, "comparison": t2_rows + rows, "crack_sequence": seq, "quasi_static": qs_json,
                                                   "rate_convergence": rc,
                                                   "cases": {r["case"]: {"peak_tau": r["peak_tau_N/mm2"], **r} for r in table}},
                                                  indent=2, default=str))
    diag = results_root() / "diagnosis" / "report.html"
    md = [f"# defa-yade study '{study}'", "", "Every number below is computed from the case folders under "
          f"`results/{study}/`; the case table is also in `cases.csv`.", ""]
    if diag.exists():
        md += ["[Sim-to-real gap diagnosis against the paper (make diagnose)](../diagnosis/report.html)", ""]
    if t2:
        md += ["## The paper's Table 2 reproduced", "",
               "Each concrete's measured values (Table 2; the noise is the record's, `materials/experiments/`) against "
               "the Table 2 set, the set with C and ft from Eqs. 1 and 4, the set determined from the record "
               "(`make determine`: link cohesion, friction and ft for which the seed means over the determination's "
               "full-size seeds meet the record's peak tau, mu and ft) and the blind prediction from the other "
               "concrete's determination (`make predict`: only its f'c, E and nu). The paper sets are one seed of "
               "this study: C is the peak at sigma_n 0, mu the slope of the friction series (run for the Table 2 "
               "sets), ft a direct tension test of a block of the same lattice. E and nu are the virtual "
               "compression test (`make calibrate`); the lattice's elasticity depends on E and nu alone, which all "
               "sets of one w/c share. The determined and predicted sets are the seed means ± sd of their own runs. "
               "Where the determinations come from, and how to redo them, is listed below the table.", ""]
        md += table2_markdown(t2, t2_sources)
        md += [""]
    md += ["## Simulation against experiment", ""]
    md += md_table(rows, ["case", "quantity", "simulation", "experiment", "difference_pct"],
                   {"simulation": "{:.3f}", "experiment": "{:.3f}", "difference_pct": "{:+.1f}"}) if rows else \
        ["No case of this study has a paper value to compare with."]
    md += ["", "## Every case", ""]
    md += md_table(table, ["case", "series", "sigma_n_N/mm2", "plate_velocity_mm/s", "peak_tau_N/mm2",
                           "gamma_at_peak_1e-6", "stop_reason", "steps", "wall_time_s", "max_KE/E_el_before_peak"],
                   {"sigma_n_N/mm2": "{:g}", "plate_velocity_mm/s": "{:g}", "peak_tau_N/mm2": "{:.3f}",
                    "gamma_at_peak_1e-6": "{:.0f}", "wall_time_s": "{:.0f}", "max_KE/E_el_before_peak": "{:.1e}"})
    md += ["", "Links broken, by Table 1 mode:", ""]
    md += md_table(table, ["case"] + [f"n_{m}" for m in CRACK_MODES + ("separation",)] + ["false_breaks_undone"])
    if tension:
        md += ["", "Direct tension tests (a block of the same lattice, pulled; ft = peak stress):", ""]
        md += md_table([{"material_set": k, "ft_N/mm2": v} for k, v in sorted(tension.items())],
                       ["material_set", "ft_N/mm2"], {"ft_N/mm2": "{:.3f}"})
    timing = results_root() / study / "timing.json"
    tm = json.loads(timing.read_text()) if timing.exists() else None
    took = ""
    if tm:
        took = (f" The run that computed them took {tm['wall_time_s'] / 60:.0f} min on "
                f"{tm.get('machine', 'a machine not recorded')} with {tm.get('workers', '?')} workers "
                f"({tm['cases_run']} cases run, {tm['case_wall_time_total_s'] / 60:.0f} min of case time).")
    md += ["", f"Steps in all: {sum(r['steps'] for r in table)}; wall time of the shear cases (one worker each): "
           f"{sum(r['wall_time_s'] for r in table):.0f} s." + took, ""]
    md += ["## Crack sequence (bending cracks on both sides before the shear-plane crack?)", ""]
    md += md_table([{"case": k, **v} for k, v in seq.items()],
                   ["case", "first_left", "first_right", "first_shear_plane", "bending_before_shear"])
    md += ["", "## Quasi-static check", "",
           f"Kinetic / elastic energy is judged from {KE_FROM_PEAK_FRACTION:.0%} of the peak displacement to the "
           "peak. Target: peak change below 2 % when the rate is halved.", ""]
    md += md_table([{"set": k, **q} for k, q in qs.items()],
                   ["set", "velocity_mm_s", "peak_tau", "velocity_slow_mm_s", "peak_tau_slow", "peak_change_pct",
                    "ke_ratio_max_before_peak"],
                   {"velocity_mm_s": "{:g}", "peak_tau": "{:.3f}", "velocity_slow_mm_s": "{:g}", "peak_tau_slow": "{:.3f}",
                    "peak_change_pct": "{:+.2f}", "ke_ratio_max_before_peak": "{:.2e}"})
    md += ["", f"![quasi_static]({qs_fig})"]
    if rc:
        md += ["", "## Rate convergence", "", "Each run against the run at half its plate velocity: the peak, the "
               "initial stiffness (N/mm2, the slope of tau against gamma below 30 % of the peak) and the crack sequence.", ""]
        md += md_table(rc, ["set", "factor", "velocity_mm/s", "peak_tau", "peak_change_vs_half_rate_pct",
                            "initial_stiffness", "stiffness_change_vs_half_rate_pct", "steps",
                            "bending_first", "same_sequence_as_half_rate"],
                       {"factor": "{:g}", "velocity_mm/s": "{:g}", "peak_tau": "{:.3f}",
                        "peak_change_vs_half_rate_pct": "{:+.2f}", "initial_stiffness": "{:.0f}",
                        "stiffness_change_vs_half_rate_pct": "{:+.1f}"})
        md += [""] + rate_remarks(rc)
    # make resolution [CONFIG=...]: which disk size a reduced specimen may use, regime by regime (each config's own folder)
    for res in sorted(results_root().glob("resolution*/summary.json"), key=lambda q: (q.parent.name != "resolution", q.parent.name)):
        from postprocess import resolution
        summary_res = json.loads(res.read_text())
        fig = resolution.figure(summary_res, figs / f"{res.parent.name}.png")
        md += ["", f"## Resolution study ({res.parent.name})", ""] + resolution.markdown(summary_res, fig.relative_to(out))
    for title, imgs in sections:
        md += ["", f"## {title}", ""] + [" ".join(f"![{Path(p).stem}]({p})" for p in imgs)]
    write_atomic(out / "index.md", "\n".join(md) + "\n")
    write_atomic(out / "index.html", to_html(md, f"defa-yade report: {study}"))
    print(f"report: {out / 'index.html'}")
    return out


def main(argv=None):
    import argparse
    from materials.errors import ConfigError
    from materials.schema import safe_name
    ap = argparse.ArgumentParser(prog="python3 -m postprocess.report",
                                 description="Write a study's report from its case folders (results/<study>/).")
    ap.add_argument("study", nargs="?", default="default", help="the study's name (default: %(default)s)")
    args = ap.parse_args(argv)
    try:
        safe_name(args.study, "command line", "STUDY")
        if not any((results_root() / args.study).glob("*/run.json")):
            raise ConfigError("command line", "STUDY", f"a study with finished cases in {results_root()} "
                              f"(run: python3 -m yade_scripts.study configs/<study>.json)", args.study)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    build(args.study)
    return 0


if __name__ == "__main__":
    sys.exit(main())
