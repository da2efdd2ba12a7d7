"""An effect's signature: the regimes against its magnitude, from sensitivity runs paired seed by
seed with the baseline, read piecewise linearly between the magnitudes a specimen realizes."""
import numpy as np


def signature(u_points, means, sds=None, realized=None):
    """Features against magnitude through the sensitivity points (piecewise linear in u), with
    the seed-to-seed spread of the effect's own response (0 at the baseline) -> f(u) = (mean, sd).
    realized: per feature, how its specimen realizes u (inverse.runs.effects.Realized, or None):
    that feature is read linearly in the realized magnitude between the points, and the
    signature is laid on the knots where any of them steps."""
    u = np.asarray(u_points, float)
    m = np.asarray(means, float)
    sd = np.zeros_like(m) if sds is None else np.asarray(sds, float)
    if realized is not None and any(r is not None and r.knots for r in realized):
        u, m, sd = on_realized_knots(u, m, sd, realized)
    order = np.argsort(u)
    u, m, sd = u[order], m[order], sd[order]
    return lambda uu: (np.array([np.interp(uu, u, m[:, j]) for j in range(m.shape[1])]),
                       np.array([np.interp(uu, u, sd[:, j]) for j in range(sd.shape[1])]))


def mean_where_alike(x, *values):
    """Points realized alike (equal x) are one geometry measured more than once: x's distinct values,
    sorted, and each of `values` (one row per point) averaged over the points at each."""
    xs, inv = np.unique(np.asarray(x, float), return_inverse=True)
    n = np.bincount(inv)
    out = []
    for v in values:
        v = np.asarray(v, float)
        total = np.zeros((len(xs),) + v.shape[1:])
        np.add.at(total, inv, v)
        out.append(total / n.reshape((-1,) + (1,) * (v.ndim - 1)))
    return (xs, *out)


def on_realized_knots(u, m, sd, realized):
    """The points' values re-read at the union of the points and every feature's knots: feature j at
    v is its points' values interpolated at realized_j(v) over realized_j(points) (mean_where_alike)."""
    knots = np.union1d(u, np.clip([k for r in realized if r is not None for k in r.knots], 0.0, 1.0))
    cols_m, cols_sd = [], []
    for j, r in enumerate(realized):
        x, xk = (u, knots) if r is None else (np.asarray(r.at(u), float), np.asarray(r.at(knots), float))
        xs, mj, sdj = mean_where_alike(x, m[:, j], sd[:, j])
        cols_m.append(np.interp(xk, xs, mj))
        cols_sd.append(np.interp(xk, xs, sdj))
    return knots, np.column_stack(cols_m), np.column_stack(cols_sd)


def of_record(signatures, specimens=1):
    """The signatures as a record that is the mean of n specimens sees them: the effect's own seed
    spread (of one specimen's change) over sqrt(n), as the record's seed scatter is (scatter); the
    means are the same. Every rule and law below reads a record's signatures through this.
    specimens: one count, or one per feature."""
    if np.all(np.asarray(specimens) == 1):
        return signatures
    k = 1.0 / np.sqrt(np.asarray(specimens, float))

    def scaled(g):
        def at(u):
            m, sd = g(u)
            return m, sd * k
        return at
    return {e: scaled(g) for e, g in signatures.items()}
