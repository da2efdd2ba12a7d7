"""Friction at the loading and support plates: the disks a plate bears on may slide along it.

By default (plate_friction null) those disks are held in x by the plate, a glued plate. With a
friction coefficient mu_p each of them is free in x, and every step (between the interaction
loop and the integrator) the plate gives it the horizontal force that keeps it still, if that is
at most mu_p N, or mu_p N against the slip otherwise; N is the disk's push on the plate (the
normal direction stays held: the plate moves the disk, or holds it, in y)."""
import math

from yade_scripts.model import yadeenv

yade = yadeenv.load()
from yade import O, Vector3  # noqa: E402


class PlateFriction:
    def __init__(self, body_ids, side, mu):
        """side: +1 for a plate above its disks (they push up on it), -1 for one below."""
        self.ids, self.side, self.mu = [int(i) for i in body_ids], float(side), float(mu)
        for i in self.ids:
            O.bodies[i].state.blockedDOFs = "yzXYZ"   # free along the plate only
        self.force = {i: 0.0 for i in self.ids}     # the plate's horizontal force on each disk, this step
        self.sliding = 0                            # disks that slid this step

    def step(self):
        dt, mu, slid = O.dt, self.mu, 0
        for i in self.ids:
            f = O.forces.f(i)
            s = O.bodies[i].state
            hold = -f[0] - s.mass * s.vel[0] / dt       # what stops the disk within this step
            cap = mu * max(self.side * f[1], 0.0)
            fx = hold if abs(hold) <= cap else math.copysign(cap, hold)
            slid += abs(hold) > cap
            O.forces.addF(i, Vector3(fx, 0.0, 0.0))
            self.force[i] = fx
        self.sliding = slid
