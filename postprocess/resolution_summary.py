"""Statistics of the resolution study: per radius and regime feature, seed mean and sd, and
whether it agrees with full size (the smallest radius). Pure numpy.

Agreement: the seed means differ by at most the larger of one pooled seed sd and tolerance_rel
of the full-size mean (the smallest difference a record's stated noise lets the diagnosis see;
on the regular lattice the seed changes strengths only, so elastic features have almost no seed
scatter and one sd alone would ask for agreement to 0.1 %)."""
import numpy as np

from postprocess.features import FEATURES

WIDE_SCATTER = 3.0   # a reduced radius that agrees while its seed sd is this many times full size's is flagged


def feature_stats(rows, feature):
    v = np.array([r[feature] for r in rows], float)
    v = v[np.isfinite(v)]
    return {"mean": float(v.mean()) if len(v) else None, "sd": float(v.std(ddof=1)) if len(v) > 1 else None,
            "n": int(len(v))}


def agrees(st, full, tolerance_rel, level=None):
    """st's mean within max(one pooled sd, tolerance_rel x |level|) of full's; level: full's mean
    unless given (a change an effect makes is judged against the regime's level, not its change)."""
    if st["mean"] is None or full["mean"] is None:
        return False
    pooled = np.sqrt(0.5 * ((st["sd"] or 0.0) ** 2 + (full["sd"] or 0.0) ** 2))
    ref = full["mean"] if level is None else level
    return bool(abs(st["mean"] - full["mean"]) <= max(pooled, tolerance_rel * abs(ref)) + 1e-12)


def summarize(rows, cfg, sigma_n=0.0):
    """rows: radius -> list of case feature dicts (at lateral stress sigma_n). Per radius the features
    that agree with full size; the chosen radius is the coarsest at which every feature agrees (and at
    every finer one)."""
    full_r = min(rows)
    tol = cfg["tolerance_rel"]
    feats = [f for f in FEATURES if f in rows[full_r][0]]   # a shear test's regimes, or a tension test's
    full = {f: feature_stats(rows[full_r], f) for f in feats}
    table = {}
    for r in sorted(rows, reverse=True):
        st = {f: feature_stats(rows[r], f) for f in feats}
        for f in feats:
            st[f]["agrees"] = agrees(st[f], full[f], tol)
        table[f"{r:g}"] = {"radius": r, "seeds": len(rows[r]), "features": st,
                           "agree": [f for f in feats if st[f]["agrees"]],
                           "disagree": [f for f in feats if not st[f]["agrees"]]}
    chosen = full_r
    for r in sorted(rows):   # fine to coarse: stop at the first radius that disagrees
        if table[f"{r:g}"]["disagree"]:
            break
        chosen = r
    return {"material_set": cfg["material_set"], "sigma_n": sigma_n, "seeds": cfg["seeds"], "full_radius": full_r,
            "chosen_radius": chosen, "tolerance_rel": tol, "features": feats,
            "rule": "a feature agrees when its seed mean is within max(one pooled seed sd, tolerance_rel x full "
                    "size's mean) of full size's; the chosen radius is the coarsest at which every feature "
                    "agrees (and at every finer radius)", "radii": table}


SET_UP_Z = 3.0   # a set-up differs from the specimen's own in a regime when their seed means are this many standard errors apart


def set_ups_against(rows, set_up_rows, set_ups):
    """Per set-up and radius, each regime's seed mean and sd beside the specimen's own set-up at that
    radius, and their difference in standard errors of the difference of two seed means (z): the
    regime tells the set-ups apart beyond seed scatter when |z| >= SET_UP_Z."""
    out = {}
    for name, by_r in set_up_rows.items():
        out[name] = {"changes": set_ups[name], "radii": {}}
        for r, srows in by_r.items():
            feats = [f for f in FEATURES if f in srows[0]]
            cells = {}
            for f in feats:
                a, b = feature_stats(rows[r], f), feature_stats(srows, f)
                z = z_apart(a, b)
                cells[f] = {"mean": b["mean"], "sd": b["sd"], "n": b["n"], "own_mean": a["mean"], "own_sd": a["sd"], "z": z,
                            "differs": z is not None and abs(z) >= SET_UP_Z}
            out[name]["radii"][f"{r:g}"] = {"features": cells, "differ": [f for f in feats if cells[f]["differs"]]}
    return out


