"""The specimen's geometry without YADE: the slots cut the shear part free at every disk size."""
import json

import numpy as np
import pytest

from yade_scripts.cases import ROOT
from yade_scripts.specimen import SpecimenGeometry, load_specimen


def _geometry(radius):
    d = json.loads((ROOT / "configs" / "specimen.json").read_text())
    return SpecimenGeometry(load_specimen({**{k: v for k, v in d.items() if not k.startswith("_")}, "radius": radius}))


@pytest.mark.parametrize("radius", [2.5, 4.0, 5.0, 7.0, 10.0])
def test_each_slot_cuts_a_full_row_between_block_and_shear_part(radius):
    """No disk of the right half may sit in the top slot's row, none of the left half in the bottom
    slot's: at 5 mm the 5 mm lower slot once fell between two rows and bonded the shear part to the
    lower block (peak 9.1 instead of ~4.2 N/mm2)."""
    g = _geometry(radius)
    cfg, (x, y) = g.cfg, g.xy.T * 1e3
    pitch = np.sqrt(3.0) * radius
    for centre, side in ((cfg.shear_part_top + 0.5 * cfg.slot_width, x >= cfg.shear_plane_x),
                         (cfg.shear_part_bottom - 0.5 * cfg.slot_width, x <= cfg.shear_plane_x)):
        gap = np.abs(y[side] - centre)
        assert gap.min() >= 0.999 * max(0.5 * cfg.slot_width, 0.5 * pitch)   # the row at the slot is gone
        # and the rows either side of the slot are one pitch apart or more: no link can bridge it
        above, below = y[side][y[side] > centre], y[side][y[side] < centre]
        assert above.min() - below.max() >= 2 * pitch * 0.999


def test_full_size_slots_are_the_5_mm_cuts_they_always_were():
    g = _geometry(2.5)
    x, y = g.xy.T * 1e3
    assert len(g.xy) == 2686                      # the study's disk count (README)
    assert not np.any((x >= 100) & (y > 200) & (y < 205)) and not np.any((x <= 100) & (y > 95) & (y < 100))


@pytest.mark.parametrize("radius", [2.5, 4.0, 5.0])
def test_eccentricity_is_realized_in_steps_where_a_plate_edge_passes_a_disk_centre(radius):
    """A plate holds whole disks: the eccentricity effect changes the specimen only where one of the
    plates' four edges (inner and outer, load and support) crosses a centre of the row it bears on.
    Those crossings, from the lattice's positions, are the steps realized_magnitude finds; between
    them the realized magnitude is flat (5 mm: u 0.77 is u 0.75, u 0.875 is u 1)."""
    from inverse.runs import effects
    d = json.loads((ROOT / "configs" / "specimen.json").read_text())
    spec = {**{k: v for k, v in d.items() if not k.startswith("_")}, "radius": radius}
    g = _geometry(radius)
    x, y = g.xy.T * 1e3
    top, bottom = x[y > y.max() - 0.5 * radius], x[y < y.min() + 0.5 * radius]
    xs, w = g.cfg.shear_plane_x, g.cfg.plate_width
    e0, e1 = spec["eccentricity"], effects.library()["effects"]["eccentricity"]["alternative"]
    # load plate: x <= xs - e and x >= xs - e - w; support plate: x >= xs + e and x <= xs + e + w
    crossings = np.concatenate([xs - top, xs - w - top, bottom - xs, bottom - xs - w])
    expected = np.unique(np.round((crossings[(crossings > e0) & (crossings < e1 - 1e-9)] - e0) / (e1 - e0), 6))
    r = effects.realized_magnitude("eccentricity", spec)
    # an edge exactly on a centre at u = 1 (a tie the floating point decides) may add a step there
    assert [s for s in np.round(r.steps, 6).tolist() if s < 1.0] == expected.tolist()
    assert r.at(0.0) == 0.0 and r.at(1.0) == 1.0
    between = np.concatenate([[0.0], expected, [1.0 + 1e-9]])
    for a, b in zip(between[:-1], between[1:]):   # flat between steps, rising across each
        inside = np.linspace(a + 1e-5, b - 1e-5, 5)
        assert len({r.at(u) for u in inside}) == 1
        if b <= 1.0:
            assert r.at(b + 1e-6) > r.at(b - 1e-5)
    if radius == 5.0:
        assert r.at(0.77) == r.at(0.75) and r.at(0.875) == r.at(1.0)
    assert effects.realized_magnitude("prestress", spec).at(0.3) == 0.3   # a stress is realized as given
