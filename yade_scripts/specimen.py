"""Geometry of the one-plane shear specimen from its config: pure numpy, no YADE.

Coordinates in metres inside; the config is in mm (as the paper's drawings would be)."""
import json
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from materials.errors import ConfigError, require_fields, require_number
from yade_scripts.geometry import disordered_lattice

MM = 1e-3


@dataclass(frozen=True)
class SpecimenConfig:
    width: float
    height: float
    thickness: float
    radius: float
    shear_plane_x: float
    shear_part_bottom: float
    shear_part_top: float
    slot_width: float
    plate_width: float
    eccentricity: float
    prestress: float
    lateral_stress: float
    bar_rows: tuple
    bar_link_span: int
    gauge_length: float
    gauge_center: tuple
    interaction_range: float
    strength_cov: float
    seed: int
    rotation_locked_fraction: float
    steel_stiffness_factor: float
    packing_disorder: float

    @property
    def assembly(self):
        """The calibration entry (materials/calibration_factors.json) this packing needs."""
        return "hex" if self.packing_disorder == 0 else f"disordered-{self.packing_disorder:g}"

    @classmethod
    def from_dict(cls, d, source):
        d = {"packing_disorder": 0.0, **d}   # cases written before the option existed
        names = [f.name for f in fields(cls)]
        require_fields(source, d, names)
        pos = lambda f, hi=None: require_number(source, f, d[f], 0.0, hi, lo_open=True)
        for f in ("width", "height", "thickness", "radius", "slot_width", "plate_width", "gauge_length"):
            pos(f)
        W, H = d["width"], d["height"]
        require_number(source, "shear_plane_x", d["shear_plane_x"], 0.0, W, True, True)
        require_number(source, "shear_part_bottom", d["shear_part_bottom"], 0.0, H, True, True)
        require_number(source, "shear_part_top", d["shear_part_top"], d["shear_part_bottom"], H, True, True)
        # each plate (inner edge at the eccentricity from the shear plane) must fit on its block's top or bottom
        room = min(d["shear_plane_x"], W - d["shear_plane_x"]) - d["plate_width"]
        require_number(source, "eccentricity", d["eccentricity"], 0.0, max(room, 0.0))
        require_number(source, "prestress", d["prestress"], 0.0, None)
        require_number(source, "lateral_stress", d["lateral_stress"], 0.0, None)
        require_number(source, "interaction_range", d["interaction_range"], 1.0, np.sqrt(3.0), False, True)
        require_number(source, "strength_cov", d["strength_cov"], 0.0, 0.33)
        require_number(source, "rotation_locked_fraction", d["rotation_locked_fraction"], 0.0, 1.0)
        require_number(source, "steel_stiffness_factor", d["steel_stiffness_factor"], 0.0, 10.0, lo_open=True)
        require_number(source, "packing_disorder", d["packing_disorder"], 0.0, 0.25)
        if d["radius"] * 8 > min(W, H):
            raise ConfigError(source, "radius", f"small enough for 8 disks across (<= {min(W, H) / 8} mm)",
                              d["radius"])
        if not isinstance(d["bar_link_span"], int) or not 1 <= d["bar_link_span"] <= 20:
            raise ConfigError(source, "bar_link_span", "an integer in [1, 20] (disks per steel link)",
                              d["bar_link_span"])
        if not isinstance(d["seed"], int) or isinstance(d["seed"], bool):
            raise ConfigError(source, "seed", "an integer", d["seed"])
        if not isinstance(d["bar_rows"], list) or not all(isinstance(v, (int, float)) and 0 < v < 1
                                                            for v in d["bar_rows"]):
            raise ConfigError(source, "bar_rows", "a list of fractions in (0, 1)", d["bar_rows"])
        gc = d["gauge_center"]
        if not (isinstance(gc, list) and len(gc) == 2 and 0 < gc[0] < W and 0 < gc[1] < H):
            raise ConfigError(source, "gauge_center", f"[x, y] inside the specimen (0..{W}, 0..{H}) mm", gc)
        vals = {n: d[n] for n in names}
        vals["bar_rows"], vals["gauge_center"] = tuple(d["bar_rows"]), tuple(gc)
        return cls(**vals)


def load_specimen(path_or_dict, source=None):
    if isinstance(path_or_dict, dict):
        return SpecimenConfig.from_dict(path_or_dict, source or "specimen config")
    p = Path(path_or_dict)
    try:
        d = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ConfigError(p, "<file>", f"a readable JSON file ({e})") from None
    return SpecimenConfig.from_dict(d, p)