def z_apart(a, b):
    """The difference of two seed means (b - a) in standard errors of that difference; None where a
    mean is missing, +-inf where neither has scatter but they differ."""
    if a["mean"] is None or b["mean"] is None:
        return None
    se = np.sqrt((a["sd"] or 0.0) ** 2 / max(a["n"], 1) + (b["sd"] or 0.0) ** 2 / max(b["n"], 1))
    d = b["mean"] - a["mean"]
    return float(d / se) if se > 0 else (0.0 if d == 0 else float(np.copysign(np.inf, d)))


def set_up_pairs(set_ups):
    """Every two changed set-ups at a radius both ran at: the regimes whose seed means lie SET_UP_Z
    or more standard errors apart (each against the specimen's own set-up is set_ups_against's)."""
    rows = []
    names = list(set_ups)
    for i, p in enumerate(names):
        for q in names[i + 1:]:
            for r in set_ups[p]["radii"]:
                if r not in set_ups[q]["radii"]:
                    continue
                fp, fq = set_ups[p]["radii"][r]["features"], set_ups[q]["radii"][r]["features"]
                zs = {f: z_apart(fp[f], fq[f]) for f in fp if f in fq}
                rows.append({"pair": (p, q), "radius": r,
                             "differ": {f: z for f, z in zs.items() if z is not None and abs(z) >= SET_UP_Z}})
    return rows


def compared_cells(c, z_digits):
    """A regime's own and changed seed mean ± sd and its z (bold where it differs), as table cells."""
    z = "-" if c["z"] is None else (f"**{c['z']:+.{z_digits}f}**" if c["differs"] else f"{c['z']:+.{z_digits}f}")
    return f"{c['own_mean']:.4g} ± {c['own_sd'] or 0:.2g}", f"{c['mean']:.4g} ± {c['sd'] or 0:.2g}", z


def set_ups_markdown(summary):
    """The set-ups against the specimen's own, regime by regime, at each radius they ran at."""
    s = summary.get("set_ups")
    if not s:
        return []
    lines = ["", f"Set-ups against the specimen's own over the same seeds: mean ± seed sd, and z, the difference "
             f"from the own set-up in standard errors of a difference of seed means (bold where |z| >= {SET_UP_Z:g}: "
             "the regime tells them apart beyond seed scatter).", ""]
    for name, d in s.items():
        for r, t in d["radii"].items():
            lines += [f"**{name}** ({', '.join(f'{k} = {v}' for k, v in d['changes'].items())}), R = {r} mm: "
                      f"{', '.join(t['differ']) or 'no regime'} differ{'s' if len(t['differ']) <= 1 else ''}.", "",
                      "| feature | own set-up | this set-up | z |", "|---|---|---|---|"]
            for f, c in t["features"].items():
                if c["mean"] is None or c["own_mean"] is None:
                    continue
                own, this, z = compared_cells(c, 1)
                lines.append(f"| {f} ({FEATURES[f][0]}) | {own} | {this} | {z} |")
            lines.append("")
    pairs = set_up_pairs(s)
    if pairs:
        lines += ["The changed set-ups against each other (z of the second against the first, only the regimes with "
                  f"|z| >= {SET_UP_Z:g}):", "", "| set-ups | R (mm) | regimes that tell them apart |", "|---|---|---|"]
        lines += [f"| {p} / {q} | {r['radius']} | " + (", ".join(f"{f} {z:+.1f}" for f, z in r["differ"].items()) or "none")
                  + " |" for r in pairs for p, q in [r["pair"]]]
        lines.append("")
    return lines


def features_of(summary):
    """The regimes a resolution summary has (every feature in one written before it named them)."""
    return summary.get("features", list(FEATURES))


