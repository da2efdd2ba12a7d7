"""Voigt-Kelvin dashpots on the pore links (the paper's Section 2: each link is springs and
dashpots in parallel): a normal and a shear dashpot per link, F = c v with v the relative velocity
of the two disks at the contact point along the link's current normal and tangent, and
c = 2 zeta sqrt(m1 m2 / (m1 + m2) k) for the link's kn or ks (zeta: the damping ratio of the link's
two-disk mode). A dashpot acts while its link is intact, and while it is cracked and closed (a
contact: length at most its initial one); an open or separated link carries none. Table 1 judges
the springs' forces only: a dashpot never breaks a link. Having every link's length each step, the
pass also ends each cracked link at the step it passes L_ut (the law alone tests only those its
last pass found near it: a crack that the dashpots held closed can open fast once they let go).

One vectorised pass per step, run by the law between the interaction loop and the integrator:
every disk's position, velocity and spin read once, the link terms in numpy, one force and one
torque added per disk. The forces are from the velocities the integrator left (half a step
behind, as every explicit viscous law)."""
import numpy as np

from yade_scripts.model import yadeenv

yade = yadeenv.load()
from yade import O  # noqa: E402

from materials.table1 import CRACKED, INTACT  # noqa: E402


class Dashpots:
    """The dashpots of one assembly's links; `dissipated` sums their work (J) over the steps run."""

    def __init__(self, law, ids, a, b, radius_a, radius_b, cn, cs, L0, L_ut):
        self.law, self.ids = law, ids
        self.a, self.b, self.radius_a, self.radius_b = a, b, radius_a, radius_b
        self.cn, self.cs, self.L0, self.L_ut = cn, cs, L0, L_ut
        self.states = None
        self.dissipated = 0.0
        self.last_fn = self.last_fs = None   # this step's forces per link (make check-law records them)
        self.events_seen, self.intact, self.cracked = -1, None, None

    @classmethod
    def of(cls, law, ids, ratio):
        """The dashpots of Table1Law `law` over the disks `ids` (body ids), damping ratio `ratio`."""
        pos = {i: k for k, i in enumerate(ids)}
        a = np.array([pos[p] for p, _ in law.links], int)
        b = np.array([pos[q] for _, q in law.links], int)
        mass = np.array([O.bodies[i].state.mass for i in ids])
        radius = np.array([O.bodies[i].shape.radius for i in ids])
        m_eff = mass[a] * mass[b] / (mass[a] + mass[b])
        cn = 2.0 * ratio * np.sqrt(m_eff * np.asarray(law.kn))
        cs = 2.0 * ratio * np.sqrt(m_eff * np.asarray(law.ks))
        return cls(law, list(ids), a, b, radius[a], radius[b], cn, cs, np.asarray(law.L0), np.asarray(law.L_ut))

    def step(self):
        if self.states is None:   # the bodies' states, looked up once
            self.states = [O.bodies[i].state for i in self.ids]
        self.refresh()
        x = np.array([(s.pos[0], s.pos[1], s.vel[0], s.vel[1], s.angVel[2]) for s in self.states])
        a, b = self.a, self.b
        d = x[b, :2] - x[a, :2]
        L = np.hypot(d[:, 0], d[:, 1])
        beyond = np.flatnonzero(self.cracked & (L > self.L_ut))
        if len(beyond):
            for k in beyond.tolist():
                self.law.separate_if_beyond(k, O.iter)
            self.refresh()
        n = d / L[:, None]
        t = np.column_stack([-n[:, 1], n[:, 0]])
        dv = x[b, 2:4] - x[a, 2:4]
        vn = np.einsum("ij,ij->i", dv, n)
        vt = np.einsum("ij,ij->i", dv, t) - x[a, 4] * self.radius_a - x[b, 4] * self.radius_b
        on = self.intact | (self.cracked & (L <= self.L0))
        fn, fs = np.where(on, self.cn * vn, 0.0), np.where(on, self.cs * vt, 0.0)
        self.last_fn, self.last_fs = fn, fs
        self.dissipated += float(np.sum(fn * vn + fs * vt)) * O.dt
        f = fn[:, None] * n + fs[:, None] * t   # on disk a; its opposite on disk b
        nb = len(self.ids)
        fx = np.bincount(a, f[:, 0], nb) - np.bincount(b, f[:, 0], nb)
        fy = np.bincount(a, f[:, 1], nb) - np.bincount(b, f[:, 1], nb)
        tz = np.bincount(a, fs * self.radius_a, nb) + np.bincount(b, fs * self.radius_b, nb)
        addF, addT = O.forces.addF, O.forces.addT
        for i, fxi, fyi, tzi in zip(self.ids, fx.tolist(), fy.tolist(), tz.tolist()):
            addF(i, (fxi, fyi, 0.0))   # a tuple: minieigen converts it, 2.6x faster than building a Vector3
            addT(i, (0.0, 0.0, tzi))

    def refresh(self):
        """The intact and cracked masks, read again when the law has logged events (states change only then)."""
        if len(self.law.events) != self.events_seen:
            state = np.asarray(self.law.state)
            self.intact, self.cracked = state == INTACT, state == CRACKED
            self.L_ut = np.asarray(self.law.L_ut)   # a bridging crack's moves with it
            self.events_seen = len(self.law.events)
