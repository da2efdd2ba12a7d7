"""Run one case of the one-plane shear test in YADE and write its result folder.

Usage: /usr/bin/python3 -m yade_scripts.model.shear_test CASE.json OUT_DIR
CASE.json is a fully resolved case (see yade_scripts/cases.py). OUT_DIR receives run.json,
history.csv (appended while running), events.csv and snapshots/*.npz."""
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from materials import mechanisms, numerics, params
from materials.seeds import stream
from materials.table1 import ALL_MODES, CONCRETE_MODES
from postprocess.results_io import git_commit
from yade_scripts.model import yadeenv
from yade_scripts.loading import validate_loading
from yade_scripts.model.energy import EnergyLedger
from yade_scripts.model.law import EVENT_FIELDS, SteelLink, in_plane_forces
from yade_scripts.model.plates import PlateFriction
from yade_scripts.model.scene import Assembly
from yade_scripts.specimen import MM, SpecimenGeometry, load_specimen

yade = yadeenv.load()
from yade import O, Vector3, utils  # noqa: E402

HISTORY_FIELDS = ["step", "time", "load", "displacement", "tau", "plate_velocity", "eps_0", "eps_45", "eps_90", "gamma",
                  "kinetic_energy", "elastic_energy", "intact_links"] + [f"n_{m}" for m in ALL_MODES]


def spring_energy(p, nf, sf):
    """Elastic energy of one interaction's normal and shear springs, from its forces nf, sf."""
    return 0.5 * (nf.squaredNorm() / p.kn + (sf.squaredNorm() / p.ks if p.ks > 0 else 0))


def steel_values(case):
    """The bars' E, yield strength (N/mm2), ultimate strain and diameter (mm): materials/assumed.json's,
    unless the case's `steel` replaces some (check-law's bar run does, to take its bars through both rows)."""
    return {**{k: v["value"] for k, v in params.assumed_facts()["steel"].items()}, **case.get("steel", {})}


def steel_links(pairs, xy, case, stiffness_factor):
    """(a, b, L0, k, f_yield, strain_ult) of each bar segment joining disks a and b: a bar of the
    case's steel (steel_values), its axial stiffness E A / L0 times stiffness_factor."""
    s = steel_values(case)
    As = math.pi * (s["bar_diameter"] * MM) ** 2 / 4
    fy = s["yield_strength"] * params.MPA * As
    out = []
    for a, b in pairs:
        L0 = float(np.linalg.norm(xy[b] - xy[a]))
        out.append((a, b, L0, s["E"] * params.MPA * As / L0 * stiffness_factor, fy, s["ultimate_strain"]))
    return out


