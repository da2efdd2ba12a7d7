"""Statistics of the resolution study: per radius and regime feature, seed mean and sd, and
whether it agrees with full size (the smallest radius) within one pooled seed sd. Pure numpy."""
import numpy as np

from postprocess.features import FEATURES


def feature_stats(rows, feature):
    v = np.array([r[feature] for r in rows], float)
    v = v[np.isfinite(v)]
    return {"mean": float(v.mean()) if len(v) else None, "sd": float(v.std(ddof=1)) if len(v) > 1 else None,
            "n": int(len(v))}


def agrees(st, full):
    """Seed means within one pooled seed sd (both sd zero: equal means only)."""
    if st["mean"] is None or full["mean"] is None:
        return False
    pooled = np.sqrt(0.5 * ((st["sd"] or 0.0) ** 2 + (full["sd"] or 0.0) ** 2))
    return bool(abs(st["mean"] - full["mean"]) <= pooled + 1e-12 * max(abs(full["mean"]), 1.0))


def summarize(rows, cfg):
    """rows: radius -> list of case feature dicts. The chosen radius is the coarsest one whose
    features all agree with full size, and whose every finer radius does as well."""
    full_r = min(rows)
    full = {f: feature_stats(rows[full_r], f) for f in FEATURES}
    table = {}
    for r in sorted(rows, reverse=True):
        st = {f: feature_stats(rows[r], f) for f in FEATURES}
        for f in FEATURES:
            st[f]["agrees"] = agrees(st[f], full[f])
        table[f"{r:g}"] = {"radius": r, "seeds": len(rows[r]), "features": st,
                           "disagree": [f for f in FEATURES if not st[f]["agrees"]]}
    chosen = full_r
    for r in sorted(rows):   # fine to coarse: stop at the first radius that disagrees
        if table[f"{r:g}"]["disagree"]:
            break
        chosen = r
    return {"material_set": cfg["material_set"], "seeds": cfg["seeds"], "full_radius": full_r,
            "chosen_radius": chosen, "rule": "coarsest radius whose every regime feature (and every finer "
            "radius') has its seed mean within one pooled seed sd of full size's", "radii": table}
