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
