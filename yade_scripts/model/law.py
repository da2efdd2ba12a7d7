"""The paper's Table 1 pore law, composed from YADE's JCFpm law and one Python engine.

How the composition works (JCFpm source read in pkg/dem/JointedCohesiveFrictionalPM.cpp):
  * JCFpm computes Fn = kn (pen - initD) (> 0 compression) and an incremental trial shear force,
    breaks a bonded link in pure tension when -Fn > FnMax (our tension cut-off T) and in shear when
    |Fs| > FsMax + tanFrictionAngle * Fn. With neverErase=True a broken link stays, carries no
    force while open and friction only (|Fs| <= tan * Fn) when closed: Table 1's after-failure rows.
  * Table 1's intact cap is C + mu max(Fn, 0). For tanFrictionAngle in {0, mu} JCFpm's cap
    C + tan Fn is never above it (tan = 0 in compression gives C, tan = mu in tension C - mu |Fn|),
    so JCFpm never misses a Table 1 shear break; it can only break early. Every shear break JCFpm
    reports is judged again by Table 1 with this step's Fn and trial shear force (rebuilt, see
    `trial_shear`) before the integrator moves the disks; a false break is undone: bond, forces on
    the link and on both disks restored.
  * The friction switch: every intact link starts on the tension row (tan = 0), which is exact in
    tension and can only break early in compression, where the undo finds it. A link that Table 1
    kept that way (compression, C < |Fs| <= C + mu Fn) is watched: after the integrator has moved
    the disks, its next Fn sign is computed from the new positions exactly as YADE's geometry will
    compute it, and its switch set to that row. It leaves the watch list (back to tan = 0) once
    |Fs| < `unwatch_fraction` C (materials/numerics.json). No pass over all intact links is needed.
  * Table 1 keeps a cracked link until its length passes L_ut; the engine erases it there.
  * At the step of a crack-slide JCFpm leaves Fs = C + tan Fn; Table 1 says Fs = mu Fn at once:
    the engine corrects that step's force.
  * Re-contact after separation (Table 1 is silent): a separated pair that touches again meets as
    a new frictional contact (Ip2's stiffness, friction mu, no cohesion): the crack faces are
    there, the bond is not.

Mechanisms concrete adds (materials/mechanisms.py; each off by default): per-link stiffness and
strength factors (meso-structure) and pre-cracked links (shrinkage) are set when the links are;
tension softening turns a tension cut-off into a bridging crack that JCFpm carries as a bond of
its own (see "tension softening" below): the engine visits a bridging crack only at the steps
JCFpm reports it, when it opens past its largest opening, closes, slides closed or opens again.

Steel links (the paper's double-pore reinforcement) join two disks of one bar row that lie
`bar_link_span` disk spacings apart, in parallel with the concrete links between them: elastic
to the yield force, then perfectly plastic, broken past the ultimate strain. They are few, so the
per-step Python engine applies them.
"""
import itertools
import math

from yade_scripts.model import yadeenv

yade = yadeenv.load()
from yade import O, Vector3  # noqa: E402
from yade.wrapper import (JCFpmMat, Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM,  # noqa: E402
                          Ip2_JCFpmMat_JCFpmMat_JCFpmPhys, Ig2_Sphere_Sphere_ScGeom)

from materials import mechanisms  # noqa: E402
from materials.table1 import (INTACT, CRACKED, SEPARATED, CRACK_SLIDE, CRACK_SEPARATION,  # noqa: E402
                              TENSION_CUTOFF, SEPARATION, STEEL_YIELD, STEEL_RUPTURE, ALL_MODES)

# Fn and Fs are the forces Table 1 judged at the step of the event (Fs: the trial shear force).
# A tension cut-off leaves Fs empty: JCFpm's tension branch returns before it computes that step's
# shear force, and the cut-off does not depend on it.
# A closed bridging crack's bond breaks in tension at any opening: a positive FnMax below every force
# (JCFpm only tests tension for FnMax > 0), whose FnMax / kn is far below any length in the model.
CLOSED_BRIDGE_FNMAX = 1e-200
# A crack record's point is its link's contact point as JCFpm printed it (every digit): within this
# share of L0 it is that link.
EXACT_MATCH = 1e-9
EVENT_FIELDS = ["step", "time", "id1", "id2", "x", "y", "Fn", "Fs", "opening", "link_class", "mode"]

