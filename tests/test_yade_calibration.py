"""Virtual uniaxial compression of a small hex block in YADE against the closed form."""
import pytest

from materials import params

calibrate = pytest.importorskip("yade_scripts.calibrate")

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
    from yade_scripts.scene import Assembly
    lp = params.link_params(params.paper_set("0.6", "test"), 0.0025, 0.1)
    with pytest.raises(ValueError, match="interaction_range"):
        Assembly([[0, 0], [0.005, 0]], 0.0025, lp, interaction_range=0.9)
