"""Where the gap lies: a record against the simulated baseline, regime by regime, in units of the
combined seed scatter and measurement noise (|z| < Z_GAP is no gap); pure numpy."""
import numpy as np

Z_GAP = 2.0            # |gap| / scatter below this: no gap
SD_FLOOR_REL = 0.01    # a feature's scatter is never below 1 % of its baseline size (features with no seed scatter)


def feature_matrix(rows, features):
    """Runs x features (NaN where a run lacks a feature)."""
    return np.array([[r.get(f, np.nan) for f in features] for r in rows], float)


def missing_as(values, reference):
    """values with each feature they lack (NaN) read as the reference's: the mean it is compared
    with, so that the missing feature carries no information."""
    return np.where(np.isnan(values), reference, values)


def mean_sd(rows, features):
    """Each feature's mean over the rows (runs) and its sample sd (0 for a single row), NaN skipped."""
    a = feature_matrix(rows, features)
    return np.nanmean(a, 0), (np.nanstd(a, 0, ddof=1) if len(a) > 1 else np.zeros(len(features)))


def pooled_sd(groups, features):
    """Seed scatter pooled over groups of runs that differ only by seed.

    Residuals about each group's mean (scaled by sqrt(n / (n - 1)) for the fitted mean), then
    the 90th percentile of their absolute values / 1.645: sigma for normal scatter, but a feature
    whose runs jump (between crack paths, a post-peak plateau or not) in more than one run in ten
    keeps those jumps in its scatter, where a median-based scale hid them."""
    res = [[] for _ in features]
    for rows in groups:
        a = feature_matrix(rows, features)
        if len(a) < 2:
            continue
        for j in range(len(features)):
            col = a[:, j][~np.isnan(a[:, j])]
            if len(col) >= 2:
                res[j].extend((col - col.mean()) * np.sqrt(len(col) / (len(col) - 1)))
    return np.array([np.quantile(np.abs(r), 0.9) / 1.645 if r else 0.0 for r in res])


def scatter(base_mean, sd, noise, specimens=1, model_runs=None):
    """A record's scatter about the model: the seed sd of one specimen, over sqrt(n) for a record
    that is the mean of n specimens, the error of the model's mean of model_runs seeds (left out if
    not given), and the record's measurement noise."""
    floor = SD_FLOOR_REL * np.maximum(np.abs(base_mean), 1e-9)
    share = 1.0 / specimens + (1.0 / model_runs if model_runs else 0.0)
    return np.sqrt(np.maximum(sd, floor) ** 2 * share + np.asarray(noise, float) ** 2)   # the floor is on one specimen's sd


def gap_table(exp_values, exp_noise, base_mean, sd, features, specimens=1, model_runs=None):
    rows = []
    s = scatter(base_mean, sd, [exp_noise.get(f, 0.0) for f in features], specimens, model_runs)
    for j, f in enumerate(features):
        x = exp_values[f]
        gap = x - base_mean[j]
        z = gap / s[j]
        rows.append({"feature": f, "experiment": x, "simulation": base_mean[j], "seed_sd": sd[j],
                     "noise": exp_noise.get(f, 0.0), "scatter": s[j], "gap": gap, "gap_pct": 100 * gap / base_mean[j] if base_mean[j] else np.nan,
                     "z": z, "verdict": "gap" if abs(z) >= Z_GAP else "no gap"})
    return rows


def combined_z(records):
    """Per feature measured in every record, Stouffer's z over the records (sum z / sqrt(n)):
    independent specimens that each sit inside scatter can together show a gap."""
    tables = [{g["feature"]: g["z"] for g in r["gap_table"]} for r in records]
    common = [f for f in tables[0] if all(f in t for t in tables)] if tables else []
    out = []
    for f in common:
        z = float(np.sum([t[f] for t in tables]) / np.sqrt(len(tables)))
        out.append({"feature": f, "z": z, "n": len(tables), "verdict": "gap" if abs(z) >= Z_GAP else "no gap"})
    return out
