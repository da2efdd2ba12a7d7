"""The paper's Table 1 pore law, composed from YADE's JCFpm law and one Python engine.

How the composition works (JCFpm source read in pkg/dem/JointedCohesiveFrictionalPM.cpp):
  * JCFpm computes Fn = kn (pen - initD) (> 0 compression) and an incremental Fs, breaks a bonded
    link in pure tension when -Fn > FnMax (our tension cut-off T) and in shear when
    |Fs| > FsMax + tanFrictionAngle * Fn. With neverErase=True a broken link stays, carries no force
    while open and friction only (|Fs| <= tan * Fn) when closed: Table 1's after-failure rows.
  * Table 1 differs in tension: an intact link in tension resists |Fs| <= C (no friction) while
    JCFpm would give C + mu Fn < C. The sweep below sets tanFrictionAngle = mu on intact links in
    compression and 0 on intact links in tension, so JCFpm's criterion is exactly Table 1's
    (C + mu Fn, or C) - with the sign of Fn of the previous step for the watched links.
  * Table 1 keeps a cracked link until its length passes L_ut; the sweep erases it there.
  * At the step of a crack-slide JCFpm leaves Fs = C + mu Fn; Table 1 says Fs = mu Fn. When the
    sweep runs every step it corrects that step's force; otherwise JCFpm caps it at mu Fn from the
    next step on.
Known differences from Table 1 (measured by make check-law): the friction switch acts one step
late (and up to full_sweep_interval steps late for links off the watch list, whose shear force is
too far from the cap for the switch to decide a break).

Steel links (the paper's double-pore reinforcement) act in parallel with the concrete link of the
same pair: elastic to the yield force, then perfectly plastic, broken past the ultimate strain.
They are few, so a per-step Python engine applies them.
"""
import math

from yade_scripts import yadeenv

yade = yadeenv.load()
from yade import O, Vector3  # noqa: E402
from yade.wrapper import (JCFpmMat, Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM,  # noqa: E402
                          Ip2_JCFpmMat_JCFpmMat_JCFpmPhys, Ig2_Sphere_Sphere_ScGeom)

from materials.table1 import (INTACT, CRACKED, SEPARATED, CRACK_SLIDE, CRACK_SEPARATION,  # noqa: E402
                              TENSION_CUTOFF, SEPARATION, STEEL_YIELD, STEEL_RUPTURE, ALL_MODES)

# Fn and Fs are the link's forces at forces_step, the last step the sweep read them before the change
EVENT_FIELDS = ["step", "time", "id1", "id2", "x", "y", "Fn", "Fs", "opening", "link_class", "mode", "forces_step"]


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
    law = Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM(neverErase=True, label="jcfpm")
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
    n = i.geom.normal
    fn = i.phys.normalForce.dot(n)
    fs = i.phys.shearForce.dot(Vector3(-n[1], n[0], 0.0))
    return fn, fs


