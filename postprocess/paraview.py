"""ParaView files of the disks, links and cracks (pure numpy + meshio; a case writes all three at
the same steps, the last one included, when its loading config sets vtk_interval):
disks-<step>.vtu the disks as points with radius (m) and displacement (m, from the bonded state);
links-<step>.vtu holds every pore link and steel bar
as a line between its disks' centres with cell data Fn, Fs (N), state (0 intact, 1 cracked,
2 separated), mode (index into MODES of the link's latest event, -1 none) and link_class
(0 concrete, 1 steel); cracks-<step>.vtu the events so far as points with mode and step;
disks.pvd, links.pvd and cracks.pvd the time series, which ParaView opens (meshio reads each .vtu,
not the .pvd collections). meshio writes the VTK XML: a kept library beats a hand-written writer."""
from pathlib import Path

import meshio
import numpy as np

from materials.table1 import ALL_MODES

MODES = list(ALL_MODES)


def _points(xy):
    return np.column_stack([xy, np.zeros(len(xy))])


def write_disks(folder, snap):
    """One .vtu of the disks at snap['step']: centres, radius and displacement as point data."""
    xy = np.asarray(snap["xy"], float)
    u = _points(xy - np.asarray(snap["xy0"], float))
    p = Path(folder) / f"disks-{int(snap['step'])}.vtu"
    meshio.write(p, meshio.Mesh(_points(xy), [("vertex", np.arange(len(xy)).reshape(-1, 1))],
                                point_data={"radius": np.asarray(snap["radii"], float), "displacement": u}))
    return p


SERIES = ("disks", "links", "cracks")   # one .pvd each


def write_series(folder, snap, time, events, steel, series):
    """The disks and links at this step, and the cracks once there is one (meshio cannot read an
    empty mesh back), appended to `series` ([(time, {name: file})]); the .pvd files rewritten."""
    files = {"disks": write_disks(folder, snap), "links": write_links(folder, snap, events, steel)}
    if events:
        files["cracks"] = write_cracks(folder, int(snap["step"]), events)
    series.append((time, files))
    for name in SERIES:
        write_pvd(Path(folder) / f"{name}.pvd", [(t, f[name]) for t, f in series if name in f])
    return series


def write_links(folder, snap, events, steel=()):
    """One .vtu of the links at snap['step'] (snapshot arrays as in snapshots/*.npz); steel: (a, b, force > 0 tension)."""
    links = np.asarray(snap["links"], int).reshape(-1, 2)
    mode = np.full(len(links), -1)
    index = {tuple(ab): k for k, ab in enumerate(map(tuple, links))}
    for e in events:
        k = index.get((min(e["id1"], e["id2"]), max(e["id1"], e["id2"])))
        if k is not None:
            mode[k] = MODES.index(e["mode"])
    st = np.array([(a, b) for a, b, _ in steel], int).reshape(-1, 2)
    cells = np.vstack([links, st])
    n_s = len(st)
    data = {"Fn": np.concatenate([snap["Fn"], [-f for _, _, f in steel]]),
            "Fs": np.concatenate([snap["Fs"], np.zeros(n_s)]),
            "state": np.concatenate([snap["state"], np.zeros(n_s, int)]).astype(int),
            "mode": np.concatenate([mode, np.full(n_s, -1)]).astype(int),
            "link_class": np.concatenate([np.zeros(len(links), int), np.ones(n_s, int)])}
    p = Path(folder) / f"links-{int(snap['step'])}.vtu"
    meshio.write(p, meshio.Mesh(_points(snap["xy"]), [("line", cells)], cell_data={k: [v] for k, v in data.items()}))
    return p


def write_cracks(folder, step, events):
    """One .vtu of the events up to `step` as points (position, mode, step)."""
    ev = [e for e in events if e["step"] <= step]
    xy = np.array([[e["x"], e["y"]] for e in ev]).reshape(-1, 2)
    cells = [("vertex", np.arange(len(ev)).reshape(-1, 1))] if ev else [("vertex", np.zeros((0, 1), int))]
    data = {"mode": [np.array([MODES.index(e["mode"]) for e in ev], int)],
            "step": [np.array([e["step"] for e in ev], int)]}
    p = Path(folder) / f"cracks-{int(step)}.vtu"
    meshio.write(p, meshio.Mesh(_points(xy), cells, cell_data=data))
    return p


def write_pvd(path, entries):
    """A ParaView time series: entries of (time in s, file name beside it)."""
    rows = "\n".join(f'    <DataSet timestep="{t:.9g}" group="" part="0" file="{Path(f).name}"/>' for t, f in entries)
    Path(path).write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                          f"{rows}\n  </Collection>\n</VTKFile>\n")