# PyRunner commands are strings run in YADE's namespace: they reach the law through this table
# (one entry per built assembly), not through a global of __main__.
RUNNERS = {}


def runner_command(name):
    """The PyRunner command that calls RUNNERS[name]."""
    return f"__import__('yade_scripts.model.law').model.law.RUNNERS['{name}']()"


def concrete_material(lp, label="concrete"):
    """A JCFpm material whose Ip2 gives new (unbonded) contacts the link's kn, ks and mu.

    Ip2 sets kn = E R for equal radii and ks = kn * poisson; strengths only need to be > 0 so
    that links form at the first step; each link's FnMax and FsMax are set afterwards."""
    R = lp.L0 / 2.0
    return JCFpmMat(young=lp.kn / R, poisson=lp.ks / lp.kn, frictionAngle=math.atan(lp.mu),
                    residualFrictionAngle=math.atan(lp.mu), tensileStrength=1.0, cohesion=1.0,
                    density=1.0, label=label)


def interaction_functors(interaction_range):
    ig2 = Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=interaction_range, label="ig2")
    ip2 = Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1, label="ip2")
    # useStrainEnergy: JCFpm stores the link's energy of the previous step's forces, which lets the
    # engine rebuild the trial shear force of a break (Table1Law.trial_shear)
    law = Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM(neverErase=True, useStrainEnergy=True, label="jcfpm")
    return ig2, ip2, law


def real_interaction(a, b):
    """The real interaction of disks a and b, or None (YADE raises IndexError when there is none)."""
    try:
        i = O.interactions[a, b]
    except IndexError:
        return None
    return i if i is not None and i.isReal else None


def scalar_forces(i):
    """(Fn > 0 compression, Fs along the 2D tangent t = (-ny, nx)) of one interaction."""
    return in_plane_forces(i.geom.normal, i.phys.normalForce, i.phys.shearForce)


def in_plane_forces(n, nf, sf):
    """scalar_forces from the normal n and the force vectors: Fs = sf . t is (n x sf)_z, the same
    digits in two calls from Python instead of four (a full-size history row reads ~8000)."""
    return nf.dot(n), n.cross(sf)[2]


def tangent(n):
    """The 2D tangent t = (-ny, nx) in which shear forces are scalars."""
    return Vector3(-n[1], n[0], 0.0)


