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
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from materials import params  # noqa: E402
from postprocess import features  # noqa: E402
from postprocess.results_io import RESULTS, write_atomic  # noqa: E402

MODE_COLORS = {"crack_slide": "tab:blue", "crack_separation": "tab:orange", "tension_cutoff": "tab:red",
               "separation": "tab:gray", "steel_yield": "tab:green", "steel_rupture": "black"}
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

    def snap(self, name):
        p = self.dir / "snapshots" / f"{name}.npz"
        return np.load(p) if p.exists() else None

    @property
    def peak_tau(self):
        return float(self.hist["tau"].max()) / MPA

    def initial_shear_modulus(self):
        """Slope of tau against gamma below 30 % of the peak (N/mm2), as the diagnosis measures it."""
        return features.initial_stiffness(self.hist)


def load_cases(study):
    d = RESULTS / study
    cases = [Case(f) for f in sorted(d.iterdir()) if f.is_dir() and (f / "run.json").exists()
             and json.loads((f / "run.json").read_text()).get("completed")] if d.exists() else []
    if not cases:
        raise SystemExit(f"no finished cases under {d}: run `make study` first")
    return cases


def savefig(fig, out, name):
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return f"figures/{name}.png"


def _outline(ax, s):
    xy = s["xy0"] * 1e3
    ax.scatter(xy[:, 0], xy[:, 1], s=0.3, c="0.85", zorder=0)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def fig_failure_mode(c, out):
    s = c.snap("post_peak")
    u = (s["xy"] - s["xy0"])
    mag = 0.05 * np.ptp(s["xy0"][:, 1]) / max(np.abs(u).max(), 1e-12)
    fig, ax = plt.subplots(figsize=(5, 6))
    p = (s["xy0"] + mag * u) * 1e3
    broken = s["state"] > 0
    sc = ax.scatter(p[:, 0], p[:, 1], s=2, c=np.linalg.norm(u, axis=1) * 1e3, cmap="viridis")
    L = s["links"]
    for a, b in L[broken]:
        ax.plot(p[[a, b], 0], p[[a, b], 1], "r-", lw=0.8)
    fig.colorbar(sc, ax=ax, label="|u| (mm)")
    ax.set_title(f"Failure mode, {c.id}\n(displacements x{mag:.0f}, broken links red)")
    ax.set_aspect("equal")
    return savefig(fig, out, f"failure_mode_{c.id}")


def fig_crack_pattern(c, out):
    s = c.snap("post_peak")
    fig, ax = plt.subplots(figsize=(5, 6))
    _outline(ax, s)
    if len(c.events):
        for m, g in c.events.groupby("mode"):
            ax.scatter(g.x * 1e3, g.y * 1e3, s=6, c=MODE_COLORS.get(m, "k"), label=f"{m} ({len(g)})")
        ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"Crack pattern by Table 1 mode, {c.id}")
    return savefig(fig, out, f"crack_pattern_{c.id}")


def fig_forces(c, out):
    s = c.snap("peak")
    xy = s["xy"] * 1e3
    fig, ax = plt.subplots(figsize=(5, 6))
    L, fn = s["links"], s["Fn"]
    fmax = np.abs(fn).max() or 1.0
    for sign, col, lab in ((1, "tab:blue", "compression"), (-1, "tab:red", "tension")):
        sel = sign * fn > 0.02 * fmax
        for (a, b), f in zip(L[sel], fn[sel]):
            ax.plot(xy[[a, b], 0], xy[[a, b], 1], color=col, lw=2.5 * abs(f) / fmax)
        ax.plot([], [], color=col, label=lab)
    ax.legend(fontsize=8)
    ax.set_aspect("equal")
    ax.set_title(f"Link normal forces at peak (width ~ |Fn|), {c.id}")
    return savefig(fig, out, f"forces_{c.id}")


