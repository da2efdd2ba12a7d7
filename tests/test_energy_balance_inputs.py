"""The energy-balance command's config is checked before any run (file and field named), and its
summary reads the last row of a run's balance as the ledger wrote it."""
import json

import pytest

from materials.errors import ConfigError
from postprocess.energy_balance import TERMS, markdown, summary
from yade_scripts import energy_balance
from yade_scripts.cases import ROOT

CFG = json.loads((ROOT / "configs/energy-balance.json").read_text())


@pytest.mark.parametrize("change, field", [
    ({"variants": {"x": {"dashpot_ratio": -0.1}}}, "dashpot_ratio"),
    ({"variants": {"x": {"dashpots": 0.05}}}, "dashpots"),
    ({"tolerance": 0.0}, "tolerance"),
    ({"energy_interval": 0}, "energy_interval"),
    ({"colour": "red"}, "colour"),
    ({"specimen_overrides": {"plate_friction": 0.3}}, "plate_friction"),
])
def test_a_bad_field_is_named_with_its_file(tmp_path, change, field):
    p = tmp_path / "eb.json"
    p.write_text(json.dumps({**CFG, **change}))
    with pytest.raises(ConfigError) as e:
        energy_balance.load_config(p)
    assert str(p) in str(e.value) and field in str(e.value)


def test_the_shipped_config_gives_one_case_per_variant_with_the_balance_on():
    cfg, cases = energy_balance.load_config(ROOT / "configs/energy-balance.json")
    assert list(cases) == list(cfg["variants"])
    assert all(c["loading"]["energy_interval"] == cfg["energy_interval"] for c in cases.values())
    assert cases["link-dashpots"]["material"]["dashpot_ratio"] == 0.05
    assert "dashpot_ratio" not in cases["global-damping"]["material"]


def test_the_summary_is_the_last_rows_shares_of_the_work_in():
    row = dict.fromkeys(TERMS, 0.0)
    first = {**row, "step": 10, "plate_travel": 0.0, "work_plate": 1.0, "elastic": 0.9, "residual": 0.1}
    last = {**row, "step": 20, "plate_travel": 1e-4, "work_plate": 8.0, "work_edges": 2.0, "elastic": 4.0, "damping": 3.0,
            "cracks": 2.5, "kinetic": 0.3, "residual": 0.02}
    s = summary([first] + [last] * 9)
    assert s["work_in_J"] == 10.0 and s["shares"]["damping"] == 0.3 and s["shares"]["cracks"] == 0.25
    assert s["largest_residual_after_first_tenth"] == 0.02   # the first row (of ten) left out
    page = markdown({"tolerance": 0.02, "material_set": "m", "seed": 1, "radius_mm": 2.5,
                     "variants": {"v": {**s, "closes": True}}})
    assert "| v | 10.000 | 3.0% | 40.0% | 30.0% |" in page and "+2.00%" in page


def test_the_report_shows_the_balance_from_its_files(tmp_path, monkeypatch):
    import shutil
    from postprocess import report as rep
    from postprocess.energy_balance import figure
    root = tmp_path / "results"
    shutil.copytree(ROOT / "tests" / "fixtures" / "study-tiny", root / "tiny")
    rows = [{**dict.fromkeys(TERMS, 0.0), "step": k, "plate_travel": 1e-6 * k, "work_plate": 0.1 * k,
             "elastic": 0.05 * k, "damping": 0.049 * k, "residual": 0.01} for k in range(1, 11)]
    (root / "energy-balance").mkdir()
    figure({"v": rows}, root / "energy-balance" / "energy.png")
    s = {"tolerance": 0.02, "material_set": "wc0.6-test", "seed": 1, "radius_mm": 2.5, "variants": {"v": {**summary(rows), "closes": True}}}
    (root / "energy-balance" / "summary.json").write_text(json.dumps(s))
    monkeypatch.setenv("DEFA_RESULTS", str(root))
    md = (rep.build("tiny") / "index.md").read_text()
    assert "## Where the work went: the energy balance" in md and "figures/energy-balance.png" in md
    assert "| v | 1.000 | 0.0% | 50.0% | 49.0% |" in md and "+1.00%" in md
