"""Standalone reference of the paper's Table 1 pore law: numpy only, vectorised over links.

It never imports YADE or yade_scripts: it replays recorded link kinematics and returns forces,
states and events, so that what YADE did can be checked by an independent implementation.

Kinematics per step and link: D = L0 - L (normal approach, > 0 compression), ds = shear
displacement increment along the link tangent, L = current length. Per step, in Table 1's order:
  intact:  tension cut-off if -kn D > T; else in compression (Fn >= 0) crack-slide when
           |Fs| > C + mu Fn, after which Fs = mu Fn; in tension crack separation when |Fs| > C,
           after which Fn = Fs = 0.
  cracked: separation (link gone) when L > L_ut; open (L > L0): Fn = Fs = 0 and the shear spring
           resets; closed: Fn = kn D, friction only, slide at |Fs| = mu Fn.
  separated: the link is gone; if the two disks touch again they meet as a new frictional
           contact (approach measured from the step it forms, shear from zero), which obeys the
           closed-crack row.

Mechanisms (the engine's are materials/mechanisms.py; these are written from the rules alone):
  tension softening (w_c > 0 per link): a tension cut-off leaves a bridging crack that carries a
           tensile force T (1 - (w_max - T/kn) / w_c) x w / w_max while open (w = -D its opening,
           w_max the largest so far) and nothing once w_max - T/kn reaches w_c;
  meso-structure: `meso_link_parameters` gives each link the factors of its class;
  pre-cracks: `precracked_links` gives the links that start cracked (state0).

An outside replay needs nothing from the engine: `link_kinematics` rebuilds D, ds and L from
the disks' positions and rotations (README, "links.npz"), `link_strengths` each link's T and C
from the material set and the seed.
"""
import numpy as np

from materials.table1 import (INTACT, CRACKED, SEPARATED, CRACK_SLIDE, CRACK_SEPARATION, TENSION_CUTOFF,
                              SEPARATION, STEEL_YIELD, STEEL_RUPTURE)


def _per_link(x, n):
    return np.broadcast_to(np.asarray(x, float), (n,)).copy()


def link_kinematics(xy, theta, links, radii, xy_bond):
    """D, ds, L and the disks' overlap per step and link from positions and rotations.

    xy [steps + 1, bodies, 2] and theta [steps + 1, bodies]: row 0 the state one step before the
    first (what the first step's velocities imply), row s + 1 the state step s sees; links
    [links, 2] body ids; radii [bodies]; xy_bond [bodies, 2] the positions at which the links
    were bonded (their zero of D). The shear increment is the tangential relative velocity
    of the contact point times dt, with the translation scaled by (R1 + R2) / L so that a rigid
    turn of the pair shears nothing (McNamara's correction, YADE's default)."""
    xy, theta, links, radii = (np.asarray(v, float) for v in (xy, theta, links, radii))
    a, b = links[:, 0].astype(int), links[:, 1].astype(int)
    d = xy[:, b] - xy[:, a]
    L = np.hypot(d[..., 0], d[..., 1])
    n = d / L[..., None]
    t = np.stack([-n[..., 1], n[..., 0]], axis=-1)
    rsum = radii[a] + radii[b]
    overlap = rsum - L
    xb = np.asarray(xy_bond, float)
    D = overlap - (rsum - np.hypot(*(xb[b] - xb[a]).T))
    du = np.diff(xy, axis=0)        # step s moved by the velocities it sees
    dth = (np.diff(theta, axis=0) + np.pi) % (2 * np.pi) - np.pi   # angles wrap at +-pi; a step turns far less
    rel = (du[:, b] - du[:, a]) * (rsum / L[1:])[..., None]
    ds = np.sum(rel * t[1:], axis=-1) - radii[b] * dth[:, b] - radii[a] * dth[:, a]
    return {"D": D[1:], "ds": ds, "L": L[1:], "overlap": overlap[1:]}


def link_strengths(T, C, n_links, cov, seed):
    """Each link's T and C: the set's values times a factor 1 + cov z, z standard normal from
    numpy's default_rng(seed) in link order, clipped to [max(1 - 3 cov, 0.05), 1 + 3 cov]."""
    z = np.random.default_rng(seed).standard_normal(n_links)
    f = np.minimum(np.maximum(1.0 + cov * z, max(1.0 - 3.0 * cov, 0.05)), 1.0 + 3.0 * cov)
    return T * f, C * f


