"""Regime-by-regime measures of one shear-test or direct-tension run, the quantities the gap diagnosis compares.

Pure pandas/numpy on a case folder (history.csv, events.csv, run.json); never imports YADE."""
import json
from pathlib import Path

import numpy as np
import pandas as pd

MPA = 1e6
INITIAL_FIT_FRACTION = 0.3   # initial stiffness: fit of tau-gamma below this fraction of the peak
SOFTENING_LEVEL = 0.75       # softening: plate travel from the peak until tau falls to this fraction
HALF_PEAK = 0.5              # travel ratio: travel at the peak over the travel at this fraction of it
BAND_RADII = 2.5             # a crack within this many disk radii of the shear plane is on it
BAND_MIN_CRACKS = 10         # a shear-part band (offset, angle) needs this many cracks: of 626 4 mm runs, the 10 with
                              # 3-7 gave the three angles beyond 30 deg (a line through a few cracks), the rest had 20 or more
PLATE_MIN_CRACKS = 10       # cracks under a plate are "seen" (a record's yes) from this many: about 5 cm of crack
                              # at the study's 2.5 mm disks, as BAND_MIN_CRACKS marks a band
TENSION_ONSET_SHARE = 0.0025  # tension onset: the stress when this share of the links has broken (a share, not a
                              # count, so that a finer lattice with more links reads the same)

PARTS = {"upper": (1, "upper part (above the upper slot's centre line)"), "shear": (0, "shear part (between the slots' centre lines)"),
         "lower": (-1, "lower part (below the lower slot's centre line)")}   # name: (part_of's number, where it is)
FEATURES = {   # name: (unit, what it measures)
    "initial_stiffness": ("N/mm2", "slope of tau against gamma below 30 % of the peak"),
    "plate_stiffness": ("N/mm2 per mm", "slope of tau against the plate's travel below 30 % of the peak"),
    "onset_tau": ("N/mm2", "tau at the first concrete crack"),
    "peak_tau": ("N/mm2", "peak of tau = P / shear-plane area"),
    "gamma_peak": ("1e-6", "gauge shear strain at the peak"),
    "peak_travel": ("mm", "plate travel at the peak"),
    "travel_ratio": ("-", "plate travel at the peak over the travel at half the peak (2 for a linear rise)"),
    "softening_disp": ("mm", "plate travel from the peak to 75 % of it"),
    "residual": ("-", "final tau over peak tau"),
    "outside_fraction": ("-", "fraction of the concrete cracks before the peak that lie off the shear plane"),
    "bending_first": ("1 = yes", "cracks on both sides of the shear plane before the first crack on it"),
    "band_offset": ("mm", f"mean x offset of the shear-part cracks from the shear plane (none below {BAND_MIN_CRACKS} cracks)"),
    "band_angle": ("deg", f"inclination of the shear-part crack band from vertical (none below {BAND_MIN_CRACKS} cracks)"),
    "prepeak_height": ("mm", "mean height of the concrete cracks before the peak above or below the shear part's middle"),
    **{f"{part}_share{end}": ("-", f"share of the concrete cracks {when} in the {where}")
       for end, when in (("", "before the peak"), ("_end", "by the end of the run")) for part, (_, where) in PARTS.items()},
    "plate_share": ("-", "share of the concrete cracks before the peak within a plate's width of the load or the support plate"),
    "plate_cracking": ("1 = yes", f"at least {PLATE_MIN_CRACKS} concrete cracks within a plate's width of the load or support plate before the peak"),
    "failure_outside": ("1 = yes", "most concrete cracks after the peak lie in the upper or lower part: the specimen failed there, not in the shear part"),
    "tension_onset": ("-", "direct tension: stress over ft when 0.25 % of the links have broken (1: the first breaks are the crack)"),
    "tension_stiffness": ("N/mm2 per mm", "direct tension: slope of stress against the plate's travel below 30 % of ft"),
}
INDICATORS = tuple(f for f, (unit, _) in FEATURES.items() if unit == "1 = yes")   # a yes or no of one run
TENSION_FEATURES = ("tension_onset", "tension_stiffness")   # the features of a direct-tension run; the others are a shear test's
ON = "@"   # a regime measured on a further specimen of a diagnosis is named feature@label (onset_tau@sn2)


def regime(feature, label=None):
    """The name of a feature as a regime of the specimen called `label` (None: the main specimen)."""
    return f"{feature}{ON}{label}" if label else feature


def feature_of(name):
    """The feature a regime name measures (onset_tau@sn2 -> onset_tau): its unit, range and noise rule."""
    return name.split(ON, 1)[0]


def label_of(name):
    """The specimen label of a regime name (onset_tau@sn2 -> sn2; None on the main specimen)."""
    return name.split(ON, 1)[1] if ON in name else None


