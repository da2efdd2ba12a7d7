"""Virtual uniaxial compression of a small hex block in YADE against the closed form."""
import pytest

from materials import params

calibrate = pytest.importorskip("yade_scripts.model.calibrate")

# closed form: materials/lattice.py (Griffiths & Mustoe 2001); bounds of the calibration issue
E_TOL_PCT, NU_TOL = 3.0, 0.02


@pytest.mark.parametrize("wc, assembly", [("0.6", "hex"), ("0.9", "hex"), ("0.9", "disordered-0.1")])
def test_block_hits_E_and_nu(wc, assembly):
    """hex: the closed form exactly; disordered-0.1: the stored factors, fitted at w/c 0.6 on a
    24 x 24 block, must carry over to the other set and a smaller block."""
    m = params.paper_set(wc, "test")
    r = calibrate.uniaxial_test(m, 0.0025, 0.1, n_cols=16, n_rows=16, load_steps=2000, settle_steps=4000,
                                assembly=assembly)
    assert abs(r["E_measured"] / r["E_target"] - 1) * 100 <= E_TOL_PCT
    assert abs(r["nu_measured"] - r["nu_target"]) <= NU_TOL
    assert r["kinetic_energy"] < 1e-9 * r["E_target"] * 1e-8  # at rest before measuring


def test_range_below_one_rejected():
    from yade_scripts.model.scene import Assembly
    lp = params.link_params(params.paper_set("0.6", "test"), 0.0025, 0.1)
    with pytest.raises(ValueError, match="interaction_range"):
        Assembly([[0, 0], [0.005, 0]], 0.0025, lp, interaction_range=0.9)


def test_meso_structure_modulus_within_hashin_shtrikman_bounds():
    """Aggregates 3x stiffer than the mortar: the block's measured E lies between the 2D
    Hashin-Shtrikman lower bound at the surely-stiff share of the material and the upper bound
    at the possibly-stiff share (link triangles: all three links aggregate, or at least one)."""
    import dataclasses
    from materials.lattice import hashin_shtrikman_2d
    agg = {"volume_fraction": 0.4, "diameter": [12.0, 20.0], "stiffness_ratio": 3.0, "strength_ratio": 1.0,
           "itz_factor": 1.0}
    m = dataclasses.replace(params.paper_set("0.6", "test"), aggregates=agg)
    r = calibrate.uniaxial_test(m, 0.0025, 0.1, n_cols=48, n_rows=56, load_steps=2000, settle_steps=6000)
    E_m = r["E_target"]   # the mortar phase has the set's E (hex: closed form exact)
    f_sure, f_some = r["aggregate_fraction"]
    lo = hashin_shtrikman_2d(E_m, 3.0 * E_m, m.nu, f_sure)[0]
    hi = hashin_shtrikman_2d(E_m, 3.0 * E_m, m.nu, f_some)[1]
    assert 0.15 < f_sure < f_some < 0.6
    assert lo <= r["E_measured"] <= hi, (lo, r["E_measured"], hi, f_sure, f_some)
    assert r["E_measured"] > 1.1 * E_m   # the aggregates stiffen: a homogeneous answer would fail