class ShearTest:
    def __init__(self, case, out_dir):
        self.case, self.out = case, Path(out_dir).resolve()
        self.ledger = None   # the energy balance's tally (loading energy_interval > 0)
        self.spec = load_specimen(case["specimen"], "case specimen")
        self.loading = validate_loading(case["loading"], "case loading")
        self.numerics = numerics.check(case["numerics"], "case numerics")
        self.mat = params.MaterialSet.from_dict(case["material"], "case material")
        self.geo = SpecimenGeometry(self.spec)
        t = self.spec.thickness * MM
        self.lp = params.link_params(self.mat, self.geo.radius, t, self.spec.assembly)
        self.steel = steel_links(self.geo.bars, self.geo.xy, case, self.spec.steel_stiffness_factor)
        self.v = self.loading["plate_velocity"] * MM
        self.a = None           # the Assembly, from build()
        self.peak, self.peak_step, self.peak_disp = 0.0, 0, 0.0
        self.peak_snap, self.peak_written = None, True   # the peak snapshot is kept in memory while the load rises
        self.first_crack_step, self.stop_reason, self.record_s = None, "max_steps", 0.0
        self.last = {"load": 0.0, "tau": 0.0}
        self.vtk_series, self.vtk_last = [], -10 ** 9   # ParaView files: [(time, {series: file})]

    def build(self):
        g, L = self.geo, self.loading
        setup, self.aggregates = mechanisms.link_setup(self.mat, self.spec.strength_cov, self.spec.seed, g.xy,
                                                       self.spec.width * MM, self.spec.height * MM)
        steel = [SteelLink(a, b, L0, k, fy, eu) for a, b, L0, k, fy, eu in self.steel]
        self.a = Assembly(g.xy, g.radius, self.lp, self.spec.interaction_range, setup,
                          self.numerics["sweep_interval"], L["damping"], L["dt_safety"], steel, radii=g.radii,
                          fracture_energy=self.mat.fracture_energy * 1e3,   # N/mm -> J/m2
                          numerics=self.numerics, dashpot_ratio=self.mat.dashpot_ratio)
        ids = self.a.ids
        if self.spec.rotation_locked_fraction > 0:   # rotational resistance, seeded
            rng = stream(self.spec.seed, "rotation_locks")
            for k in np.flatnonzero(rng.random(len(ids)) < self.spec.rotation_locked_fraction):
                O.bodies[ids[k]].state.blockedDOFs = "zXYZ"
        for k in g.support:
            O.bodies[ids[k]].state.blockedDOFs = "xyzXYZ"
        for k in g.load:
            O.bodies[ids[k]].state.blockedDOFs = "xyzXYZ"
        self.plates = []
        if self.spec.plate_friction is not None:   # the disks may slide along the plates
            self.plates = [PlateFriction([ids[k] for k in g.load], +1, self.spec.plate_friction),
                           PlateFriction([ids[k] for k in g.support], -1, self.spec.plate_friction)]
            self.a.law.boundary += [p.step for p in self.plates]
        t = self.spec.thickness * MM
        f_ps = self.spec.prestress * params.MPA * g.row_spacing * t   # per edge disk
        f_lat = self.spec.lateral_stress * params.MPA * g.row_spacing * t
        self.edge_forces = {}   # body id -> horizontal force (a disk can be in two groups)
        for groups, f in (((g.prestress_left, g.prestress_right), f_ps), ((g.lateral_left, g.lateral_right), f_lat)):
            for sign, group in zip((1.0, -1.0), groups):
                for k in group:
                    self.edge_forces[ids[k]] = self.edge_forces.get(ids[k], 0.0) + sign * f
        self.plate_velocity(0.0)
        self.gauges = g.gauge_points()
        self._link_index = {link: k for k, link in enumerate(self.a.links)}   # links from contacts, in snapshot()

    def plate_velocity(self, v):
        for k in self.geo.load:   # x is the plate's friction's (yade_scripts/model/plates.py) or held at 0
            st = O.bodies[self.a.ids[k]].state
            st.vel = Vector3(st.vel[0], -v, 0)

    def preload(self):
        """Ramp prestress and lateral stress up with the plates held, then let the specimen settle.

        Returns the plate reaction there (the load cell's zero) and what the preload did."""
        n = int(self.loading["preload_steps"])
        ramps = 20 if n >= 20 else max(n, 1)
        for j in range(1, ramps + 1):
            for body, f in self.edge_forces.items():
                O.forces.setPermF(body, Vector3(f * j / ramps, 0, 0))
            if n:
                O.run(max(n // ramps, 1), True)
        held, ratio = 0, float("nan")
        while n and held < n:
            O.run(max(n // ramps, 1), True)
            held += max(n // ramps, 1)
            e = self.elastic_energy()
            ratio = utils.kineticEnergy() / e if e > 0 else 0.0
            if ratio < self.loading["preload_ke_ratio"]:
                break
        return self.load_force(), {"preload_steps": O.iter, "preload_ke_ratio": ratio,
                                   "preload_events": len(self.a.law.events)}

    def start_loading(self):
        """Preload, then the plate at its velocity (check-law and the benchmark step from here themselves)."""
        P0, info = self.preload()
        self.plate_velocity(self.v)
        return P0, info

    # -- measurements ---------------------------------------------------------------------
    def load_force(self):
        return sum(O.forces.f(self.a.ids[k])[1] for k in self.geo.load)

    def gauge_strains(self):
        out = {}
        for name, (i, j, ang) in self.gauges.items():
            pi0, pj0 = self.geo.xy[i], self.geo.xy[j]
            bi, bj = O.bodies[self.a.ids[i]].state.pos, O.bodies[self.a.ids[j]].state.pos
            d0 = pj0 - pi0
            L0 = np.linalg.norm(d0)
            du = np.array([bj[0] - bi[0], bj[1] - bi[1]]) - d0
            out[name] = float(du @ (d0 / L0) / L0)
        out["gamma"] = 2 * out["eps_45"] - out["eps_0"] - out["eps_90"]
        return out

    def elastic_energy(self):
        e = 0.0
        for i in O.interactions:
            p = i.phys
            e += spring_energy(p, p.normalForce, p.shearForce)
        return e

    def forces_and_energy(self):
        """(Fn, Fs of every link (0 without a real interaction), the other real contacts as rows
        (id1, id2, Fn, Fs), the elastic energy): one pass over the interactions, since reading a
        YADE interaction from Python costs ~10 us and a full-size specimen has ~8000 of them."""
        fn, fs = np.zeros(len(self.a.links)), np.zeros(len(self.a.links))
        contacts, e = [], 0.0
        for i in O.interactions:
            p = i.phys
            nf, sf = p.normalForce, p.shearForce
            f, s = in_plane_forces(i.geom.normal, nf, sf)
            k = self._link_index.get((i.id1, i.id2) if i.id1 < i.id2 else (i.id2, i.id1))
            if k is None:
                contacts.append((i.id1, i.id2, f, s))
            else:
                fn[k], fs[k] = f, s
            e += spring_energy(p, nf, sf)
        return fn, fs, np.array(contacts, float).reshape(-1, 4), e

    def snapshot(self, stage_info, measured=None):
        """Positions, link forces and states, contacts now (in memory; write_snapshot saves it);
        measured: this step's forces_and_energy(), if already read."""
        fn, fs, contacts, _ = measured or self.forces_and_energy()
        return dict(xy0=self.geo.xy, xy=self.a.positions(), links=np.array(self.a.links), Fn=fn, Fs=fs,
                    state=np.array(self.a.law.state), contacts=contacts,
                    radius=self.geo.radius, radii=self.geo.radii, step=O.iter, **stage_info)

    def write_snapshot(self, name, snap):
        d = self.out / "snapshots"
        d.mkdir(exist_ok=True)
        tmp = d / f".{name}.tmp.npz"
        np.savez_compressed(tmp, **snap)
        tmp.replace(d / f"{name}.npz")

    def time_shares(self, wall, record_s):
        """Share of the case's wall time in each engine (YADE's timing), in the law's Python
        runners together, and in recording (history rows, snapshots)."""
        engines = {e.label or type(e).__name__: e.execTime * 1e-9 for e in O.engines}
        law = sum(t for name, t in engines.items() if name.startswith("table1"))
        return {"wall_s": wall, "law_python": law / wall, "recording": record_s / wall,
                "engines": {k: v / wall for k, v in engines.items()}}

    def write_energy(self):
        rows = self.ledger.rows + [self.ledger.balance()]
        with open(self.out / "energy.csv", "w", newline="") as f:
            w = csv.DictWriter(f, list(rows[-1]))
            w.writeheader()
            w.writerows(rows)

    def write_events(self):
        with open(self.out / "events.csv", "w", newline="") as f:
            w = csv.DictWriter(f, EVENT_FIELDS)
            w.writeheader()
            w.writerows(self.a.law.events)

    # -- the run: build, preload, load, finish ----------------------------------------------
    def run(self, progress=True):
        self.out.mkdir(parents=True, exist_ok=True)
        self.t0 = time.time()
        self.run_info = {"case": self.case, "yade_version": yadeenv.version(), "git_commit": git_commit(),
                         "completed": False, "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        (self.out / "run.json").write_text(json.dumps(self.run_info, indent=2))
        self.build()
        if self.loading.get("vtk_interval", 0):   # ParaView: disks, links and cracks at the same steps
            (self.out / "vtk").mkdir(exist_ok=True)
        O.timingEnabled = True   # per-engine wall time, for the law's share of the case (run.json: time_shares)
        self.P0, self.preload_info = self.preload()
        if self.loading.get("energy_interval", 0):   # from the start of loading: the edge forces are constant from here
            self.ledger = EnergyLedger.of(self, self.loading["energy_interval"])
            self.ledger.start()
        with open(self.out / "history.csv", "w", newline="") as hf:
            try:
                self.load(csv.DictWriter(hf, HISTORY_FIELDS), hf, progress)
            finally:   # an interrupted run keeps what it has measured (run.json stays completed = false)
                if not self.peak_written:
                    self.write_snapshot("peak", self.peak_snap)
                self.write_events()
                if self.ledger:
                    self.write_energy()
        return self.finish()

    def concrete_events(self, counts):
        return sum(counts[m] for m in CONCRETE_MODES)

    def load(self, hw, hf, progress):
        """Move the load plate: at fast_factor x the plate velocity until the first concrete crack
        (it keeps the peak and the crack sequence, not the initial stiffness), then at the plate velocity; a history
        row every history_interval steps (history_interval_cracking once cracking has begun);
        stop at stop_fraction of the peak or post_peak_travel past it (after cracking), or at
        max_displacement."""
        L = self.loading
        hw.writeheader()
        step0, v = O.iter, self.v * L.get("fast_factor", 1.0)
        self.plate_velocity(v)
        disp, cracking, last_print = 0.0, False, 0.0
        while O.iter - step0 < L["max_steps"]:
            n = int(L["history_interval"] if not cracking else
                    L.get("history_interval_post_peak", L.get("history_interval_cracking", L["history_interval"]))
                    if self.peak_written and self.peak > 0 else L.get("history_interval_cracking", L["history_interval"]))
            O.run(n, True)
            disp += v * n * O.dt
            t_rec = time.perf_counter()
            P = self.load_force() - self.P0  # the specimen pushes the plate up: > 0; zeroed after preload
            tau = P / self.geo.shear_plane_area
            counts = self.a.law.counts()
            rising = P > self.peak   # a new peak so far: its snapshot is kept, from the same pass as the energy
            measured = self.forces_and_energy() if rising else None
            hw.writerow({"step": O.iter, "time": O.time, "load": P, "displacement": disp, "tau": tau,
                         "plate_velocity": v, **self.gauge_strains(), "kinetic_energy": utils.kineticEnergy(),
                         "elastic_energy": measured[3] if rising else self.elastic_energy(),
                         "intact_links": sum(1 for s in self.a.law.state if s == 0),
                         **{f"n_{m}": counts[m] for m in ALL_MODES}})
            hf.flush()
            n_ev = sum(counts.values())
            if self.first_crack_step is None and n_ev > 0:
                self.write_snapshot("first_crack", self.snapshot({"load": P, "tau": tau}, measured))
                self.first_crack_step = O.iter
            if not cracking and self.concrete_events(counts) > 0:
                cracking, v = True, self.v
                self.plate_velocity(v)
            if rising:
                self.peak, self.peak_step, self.peak_disp = P, O.iter, disp
                self.peak_snap, self.peak_written = self.snapshot({"load": P, "tau": tau}, measured), False
            elif not self.peak_written:   # the load fell: that was the peak so far
                self.write_snapshot("peak", self.peak_snap)
                self.peak_written = True
            if L.get("vtk_interval", 0) and O.iter - self.vtk_last >= L["vtk_interval"]:
                self.write_vtk()
            self.record_s += time.perf_counter() - t_rec
            self.last = {"load": P, "tau": tau}
            if progress and time.time() - last_print > 5:
                last_print = time.time()
                print(f"  [{self.case['case_id']}] step {O.iter:7d} disp {disp / MM:.4f} mm  tau {tau / 1e6:6.3f} "
                      f"N/mm2  peak {self.peak / self.geo.shear_plane_area / 1e6:6.3f}  events {n_ev}  "
                      f"{time.time() - self.t0:5.0f} s", flush=True)
            # post-peak means fracture: a load drop before any crack is the plate's start-up transient
            if cracking and self.peak > 0 and O.iter > self.peak_step:
                if P < L["stop_fraction"] * self.peak:
                    self.stop_reason = "post_peak_fraction"
                    break
                if L.get("post_peak_travel", 0.0) > 0 and disp - self.peak_disp >= L["post_peak_travel"] * MM:
                    self.stop_reason = "post_peak_travel"
                    break
            if disp >= L["max_displacement"] * MM:
                self.stop_reason = "max_displacement"
                break

    def write_vtk(self):
        """Disks, links and cracks now, for ParaView (postprocess/paraview.py), and the time series so far."""
        from postprocess import paraview
        law = self.a.law
        steel = [(sl.a, sl.b, sl.last_force) for sl in law.steel if not sl.broken]
        paraview.write_series(self.out / "vtk", self.snapshot({}), O.time, law.events, steel, self.vtk_series)
        self.vtk_last = O.iter

    def finish(self):
        """The post-peak snapshot, the final ParaView files and the completed run.json."""
        self.write_snapshot("post_peak", self.snapshot(self.last))
        if self.loading.get("vtk_interval", 0) and self.vtk_last != O.iter:
            self.write_vtk()
        wall = time.time() - self.t0
        self.run_info.update({
            "completed": True, "wall_time_s": wall, "steps": O.iter, "dt": O.dt,
            "time_shares": self.time_shares(wall, self.record_s), "events_by_mode": self.a.law.counts(),
            "dt_critical": self.a.dt_crit, "disks": len(self.geo.xy), "links": len(self.a.links),
            "steel_links": len(self.steel), "stop_reason": self.stop_reason, **self.a.law.diagnostics(),
            "peak_load": self.peak, "peak_step": self.peak_step, "first_crack_step": self.first_crack_step,
            "load_zero": self.P0, **self.preload_info, "peak_tau": self.peak / self.geo.shear_plane_area,
            "shear_plane_area": self.geo.shear_plane_area, "load_x": self.geo.load_x,
            "support_x": self.geo.support_x, "link_params": self.lp.__dict__})
        (self.out / "run.json").write_text(json.dumps(self.run_info, indent=2, default=float))
        return self.run_info


def main(argv=None):
    from yade_scripts.cases import case_command
    return case_command(argv, "yade_scripts.model.shear_test", __doc__.split("\n\n")[0],
                        lambda case, out: ShearTest(case, out).run(),
                        lambda info: f"peak tau {info['peak_tau'] / 1e6:.3f} N/mm2")


if __name__ == "__main__":
    sys.exit(main())