def read_case(folder):
    folder = Path(folder)
    run = json.loads((folder / "run.json").read_text())
    hist = pd.read_csv(folder / "history.csv")
    ev = folder / "events.csv"
    events = pd.read_csv(ev) if ev.exists() and ev.stat().st_size > 0 else pd.DataFrame(
        columns=["step", "x", "y", "link_class", "mode"])
    return run, hist, events


def rising_part(hist):
    """The rows before tau first reaches INITIAL_FIT_FRACTION of its peak: the loading branch a
    stiffness is fitted on. (A post-peak tail that falls below that level again is not part of it: a
    run whose residual ended below 30 % once gave a plate stiffness of 7.4 against 36.8.)"""
    reached = np.flatnonzero(hist.tau.to_numpy() >= INITIAL_FIT_FRACTION * hist.tau.max())
    return hist.iloc[:reached[0]] if len(reached) else hist


def initial_stiffness(hist):
    h = rising_part(hist)
    sel = (h.tau > 0) & (h.gamma.abs() > 0)
    if sel.sum() < 3:
        return float("nan")
    return float(np.polyfit(h.gamma[sel], h.tau[sel], 1)[0]) / MPA


def plate_stiffness(hist):
    """Slope of tau against plate travel (N/mm2 per mm) below INITIAL_FIT_FRACTION of the peak:
    a stiffness that does not depend on which disks a gauge's ends land on."""
    h = rising_part(hist)
    sel = (h.tau > 0) & (h.displacement > 0)
    if sel.sum() < 3:
        return float("nan")
    return float(np.polyfit(h.displacement[sel] * 1e3, h.tau[sel], 1)[0]) / MPA


def travel_at(hist, tau):
    """Plate travel where tau first reaches `tau`, interpolated between the history rows around it."""
    t, d = hist.tau.to_numpy(), hist.displacement.to_numpy()
    j = int(np.flatnonzero(t >= tau)[0])
    if j == 0:
        return float(d[0])
    return float(np.interp(tau, t[j - 1:j + 1], d[j - 1:j + 1]))


def concrete_cracks(events):
    """Breaks of concrete links (a separation beyond L_ut is not a new crack)."""
    return events[(events.link_class == "concrete") & (events["mode"] != "separation")] if len(events) else events


def shear_plane_band(spec):
    """(x of the shear plane, half-width of the band counted as on it), in metres."""
    return spec["shear_plane_x"] * 1e-3, BAND_RADII * spec["radius"] * 1e-3


def crack_sequence(spec, events):
    """Steps of the first concrete crack left of, right of and on the shear plane."""
    xs, band = shear_plane_band(spec)
    e = concrete_cracks(events)
    on, left, right = e[np.abs(e.x - xs) <= band], e[e.x < xs - band], e[e.x > xs + band]
    first = lambda g: int(g.step.min()) if len(g) else None  # noqa: E731
    r = {"first_shear_plane": first(on), "first_left": first(left), "first_right": first(right),
         "n_shear_plane": int(len(on)), "n_outside": int(len(left) + len(right))}
    r["bending_before_shear"] = bool(r["first_left"] is not None and r["first_right"] is not None and
                                     (r["first_shear_plane"] is None or
                                      max(r["first_left"], r["first_right"]) < r["first_shear_plane"]))
    return r


def part_of(spec, y):
    """-1 lower part, 0 shear part, 1 upper part for heights y (m): the parts begin at the slots'
    centre lines, as the specimen's blocks do (yade_scripts/specimen.py)."""
    g = 0.5 * spec["slot_width"]
    y = np.asarray(y, float) * 1e3
    return np.where(y > spec["shear_part_top"] + g, 1, np.where(y < spec["shear_part_bottom"] - g, -1, 0))


def part_counts(spec, cracks):
    """The cracks in each part, {name: count} in PARTS' order."""
    part = part_of(spec, cracks.y) if len(cracks) else np.zeros(0, int)
    return {name: int(np.sum(part == k)) for name, (k, _) in PARTS.items()}


def part_shares(spec, cracks):
    """Shares of the cracks in each part, in PARTS' order; NaN each without cracks."""
    n = part_counts(spec, cracks)
    total = sum(n.values())
    return tuple(v / total if total else float("nan") for v in n.values())


def near_plates(spec, cracks):
    """Whether each crack lies within a plate's width of the load plate (on the top face, its inner
    edge at the eccentricity left of the shear plane) or the support plate (bottom face, right)."""
    x, y = cracks.x.to_numpy() * 1e3, cracks.y.to_numpy() * 1e3
    w, e, xs = spec["plate_width"], spec["eccentricity"], spec["shear_plane_x"]

    def within(x0, x1, yp):   # distance from the plate's footprint, a segment on a face
        dx = np.maximum(np.maximum(x0 - x, x - x1), 0.0)
        return np.hypot(dx, y - yp) <= w
    return within(xs - e - w, xs - e, spec["height"]) | within(xs + e, xs + e + w, 0.0)


