"""Virtual uniaxial compression test of a disk assembly: measured E and nu against the targets.

Bottom row held vertically (one disk also horizontally), top row pushed down at constant speed to a
small strain, then held until the assembly is at rest. E and nu come from the top force and an
affine fit of the interior disks' displacements (free of boundary rows)."""
import sys

import numpy as np

from materials import mechanisms, params, schema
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
    meso, circles = mechanisms.link_setup(mat, 0.0, 1, xy, width, height)   # a meso-structure's stiffness, seed 1

    def setup(links):   # strong links: the elastic test must not crack
        return {**meso(links), "strength": [1e6] * len(links)}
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


def fit_factors(assembly, spec):
    """Stiffness factors that make a packing hit E and nu: one test at factors 1, then the
    closed-form lattice relations solved for the measured offsets (the disorder is taken to scale
    E and shift nu), then a check run with the fitted factors."""
    mat = params.paper_set("0.6", "test")
    r0 = uniaxial_test(mat, spec["radius_m"], spec["thickness_m"], spec["n_cols"], spec["n_rows"], spec["strain"],
                       assembly, factors=(1.0, 1.0))
    kn0, ks0 = params.lattice.link_stiffness(mat.E * params.MPA, mat.nu, spec["thickness_m"])
    rho0 = ks0 / kn0
    g = lambda rho: (1 + rho) / (3 + rho)                     # E = 2 sqrt(3) kn g(rho) / t  # noqa: E731
    nu_shift = r0["nu_measured"] - (1 - rho0) / (3 + rho0)
    nu_want = mat.nu - nu_shift
    rho1 = (1 - 3 * nu_want) / (1 + nu_want)
    fkn = (r0["E_target"] / r0["E_measured"]) * g(rho0) / g(rho1)
    fks = fkn * rho1 / rho0
    r1 = uniaxial_test(mat, spec["radius_m"], spec["thickness_m"], spec["n_cols"], spec["n_rows"], spec["strain"],
                       assembly, factors=(fkn, fks))
    return {"kn_factor": fkn, "ks_factor": fks, "first": r0, "check": r1}


CONFIG_SCHEMA = {"radius_m": number(0.0, 0.1, lo_open=True), "thickness_m": number(0.0, 1.0, lo_open=True),
                 "n_cols": integer(6, 200), "n_rows": integer(6, 200), "strain": number(0.0, 0.01, lo_open=True),
                 "E_tolerance_pct": number(0.0, 100.0, lo_open=True), "nu_tolerance": number(0.0, 1.0, lo_open=True)}


def main(argv=None):
    """make calibrate: every paper set's E and nu measured for every stored assembly type;
    --fit ASSEMBLY fits the stiffness factors of a packing instead."""
    import argparse
    import json
    from postprocess.results_io import results_root, write_result
    ap = argparse.ArgumentParser(prog="python3 -m yade_scripts.model.calibrate",
                                 description="Virtual uniaxial compression: E and nu of the disk assembly against "
                                             "their targets (configs/calibration.json).")
    ap.add_argument("--fit", metavar="ASSEMBLY", help="fit the stiffness factors of a packing, e.g. disordered-0.1")
    args = ap.parse_args(argv)
    rc = yadeenv.working_folder(results_root() / "materials", "yade_scripts.model.calibrate", ["--fit", args.fit] if args.fit else [])
    if rc is not None:
        return rc
    try:
        spec = schema.load(params.ROOT_CONFIGS / "calibration.json", CONFIG_SCHEMA)
        if args.fit:
            params.assembly_disorder(args.fit)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.fit:
        r = fit_factors(args.fit, spec)
        write_result(results_root() / "materials" / f"calibration-fit-{args.fit}.json", r)
        print(json.dumps({"kn_factor": r["kn_factor"], "ks_factor": r["ks_factor"],
                          "E_error_pct_first": 100 * (r["first"]["E_measured"] / r["first"]["E_target"] - 1),
                          "nu_first": r["first"]["nu_measured"],
                          "E_error_pct_check": 100 * (r["check"]["E_measured"] / r["check"]["E_target"] - 1),
                          "nu_check": r["check"]["nu_measured"]}))
        return 0
    factors = schema.load(params.CALIBRATION_FILE, params.CALIBRATION_SCHEMA)["assemblies"]
    rows = []
    for assembly in factors:
        for wc in params.WC_VALUES:
            mat = params.paper_set(wc, "test")
            r = uniaxial_test(mat, spec["radius_m"], spec["thickness_m"], spec["n_cols"], spec["n_rows"],
                              spec["strain"], assembly)
            r["E_error_pct"] = 100 * (r["E_measured"] / r["E_target"] - 1)
            r["nu_error"] = r["nu_measured"] - r["nu_target"]
            r["within_bounds"] = bool(abs(r["E_error_pct"]) <= spec["E_tolerance_pct"] and \
                abs(r["nu_error"]) <= spec["nu_tolerance"])
            rows.append(r)
            print(f"calibrate {assembly} w/c={wc}: E {r['E_measured'] / 1e9:.3f} GPa (target "
                  f"{r['E_target'] / 1e9:.3f}, {r['E_error_pct']:+.2f}%), nu {r['nu_measured']:.4f} "
                  f"(target {r['nu_target']:.2f})", flush=True)
    write_result(results_root() / "materials" / "calibration.json", {"spec": spec, "cases": rows})
    print(f"wrote {results_root() / 'materials' / 'calibration.json'}")
    return 0 if all(r["within_bounds"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
