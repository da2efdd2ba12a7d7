"""Eqs. 1-4 and Table 2 against the paper's printed numbers; bad input gets a clear error."""
import json
import subprocess
import sys

import pytest

from materials import params, strength
from materials.errors import ConfigError

# The paper prints the parenthesised Eq. values of Table 2 to two decimals. Computed from the
# printed f'c with the kgf/cm2 form of Eq. 1 they come out 2.82, 2.04 (ft) and 4.78, 3.36 (C):
# within one unit in the second decimal plus rounding of the paper's own inputs. We assert
# agreement within 0.03 N/mm2 (about 1%) and record the exact differences in table2.md.
PAPER_ROUNDING = 0.03  # N/mm2


@pytest.mark.parametrize("wc,ft_paper,c_paper", [("0.6", 2.80, 4.75), ("0.9", 2.05, 3.35)])
def test_eq1_eq4_reproduce_table2(wc, ft_paper, c_paper):
    fc = params.paper_facts()["concrete"][wc]["fc"]["value"]
    s = strength.strengths(fc)
    assert abs(s["ft_eq1"] - ft_paper) <= PAPER_ROUNDING
    assert abs(s["cohesion_eq4"] - c_paper) <= PAPER_ROUNDING
    # Eq. 4 is computed from Eq. 1's ft, as the paper does
    assert s["cohesion_eq4"] == pytest.approx(0.5 * (s["ft_eq1"] * fc) ** 0.5, rel=1e-12)


def test_eq1_by_hand_in_kgf_units():
    # f'c = 30 N/mm2 = 305.915 kgf/cm2; log10 -> 2.4856 * 0.84 = 2.0879 -> 122.41;
    # 0.22 * 122.41 = 26.93 kgf/cm2 = 2.641 N/mm2
    assert strength.ft_direct_tension(30.0) == pytest.approx(2.641, abs=1e-3)


@pytest.mark.parametrize("fc", [22.07, 32.39])
def test_eqs_against_the_ranges_of_section3(fc):
    # the ranges are stated for the paper's concretes; outside them Eq. 2 drifts below 0.1 f'c
    s = strength.strengths(fc)
    assert s["ft_eq1"] < 0.1 * fc                       # "less than 0.1 f'c"
    assert 0.09 <= s["ft_eq2"] / fc <= 0.15             # "approximately between 0.1 and 0.15 f'c"
    assert 0.13 <= s["ft_eq3"] / fc <= 0.20             # "about 0.15 f'c" (0.165 at 32 N/mm2)
    assert s["ft_eq1"] < s["ft_eq2"] < s["ft_eq3"]


def test_cli_prints_one_json_object():
    out = subprocess.run([sys.executable, "-m", "materials.strength", "47.5"], capture_output=True, text=True,
                         check=True).stdout
    d = json.loads(out)
    assert set(d) == {"fc", "ft_eq1", "ft_eq2", "ft_eq3", "cohesion_eq4"}
    assert d["cohesion_eq4"] == pytest.approx(strength.cohesion(d["ft_eq1"], 47.5))


@pytest.mark.parametrize("arg", ["0", "-3", "abc"])
def test_cli_rejects_bad_fc(arg):
    p = subprocess.run([sys.executable, "-m", "materials.strength", arg], capture_output=True, text=True)
    assert p.returncode == 2 and "FC" in p.stderr or "fc" in p.stderr


def test_four_paper_sets():
    sets = {s.name: s for s in params.all_paper_sets()}
    assert set(sets) == {"wc0.6-test", "wc0.6-eq", "wc0.9-test", "wc0.9-eq"}
    assert sets["wc0.6-test"].cohesion == 5.40 and sets["wc0.9-test"].ft == 2.17
    assert sets["wc0.6-eq"].ft == pytest.approx(strength.ft_direct_tension(32.39))
    assert sets["wc0.9-eq"].E == sets["wc0.9-test"].E == 17600.0


def _write(tmp_path, **over):
    d = params.paper_set("0.6", "test").to_dict()
    d.update(over)
    for k in [k for k, v in over.items() if v is None]:
        del d[k]
    p = tmp_path / "mat.json"
    p.write_text(json.dumps(d))
    return str(p)


@pytest.mark.parametrize("over,field", [({"E": -1.0}, "E"), ({"E": 0}, "E"), ({"nu": 0.4}, "nu"),
                                        ({"nu": -1.0}, "nu"), ({"cohesion": -2}, "cohesion"),
                                        ({"ft": "high"}, "ft"), ({"friction": None}, "friction"),
                                        ({"fc": 0.0}, "fc")])
def test_bad_material_file_names_file_field_and_range(tmp_path, over, field):
    path = _write(tmp_path, **over)
    with pytest.raises(ConfigError) as e:
        params.material_set(path)
    msg = str(e.value)
    assert path in msg and f"'{field}'" in msg
    assert ("must be" in msg)


def test_broken_json_is_named(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{ not json")
    with pytest.raises(ConfigError, match="bad.json"):
        params.material_set(str(p))


def test_table2_written(results_dir):
    from postprocess import materials_table   # the results folder is read when it writes, not at import
    materials_table.main([])
    import pandas as pd
    df = pd.read_csv(results_dir / "materials" / "table2.csv")
    row = df[(df.wc == 0.6) & (df.entry == "ft Eq. 1 (N/mm2)")].iloc[0]
    assert row.paper == 2.80 and row.computed == pytest.approx(strength.ft_direct_tension(32.39))
    assert (results_dir / "materials" / "table2.md").exists()
