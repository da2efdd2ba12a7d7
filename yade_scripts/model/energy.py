"""Where the work done on a shear specimen goes, step by step: the energy balance of one run.

Work in (the load plate's push times its velocity, the edge forces of prestress and lateral stress
times their disks' travel) against what the specimen holds (kinetic energy, the springs' elastic
energy) and what it has lost: global damping (YADE's own tally), the link dashpots (their own
tally), friction in sliding contacts, cracks and the bars' plastic flow. Each term comes from its
own reading, so the balance can fail: a force the bodies felt that no spring holds, or a spring
energy that no work paid for, leaves a residual.

Losses in the springs are read from each interaction's trial state: the elastic force it would
carry had nothing slid or broken (Fn = kn D while bonded or closed, at the stiffness it had; Fs =
last step's Fs minus ks times this step's shear increment) against the force it carries. A normal
spring loses the difference of their energies (a bridging crack's bond softening onto its next
secant); a shear spring the plastic work of its slip at the force it kept; a link that cracks the
energy of the trial forces Table 1 judged less what it keeps. An intact link below its caps is
elastic, so only cracked links, contacts that are not links and links with an event this step
are read (the rest are skipped)."""
import math

from yade_scripts.model import yadeenv

yade = yadeenv.load()
from yade import O  # noqa: E402

from materials.table1 import INTACT, SEPARATED  # noqa: E402
from postprocess.energy_balance import TERMS  # noqa: E402


def spring_energy(fn, fs, kn, ks):
    """Elastic energy of a normal and a shear spring carrying fn and fs (a shear spring of ks = 0 holds none)."""
    return 0.5 * (fn * fn / kn + (fs * fs / ks if ks > 0 else 0.0))


def forces_along(i):
    """(D, Fn > 0 compression, Fs along t = (-ny, nx), shear increment along t) of one interaction now."""
    p, g = i.phys, i.geom
    n = g.normal
    return (g.penetrationDepth - p.initD, p.normalForce.dot(n), n.cross(p.shearForce)[2],
            g.shearInc[1] * n[0] - g.shearInc[0] * n[1])