def meso_link_parameters(xy_bond, links, circles, agg, kn, ks, T, C):
    """Per-link (kn, ks, T, C) of a meso-structure of aggregate circles [(x, y, r)] (m): a link
    whose two bonded centres lie inside one circle is aggregate (stiffness and strength ratios),
    a link with its ends in different circles or phases is interfacial (strength x itz_factor),
    every other link mortar."""
    xy = np.asarray(xy_bond, float)
    links = np.asarray(links, int)
    n = len(links)
    kn, ks, T, C = (_per_link(v, n) for v in (kn, ks, T, C))
    home = np.full(len(xy), -1)
    for j, (cx, cy, r) in enumerate(np.asarray(circles, float).reshape(-1, 3)):
        home[(xy[:, 0] - cx) ** 2 + (xy[:, 1] - cy) ** 2 < r * r] = j
    h1, h2 = home[links[:, 0]], home[links[:, 1]]
    grain = (h1 == h2) & (h1 >= 0)
    itz = h1 != h2
    stiff = np.where(grain, agg["stiffness_ratio"], 1.0)
    strong = np.where(grain, agg["strength_ratio"], np.where(itz, agg["itz_factor"], 1.0))
    return kn * stiff, ks * stiff, T * strong, C * strong


def precracked_links(n, fraction, seed):
    """The links that start cracked: uniform draws below `fraction`, from stream 4 of the seed
    (numpy SeedSequence(seed, spawn_key=(4,)))."""
    u = np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=(4,)))).random(n)
    return u < fraction


def replay(D, ds, L, kn, ks, T, C, mu, L_ut, state0=None, fs0=None, steps=None, contact_factor=1.0, overlap=None,
           w_c=None):
    """Run Table 1 over recorded kinematics (arrays of shape [steps, links]).

    contact_factor (per link) scales kn and ks of the new frictional contact two separated disks
    make when they touch again (YADE's Ip2 gives it 2 R1 R2 / ((R1 + R2) R) of the material's
    stiffness, so a link stiffer than the material, an aggregate one, meets again softer).
    With `overlap` (R1 + R2 - L per step) a separated pair's approach is rebuilt: the contact forms
    at the first step the disks overlap and its approach counts from there; without it, D of a
    separated pair is taken as recorded.

    Returns dict with Fn, Fs, state ([steps, links]) and events (list of dicts: step index or
    steps[k], link, mode, and the Fn and trial Fs that Table 1 judged at that step)."""
    D, ds, L = (np.atleast_2d(np.asarray(a, float)) for a in (D, ds, L))
    n_steps, n = D.shape
    kn, ks, T, C, mu, L_ut, cf = (_per_link(v, n) for v in (kn, ks, T, C, mu, L_ut, contact_factor))
    w_c = np.zeros(n) if w_c is None else _per_link(w_c, n)
    bridging = np.zeros(n, bool)     # tension cut-offs whose bridging traction has not ended
    w_max = np.zeros(n)
    state = np.full(n, INTACT) if state0 is None else np.asarray(state0).copy()
    fs = np.zeros(n) if fs0 is None else np.asarray(fs0, float).copy()
    out_fn, out_fs, out_state = np.zeros((n_steps, n)), np.zeros((n_steps, n)), np.zeros((n_steps, n), int)
    events = []
    step_ids = np.arange(n_steps) if steps is None else np.asarray(steps)
    overlap = None if overlap is None else np.atleast_2d(np.asarray(overlap, float))
    touch0 = np.full(n, np.nan)     # a separated pair's overlap at the step its new contact formed

    def log(k, mask, mode, fn_judged, fs_judged):
        for j in np.flatnonzero(mask):
            events.append({"step": int(step_ids[k]), "link": int(j), "mode": mode,
                           "Fn": float(fn_judged[j]), "Fs": float(fs_judged[j])})

    for k in range(n_steps):
        d = D[k]
        sepd = state == SEPARATED
        if overlap is not None and sepd.any():
            ov = overlap[k]
            forms = sepd & np.isnan(touch0) & (ov > 0)
            touch0[forms] = ov[forms]
            d = np.where(sepd, np.where(np.isnan(touch0), np.minimum(ov, 0.0), ov - np.nan_to_num(touch0)), d)
        kn_k, ks_k = np.where(sepd, kn * cf, kn), np.where(sepd, ks * cf, ks)
        fn = kn_k * d
        fs_trial = fs - ks_k * ds[k]
        new_fs = fs_trial.copy()
        new_fn = fn.copy()
        intact = state == INTACT
        cracked = state == CRACKED
        # intact, pure tension beyond T
        cut = intact & (d < 0) & (-fn > T)
        # intact, compression: C + mu Fn; tension: C only (no friction)
        cap = np.where(fn >= 0, C + mu * fn, C)
        shear_fail = intact & ~cut & (np.abs(fs_trial) > cap)
        slide = shear_fail & (fn >= 0)
        sep_t = shear_fail & (fn < 0)
        new_fs[slide] = np.sign(fs_trial[slide]) * mu[slide] * fn[slide]
        broken_open = cut | sep_t
        new_fn[broken_open], new_fs[broken_open] = 0.0, 0.0
        log(k, cut, TENSION_CUTOFF, fn, fs_trial)
        log(k, slide, CRACK_SLIDE, fn, fs_trial)
        log(k, sep_t, CRACK_SEPARATION, fn, fs_trial)
        # a bridging crack cannot separate before its bridging ends: L_ut from the bonded length L + D
        starts = cut & (w_c > 0)
        L_ut = np.where(starts, np.maximum(L_ut, L[k] + d + T / kn + w_c), L_ut)
        # cracked: separation beyond L_ut, open, or friction only
        gone = cracked & (L[k] > L_ut)
        after = (cracked & ~gone) | sepd
        is_open = after & (d < 0)
        closed = after & ~is_open
        fcap = mu * np.maximum(fn, 0.0)
        over = closed & (np.abs(fs_trial) > fcap)
        new_fs[over] = np.sign(fs_trial[over]) * fcap[over]
        new_fn[is_open | gone], new_fs[is_open | gone] = 0.0, 0.0
        log(k, gone, SEPARATION, np.zeros(n), np.zeros(n))   # an open link carries no force
        # tension softening: bridging cracks (new this step from a cut, or older) pull while open
        bridging |= cut & (w_c > 0)
        bridging &= ~gone
        w = -d
        w_max = np.where(bridging, np.maximum(w_max, w), w_max)
        envelope = T * (1.0 - (w_max - T / kn) / np.where(w_c > 0, w_c, 1.0))
        bridging &= envelope > 0
        pull = bridging & (w > 0)
        new_fn[pull] = -envelope[pull] * w[pull] / w_max[pull]
        state = state.copy()
        state[cut | shear_fail] = CRACKED
        state[gone] = SEPARATED
        fs = new_fs
        out_fn[k], out_fs[k], out_state[k] = new_fn, new_fs, state
    return {"Fn": out_fn, "Fs": out_fs, "state": out_state, "events": events}


