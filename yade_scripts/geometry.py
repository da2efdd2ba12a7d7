"""Disk positions of a triangular (hexagonal) packing, regular or disordered: pure numpy (no YADE)."""
import numpy as np


def hex_lattice(width, height, radius, origin=(0.0, 0.0)):
    """Centres of touching equal disks in horizontal rows filling [0,width] x [0,height]."""
    dx, dy = 2.0 * radius, np.sqrt(3.0) * radius
    rows = int(np.floor((height - 2.0 * radius) / dy)) + 1
    pts = []
    for j in range(rows):
        shift = radius if j % 2 else 0.0
        cols = int(np.floor((width - 2.0 * radius - shift) / dx + 1e-9)) + 1
        y = radius + j * dy
        for i in range(cols):
            pts.append((radius + shift + i * dx, y))
    return np.asarray(pts) + np.asarray(origin)


def disordered_lattice(width, height, radius, disorder, rng):
    """The hex lattice with physical disorder d: each centre moved by up to d R in a random
    direction and each radius drawn uniformly in [R (1 - 2d), R (1 - d)], so no two disks overlap
    (neighbours stay >= 2 R (1 - d) apart). d = 0 gives the regular lattice of touching disks."""
    xy = hex_lattice(width, height, radius)
    radii = np.full(len(xy), float(radius))
    if disorder <= 0:
        return xy, radii
    r = disorder * radius * np.sqrt(rng.random(len(xy)))
    a = 2 * np.pi * rng.random(len(xy))
    xy = xy + np.column_stack([r * np.cos(a), r * np.sin(a)])
    radii = radius * (1 - disorder - disorder * rng.random(len(xy)))
    return xy, radii


def column_bars(xy, radius, fractions, span):
    """Index pairs along straight vertical bars, one per fraction of the block's width. A vertical
    line meets disk centres in every other row of the lattice, so a bar runs through the rows of the
    bottom row's parity, from the bottom row to the highest such row, an anchor every `span` rows
    (rounded up to even); the first and last anchor of each bar are its ends."""
    pitch = np.sqrt(3.0) * radius
    x, y = xy[:, 0], xy[:, 1]
    row = np.round((y - y.min()) / pitch).astype(int)   # a disordered packing moves disks < pitch / 2
    last = int(row.max()) // 2 * 2
    step = 2 * int(np.ceil(span / 2))
    pairs = []
    for frac in fractions:
        line = x.min() + frac * (x.max() - x.min())
        column = x[row == 0][np.argmin(np.abs(x[row == 0] - line))]   # the bottom row's disk nearest the line
        rows = sorted(set(range(0, last + 1, step)) | {last})
        anchors = [int(np.flatnonzero(row == r)[np.argmin(np.abs(x[row == r] - column))]) for r in rows]
        pairs += list(zip(anchors[:-1], anchors[1:]))
    return pairs


def near_pairs(xy, radii, interaction_range):
    """Index pairs (i<j) whose centre distance <= range * (Ri + Rj): the pore links."""
    from scipy.spatial import cKDTree
    tree = cKDTree(xy)
    rmax = float(np.max(radii))
    pairs = tree.query_pairs(2.0 * rmax * interaction_range * (1 + 1e-9), output_type="ndarray")
    if len(pairs) == 0:
        return pairs.reshape(0, 2)
    d = np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1)
    keep = d <= interaction_range * (radii[pairs[:, 0]] + radii[pairs[:, 1]]) * (1 + 1e-9)
    return pairs[keep]