class Table1Law:
    """Each pore link's Table 1 state and the event log; `step` runs every step as a YADE PyRunner,
    between the interaction loop and the integrator."""

    def __init__(self, lp, links, law2, crack_file, setup=None, sweep_interval=1, steel=None, fracture_energy=0.0,
                 *, numerics):
        """Built after the first step created the links: sets each one's stiffness and strengths.

        numerics: the law's settings (materials/numerics.json). setup: per-link arrays 'strength'
        and 'stiffness' (factors on lp's T, C and kn, ks) and 'precracked' (bool), each optional;
        fracture_energy in J/m2 (0: brittle cut-off)."""
        self.lp, self.law2, self.crack_file = lp, law2, str(crack_file)
        self.links = [tuple(sorted(map(int, ab))) for ab in links]
        n = len(self.links)
        self.index = {ab: k for k, ab in enumerate(self.links)}
        setup = setup or {}
        per_link = {}
        for key, default in (("strength", 1.0), ("stiffness", 1.0), ("precracked", False)):
            v = setup.get(key)
            per_link[key] = [default] * n if v is None else list(v)
            if len(per_link[key]) != n:
                raise ValueError(f"{len(per_link[key])} {key} values for {n} links")
        self.T = [lp.T * float(fi) for fi in per_link["strength"]]
        self.C = [lp.C * float(fi) for fi in per_link["strength"]]
        self.kn = [lp.kn * float(fi) for fi in per_link["stiffness"]]
        self.ks = [lp.ks * float(fi) for fi in per_link["stiffness"]]
        self.mu = lp.mu
        self.state = [INTACT] * n
        self.tan = [0.0] * n          # each intact link's friction switch: mu (compression row) or 0 (tension row)
        self.L0, self.L_ut = self._apply_link_parameters()
        self.fracture_energy = float(fracture_energy)
        self.bridging = {}     # bridging crack -> [largest opening so far, interaction, w_c]
        self.bridges_ended = 0
        self.boundary = []     # per-step engines of the boundary, run after the law's own work
        self.sweep_interval = int(sweep_interval)
        # materials/numerics.json: the watch list's hysteresis, and how near L_ut a cracked link is tested every step
        self.unwatch_fraction = float(numerics["unwatch_fraction"])
        self.near_rate_factor, self.near_margin = float(numerics["near_rate_factor"]), float(numerics["near_margin"])
        self.steel = steel or []       # list of SteelLink
        self.steel_trace = None        # a list to append each step's bar ends and forces to (an outside replay's input)
        self.events = []
        self.crack_offset, self.cracks_seen, self.crack_columns = 0, 0, None
        self.cracked = []      # cracked links, not yet separated
        self.near_ut = []      # cracked links that may pass L_ut before the next pass over `cracked`
        self.L_last = {}       # cracked link -> (length, step) at the last pass over `cracked`
        self.last_cracked = -10 ** 9
        self.grid_cell = lp.L0
        self.grid = self._link_grid()
        self.watch = {}        # watched link -> (phys, geom, state of disk 1, state of disk 2, R1 + R2)
        self.fs_last = {}      # watched link -> its Fs along t at the end of the last step
        self.other_row_breaks = 0             # JCFpm breaks judged by the row of the other sign, judged again
        self.false_breaks_undone = 0          # ... of which Table 1 rejects these: restored
        self.separations_off_near_list = 0    # found by a pass over `cracked`, not on near_ut
        self.ambiguous_trials = 0             # breaks whose trial Fs had two possible signs (see trial_shear)
        self.unjudged_rows = 0                # crack records of steps the law did not run (none in a study)
        self.inexact_matches = 0              # crack records matched to the nearest link, not to its exact point
        self.max_watched = 0
        self.precracked = [k for k, c in enumerate(per_link["precracked"]) if c]
        for k in self.precracked:
            self._crack_at_start(k)

    def _crack_at_start(self, k):
        """A shrinkage pre-crack: the link starts on Table 1's after-failure rows (no event: no load made it)."""
        p = real_interaction(*self.links[k]).phys
        p.isCohesive, p.isBroken, p.FnMax, p.FsMax = False, True, 0.0, 0.0
        p.tanFrictionAngle = self.tan[k] = self.mu
        self.state[k] = CRACKED
        self.cracked.append(k)
        self.near_ut.append(k)
        self.L_last[k] = (self._length(k), O.iter)

    def _apply_link_parameters(self):
        missing, L0, L_ut = [], [], []
        gap = self.gap = self.lp.L_ut - self.lp.L0       # the same separation opening for every link
        for k, (a, b) in enumerate(self.links):
            i = real_interaction(a, b)
            if i is None:
                missing.append((a, b))
                continue
            p = i.phys
            L0.append((O.bodies[b].state.pos - O.bodies[a].state.pos).norm())  # a disordered packing varies
            L_ut.append(L0[-1] + gap)
            p.kn, p.ks = self.kn[k], self.ks[k]
            p.FnMax, p.FsMax = self.T[k], self.C[k]
            p.crossSection = self.lp.area   # width x t, not JCFpm's pi Rmin^2
            p.tanFrictionAngle = 0.0
            p.isCohesive = True
        if missing:
            raise RuntimeError(f"{len(missing)} pore links were not created by the collider, e.g. {missing[:3]}")
        return L0, L_ut

    def _link_grid(self):
        """Links by the grid cell of their initial midpoint (a coarse grid and one of half-link
        cells), to find the link at a crack's contact point; and each link's interaction (kept: a
        link is never erased while intact or bridging)."""
        grid, self.fine = {}, {}
        self.interaction = []
        for k, (a, b) in enumerate(self.links):
            pa, pb = O.bodies[a].state.refPos, O.bodies[b].state.refPos
            mx, my = (pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2
            grid.setdefault((int(mx // self.grid_cell), int(my // self.grid_cell)), []).append(k)
            self.fine.setdefault(self._fine_cell(mx, my), []).append(k)
            self.interaction.append(real_interaction(a, b))
        return grid

    def _fine_cell(self, x, y):
        """A cell of half a link length: about one link midpoint each."""
        return int(x // (0.5 * self.lp.L0)), int(y // (0.5 * self.lp.L0))

    # -- every step -------------------------------------------------------------------------
    # A Python visit of every link costs ~5 us, so the engine visits few: breaks come from JCFpm's
    # crack file (exact step and position), separation beyond L_ut is tested every step for the
    # cracked links that may reach L_ut before the next pass over all cracked links (every
    # sweep_interval steps; see _cracked_pass), bridging cracks only when JCFpm reports them.
    def step(self):
        """Between the interaction loop and the integrator: judge this step's breaks, separations."""
        it = O.iter
        if self.law2.nbTensCracks + self.law2.nbShearCracks != self.cracks_seen:
            self._new_cracks(it)
        if it - self.last_cracked >= self.sweep_interval:
            self._cracked_pass(it)
        elif self.near_ut:
            self.near_ut = [k for k in self.near_ut if self.state[k] == CRACKED and not self.separate_if_beyond(k, it)]
        if self.steel:
            self.steel_step()
        for hook in self.boundary:   # e.g. plate friction (yade_scripts/model/plates.py)
            hook()

    def after_integration(self):
        """After the integrator: set each watched link's switch to the sign its Fn will have next step."""
        mu = self.mu
        for k in list(self.watch):
            p, g, sa, sb, rsum = self.watch[k]
            fs = p.shearForce.dot(tangent(g.normal))
            if self.state[k] != INTACT or abs(fs) < self.unwatch_fraction * self.C[k]:
                del self.watch[k]
                self.fs_last.pop(k, None)
                if self.state[k] == INTACT:
                    p.tanFrictionAngle = self.tan[k] = 0.0
                continue
            self.fs_last[k] = fs
            D = rsum - (sb.pos - sa.pos).norm() - p.initD    # Ig2_Sphere_Sphere_ScGeom's penetration, next step
            want = mu if D >= 0.0 else 0.0
            if want != self.tan[k]:
                p.tanFrictionAngle = self.tan[k] = want

    def _watch(self, k, i):
        if k not in self.watch:
            s1, s2 = O.bodies[i.id1], O.bodies[i.id2]
            self.watch[k] = (i.phys, i.geom, s1.state, s2.state, s1.shape.radius + s2.shape.radius)
            self.max_watched = max(self.max_watched, len(self.watch))

    def _crack_rows(self):
        """JCFpm's new crack records, each (iter, x, y, type, energy) by the file's own header."""
        with open(self.crack_file) as f:
            f.seek(self.crack_offset)
            lines = f.readlines()
            self.crack_offset = f.tell()
        rows = []
        for line in lines:
            cols = line.split()
            if not cols:
                continue
            if cols[0] == "iter":
                self.crack_columns = [cols.index(c) for c in ("iter", "p0", "p1", "type", "nrg")]
                continue
            j = self.crack_columns
            rows.append((int(cols[j[0]]), float(cols[j[1]]), float(cols[j[2]]), int(cols[j[3]]), cols[j[4]]))
        return rows

    def _new_cracks(self, it):
        """Judge each break JCFpm reported this step by Table 1; name it after its row or undo it."""
        self.cracks_seen = self.law2.nbTensCracks + self.law2.nbShearCracks
        for step, x, y, kind, energy in self._crack_rows():
            if step != it:   # written while the law's runners were off (bench-law's plain JCFpm blocks)
                self.unjudged_rows += 1
                continue
            k, i = self._link_at(x, y)
            if k is None:
                continue
            if k in self.bridging:      # a bridging crack's bond, not a Table 1 event
                self._bridging_reported(k, i, kind == 1)
                continue
            p, g = i.phys, i.geom
            if kind == 1:              # 2023.02a: 1 = tensile, 2 = shear
                fn, fs, mode = p.kn * (g.penetrationDepth - p.initD), None, TENSION_CUTOFF
            else:
                fn, fs = self.trial_shear(k, i, float(energy))
                if (fn >= 0.0) != (self.tan[k] == self.mu):
                    self.other_row_breaks += 1
                cap = self.C[k] + self.mu * fn if fn >= 0.0 else self.C[k]   # Table 1's intact rows
                if abs(fs) <= cap:                 # JCFpm's row of the other sign broke it early
                    self._undo_break(k, i, fn, fs)
                    continue
                mode = CRACK_SLIDE if fn >= 0.0 else CRACK_SEPARATION
                if mode == CRACK_SLIDE:
                    self._slide_at_friction(i, fn, fs)
            self.state[k] = CRACKED
            self.cracked.append(k)
            self.near_ut.append(k)       # until the next pass over `cracked` knows its rate
            self.L_last[k] = (self._length(k), it)
            p.tanFrictionAngle = self.mu       # after failure: friction only
            self.tan[k] = self.mu
            self._event(it, O.time, *self.links[k], fn, fs, mode)
            if mode == TENSION_CUTOFF and self.fracture_energy > 0.0:
                self._start_bridging(k, i)

    # -- tension softening ------------------------------------------------------------------
    # A bridging crack is handed back to JCFpm as a bond that JCFpm computes every step by itself,
    # set up so that each change of the bridging rule's branch is a JCFpm break the engine reads
    # from the crack file (materials/mechanisms.py: bridging_force):
    #   open:   a secant spring kn' = envelope(w_max) / w_max from zero opening, FnMax = envelope
    #           (so a tension break = opening past w_max: the engine moves along the envelope and
    #           sets the new secant), no shear (ks = 0), tan = -1 (the first compressive step gives
    #           a cap below zero: a "shear" break = the crack closed);
    #   closed: the cracked link's contact (kn, ks, tan = mu, no cohesion) with a tensile strength
    #           below any force (the first opening step breaks it = reopened); a slip breaks it at
    #           the friction force JCFpm applies itself, and the engine only restores the bond.
    # A crack at rest costs nothing; one that opens further costs one visit per step it does so.
    def _start_bridging(self, k, i):
        """A tension cut-off becomes a bridging crack; it may not separate before its bridging ends."""
        w_c = mechanisms.bridging_length(self.T[k], self.lp.area, self.fracture_energy)
        self.L_ut[k] = max(self.L_ut[k], self.L0[k] + self.T[k] / self.kn[k] + w_c)
        self.bridging[k] = [0.0, i, w_c, False]   # largest opening, interaction, w_c, open (set next)
        self._bridging_reported(k, i, True)

    def _bridging_reported(self, k, i, tension):
        """JCFpm broke bridging crack k's bond this step (tension: it opened past what its bond
        allows; else in shear: it closed, or slid closed): this step's force and the next bond."""
        rec = self.bridging[k]
        p, g = i.phys, i.geom
        D = g.penetrationDepth - p.initD
        if not tension and not rec[3]:   # closed and sliding: JCFpm applied the friction force
            self._closed_bond(p)
            return
        if not tension:                  # closed this step: the cracked link's contact force
            n, t = g.normal, tangent(g.normal)
            fn = self.kn[k] * D
            fs = -self.ks[k] * g.shearInc.dot(t)        # JCFpm's shear of a broken link: from zero
            fs = math.copysign(min(abs(fs), self.mu * fn), fs)
            force = n * fn + t * fs
            self._add_link_force(i, force - (p.normalForce + p.shearForce))
            p.normalForce, p.shearForce = n * fn, t * fs
            rec[3] = False
            self._closed_bond(p, k)
            return
        rec[0] = max(rec[0], -D)         # opened: JCFpm applied no force this step
        f, ended = mechanisms.bridging_force(-D, rec[0], self.T[k], self.kn[k], rec[2])
        env = f if -D >= rec[0] else mechanisms.bridging_force(rec[0], rec[0], self.T[k], self.kn[k], rec[2])[0]
        if ended:                        # a plain cracked link from here (JCFpm's broken state)
            p.kn, p.ks, p.tanFrictionAngle = self.kn[k], self.ks[k], self.mu
            del self.bridging[k]
            self.bridges_ended += 1
            self.separate_if_beyond(k, O.iter)   # its L_ut is where the bridging ends: this step, as a rule
            return
        pull = g.normal * (-f)           # Fn < 0: tension pulls the disks together
        O.forces.addF(i.id1, -pull)      # a force along the normal: no torque
        O.forces.addF(i.id2, pull)
        p.normalForce = pull             # JCFpm's break zeroed both forces and FsMax
        if not rec[3]:                   # from the closed bond (or the cut-off): the open one's stiffness and friction
            p.ks, p.tanFrictionAngle = 0.0, -1.0
            p.shearForce = Vector3(0.0, 0.0, 0.0)
            rec[3] = True
        p.kn, p.FnMax = env / rec[0], env
        p.isCohesive, p.isBroken = True, False

    def _closed_bond(self, p, k=None):
        if k is not None:
            p.kn, p.ks, p.tanFrictionAngle = self.kn[k], self.ks[k], self.mu
        p.FnMax, p.FsMax = CLOSED_BRIDGE_FNMAX, 0.0
        p.isCohesive, p.isBroken = True, False

    def trial_shear(self, k, i, crack_energy):
        """(Fn, trial Fs along t) of this step for a link JCFpm just broke in shear.

        JCFpm has replaced the trial force by its cap (or by zero in tension), but it keeps two
        energies: strainEnergy = (Fn'^2 / kn + Fs'^2 / ks) / 2 of the previous step's forces, and
        the crack record's energy, the same with its cap in place of Fs'. So
        |Fs'|^2 = cap^2 + 2 ks (strainEnergy - crack_energy); the trial force is Fs' turned with the
        contact (which keeps its length) minus ks times this step's shear increment. The sign of
        Fs' is the watched link's stored one; otherwise the one that makes JCFpm's break consistent
        (|trial| above its cap and, in compression, along the capped force it kept). Only a shear
        increment larger than C / ks in one step leaves both signs possible (counted)."""
        p, g = i.phys, i.geom
        t = tangent(g.normal)
        fn = p.kn * (g.penetrationDepth - p.initD)
        jcfpm_cap = self.C[k] + fn * self.tan[k]
        fs_prev = math.sqrt(max(jcfpm_cap ** 2 + 2.0 * p.ks * (p.strainEnergy - crack_energy), 0.0))
        q = -p.ks * g.shearInc.dot(t)
        if k in self.fs_last:
            return fn, math.copysign(fs_prev, self.fs_last[k]) + q
        kept = p.shearForce.dot(t)       # zero when JCFpm returned in tension
        cands = [c for c in (fs_prev + q, -fs_prev + q) if abs(c) > abs(jcfpm_cap) and c * kept >= 0.0]
        if len(cands) != 1:
            self.ambiguous_trials += 1
            return fn, math.copysign(fs_prev, q if kept == 0.0 else kept) + q
        return fn, cands[0]

    def _add_link_force(self, i, df):
        """Add df to the force link i puts on its second disk (and -df on its first), with JCFpm's lever arms."""
        g = i.geom
        O.forces.addF(i.id1, -df)
        O.forces.addF(i.id2, df)
        O.forces.addT(i.id1, (g.refR1 - 0.5 * g.penetrationDepth) * g.normal.cross(-df))
        O.forces.addT(i.id2, (g.refR2 - 0.5 * g.penetrationDepth) * g.normal.cross(-df))

    def _undo_break(self, k, i, fn, fs):
        """Restore a link that Table 1 keeps intact: bond, this step's forces, the disks' forces."""
        p, g = i.phys, i.geom
        n = g.normal
        correct = n * fn + tangent(n) * fs
        self._add_link_force(i, correct - (p.normalForce + p.shearForce))   # JCFpm applied the latter (zero in tension)
        p.normalForce, p.shearForce = n * fn, tangent(n) * fs
        p.isCohesive, p.isBroken, p.momentBroken = True, False, False
        p.FnMax, p.FsMax = self.T[k], self.C[k]
        p.tanFrictionAngle = self.tan[k] = self.mu if fn >= 0.0 else 0.0   # this step's row
        self._watch(k, i)
        self.false_breaks_undone += 1

    def _slide_at_friction(self, i, fn, fs):
        """Table 1: after a crack-slide Fs = mu Fn at once; JCFpm applied its cap this step."""
        p = i.phys
        target = tangent(i.geom.normal) * math.copysign(self.mu * fn, fs)
        self._add_link_force(i, target - p.shearForce)
        p.shearForce = target

    def _link_at(self, x, y):
        """The intact link (or bridging crack's bond) that JCFpm just broke at contact point (x, y)."""
        exact = (EXACT_MATCH * self.lp.L0) ** 2
        # the record's point is the link's own contact point to the last digit: first the links whose
        # initial midpoint shares its half-link cell or touches it, then the nearest of all around
        fx, fy = self._fine_cell(x, y)
        own = self.fine.get((fx, fy), [])
        around = (k for dx in (0, -1, 1) for dy in (0, -1, 1) if dx or dy for k in self.fine.get((fx + dx, fy + dy), []))
        for k in itertools.chain(own, around):
            if self.state[k] == INTACT or k in self.bridging:
                i = self.interaction[k]
                c = i.geom.contactPoint
                if (c[0] - x) ** 2 + (c[1] - y) ** 2 <= exact and not i.phys.isCohesive:
                    return k, i
        best, best_d = (None, None), float("inf")
        cx, cy = int(x // self.grid_cell), int(y // self.grid_cell)
        for k in (k for dx in (-1, 0, 1) for dy in (-1, 0, 1) for k in self.grid.get((cx + dx, cy + dy), [])):
            if self.state[k] != INTACT and k not in self.bridging:
                continue
            i = self.interaction[k]
            if i.phys.isCohesive:
                continue
            c = i.geom.contactPoint
            d = (c[0] - x) ** 2 + (c[1] - y) ** 2
            if d < best_d:
                best, best_d = (k, i), d
        if best_d > exact:   # an exact point found only here: its link moved beyond the half-link cells around it
            self.inexact_matches += 1
        return best

    def _length(self, k):
        """Link length from this step's contact geometry (the length the law used this step)."""
        g = O.interactions[self.links[k]].geom
        return g.refR1 + g.refR2 - g.penetrationDepth

    def separate_if_beyond(self, k, it):
        """Table 1: a cracked link longer than L_ut is gone (Fn = Fs = 0 for good)."""
        L = self._length(k)
        if L <= self.L_ut[k]:
            return False
        a, b = self.links[k]
        self._event(it, O.time, a, b, 0.0, 0.0, SEPARATION, opening=L - self.L0[k])
        O.interactions.erase(a, b)
        self.state[k] = SEPARATED
        self.bridging.pop(k, None)
        return True

    def _cracked_pass(self, it):
        keep, near = [], []
        for k in self.cracked:
            if self.state[k] != CRACKED:
                continue   # separated from the near_ut list
            if self.separate_if_beyond(k, it):
                self.separations_off_near_list += 1   # exact step only if it crossed at this pass
                continue
            L = self._length(k)
            L_prev, it_prev = self.L_last[k]
            keep.append(k)
            if it - it_prev < self.sweep_interval:   # cracked since the last pass: no rate yet
                near.append(k)
                continue
            rate = abs(L - L_prev) / (it - it_prev)
            self.L_last[k] = (L, it)
            # tested every step if it could reach L_ut before the next pass: at several times its rate,
            # or when already within a margin (a share of the bonded link's L0..L_ut gap) of it; a crack
            # at rest (a shrinkage pre-crack, say) stays off the list. A miss is counted, not lost: the
            # next pass finds it (separations_off_near_list).
            reach = self.near_rate_factor * rate * self.sweep_interval + self.near_margin * self.gap
            if L + reach >= self.L_ut[k]:
                near.append(k)
        self.cracked, self.near_ut, self.last_cracked = keep, near, it

    def _event(self, it, t, a, b, fn, fs, mode, opening=None, link_class="concrete"):
        pa, pb = O.bodies[a].state.pos, O.bodies[b].state.pos
        L = (pb - pa).norm()
        self.events.append({"step": it, "time": t, "id1": a, "id2": b, "x": 0.5 * (pa[0] + pb[0]),
                            "y": 0.5 * (pa[1] + pb[1]), "Fn": fn, "Fs": fs,
                            "opening": L - self.L0[self.index[(a, b)]] if opening is None else opening,
                            "link_class": link_class, "mode": mode})

    def diagnostics(self):
        """Counters of the composition for run.json and check-law."""
        return {"other_row_breaks": self.other_row_breaks, "false_breaks_undone": self.false_breaks_undone, "ambiguous_trials": self.ambiguous_trials,
                "max_watched_links": self.max_watched, "separations_off_near_list": self.separations_off_near_list,
                "precracked_links": len(self.precracked), "bridges_open": len(self.bridging),
                "bridges_ended": self.bridges_ended, "unjudged_rows": self.unjudged_rows,
                "inexact_matches": self.inexact_matches}

    # -- steel ----------------------------------------------------------------------------
    def steel_step(self):
        it, t = O.iter, O.time
        for s in self.steel:
            if s.broken:
                continue
            pa, pb = O.bodies[s.a].state.pos, O.bodies[s.b].state.pos
            d = pb - pa
            L = d.norm()
            f, change = s.force(L)
            if change:
                self.events.append({"step": it, "time": t, "id1": s.a, "id2": s.b, "x": 0.5 * (pa[0] + pb[0]),
                                    "y": 0.5 * (pa[1] + pb[1]), "Fn": -s.last_force, "Fs": 0.0,
                                    "opening": L - s.L0, "link_class": "steel", "mode": change})
            if f != 0.0:
                fv = d * (f / L)   # f > 0 tension pulls the disks together
                O.forces.addF(s.a, fv)
                O.forces.addF(s.b, -fv)
        if self.steel_trace is not None:
            self.steel_trace.append(self.steel_row(it))

    def steel_row(self, it):
        """Step it, each bar segment's end positions (xa, ya, xb, yb), then each one's force (0 once broken)."""
        ends = [c for s in self.steel for b in (s.a, s.b) for c in tuple(O.bodies[b].state.pos)[:2]]
        return [it] + ends + [0.0 if s.broken else s.last_force for s in self.steel]

    def counts(self):
        out = {m: 0 for m in ALL_MODES}
        for e in self.events:
            out[e["mode"]] += 1
        return out


class SteelLink:
    """Elastic - perfectly plastic bar segment between two disks; breaks past the ultimate strain."""

    def __init__(self, a, b, L0, k, f_yield, strain_ult):
        self.a, self.b, self.L0 = int(a), int(b), float(L0)
        self.k, self.f_yield, self.strain_ult = float(k), float(f_yield), float(strain_ult)
        self.plastic = 0.0   # plastic elongation
        self.yielded = False
        self.broken = False
        self.last_force = 0.0

    def force(self, L):
        """Axial force (> 0 tension) at length L, and the event it causes (or None)."""
        change = None
        if (L - self.L0) / self.L0 > self.strain_ult:
            self.broken = True
            self.last_force, f = self.last_force, 0.0
            return 0.0, STEEL_RUPTURE
        f = self.k * (L - self.L0 - self.plastic)
        if abs(f) > self.f_yield:
            fy = math.copysign(self.f_yield, f)
            self.plastic = L - self.L0 - fy / self.k
            f = fy
            if not self.yielded:
                self.yielded = True
                change = STEEL_YIELD
        self.last_force = f
        return f, change