class SpecimenGeometry:
    """Disk centres and the groups the loading needs (indices into xy), in metres."""

    def __init__(self, cfg: SpecimenConfig):
        self.cfg = cfg
        R = cfg.radius * MM
        xy, radii = disordered_lattice(cfg.width * MM, cfg.height * MM, R, cfg.packing_disorder, cfg.seed + 104729)
        xs, yb, yt, g = cfg.shear_plane_x * MM, cfg.shear_part_bottom * MM, cfg.shear_part_top * MM, cfg.slot_width * MM
        x, y = xy[:, 0], xy[:, 1]
        # slots: from the right face down to the shear plane above the shear part, from the left below it.
        # A slot narrower than the row pitch still cuts the row nearest its centre line: without that,
        # 5 mm disks (pitch 8.7 mm) left the lower 5 mm slot uncut and the shear part bonded to the block.
        half = max(0.5 * g, 0.5 * np.sqrt(3.0) * R * (1 + 1e-6))
        top_slot = (x >= xs) & (np.abs(y - (yt + 0.5 * g)) < half)
        bottom_slot = (x <= xs) & (np.abs(y - (yb - 0.5 * g)) < half)
        keep = ~(top_slot | bottom_slot)
        self.xy, self.radii = xy[keep], radii[keep]
        self.radius = R   # nominal: the lattice spacing is 2 R
        x, y = self.xy[:, 0], self.xy[:, 1]
        ymin, ymax, xmin, xmax = y.min(), y.max(), x.min(), x.max()
        half = 0.5 * cfg.plate_width * MM
        e = cfg.eccentricity * MM
        # plates: inner edge at `eccentricity` from the shear plane, each on its own block's side
        self.load = np.flatnonzero((y > ymax - 0.5 * R) & (x <= xs - e) & (x >= xs - e - 2 * half))
        self.support = np.flatnonzero((y < ymin + 0.5 * R) & (x >= xs + e) & (x <= xs + e + 2 * half))
        self.upper = y > yt + 0.5 * g   # the blocks begin at the slots' centre lines
        self.lower = y < yb - 0.5 * g
        self.middle = ~self.upper & ~self.lower
        edge_l, edge_r = x < xmin + 0.5 * R, x > xmax - 0.5 * R
        self.prestress_left = np.flatnonzero(edge_l & (self.upper | self.lower))
        self.prestress_right = np.flatnonzero(edge_r & (self.upper | self.lower))
        self.lateral_left = np.flatnonzero(edge_l & self.middle)
        self.lateral_right = np.flatnonzero(edge_r & self.middle)
        self.row_spacing = np.sqrt(3.0) * R
        self.shear_plane_area = (yt - yb) * cfg.thickness * MM
        self.load_x = float(x[self.load].mean())
        self.support_x = float(x[self.support].mean())
        self.bars = self._bars(x, y, yb - g, yt + g, ymin, ymax)

    def _bars(self, x, y, lower_top, upper_bottom, ymin, ymax):
        """Pairs of horizontal neighbours along the row nearest each bar's height."""
        pairs = []
        for lo, hi in ((ymin, lower_top), (upper_bottom, ymax)):
            for frac in self.cfg.bar_rows:
                target = lo + frac * (hi - lo)
                rows = np.unique(np.round(y, 9))
                row_y = rows[np.argmin(np.abs(rows - target))]
                idx = np.flatnonzero(np.abs(y - row_y) < 1e-9)
                idx = idx[np.argsort(x[idx])]
                span = int(self.cfg.bar_link_span)
                anchors = idx[::span]
                pairs += [(int(a), int(b)) for a, b in zip(anchors[:-1], anchors[1:])]
        return pairs

    def gauge_points(self):
        """Index pairs of the disks nearest each gauge end, for the 0, 45 and 90 degree gauges."""
        cx, cy = (np.asarray(self.cfg.gauge_center) * MM)
        half = 0.5 * self.cfg.gauge_length * MM
        out = {}
        for name, ang in (("eps_0", 0.0), ("eps_45", 45.0), ("eps_90", 90.0)):
            d = np.array([np.cos(np.radians(ang)), np.sin(np.radians(ang))]) * half
            ends = [np.argmin(np.linalg.norm(self.xy - (np.array([cx, cy]) + s * d), axis=1)) for s in (-1, 1)]
            out[name] = (int(ends[0]), int(ends[1]), np.radians(ang))
        return out
