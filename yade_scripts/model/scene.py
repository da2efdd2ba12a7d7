"""Build a 2D disk assembly in YADE: disks of thickness t, pore links, the Table 1 law, Newton."""
import math
import os

import numpy as np

from yade_scripts.model import yadeenv
from materials import lattice
from materials import numerics as numerics_file
from yade_scripts.geometry import near_pairs
from yade_scripts.model import law as table1
from yade_scripts.model.dashpots import Dashpots

yade = yadeenv.load()
from yade import O, Vector3, utils  # noqa: E402
from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,  # noqa: E402
                          NewtonIntegrator, PyRunner)

DT_SAFETY_DEFAULT = 0.8
CRACK_KEY = "defa"   # JCFpm's crack file is cracks_<key>.txt in the process's working folder


def critical_timestep(lp, links_per_disk=6, mass=None, stiffness_factor=1.0, regular=True, steel_stiffness=0.0):
    """Stable explicit step 2 / omega_max of the assembly's largest eigenfrequency.

    regular: the triangular lattice of equal disks, whose omega_max^2 is computed exactly from its
    Bloch waves (materials/lattice.py: max_frequency_squared); otherwise a Gershgorin bound (per
    disk, links_per_disk links of 4 (kn + ks) / m translational and 8 ks / m rotational). The
    stiffest link (stiffness_factor x lp's) bounds a heterogeneous lattice; steel links add at most
    4 k / m (two per disk, Weyl's inequality: the largest eigenvalue of a sum is at most the sum)."""
    m = mass or lp.disk_mass
    if regular:
        inertia = lp.disk_inertia * m / lp.disk_mass
        omega2 = stiffness_factor * lattice.max_frequency_squared(lp.kn, lp.ks, lp.L0 / 2.0, m, inertia)
    else:
        omega2 = stiffness_factor * links_per_disk * (4.0 * (lp.kn + lp.ks) + 8.0 * lp.ks) / m
    return 2.0 / math.sqrt(omega2 + 4.0 * steel_stiffness / m)


class Assembly:
    """A built scene: body ids, pore links and the Table 1 law object.

    link_setup: a function of the links ([n, 2] indices into xy) giving their per-link arrays
    (Table1Law's `setup`: strength and stiffness factors, pre-cracks); fracture_energy J/m2;
    dashpot_ratio: the links' Voigt-Kelvin dashpots as a damping ratio (0: none; dashpots.py)."""

    def __init__(self, xy, radius, lp, interaction_range=1.2, link_setup=None, sweep_interval=1,
                 damping=0.0, dt_safety=DT_SAFETY_DEFAULT, steel=None, radii=None, fracture_energy=0.0,
                 numerics=None, dashpot_ratio=0.0):
        if interaction_range < 1.0:
            raise ValueError(f"interaction_range must be >= 1 (got {interaction_range})")
        O.reset()
        self.xy = np.asarray(xy, float)
        self.radius, self.lp = float(radius), lp
        radii = np.full(len(self.xy), self.radius) if radii is None else np.asarray(radii, float)
        mat = O.materials.append(table1.concrete_material(lp))
        self.ids = []
        for (x, y), r in zip(self.xy, radii):
            b = utils.sphere((float(x), float(y), 0.0), float(r), material=mat)
            m = lp.disk_mass * (r / self.radius) ** 2   # a disk of thickness t and radius r
            b.state.mass = m
            b.state.inertia = Vector3(*(3 * [0.5 * m * r ** 2]))
            b.state.blockedDOFs = "zXY"   # 2D: in-plane motion and rotation about z only
            self.ids.append(O.bodies.append(b))
        # pore links join lattice neighbours: the range applies to the nominal spacing 2 R, so a
        # disordered packing (smaller, shifted disks) keeps the regular lattice's topology
        nominal = np.full(len(self.xy), self.radius)
        self.links = [tuple(int(self.ids[k]) for k in p) for p in near_pairs(self.xy, nominal, interaction_range)]
        reach = interaction_range * 2 * self.radius / (2 * radii.min())   # YADE's factor applies to R1 + R2
        ig2, ip2, law = table1.interaction_functors(reach)
        law.recordCracks, law.Key = True, CRACK_KEY   # writes cracks_<key>.txt in the working folder
        crack_file = f"cracks_{CRACK_KEY}.txt"
        if os.path.exists(crack_file):
            os.remove(crack_file)
        self.bo1 = Bo1_Sphere_Aabb(aabbEnlargeFactor=reach, label="bo1")
        self.ig2, self.law2 = ig2, law
        self.newton = NewtonIntegrator(damping=damping, gravity=(0, 0, 0), label="newton")
        O.engines = [ForceResetter(), InsertionSortCollider([self.bo1]), InteractionLoop([ig2], [ip2], [law]),
                     self.newton]
        setup = link_setup(np.array(self.links, int).reshape(-1, 2)) if link_setup else {}
        stiffest = float(np.max(setup["stiffness"])) if setup.get("stiffness") is not None and len(self.links) else 1.0
        self.dt_crit = critical_timestep(lp, mass=lp.disk_mass * float((radii.min() / self.radius) ** 2),
                                         stiffness_factor=stiffest, regular=bool(np.all(radii == self.radius)),
                                         steel_stiffness=max((s.k for s in steel or []), default=0.0))
        O.dt = dt_safety * self.dt_crit
        O.step()  # creates the links at their initial length: zero force
        if reach > interaction_range:   # the wider first-step reach also bonded some non-neighbours
            wanted = set(self.links)
            for i in list(O.interactions):
                if (min(i.id1, i.id2), max(i.id1, i.id2)) not in wanted:
                    O.interactions.erase(i.id1, i.id2)
        self.bo1.aabbEnlargeFactor = 1.0
        self.ig2.interactionDetectionFactor = 1.0
        self.law = table1.Table1Law(lp, self.links, law, crack_file, setup, sweep_interval, steel, fracture_energy,
                                    numerics=numerics if numerics is not None else numerics_file.load())
        self.dashpots = None
        if dashpot_ratio > 0.0:   # run by the law each step, after its own work, before the integrator
            self.dashpots = Dashpots.of(self.law, self.ids, dashpot_ratio)
            self.law.boundary.append(self.dashpots.step)
        table1.RUNNERS.clear()   # O.reset() above ended the previous assembly
        table1.RUNNERS.update(step=self.law.step, after=self.law.after_integration)
        # two per-step runners, before and after the integrator: a Python call costs ~10 us, the
        # law itself visits few links
        O.engines = O.engines[:3] + [PyRunner(command=table1.runner_command("step"), iterPeriod=1, label="table1"), self.newton,
                                     PyRunner(command=table1.runner_command("after"), iterPeriod=1, label="table1_after")]

    def positions(self):
        return np.array([[O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]] for i in self.ids])

    def displacements(self):
        return self.positions() - self.xy