class Table1Law:
    """Keeps each pore link's Table 1 state and the event log; runs as a YADE PyRunner."""

    def __init__(self, lp, links, strength_factors=None, sweep_interval=1, steel=None):
        self.lp = lp
        self.links = [tuple(sorted(map(int, ab))) for ab in links]
        n = len(self.links)
        f = list(strength_factors)[:n] if strength_factors is not None else [1.0] * n
        self.T = [lp.T * fi for fi in f]
        self.C = [lp.C * fi for fi in f]
        self.state = [INTACT] * n
        self.tan = [None] * n
        self.last = [(0.0, 0.0)] * n   # (Fn, Fs) at the last sweep: "just before" a change
        self.sweep_interval = int(sweep_interval)
        self.events = []
        self.steel = steel or []       # list of SteelLink
        self.tan_mu = lp.mu

    # -- set-up -------------------------------------------------------------------------
    def apply_link_parameters(self, area_override=True):
        """After the first step created the links: set each one's stiffness and strengths."""
        missing = []
        self.L0 = [self.lp.L0] * len(self.links)     # initial length of each link (a disordered packing varies)
        self.L_ut = [self.lp.L_ut] * len(self.links)
        for k, (a, b) in enumerate(self.links):
            i = O.interactions[a, b]
            if i is None or not i.isReal:
                missing.append((a, b))
                continue
            p = i.phys
            self.L0[k] = (O.bodies[b].state.pos - O.bodies[a].state.pos).norm()
            self.L_ut[k] = self.L0[k] + (self.lp.L_ut - self.lp.L0)   # the same separation opening for every link
            p.kn, p.ks = self.lp.kn, self.lp.ks
            p.FnMax, p.FsMax = self.T[k], self.C[k]
            if area_override:
                p.crossSection = self.lp.area  # width x t, not JCFpm's pi Rmin^2
            p.tanFrictionAngle = self.tan_mu
            p.isCohesive = True
            self.tan[k] = self.tan_mu
        if missing:
            raise RuntimeError(f"{len(missing)} pore links were not created by the collider, e.g. {missing[:3]}")

    # -- the sweep ------------------------------------------------------------------------
    # Cost matters (a Python visit of every link costs ~5 us), so the sweep runs every step but
    # visits few links: breaks are found from JCFpm's crack file (exact step, position, type);
    # the friction switch is updated every step for the watch list (intact links whose normal
    # force may change sign before the next full pass while their shear force is near the cap)
    # and every full_sweep_interval steps for all intact links; separation beyond L_ut is tested
    # every step for the open cracked links and the closed ones whose length may reach L_ut
    # before the next pass over all cracked links (every sweep_interval steps).
    def attach(self, law2, full_sweep_interval, crack_file):
        self.law2, self.full_interval, self.crack_file = law2, int(full_sweep_interval), crack_file
        self.crack_offset, self.cracks_seen, self.last_full, self.last_cracked = 0, 0, -10 ** 9, -10 ** 9
        self.index = {ab: k for k, ab in enumerate(self.links)}
        self.D_last = [0.0] * len(self.links)
        self.Fs_last = [0.0] * len(self.links)
        self.L_last = {}
        self.watch = list(range(len(self.links)))
        self.cracked = []      # cracked links, not yet separated
        self.near_ut = []      # cracked links that may pass L_ut before the next pass over `cracked`
        self.forces_step = [0] * len(self.links)
        self.separations_off_near_list = 0   # found by a pass over `cracked`, not on near_ut
        self.switch_lag_breaks = 0   # shear breaks judged by the row of the other sign of Fn (known difference)

    def sweep(self):
        it = O.iter
        if self.law2.nbTensCracks + self.law2.nbShearCracks != self.cracks_seen:
            self._new_cracks(it)
        if it - self.last_full >= self.full_interval:
            self._full_pass(it)
        else:
            self._watch_pass(it)
        if it - self.last_cracked >= self.sweep_interval:
            self._cracked_pass(it)
        elif self.near_ut:
            self.near_ut = [k for k in self.near_ut if not self._separate_if_beyond(k, it)]
        if self.steel:
            self.steel_step()

    def _set_tan(self, k, p, D):
        want = self.tan_mu if D >= 0.0 else 0.0   # Table 1: friction in compression only
        if want != self.tan[k]:
            p.tanFrictionAngle = want
            self.tan[k] = want

    def _full_pass(self, it):
        dt_steps = max(it - self.last_full, 1) if self.last_full >= 0 else 1
        floor = 1e-3 * self.lp.T / self.lp.kn
        watch = []
        idx, state = self.index, self.state
        for i in O.interactions:
            k = idx.get((i.id1, i.id2)) if i.id1 < i.id2 else idx.get((i.id2, i.id1))
            if k is None or state[k] != INTACT:
                continue
            p = i.phys
            if not p.isCohesive:
                continue  # found by _new_cracks
            D = i.geom.penetrationDepth - p.initD
            self._set_tan(k, p, D)
            rate = abs(D - self.D_last[k]) / dt_steps
            self.D_last[k] = D
            fs = p.shearForce.norm()
            margin = 6.0 * rate * self.full_interval + floor   # rates change: a wide look-ahead
            if abs(D) <= margin:
                # the sign may flip before the next pass; it matters only if the shear force can
                # come within mu |Fn| of C (where the wrong friction switch would decide a break)
                fs_rate = abs(fs - self.Fs_last[k]) / dt_steps
                if fs + 6.0 * fs_rate * self.full_interval >= self.C[k] - self.tan_mu * self.lp.kn * (abs(D) + margin):
                    watch.append(k)
            self.Fs_last[k] = fs
        self.watch, self.last_full = watch, it

    def _watch_pass(self, it):
        keep = []
        for k in self.watch:
            if self.state[k] != INTACT:
                continue
            a, b = self.links[k]
            i = O.interactions[a, b]
            p = i.phys
            if p.isCohesive:
                D = i.geom.penetrationDepth - p.initD
                self._set_tan(k, p, D)
                self.last[k] = scalar_forces(i)
                self.forces_step[k] = it
                keep.append(k)
        self.watch = keep

    def _new_cracks(self, it):
        """Read JCFpm's new crack records and name each break after its Table 1 row."""
        with open(self.crack_file) as f:
            f.seek(self.crack_offset)
            lines = f.readlines()
            self.crack_offset = f.tell()
        self.cracks_seen = self.law2.nbTensCracks + self.law2.nbShearCracks
        for line in lines:
            cols = line.split()
            if not cols or cols[0] == "iter":
                continue
            step, ctype = int(cols[0]), int(cols[5])
            x, y = float(cols[2]), float(cols[3])
            k, i = self._link_at(x, y)
            if k is None:
                continue
            p = i.phys
            D = i.geom.penetrationDepth - p.initD
            if ctype == 1:                       # 2023.02a: 1 = tensile, 2 = shear
                mode = TENSION_CUTOFF
            else:
                mode = CRACK_SEPARATION if D < 0.0 else CRACK_SLIDE
                if (D < 0.0) != (self.tan[k] == 0.0):   # judged by the other sign's row: the switch lagged a flip
                    self.switch_lag_breaks += 1
                if mode == CRACK_SLIDE and step == it:
                    self._correct_crack_slide(i, *self.links[k])
            self.state[k] = CRACKED
            self.cracked.append(k)
            self.near_ut.append(k)       # until the next pass over `cracked` knows its rate
            self.L_last[k] = (self._length(k), it)
            p.tanFrictionAngle = self.tan_mu       # after failure: friction only
            self.tan[k] = self.tan_mu
            fn0, fs0 = self.last[k]
            self._event(step, O.time, i, *self.links[k], fn0, fs0, mode, forces_step=self.forces_step[k])

    def _link_at(self, x, y):
        """The intact link that JCFpm just broke at contact point (x, y)."""
        best, best_d = (None, None), float("inf")
        for k in self._candidates(x, y):
            if self.state[k] != INTACT:
                continue
            a, b = self.links[k]
            i = O.interactions[a, b]
            if i is None or not i.isReal or i.phys.isCohesive:
                continue
            c = i.geom.contactPoint
            d = (c[0] - x) ** 2 + (c[1] - y) ** 2
            if d < best_d:
                best, best_d = (k, i), d
        return best

    def _candidates(self, x, y):
        if not hasattr(self, "_grid"):
            self._cell = self.lp.L0
            self._grid = {}
            for k, (a, b) in enumerate(self.links):
                pa, pb = O.bodies[a].state.refPos, O.bodies[b].state.refPos
                key = (int((pa[0] + pb[0]) / 2 // self._cell), int((pa[1] + pb[1]) / 2 // self._cell))
                self._grid.setdefault(key, []).append(k)
        cx, cy = int(x // self._cell), int(y // self._cell)
        return [k for dx in (-1, 0, 1) for dy in (-1, 0, 1) for k in self._grid.get((cx + dx, cy + dy), [])]

    def _length(self, k):
        """Link length from this step's contact geometry (the length the law used this step)."""
        g = O.interactions[self.links[k]].geom
        return g.refR1 + g.refR2 - g.penetrationDepth

    def _separate_if_beyond(self, k, it):
        """Table 1: a cracked link longer than L_ut is gone (Fn = Fs = 0 for good)."""
        L = self._length(k)
        if L <= self.L_ut[k]:
            return False
        a, b = self.links[k]
        self._event(it, O.time, O.interactions[a, b], a, b, 0.0, 0.0, SEPARATION, opening=L - self.L0[k],
                    forces_step=it)
        O.interactions.erase(a, b)
        self.state[k] = SEPARATED
        return True

    def _cracked_pass(self, it):
        keep, near = [], []
        for k in self.cracked:
            if self.state[k] != CRACKED:
                continue   # separated from the near_ut list
            if self._separate_if_beyond(k, it):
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
            # an open crack, or a closed one within one L0..L_ut gap of opening, can reach L_ut
            # within a few steps: watched every step; the others only if their rate could take them there
            gap = self.L_ut[k] - self.L0[k]
            if L > self.L0[k] - gap or L + 5.0 * rate * self.sweep_interval >= self.L0[k] - gap:
                near.append(k)
        self.cracked, self.near_ut, self.last_cracked = keep, near, it

    def _correct_crack_slide(self, i, a, b):
        """Table 1: after a crack-slide Fs = mu Fn at once; JCFpm applied C + mu Fn this step."""
        p, g = i.phys, i.geom
        fn = p.normalForce.dot(g.normal)
        fs_vec = p.shearForce
        mag = fs_vec.norm()
        if mag <= 0.0:
            return
        target = fs_vec * (max(fn, 0.0) * self.tan_mu / mag)
        df = target - fs_vec
        p.shearForce = target
        O.forces.addF(a, -df)
        O.forces.addF(b, df)
        O.forces.addT(a, (g.refR1 - 0.5 * g.penetrationDepth) * g.normal.cross(-df))
        O.forces.addT(b, (g.refR2 - 0.5 * g.penetrationDepth) * g.normal.cross(-df))

    def _event(self, it, t, i, a, b, fn, fs, mode, opening=None, link_class="concrete", forces_step=None):
        pa, pb = O.bodies[a].state.pos, O.bodies[b].state.pos
        L = (pb - pa).norm()
        self.events.append({"step": it, "time": t, "id1": a, "id2": b, "x": 0.5 * (pa[0] + pb[0]),
                            "y": 0.5 * (pa[1] + pb[1]), "Fn": fn, "Fs": fs,
                            "opening": L - self.L0[self.index[(a, b)]] if opening is None else opening,
                            "link_class": link_class, "mode": mode,
                            "forces_step": it if forces_step is None else forces_step})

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
                                    "opening": L - s.L0, "link_class": "steel", "mode": change,
                                    "forces_step": it})
            if f != 0.0:
                fv = d * (f / L)   # f > 0 tension pulls the disks together
                O.forces.addF(s.a, fv)
                O.forces.addF(s.b, -fv)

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
