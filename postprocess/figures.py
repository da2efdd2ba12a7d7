"""The study report's figures: one function per figure, drawn from the case folders with the Agg
backend and written to figures/<name>.png; scales shared by compared cases are passed in."""
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
import numpy as np  # noqa: E402

from materials import params  # noqa: E402
from postprocess import features  # noqa: E402
from postprocess.report_tables import CRACK_MODES, friction_fit  # noqa: E402
from postprocess.stresses import principal_difference  # noqa: E402

MPA = params.MPA


MODE_COLORS = {"crack_slide": "tab:blue", "crack_separation": "tab:orange", "tension_cutoff": "tab:red",
               "separation": "tab:purple", "steel_yield": "tab:green", "steel_rupture": "black"}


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


def grid_pick(xy, cell):
    """The index of the disk nearest each occupied cell's centre of a square grid of this size."""
    key = np.floor(xy / cell).astype(int)
    d = np.linalg.norm(xy - (key + 0.5) * cell, axis=1)
    order = np.lexsort((d, key[:, 1], key[:, 0]))
    first = np.ones(len(order), bool)
    first[1:] = np.any(np.diff(key[order], axis=0) != 0, axis=1)
    return order[first]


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


PART_COLORS = {"upper": "tab:blue", "shear": "tab:red", "lower": "tab:green"}   # features.PARTS' names


def crack_parts(c):
    """Concrete cracks per part (features.part_counts), before the peak and by the end."""
    cr = features.concrete_cracks(c.events)
    spec = c.case["specimen"]
    if not len(cr):
        return features.part_counts(spec, cr), features.part_counts(spec, cr)
    peak_step = int(c.hist.step[c.hist.tau.idxmax()])
    return features.part_counts(spec, cr[cr.step <= peak_step]), features.part_counts(spec, cr)


def fig_crack_parts(cases, out):
    """Where each case cracks: its concrete cracks in the upper, shear and lower parts, before the
    peak and by the end (the paper's preliminary tests without bars failed in the upper and lower parts)."""
    fig, ax = plt.subplots(figsize=(10, 0.8 + 0.7 * len(cases)))
    ticks, labels = [], []
    for i, c in enumerate(cases):
        for j, (phase, counts) in enumerate(zip(("before the peak", "by the end"), crack_parts(c))):
            y, left = -(2.2 * i + j), 0
            for name, colour in PART_COLORS.items():
                ax.barh(y, counts[name], left=left, color=colour, alpha=1.0 if j == 0 else 0.55,
                        label=f"{name} part" if i == 0 and j == 0 else None)
                left += counts[name]
            ticks.append(y)
            labels.append(f"{c.id}, {phase}")
    ax.set_yticks(ticks, labels, fontsize=7)
    ax.set_xlabel("concrete cracks (links broken)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_title("Concrete cracks by part of the specimen", fontsize=9)
    return savefig(fig, out, "crack_parts")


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


def fig_reinforced_tie(hist, plateau, events, out):
    """The reinforced tie's stress against the plate's travel, with its bars' closed-form yield
    plateau and the steps its bars yielded and broke (events: [(step, mode)])."""
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    d = hist["displacement"].to_numpy() / 1e-3
    ax.plot(d, hist["stress"] / MPA, color="0.2", lw=1.2, label="simulated")
    ax.axhline(plateau / MPA, color="tab:green", ls="--", lw=1, label="the bars' yield force / section (closed form)")
    for mode in ("steel_yield", "steel_rupture"):
        at = [np.interp(s, hist["step"], d) for s, m in events if m == mode]
        if at:
            ax.plot(at, np.interp(at, d, hist["stress"] / MPA), "o", ms=5, color=MODE_COLORS[mode],
                    label=mode.replace("_", " "))
    ax.set_xlabel("plate travel (mm)")
    ax.set_ylabel("stress on the block's section (N/mm2)")
    ax.legend(fontsize=7)
    return savefig(fig, out, "reinforced_tie")