class EnergyLedger:
    """The running tally of one run's energy terms (J), from the step `start` is called on."""

    def __init__(self, law, dashpots, springs, free_ids, load_ids, edge_forces, damping, sample_interval):
        """springs: a callable giving every interaction's elastic energy now (ShearTest.elastic_energy)."""
        self.law, self.dashpots, self.springs = law, dashpots, springs
        self.free_ids, self.load_ids, self.edge_forces = free_ids, load_ids, edge_forces
        self.damping, self.sample_interval = damping, sample_interval
        self.link_index = {ab: k for k, ab in enumerate(law.links)}
        self.tracked = {}      # interaction key -> (interaction, Fs, energy, kn at the last step; Fs None: cracked this step)
        self.real = 0          # real interactions at the last rescan: the count moves with a new contact or an erased link
        self.plastic = [s.plastic for s in law.steel]
        self.broken = [s.broken for s in law.steel]
        self.total = dict.fromkeys(TERMS, 0.0)
        self.blocked_damping = 0.0   # YADE's tally counts the moving plate's blocked disks too: taken off
        self.rows, self.start_state = [], None

    @classmethod
    def of(cls, test, sample_interval=500):
        """The ledger of a built ShearTest `test` whose preload has finished (the edge forces are constant from here)."""
        if test.plates:
            raise ValueError("the energy balance covers glued plates only (specimen plate_friction null): "
                             "a sliding plate's friction is work the ledger does not read")
        ids, g = test.a.ids, test.geo
        held = {ids[k] for k in list(g.load) + list(g.support)}
        return cls(test.a.law, test.a.dashpots, test.elastic_energy, [i for i in ids if i not in held], [ids[k] for k in g.load],
                   dict(test.edge_forces), float(test.a.newton.damping), int(sample_interval))

    # -- the state terms, read whole -------------------------------------------------------
    def kinetic(self):
        e = 0.0
        for i in self.free_ids:
            s = O.bodies[i].state
            v, w = s.vel, s.angVel
            e += 0.5 * (s.mass * v.squaredNorm() + s.inertia[2] * w[2] * w[2])
        return e

    def elastic(self):
        """Every interaction's springs and every unbroken bar."""
        return self.springs() + sum(0.5 * s.last_force ** 2 / s.k for s in self.law.steel if not s.broken)

    def plate_y(self):
        return O.bodies[self.load_ids[0]].state.pos[1] if self.load_ids else 0.0

    def edge_positions(self):
        return {i: O.bodies[i].state.pos[0] for i in self.edge_forces}

    def start(self):
        """Begin the tally here: energy tracking on (YADE's damping tally), the state terms read."""
        O.trackEnergy = True
        O.energy.clear()
        self.start_state = {"kinetic": self.kinetic(), "elastic": self.elastic(), "x": self.edge_positions(),
                            "dashpots": self.dashpots.dissipated if self.dashpots else 0.0, "step": O.iter,
                            "plate_y": self.plate_y()}
        self._rescan(initial=True)
        self.law.boundary.append(self.step)   # last: after the bars, plates and dashpots added their forces

    # -- every step, before the integrator --------------------------------------------------
    def step(self):
        dt = O.dt
        for i in self.load_ids:   # the plate disks move as prescribed: their push times their velocity
            f, v = O.forces.f(i), O.bodies[i].state.vel
            self.total["work_plate"] -= (f[0] * v[0] + f[1] * v[1]) * dt
            self.blocked_damping += self.damping * (abs(f[0] * v[0]) + abs(f[1] * v[1])) * dt
        if O.interactions.countReal() != self.real or self.law.events and self.law.events[-1]["step"] == O.iter:
            self._rescan()
        self._springs()
        self._steel()
        if (O.iter - self.start_state["step"]) % self.sample_interval == 0:
            self.rows.append(self.balance())

    def _rescan(self, initial=False):
        """Track every real interaction that can lose energy: all but the intact links. Found at the
        start: what it holds now; later, a fresh contact holds nothing, a link that just cracked what
        its trial forces held at the break."""
        state = self.law.state
        cracks_now = {(e["id1"], e["id2"]): e for e in reversed(self.law.events) if e["step"] == O.iter}
        seen, real = set(), 0
        for i in O.interactions:
            key = (i.id1, i.id2) if i.id1 < i.id2 else (i.id2, i.id1)
            k = self.link_index.get(key)
            real += 1
            if k is not None and state[k] == INTACT:
                continue
            seen.add(key)
            if key in self.tracked:
                continue
            if initial:
                _, fn, fs, _ = forces_along(i)
                self.tracked[key] = (i, fs, spring_energy(fn, fs, i.phys.kn, i.phys.ks), i.phys.kn)
            elif k is not None and state[k] != SEPARATED:
                self.tracked[key] = (i, None, self._held_at_crack(k, i, cracks_now.get(key)), None)
            else:
                self.tracked[key] = (i, 0.0, 0.0, i.phys.kn)
        for key in [key for key in self.tracked if key not in seen]:   # erased (a separation): what it held is lost
            self.total["cracks"] += self.tracked.pop(key)[2]
        self.real = real

    def _held_at_crack(self, k, i, event):
        """What link k held when it cracked this step: the energy of the trial forces Table 1 judged
        (a shear break's event has both; a tension cut-off's has Fn, and its shear spring keeps the
        last step's share of JCFpm's strainEnergy, the normal one's read from that step's length)."""
        kn, ks = self.law.kn[k], self.law.ks[k]
        if event is None:   # a crack without an event of its own this step (none expected): what it held
            return i.phys.strainEnergy
        if event["Fs"] is not None:
            return spring_energy(event["Fn"], event["Fs"], kn, ks)
        g = i.geom
        dv = O.bodies[i.id2].state.vel - O.bodies[i.id1].state.vel
        fn_last = kn * (g.penetrationDepth - i.phys.initD + dv.dot(g.normal) * O.dt)
        return max(i.phys.strainEnergy - 0.5 * fn_last ** 2 / kn, 0.0) + 0.5 * event["Fn"] ** 2 / kn

    def _springs(self):
        """Each tracked interaction's loss this step: the normal spring's from the energy of its trial
        force at the stiffness it had (a bridging crack's bond softens onto a new secant), the shear
        spring's as the plastic work of its slip at the force it kept."""
        for key, (i, fs_last, e_last, kn_last) in self.tracked.items():
            p = i.phys
            D, fn, fs, du = forces_along(i)
            e = spring_energy(fn, fs, p.kn, p.ks)
            if fs_last is None:    # a link that cracked this step
                self.total["cracks"] += e_last - e
            elif p.isCohesive or D >= 0.0:
                fn_trial = kn_last * D
                loss = 0.5 * (fn_trial * fn_trial / kn_last - fn * fn / p.kn)
                slip = abs(fs_last - p.ks * du) - abs(fs)
                if p.ks > 0.0 and slip > 0.0:
                    loss += abs(fs) * slip / p.ks
                self.total["cracks" if p.isCohesive else "friction"] += loss
            else:                  # it opened: it lets go of what it held
                self.total["friction"] += e_last - e
            self.tracked[key] = (i, fs, e, p.kn)

    def _steel(self):
        for j, s in enumerate(self.law.steel):
            if s.broken and not self.broken[j]:
                self.total["steel"] += 0.5 * s.last_force ** 2 / s.k
                self.broken[j] = True
            elif not s.broken:
                self.total["steel"] += abs(s.last_force) * abs(s.plastic - self.plastic[j])
                self.plastic[j] = s.plastic

    # -- the balance ------------------------------------------------------------------------
    def balance(self):
        """Every term since `start` (J) and the residual: work in less what is held and lost, over work in."""
        s0 = self.start_state
        row = {"step": O.iter, "plate_travel": s0["plate_y"] - self.plate_y(), **self.total}
        row["work_edges"] = sum(f * (O.bodies[i].state.pos[0] - s0["x"][i]) for i, f in self.edge_forces.items())
        row["kinetic"] = self.kinetic() - s0["kinetic"]
        row["elastic"] = self.elastic() - s0["elastic"]
        row["damping"] = O.energy["nonviscDamp"] - self.blocked_damping if "nonviscDamp" in O.energy.keys() else 0.0
        row["dashpots"] = (self.dashpots.dissipated - s0["dashpots"]) if self.dashpots else 0.0
        work = row["work_plate"] + row["work_edges"]
        out = sum(row[k] for k in TERMS[2:])
        row["residual"] = (work - out) / work if work > 0 else math.nan
        return row