def steel_replay(L, L0, k, f_yield, strain_ult):
    """Axial force (> 0 tension) of one elastic-perfectly plastic steel link along lengths L."""
    plastic, broken, yielded = 0.0, False, False
    forces, events = [], []
    for step, l in enumerate(np.asarray(L, float)):
        if broken:
            forces.append(0.0)
            continue
        if (l - L0) / L0 > strain_ult:
            broken = True
            events.append({"step": step, "mode": STEEL_RUPTURE})
            forces.append(0.0)
            continue
        f = k * (l - L0 - plastic)
        if abs(f) > f_yield:
            f = np.copysign(f_yield, f)
            plastic = l - L0 - f / k
            if not yielded:
                yielded = True
                events.append({"step": step, "mode": STEEL_YIELD})
        forces.append(f)
    return np.asarray(forces), events


def dashpot_forces(xy, theta, links, radii, cn, cs, on, dt):
    """The links' Voigt-Kelvin dashpot forces (normal, shear; [steps, links]) from disk positions
    xy [steps + 1, bodies, 2] and rotations theta [steps + 1, bodies], each frame the one a step
    saw after the one before it (their difference over dt: the velocities that step saw), the
    coefficients cn, cs per link and where each dashpot acts (`on`, [steps, links]). A force is c
    times the opening (normal) or sliding (shear) rate of the two disks at their contact point,
    the rolling of both disks included in the sliding."""
    v, w = np.diff(xy, axis=0) / dt, np.diff(theta, axis=0) / dt
    a, b = links[:, 0], links[:, 1]
    d = xy[1:, b] - xy[1:, a]
    n = d / np.hypot(d[..., 0], d[..., 1])[..., None]
    t = np.stack([-n[..., 1], n[..., 0]], axis=-1)
    dv = v[:, b] - v[:, a]
    vn = np.sum(dv * n, axis=-1)
    vt = np.sum(dv * t, axis=-1) - w[:, a] * radii[a] - w[:, b] * radii[b]
    return np.where(on, cn * vn, 0.0), np.where(on, cs * vt, 0.0)
