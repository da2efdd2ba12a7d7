"""Geometry of the one-plane shear specimen from its config: pure numpy, no YADE.

Coordinates in metres inside; the config is in mm (as the paper's drawings would be)."""
from dataclasses import dataclass

import numpy as np

from materials import params, schema
from materials.errors import ConfigError, require_number
from materials.seeds import stream
from materials.schema import integer, list_of, nullable, number, optional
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
    plate_friction: float = None

    @property
    def assembly(self):
        """The calibration entry (materials/calibration_factors.json) this packing needs."""
        return params.assembly_name(self.packing_disorder)

    # the specimen file's schema (lengths mm, stresses N/mm2); the constraints between fields follow in from_dict
    SCHEMA = {
        "width": number(0.0, 5000.0, lo_open=True), "height": number(0.0, 5000.0, lo_open=True),
        "thickness": number(0.0, 1000.0, lo_open=True), "radius": number(0.0, 100.0, lo_open=True),
        "shear_plane_x": number(0.0, 5000.0, lo_open=True), "shear_part_bottom": number(0.0, 5000.0, lo_open=True),
        "shear_part_top": number(0.0, 5000.0, lo_open=True), "slot_width": number(0.0, 500.0, lo_open=True),
        "plate_width": number(0.0, 5000.0, lo_open=True), "eccentricity": number(0.0, 5000.0),
        "prestress": number(0.0, 50.0), "lateral_stress": number(0.0, 50.0),
        "bar_rows": list_of(number(0.0, 1.0, lo_open=True, hi_open=True), 0, 10),
        "bar_link_span": integer(1, 20), "gauge_length": number(0.0, 5000.0, lo_open=True),
        "gauge_center": list_of(number(0.0, 5000.0, lo_open=True), 2, 2),
        "interaction_range": number(1.0, float(np.sqrt(3.0)), hi_open=True),
        "strength_cov": number(0.0, 0.33), "seed": integer(0, 2 ** 32 - 1),
        "rotation_locked_fraction": number(0.0, 1.0), "steel_stiffness_factor": number(0.0, 10.0, lo_open=True),
        "packing_disorder": optional(number(0.0, 0.25), 0.0),
        "plate_friction": optional(nullable(number(0.0, 2.0))),   # null: glued plates (yade_scripts/model/plates.py)
    }

    @classmethod
    def from_dict(cls, d, source):
        d = schema.check_fields(d, cls.SCHEMA, str(source))
        W, H = d["width"], d["height"]
        require_number(source, "shear_plane_x", d["shear_plane_x"], 0.0, W, True, True)
        require_number(source, "shear_part_bottom", d["shear_part_bottom"], 0.0, H, True, True)
        require_number(source, "shear_part_top", d["shear_part_top"], d["shear_part_bottom"], H, True, True)
        # each plate (inner edge at the eccentricity from the shear plane) must fit on its block's top or bottom
        room = min(d["shear_plane_x"], W - d["shear_plane_x"]) - d["plate_width"]
        require_number(source, "eccentricity", d["eccentricity"], 0.0, max(room, 0.0))
        if d["radius"] * 8 > min(W, H):
            raise ConfigError(source, "radius", f"small enough for 8 disks across (<= {min(W, H) / 8} mm)",
                              d["radius"])
        gc = d["gauge_center"]
        if not (0 < gc[0] < W and 0 < gc[1] < H):
            raise ConfigError(source, "gauge_center", f"[x, y] inside the specimen (0..{W}, 0..{H}) mm", gc)
        if d["gauge_length"] >= min(W, H):
            raise ConfigError(source, "gauge_length", f"shorter than the specimen's smaller side ({min(W, H)} mm)",
                              d["gauge_length"])
        d["bar_rows"], d["gauge_center"] = tuple(d["bar_rows"]), tuple(gc)
        return cls(**d)


def load_specimen(path_or_dict, source=None):
    if isinstance(path_or_dict, dict):
        return SpecimenConfig.from_dict(path_or_dict, source or "specimen config")
    return SpecimenConfig.from_dict(schema.read_json(path_or_dict), path_or_dict)


class SpecimenGeometry:
    """Disk centres and the groups the loading needs (indices into xy), in metres."""

    def __init__(self, cfg: SpecimenConfig):
        self.cfg = cfg
        R = cfg.radius * MM
        xy, radii = disordered_lattice(cfg.width * MM, cfg.height * MM, R, cfg.packing_disorder, stream(cfg.seed, "packing"))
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
        pitch = np.sqrt(3.0) * self.radius
        row = np.round((y - ymin) / pitch)   # the lattice row of each disk (a disordered packing moves disks < pitch / 2)
        for lo, hi in ((ymin, lower_top), (upper_bottom, ymax)):
            for frac in self.cfg.bar_rows:
                target = np.round((lo + frac * (hi - lo) - ymin) / pitch)
                rows = np.unique(row[(y >= lo) & (y <= hi)])
                idx = np.flatnonzero(row == rows[np.argmin(np.abs(rows - target))])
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