def fig_displacements(c, out):
    s = c.snap("peak")
    u = (s["xy"] - s["xy0"]) * 1e3
    xy = s["xy0"] * 1e3
    step = max(1, len(xy) // 600)
    fig, ax = plt.subplots(figsize=(5, 6))
    q = ax.quiver(xy[::step, 0], xy[::step, 1], u[::step, 0], u[::step, 1], np.linalg.norm(u[::step], axis=1),
                  cmap="plasma", scale_units="xy", angles="xy")
    fig.colorbar(q, ax=ax, label="|u| (mm)")
    ax.set_aspect("equal")
    ax.set_title(f"Displacement distribution and direction at peak, {c.id}")
    return savefig(fig, out, f"displacements_{c.id}")


def disk_stress(s, thickness):
    """Per-disk Love-Weber stress from the pore-link forces (Pa): sigma_i = sum f x l / (2 V_i)."""
    xy, L = s["xy"], s["links"]
    n = len(xy)
    R = float(s["radius"])
    V = 2 * np.sqrt(3) * R ** 2 * thickness  # Voronoi cell of the lattice times t
    l = xy[L[:, 1]] - xy[L[:, 0]]
    dist = np.linalg.norm(l, axis=1)
    nrm = l / dist[:, None]
    tng = np.column_stack([-nrm[:, 1], nrm[:, 0]])
    f = -(s["Fn"][:, None] * nrm) + s["Fs"][:, None] * tng   # force on disk 2, tension > 0 in sigma
    sig = np.zeros((n, 2, 2))
    contrib = -np.einsum("ki,kj->kij", f, l) / (2 * V)
    np.add.at(sig, L[:, 0], contrib)
    np.add.at(sig, L[:, 1], contrib)
    return sig


def fig_photoelastic(c, out, fringes=8):
    """Isochromatic fringes: intensity sin^2(pi N), N proportional to sigma1 - sigma2 (Fig. 8)."""
    from scipy.interpolate import griddata
    s = c.snap("peak")
    t = c.case["specimen"]["thickness"] * 1e-3
    sig = disk_stress(s, t)
    diff = np.sqrt((sig[:, 0, 0] - sig[:, 1, 1]) ** 2 + 4 * sig[:, 0, 1] ** 2)
    xy = s["xy0"] * 1e3
    gx, gy = np.meshgrid(np.linspace(xy[:, 0].min(), xy[:, 0].max(), 300),
                         np.linspace(xy[:, 1].min(), xy[:, 1].max(), 450))
    d = griddata(xy, diff, (gx, gy), method="linear")
    order = fringes * d / np.nanpercentile(diff, 99)
    fig, ax = plt.subplots(figsize=(5, 6))
    ax.imshow(np.sin(np.pi * order) ** 2, origin="lower", cmap="gray",
              extent=(gx.min(), gx.max(), gy.min(), gy.max()))
    ax.set_title(f"Isochromatic fringes of sigma1 - sigma2 at peak\n(dark field, {fringes} fringes at the 99th pct), {c.id}")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    return savefig(fig, out, f"photoelastic_{c.id}")


def fig_tau_gamma(cases, out):
    facts = params.paper_facts()["concrete"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for c in cases:
        ax.plot(c.hist.gamma * 1e6, c.hist.tau / MPA, label=c.mat["name"])
    for wc, ls in (("0.6", "--"), ("0.9", ":")):
        ax.axhline(facts[wc]["shear_strength_test"]["value"], color="k", ls=ls, lw=0.8,
                   label=f"test shear strength w/c={wc}")
    ax.set_xlabel("shear strain gamma at the gauge (1e-6)")
    ax.set_ylabel("tau = P / A (N/mm2)")
    ax.legend(fontsize=7)
    ax.set_title("Shear stress against shear strain (cf. Fig. 9)")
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
    fig, ax = plt.subplots(figsize=(6, 3.5))
    if len(c.events):
        xs = c.case["specimen"]["shear_plane_x"] * 1e-3
        ax.scatter(c.events.step, (c.events.x - xs) * 1e3, s=5,
                   c=[MODE_COLORS.get(m, "k") for m in c.events["mode"]])
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("step")
    ax.set_ylabel("x - x_shear plane (mm)")
    ax.set_title(f"Crack sequence, {c.id}")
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


def fig_quasi_static(qs, cases, out):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for name, q in qs.items():
        for c, ls in ((q["fast"], "-"), (q["slow"], "--")):
            a1.plot(c.hist.gamma * 1e6, c.hist.tau / MPA, ls, label=f"{name}, {c.case['loading']['plate_velocity']:g} mm/s")
    for c in cases:
        h = c.hist[c.hist.elastic_energy > 0]
        a2.semilogy(h.displacement * 1e3, h.kinetic_energy / h.elastic_energy, lw=0.8, label=c.id)
    a1.set_xlabel("gamma (1e-6)")
    a1.set_ylabel("tau (N/mm2)")
    a1.legend(fontsize=7)
    a1.set_title("Loading rate halved")
    a2.set_xlabel("plate displacement (mm)")
    a2.set_ylabel("kinetic / elastic energy")
    a2.legend(fontsize=5)
    a2.set_title("Kinetic against elastic energy")
    return savefig(fig, out, "quasi_static")


def pct(sim, ref):
    return 100.0 * (sim - ref) / ref


def build(study):
    cases = load_cases(study)
    out = RESULTS / ("report" if study == "default" else f"report-{study}")
    figs = out / "figures"
    main = [c for c in cases if c.series == "table2"]
    facts = params.paper_facts()["concrete"]
    rows, seq = [], {}
    for c in main:
        wc = c.mat["wc"]
        G = c.mat["E"] / (2 * (1 + c.mat["nu"]))
        test_tau = facts[wc]["shear_strength_test"]["value"]
        Gs = c.initial_shear_modulus()
        rows.append({"case": c.mat["name"], "quantity": "peak tau (N/mm2)", "simulation": c.peak_tau,
                     "experiment": test_tau, "difference_pct": pct(c.peak_tau, test_tau)})
        rows.append({"case": c.mat["name"], "quantity": "initial shear stiffness (N/mm2)", "simulation": Gs,
                     "experiment": G, "difference_pct": pct(Gs, G)})
        seq[c.id] = crack_sequence(c)
    for wc in params.WC_VALUES:
        fit = friction_fit(cases, wc)
        if fit:
            for q, key, ref in (("C_macro (N/mm2)", "C_macro", facts[wc]["cohesion_test"]["value"]),
                                ("mu_macro", "mu_macro", facts[wc]["friction"]["value"])):
                rows.append({"case": f"w/c={wc} friction series", "quantity": q, "simulation": fit[key],
                             "experiment": ref, "difference_pct": pct(fit[key], ref)})
    table = pd.DataFrame(rows)
    write_atomic(out / "comparison.csv", table.to_csv(index=False))
    qs = quasi_static(cases)
    sections = [("Shear stress - strain (Fig. 9)", [fig_tau_gamma(main, figs)]),
                ("Quasi-static check", [fig_quasi_static(qs, cases, figs)]),
                ("Peak strength against lateral compression", [fig_friction(cases, figs)])]
    for c in main:
        sections.append((f"Case {c.id}", [fig_failure_mode(c, figs), fig_crack_pattern(c, figs), fig_forces(c, figs),
                                          fig_displacements(c, figs), fig_photoelastic(c, figs),
                                          fig_crack_sequence(c, figs)]))
    qs_json = {k: {f: v for f, v in q.items() if f not in ("fast", "slow")} for k, q in qs.items()}
    write_atomic(out / "summary.json", json.dumps({"comparison": rows, "crack_sequence": seq, "quasi_static": qs_json,
                                                   "cases": {c.id: {"peak_tau": c.peak_tau,
                                                                     "wall_time_s": c.run["wall_time_s"],
                                                                     "disks": c.run["disks"],
                                                                     "ke_ratio_max_before_peak": kinetic_ratio_before_peak(c)}
                                                             for c in cases}},
                                                  indent=2))
    diag = RESULTS / "diagnosis" / "report.html"
    md = [f"# defa-yade study '{study}'", "", "Every number below is computed from the case folders under "
          f"`results/{study}/`.", ""]
    if diag.exists():
        md += ["[Sim-to-real gap diagnosis of this study against the paper (make diagnose)](../diagnosis/report.html)", ""]
    md += ["## Simulation against experiment", "",
          "| case | quantity | simulation | experiment | difference % |", "|---|---|---|---|---|"]
    md += [f"| {r['case']} | {r['quantity']} | {r['simulation']:.3f} | {r['experiment']:.3f} | "
           f"{r['difference_pct']:+.1f} |" for r in rows]
    md += ["", "## Crack sequence (bending cracks on both sides before the shear-plane crack?)", "",
           "| case | first left | first right | first on shear plane | bending first |", "|---|---|---|---|---|"]
    md += [f"| {k} | {v.get('first_left')} | {v.get('first_right')} | {v.get('first_shear_plane')} | "
           f"{v.get('bending_before_shear')} |" for k, v in seq.items()]
    md += ["", "## Quasi-static check", "",
           f"Kinetic / elastic energy is judged from {KE_FROM_PEAK_FRACTION:.0%} of the peak displacement to the "
           "peak (the plate starts at full speed). Target: peak change below 2 % when the rate is halved.", "",
           "| set | rate (mm/s) | peak tau | half rate | peak tau | change % | max KE/E_el before peak |",
           "|---|---|---|---|---|---|---|"]
    md += [f"| {k} | {q['velocity_mm_s']:g} | {q['peak_tau']:.3f} | {q['velocity_slow_mm_s']:g} | "
           f"{q['peak_tau_slow']:.3f} | {q['peak_change_pct']:+.2f} | {q['ke_ratio_max_before_peak']:.2e} |"
           for k, q in qs.items()]
    for title, imgs in sections:
        md += ["", f"## {title}", ""] + [f"![]({p})" for p in imgs]
    write_atomic(out / "index.md", "\n".join(md) + "\n")
    body = []
    for line in md:
        if line.startswith("# "):
            body.append(f"<h1>{html.escape(line[2:])}</h1>")
        elif line.startswith("## "):
            body.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("![]("):
            body.append(f'<img src="{line[4:-1]}" style="max-width:48%;margin:4px">')
        elif line.startswith("[") and "](" in line:
            text, href = line[1:-1].split("](")
            body.append(f'<p><a href="{html.escape(href)}">{html.escape(text)}</a></p>')
        elif line.startswith("|") and not line.startswith("|---"):
            cells = [html.escape(x.strip()) for x in line.strip("|").split("|")]
            body.append("<tr>" + "".join(f"<td>{x}</td>" for x in cells) + "</tr>")
        elif line:
            body.append(f"<p>{html.escape(line)}</p>")
    page = ("<html><head><meta charset='utf-8'><title>defa-yade report</title><style>body{font-family:sans-serif;"
            "max-width:1100px;margin:auto} td{border:1px solid #ccc;padding:3px 6px}</style></head><body>"
            + "\n".join(body).replace("</p>\n<tr>", "</p>\n<table><tr>").replace("</tr>\n<h", "</tr></table>\n<h")
            + "</body></html>")
    write_atomic(out / "index.html", page)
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
        if not any((RESULTS / args.study).glob("*/run.json")):
            raise ConfigError("command line", "STUDY", f"a study with finished cases in {RESULTS} "
                              f"(run: python3 -m yade_scripts.study configs/<study>.json)", args.study)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    build(args.study)
    return 0


if __name__ == "__main__":
    sys.exit(main())