def markdown(summary, figure=None):
    """The resolution table (mean +- seed sd per radius, a cross where it disagrees with full size, and
    the seed sd's ratio to full size's where a radius agrees only through a scatter WIDE_SCATTER times wider)."""
    radii = list(summary["radii"])
    full = summary["radii"][f"{summary['full_radius']:g}"]["features"]
    lines = [f"Material set {summary['material_set']} at sigma_n = {summary.get('sigma_n', 0.0):g} N/mm2, "
             f"{len(summary['seeds'])} seeds per radius. "
             f"Rule: {summary['rule']} (tolerance_rel = {summary['tolerance_rel']:g}). Coarsest radius with every "
             f"regime of full size: **{summary['chosen_radius']:g} mm**.", "",
             "| feature | " + " | ".join(f"R = {r} mm" for r in radii) + " |", "|---" * (len(radii) + 1) + "|"]
    for f in features_of(summary):
        unit, cells = FEATURES[f][0], []
        for r in radii:
            st = summary["radii"][r]["features"][f]
            if st["mean"] is None:
                cells.append("-")
                continue
            ratio = (st["sd"] or 0.0) / full[f]["sd"] if full[f]["sd"] else 0.0
            flag = " ✗" if not st["agrees"] else (f" (sd x{ratio:.0f})" if ratio >= WIDE_SCATTER else "")
            cells.append(f"{st['mean']:.4g} ± {st['sd'] or 0:.2g}" + flag)
        lines.append(f"| {f} ({unit}) | " + " | ".join(cells) + " |")
    lines += ["", "✗: differs from full size by more than the rule allows; a study at that radius does not compare "
              f"this regime. (sd xN): agrees, but its seed scatter is N >= {WIDE_SCATTER:g} times full size's, so "
              "the rule's pooled sd is wide there."]
    if figure:
        lines += ["", f"![resolution]({figure})"]
    return lines + set_ups_markdown(summary)


def figure(summary, path):
    """Every feature's difference from full size in units of what the rule allows (|d| <= 1 agrees)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    full = summary["radii"][f"{summary['full_radius']:g}"]["features"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.set_prop_cycle(color=plt.cm.tab20.colors[::2] + plt.cm.tab20.colors[1::2])   # one colour per feature
    for f in features_of(summary):
        ref = full[f]
        pts = []
        for t in summary["radii"].values():
            st = t["features"][f]
            if st["mean"] is None or ref["mean"] is None:
                continue
            pooled = np.sqrt(0.5 * ((st["sd"] or 0.0) ** 2 + (ref["sd"] or 0.0) ** 2))
            allowed = max(pooled, summary["tolerance_rel"] * abs(ref["mean"]), 1e-12)
            pts.append((t["radius"], (st["mean"] - ref["mean"]) / allowed))
        if pts:
            r, d = zip(*sorted(pts))
            ax.plot(r, np.clip(d, -10, 10), marker="o", label=f)
    ax.axhspan(-1, 1, color="0.85", zorder=0, label="agrees with full size")
    ax.set_xlabel("disk radius (mm)")
    ax.set_ylabel("(mean - full-size mean) / allowed difference\n(clipped at +-10)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def effect_markdown(summary, heading=True):
    """A material change's effect (yade_scripts.material_effect): each regime with and without it
    per speed factor, and the slowest speed at which some regime differs."""
    lines = ([f"# {summary['name']}: {summary['change']} on {summary['material_set']}", ""] if heading else []) + [
             f"{summary['radius_mm']:g} mm disks, {len(summary['seeds'])} seeds; mean ± seed sd without and with the change, the "
             f"change relative to the level without it, and z, the change in standard errors of a difference of seed means "
             f"(bold where |z| >= {SET_UP_Z:g}; the change marked ! where it is also at least {summary['tolerance_rel']:.0%} "
             "of the level, the smallest noise a record states).", ""]
    for f, t in summary["by_speed"].items():
        lines += [f"## {f} x the plate speed: differs in {', '.join(t['differ']) or 'no regime'}"
                  f"{'; by at least the tolerance in ' + ', '.join(t['matter']) if t['matter'] else ''}", "",
                  "| regime | without | with | change | z |", "|---|---|---|---|---|"]
        for feat, c in t["features"].items():
            if c["mean"] is None or c["own_mean"] is None:
                continue
            own, this, z = compared_cells(c, 2)
            ch = "-" if c["change_rel"] is None else f"{c['change_rel']:+.1%}" + (" !" if c["matters"] else "")
            lines.append(f"| {feat} | {own} | {this} | {ch} | {z} |")
        lines.append("")
    first, top = summary["first_speed_that_differs"], max(float(f) for f in summary["by_speed"])
    lines.append(f"Without the change no regime differs beyond seed scatter at any speed run, up to {top:g} x the plate speed."
                 if first is None else f"The slowest speed at which some regime differs: {first:g} x the plate speed.")
    big = summary["first_speed_that_matters"]
    lines.append(f"No regime changes by {summary['tolerance_rel']:.0%} or more beyond seed scatter at any speed run: "
                 "leaving the change out is justified there." if big is None else
                 f"From {big:g} x the plate speed on, some regime changes by {summary['tolerance_rel']:.0%} or more beyond "
                 "seed scatter: leaving the change out is not justified there.")
    return "\n".join(lines) + "\n"
