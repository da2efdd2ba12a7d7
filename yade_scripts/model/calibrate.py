"""Virtual uniaxial compression test of a disk assembly: measured E and nu against the targets.

Bottom row held vertically (one disk also horizontally), top row pushed down at constant speed to a
small strain, then held until the assembly is at rest. E and nu come from the top force and an
affine fit of the interior disks' displacements (free of boundary rows)."""
import sys

import numpy as np

from materials import mechanisms, params, schema
from materials.seeds import stream
from materials.errors import ConfigError
from materials.schema import integer, number
from yade_scripts.model import yadeenv
from yade_scripts.geometry import disordered_lattice
from yade_scripts.model.scene import Assembly

yade = yadeenv.load()
from yade import O  # noqa: E402


def lattice_box(x_min, y_min, width, height, radius, margin=0.2):
    """Interior box holding whole lattice periods, its edges between link midpoints.

    Link midpoints sit on a grid of R/2 in x and sqrt(3)R/2 in y; a box of whole periods (2R by
    2 sqrt(3) R) offset by a quarter grid step counts every link exactly once per period, so the
    mean stress carries no edge-counting error."""
    gx, gy = radius / 2.0, np.sqrt(3.0) * radius / 2.0
    x_a = x_min + gx / 2.0 + np.round(margin * width / gx) * gx
    y_a = y_min + gy / 2.0 + np.round(margin * height / gy) * gy
    nx = max(1, int(np.round((1 - 2 * margin) * width / (2 * radius))))
    ny = max(1, int(np.round((1 - 2 * margin) * height / (2 * np.sqrt(3.0) * radius))))
    return (x_a, x_a + nx * 2 * radius, y_a, y_a + ny * 2 * np.sqrt(3.0) * radius)


def interior_stress(box, thickness):
    """Love-Weber mean stress (Pa, tension > 0) of the links whose midpoint lies in box."""
    s = np.zeros((2, 2))
    for i in O.interactions:
        p1, p2 = O.bodies[i.id1].state.pos, O.bodies[i.id2].state.pos
        mx, my = 0.5 * (p1[0] + p2[0]), 0.5 * (p1[1] + p2[1])
        if not (box[0] < mx < box[1] and box[2] < my < box[3]):
            continue
        f = i.phys.normalForce + i.phys.shearForce   # force on body 2
        l = p2 - p1
        s += np.array([[-f[0] * l[0], -f[0] * l[1]], [-f[1] * l[0], -f[1] * l[1]]])
    return s / ((box[1] - box[0]) * (box[3] - box[2]) * thickness)


def uniaxial_test(mat, radius, thickness, n_cols=24, n_rows=24, strain=1e-4, assembly="hex",
                  load_steps=3000, settle_steps=6000, damping=0.6, factors=None):
    lp = params.link_params(mat, radius, thickness, assembly, factors)
    width, height = 2 * radius * n_cols, radius * (2 + np.sqrt(3) * (n_rows - 1))
    xy, radii = disordered_lattice(width, height, radius, params.assembly_disorder(assembly),
                                   np.random.default_rng(1))   # the packing the stored calibration was fitted on
    # strong links: the elastic test must not crack
    circles = (mechanisms.aggregate_circles(width, height, mat.aggregates, stream(1, "aggregates"))
               if mat.aggregates else np.zeros((0, 3)))

    def setup(links):   # strong links (the elastic test must not crack); a meso-structure's stiffness
        out = {"strength": [1e6] * len(links)}
        if mat.aggregates:
            out["stiffness"] = mechanisms.class_factors(mechanisms.link_classes(xy, links, circles), mat.aggregates)[0]
        return out
    a = Assembly(xy, radius, lp, link_setup=setup, damping=damping, sweep_interval=10 ** 6, radii=radii)
    y = a.xy[:, 1]
    bottom = np.where(y < y.min() + 0.5 * radius)[0]
    top = np.where(y > y.max() - 0.5 * radius)[0]
    for k in bottom:
        O.bodies[a.ids[k]].state.blockedDOFs = "yzXY"
    O.bodies[a.ids[bottom[0]]].state.blockedDOFs = "xyzXY"
    H = y.max() - y.min()
    v = strain * H / (load_steps * O.dt)
    for k in top:
        b = O.bodies[a.ids[k]]
        b.state.blockedDOFs = "yzXY"
        b.state.vel = (0, -v, 0)
    O.run(load_steps, True)
    for k in top:
        O.bodies[a.ids[k]].state.vel = (0, 0, 0)
    O.run(settle_steps, True)
    u = a.displacements()
    x0, y0 = a.xy[:, 0], a.xy[:, 1]
    box = lattice_box(x0.min(), y0.min(), width, H, radius)
    inner = (x0 > box[0]) & (x0 < box[1]) & (y0 > box[2]) & (y0 < box[3])
    sigma = -interior_stress(box, thickness)[1, 1]  # compression > 0
    A = np.column_stack([np.ones(inner.sum()), x0[inner], y0[inner]])
    gx = np.linalg.lstsq(A, u[inner, 0], rcond=None)[0]
    gy = np.linalg.lstsq(A, u[inner, 1], rcond=None)[0]
    eps_xx, eps_yy = gx[1], gy[2]
    return {"E_target": mat.E * params.MPA, "E_measured": sigma / -eps_yy, "nu_target": mat.nu,
            "nu_measured": -eps_xx / eps_yy, "disks": len(xy), "strain": -eps_yy, "assembly": assembly,
            "material_set": mat.name, "kinetic_energy": yade.utils.kineticEnergy(),
            "aggregate_fraction": aggregate_fraction_bounds(a, circles, box)}


def aggregate_fraction_bounds(a, circles, box):
    """(surely stiff, possibly stiff) share of the material in the box. The lattice's material
    is its link triangles (equal areas); a triangle of three aggregate links is the stiff phase,
    one without any the soft, a mixed one lies between (its stiffness rises with its links'), so
    the composite's E lies between the bounds at these two fractions."""
    links = np.array(a.links, int).reshape(-1, 2)
    stiff = mechanisms.link_classes(a.xy, links, circles) == mechanisms.AGGREGATE
    kind = {tuple(sorted(ab)): s for ab, s in zip(links.tolist(), stiff)}
    nbrs = {}
    for i, j in links.tolist():
        nbrs.setdefault(i, set()).add(j)
        nbrs.setdefault(j, set()).add(i)
    n_all = n_sure = n_some = 0
    for i, j in links.tolist():
        for k in nbrs[i] & nbrs[j]:
            if k < max(i, j):   # each triangle once: counted from its edge of the two smallest ids
                continue
            c = (a.xy[i] + a.xy[j] + a.xy[k]) / 3.0
            if not (box[0] < c[0] < box[1] and box[2] < c[1] < box[3]):
                continue
            s = [kind[tuple(sorted(e))] for e in ((i, j), (j, k), (i, k))]
            n_all += 1
            n_sure += all(s)
            n_some += any(s)
    return (n_sure / n_all, n_some / n_all) if n_all else (0.0, 0.0)