def location_features(spec, cracks, peak_step):
    """Where the concrete cracks lie: by part before the peak and at the end, under the plates,
    and the part the post-peak cracking (the failure) is in."""
    pre, post = cracks[cracks.step <= peak_step], cracks[cracks.step > peak_step]
    f = dict(zip((f"{p}_share" for p in PARTS), part_shares(spec, pre)))
    f.update(zip((f"{p}_share_end" for p in PARTS), part_shares(spec, cracks)))
    near = near_plates(spec, pre) if len(pre) else np.zeros(0, bool)
    f["plate_share"] = float(near.mean()) if len(pre) else float("nan")
    f["plate_cracking"] = float(near.sum() >= PLATE_MIN_CRACKS)
    f["failure_outside"] = float(np.mean(part_of(spec, post.y) != 0) > 0.5) if len(post) else float("nan")
    return f


def tension_features(run, h):
    """A direct-tension run's regimes (its run.json, and its history: step, displacement, stress,
    cumulative link events)."""
    s, ev = h.stress.to_numpy() / MPA, h.events.to_numpy()
    pk = float(s.max())
    rise = h.iloc[:int(np.flatnonzero(s >= INITIAL_FIT_FRACTION * pk)[0])]
    sel = (rise.stress > 0) & (rise.displacement > 0)
    k = float(np.polyfit(rise.displacement[sel] * 1e3, rise.stress[sel] / MPA, 1)[0]) if sel.sum() >= 3 else float("nan")
    broken = np.flatnonzero(ev >= max(TENSION_ONSET_SHARE * run["links"], 1.0))
    # the last row before those breaks: a row is written after its steps' breaks, when a brittle crack has already dropped the stress
    onset = float(s[max(broken[0] - 1, 0)]) / pk if len(broken) else 1.0
    return {"tension_onset": onset, "tension_stiffness": k}


def case_features(folder):
    run, h, ev = read_case(folder)
    if run.get("test") == "tension":
        return tension_features(run, h)
    spec = run["case"]["specimen"]
    ip = int(h.tau.idxmax())
    peak = float(h.tau[ip]) / MPA
    cracks = concrete_cracks(ev)
    f = {"initial_stiffness": initial_stiffness(h), "plate_stiffness": plate_stiffness(h), "peak_tau": peak, "gamma_peak": float(h.gamma[ip]) * 1e6}
    f["peak_travel"] = float(h.displacement[ip]) * 1e3
    half = travel_at(h, HALF_PEAK * h.tau[ip])
    f["travel_ratio"] = float(h.displacement[ip] / half) if half > 0 else float("nan")
    f["onset_tau"] = float("nan")
    if len(cracks):   # the history row at or just after the first crack
        after = h[h.step >= int(cracks.step.min())]
        f["onset_tau"] = float((after.iloc[0] if len(after) else h.iloc[-1]).tau) / MPA
    post = h.iloc[ip:]
    below = post[post.tau < SOFTENING_LEVEL * h.tau[ip]]
    f["softening_disp"] = float((below.displacement.iloc[0] if len(below) else post.displacement.iloc[-1])
                                - h.displacement[ip]) * 1e3
    f["residual"] = float(h.tau.iloc[-1] / h.tau[ip])
    peak_step = int(h.step[ip])
    pre = cracks[cracks.step <= peak_step] if len(cracks) else cracks
    xs, band = shear_plane_band(spec)
    f["outside_fraction"] = float((np.abs(pre.x - xs) > band).mean()) if len(pre) else 0.0
    lo, hi = spec["shear_part_bottom"] * 1e-3, spec["shear_part_top"] * 1e-3
    f["prepeak_height"] = float(np.abs(pre.y - 0.5 * (lo + hi)).mean() * 1e3) if len(pre) else float("nan")
    f["bending_first"] = float(crack_sequence(spec, ev)["bending_before_shear"])
    f.update(location_features(spec, cracks, peak_step))
    sp = cracks[(cracks.y >= lo) & (cracks.y <= hi) & (np.abs(cracks.x - xs) <= 4 * band)] if len(cracks) else cracks
    f["band_offset"] = f["band_angle"] = float("nan")   # no band: not a vertical one on the plane
    if len(sp) >= BAND_MIN_CRACKS and np.ptp(sp.y) > 0:
        f["band_offset"] = float((sp.x - xs).mean() * 1e3)
        slope = np.polyfit(sp.y, sp.x, 1)[0]   # dx/dy: 0 for a vertical band
        f["band_angle"] = float(np.degrees(np.arctan(slope)))
    return f
