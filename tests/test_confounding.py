"""Calibration and discrepancy, linearised (postprocess.confounding), in a linear world where the
answer is known: targets and regimes are exact linear functions of the log factors and an effect."""
import numpy as np
import pytest

from postprocess import confounding as cf

RNG = np.random.default_rng(7)
J_Q = np.array([[0.9, 0.3, 0.2], [0.05, 0.8, -0.1], [0.1, 0.0, 1.0]])   # log targets per log factor
J_F = np.array([[0.0, 0.0, 0.0], [1.2, 0.1, 0.6], [-0.05, 0.02, 0.1]])   # regimes per log factor
Q0, F0 = np.log([4.2, 0.8, 2.6]), np.array([37.0, 2.4, 0.69])
S_Q, S_F = np.array([0.08, -0.02, 0.05]), np.array([-1.5, 0.3, 0.04])   # one effect at u = 1


def world(logk, u):
    return Q0 + J_Q @ logk + u * S_Q, F0 + J_F @ logk + u * S_F


def test_parameter_offsets_leave_no_gap_once_determined():
    """Truth = offsets only; a determination that stopped short of the targets (the checked point
    misses by a few %) is carried to them: the regimes agree and the offsets are recovered."""
    k_true = np.log([0.8, 1.3, 0.85])
    q_rec, f_rec = world(k_true, 0.0)
    k_d = k_true + np.array([0.03, -0.04, 0.02])            # the nearest checked point
    q_d, f_d = world(k_d, 0.0)
    A = cf.carried(J_F, J_Q)
    assert cf.determined_regimes(f_d, A, q_rec, q_d) == pytest.approx(f_rec, abs=1e-12)
    assert cf.parameters(k_d, J_Q, q_rec, q_d) == pytest.approx(k_true, abs=1e-12)


def test_an_effect_leaves_its_projected_signature_and_is_taken_out_of_the_parameters():
    k_true, u = np.log([1.25, 0.8, 1.1]), 0.6
    q_rec, f_rec = world(k_true, u)
    # the determination absorbs the effect's change of the targets into the parameters
    k_d = k_true + np.linalg.solve(J_Q, u * S_Q)
    q_d, f_d = world(k_d, 0.0)
    assert q_d == pytest.approx(q_rec, abs=1e-12)
    assert not np.allclose(k_d, k_true, atol=1e-3)           # the absorbed parameters are wrong ...
    A = cf.carried(J_F, J_Q)
    gap = f_rec - cf.determined_regimes(f_d, A, q_rec, q_d)
    assert gap == pytest.approx(cf.after_determination(u * S_F, u * S_Q, A), abs=1e-12)   # ... the gap is P(u)
    assert cf.parameters(k_d, J_Q, q_rec, q_d, u * S_Q) == pytest.approx(k_true, abs=1e-12)


def test_an_effect_the_parameters_can_mimic_leaves_no_gap():
    """An effect whose regimes change is exactly what its target change implies through the
    parameters (S_f = A S_q) is indistinguishable from an offset: no signature after determination."""
    A = cf.carried(J_F, J_Q)
    assert cf.after_determination(A @ S_Q, S_Q, A) == pytest.approx(np.zeros(3), abs=1e-12)
    assert np.abs(cf.after_determination(S_F, S_Q, A)).max() > 0.1
