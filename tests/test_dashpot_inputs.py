"""The dashpots' inputs: a damping ratio outside [0, 1] or not a number, in a material set or in
the dashpot-effect config, is named with its file and field before any run."""
import json

import pytest

from materials import params
from materials.errors import ConfigError
from yade_scripts import material_effect
from yade_scripts.cases import ROOT

BASE = params.paper_set("0.6", "test").to_dict()


@pytest.mark.parametrize("bad", [-0.05, 1.5, "abc", None, float("nan")])
def test_a_bad_damping_ratio_in_a_material_set_is_named(bad):
    with pytest.raises(ConfigError) as e:
        params.MaterialSet.from_dict({**BASE, "dashpot_ratio": bad}, "mat.json")
    assert "mat.json" in str(e.value) and "dashpot_ratio" in str(e.value)


def test_dashpots_off_leave_a_sets_name_and_hash_as_before():
    assert "dashpot_ratio" not in params.MaterialSet.from_dict({**BASE, "dashpot_ratio": 0.0}, "m").to_dict()
    assert params.MaterialSet.from_dict({**BASE, "dashpot_ratio": 0.05}, "m").mechanisms == ["dashpot_ratio"]


@pytest.mark.parametrize("change, field", [({"dashpot_ratio": 0.0}, "change"), ({"dashpot_ratio": -1.0}, "dashpot_ratio"),
                                           ({"dashpot": 0.05}, "dashpot"), ({"dashpot_ratio": "x"}, "dashpot_ratio")])
def test_a_bad_change_in_the_dashpot_effect_config_is_named(tmp_path, change, field):
    cfg = json.loads((ROOT / "configs/dashpot-effect.json").read_text())
    p = tmp_path / "effect.json"
    p.write_text(json.dumps({**cfg, "change": change}))
    with pytest.raises(ConfigError) as e:
        material_effect.load_config(p)
    assert str(p) in str(e.value) and field in str(e.value)


def test_the_effect_page_names_the_slowest_speed_at_which_a_regime_differs():
    from postprocess.resolution_summary import effect_markdown, set_ups_against
    rows = lambda m: [{"peak_tau": m + 0.01 * k} for k in range(8)]   # noqa: E731
    # without the change 5.0 at both speeds; with it 5.0 at 1 x (no change) and 5.5 at 4 x (many se away)
    by = set_ups_against({1.0: rows(5.0), 4.0: rows(5.0)}, {"c": {1.0: rows(5.0), 4.0: rows(5.5)}}, {"c": {}})["c"]["radii"]
    for t in by.values():
        for c in t["features"].values():
            c["change_rel"], c["matters"] = (c["mean"] - c["own_mean"]) / c["own_mean"], c["differs"]
        t["matter"] = t["differ"]
    s = {"name": "e", "change": {}, "material_set": "m", "seeds": list(range(8)), "radius_mm": 2.5, "by_speed": by,
         "first_speed_that_differs": 4.0, "first_speed_that_matters": 4.0, "tolerance_rel": 0.05}
    assert by["4"]["differ"] == ["peak_tau"] and by["1"]["differ"] == []
    assert "slowest speed at which some regime differs: 4 x" in effect_markdown(s)
    assert "From 4 x the plate speed on, some regime changes by 5% or more" in effect_markdown(s)
    assert "no regime differs beyond seed scatter at any speed run, up to 4 x" in \
        effect_markdown({**s, "first_speed_that_differs": None, "first_speed_that_matters": None})
