"""Calibration and discrepancy, linearised (inverse.numbers.confounding), in a linear world where the
answer is known: targets and regimes are exact linear functions of the log factors and an effect."""
import numpy as np
import pytest

from inverse.numbers import confounding as cf
from inverse.numbers import signatures as sg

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


def test_inside_the_bounds_the_bounded_model_is_the_closed_form():
    k_true, u = np.log([1.25, 0.8, 1.1]), 0.6
    q_rec, f_rec = world(k_true, u)
    k_d = k_true + np.array([0.05, -0.03, 0.02])
    q_d, f_d = world(k_d, 0.0)
    A = cf.carried(J_F, J_Q)
    model = cf.bounded_model(f_d, J_F, J_Q, k_d, np.exp(q_rec), q_d, [0.1, 0.05, 0.05], [0.05, 5.0])
    f, q, k = model(np.ones(3), np.zeros(3))
    assert f == pytest.approx(cf.determined_regimes(f_d, A, q_rec, q_d), abs=1e-9) and q == pytest.approx(np.exp(q_rec), abs=1e-9)
    f, q, k = model(np.exp(u * S_Q), u * S_F)   # the truth's effect taken out: its factors and regimes
    assert k == pytest.approx(k_true, abs=1e-9) and f == pytest.approx(f_rec, abs=1e-9) and q == pytest.approx(np.exp(q_rec), abs=1e-9)


def test_a_bound_leaves_the_targets_a_residual_that_an_effect_can_explain():
    """By hand, targets that each follow one factor: mu needs log k_friction -4 (0.5 per log factor,
    e^-2 of the model's), beyond the bound log 0.05 = -3.0. The factor stops there and mu is
    e^(0.5 log 0.05) = 0.224 against the record's 0.135; an effect that lowers log mu by 1.0 brings
    the step to -2.0, inside."""
    J_q, J_f = np.diag([1.0, 0.5, 1.0]), np.array([[2.0, 1.0, 0.0]])
    lo = np.log(0.05)
    model = cf.bounded_model([10.0], J_f, J_q, np.zeros(3), np.exp([0.1, -2.0, 0.05]), np.zeros(3), [0.2, 0.02, 0.1], [0.05, 5.0])
    f, q, k = model(np.ones(3), np.zeros(1))
    assert k == pytest.approx([0.1, lo, 0.05], abs=1e-6)
    assert q == pytest.approx(np.exp([0.1, 0.5 * lo, 0.05]), abs=1e-6)
    assert f == pytest.approx([10.0 + 0.2 + lo], abs=1e-6)
    f, q, k = model(np.exp([0.0, -1.0, 0.0]), np.array([0.3]))
    assert k == pytest.approx([0.1, -2.0, 0.05], abs=1e-9) and q == pytest.approx(np.exp([0.1, -2.0, 0.05]), abs=1e-9)
    assert f == pytest.approx([10.0 + 0.2 - 2.0 + 0.3], abs=1e-6)


def test_an_effect_that_turns_a_target_negative_is_fitted_within_the_bounds():
    """R < 0 for mu (a friction series the effect makes fall): no factor makes the model's mu
    negative, so the factors meet the other targets and mu keeps its residual, as small as the
    bounds let it be (friction at its lower bound, where the model's mu is nearest)."""
    J_q = np.diag([1.0, 0.5, 1.0])
    model = cf.bounded_model([0.0], np.zeros((1, 3)), J_q, np.zeros(3), [1.2, 0.3, 0.9], np.zeros(3), [0.1, 0.05, 0.1],
                             [0.05, 5.0])
    f, q, k = model(np.array([1.0, -0.1, 1.0]), np.zeros(1))
    assert k == pytest.approx([np.log(1.2), np.log(0.05), np.log(0.9)], abs=1e-6)
    assert q[1] == pytest.approx(-0.1 * np.exp(0.5 * np.log(0.05)), abs=1e-6)


def test_a_target_out_of_reach_is_not_traded_against_the_others():
    """The 5 mm Jacobian (log targets per log factor at the base set, J_SHEAR of the determination
    tests) and a record whose friction slope 0.018 no friction factor reaches: weighted as the
    others, its miss of 10 sd pulls the tensile strength 2.5 % above the record through
    d log mu / d log ft = -0.435; left out of reach, peak and ft are met and the slope stays as
    near as friction at its lower bound brings it."""
    J_q = np.array([[0.691, 0.044, 0.071], [0.03, 0.293, -0.435], [0.0, 0.0, 0.98]])
    q_d, q_rec = np.log([4.218, 0.750, 1.950]), np.array([4.640, 0.018, 1.755])
    args = ([0.0], np.zeros((1, 3)), J_q, np.zeros(3), q_rec, q_d, [0.08, 0.03, 0.04], [0.05, 5.0])
    _, q, _ = cf.bounded_model(*args)(np.ones(3), np.zeros(1))
    assert q[2] / q_rec[2] - 1 > 0.02
    _, q, k = cf.bounded_model(*args, out_of_reach=[1])(np.ones(3), np.zeros(1))
    assert q[[0, 2]] == pytest.approx(q_rec[[0, 2]], rel=1e-4) and k[1] == pytest.approx(np.log(0.05), abs=1e-6)


def test_a_factor_the_determination_held_stays_where_it_held_it():
    """The same record with friction held (its slope out of reach): the factor stays at the
    determined value (log 0.1 here) for any effect, where free it went to its lower bound; peak and
    ft are met by the other two, and the slope's residual is the model's at the held factor, what is
    left for an effect to explain."""
    J_q = np.array([[0.691, 0.044, 0.071], [0.03, 0.293, -0.435], [0.0, 0.0, 0.98]])
    q_d, q_rec = np.log([4.218, 0.750, 1.950]), np.array([4.640, 0.018, 1.755])
    k_d = np.array([0.0, 0.1, 0.0])
    model = cf.bounded_model([0.0], np.zeros((1, 3)), J_q, k_d, q_rec, q_d, [0.08, 0.03, 0.04], [0.05, 5.0],
                             out_of_reach=[1], held=[1])
    for R in (np.ones(3), np.array([1.1, 0.5, 0.95])):
        _, q, k = model(R, np.zeros(1))
        assert k[1] == pytest.approx(0.1, abs=1e-12)
        assert q[[0, 2]] == pytest.approx(q_rec[[0, 2]], rel=1e-4)
        assert q[1] == pytest.approx(R[1] * np.exp(q_d[1] + J_q[1] @ (k - k_d)), rel=1e-9)
    assert q[1] > 10 * q_rec[1]   # still out of reach: a residual, not met


def test_with_the_base_set_the_model_passes_through_both_simulated_points():
    """A world whose true slopes differ from the measured Jacobians: with the base set's values the
    model is exact at the base set, at k_d, and (the world being linear) on the segment between."""
    J_q_true, J_f_true = J_Q + np.array([[0.1, 0.0, 0.0], [0.0, -0.3, 0.0], [0.0, 0.0, 0.1]]), J_F * 1.5
    truth = lambda k: (Q0 + J_q_true @ k, F0 + J_f_true @ k)  # noqa: E731
    k_d = np.log([1.2, 0.5, 0.9])
    (q_d, f_d), base = truth(k_d), (F0, Q0)
    for point in (np.zeros(3), 0.5 * k_d, k_d):
        q_rec, f_rec = truth(point)
        model = cf.bounded_model(f_d, J_F, J_Q, k_d, np.exp(q_rec), q_d, [0.05, 0.02, 0.05], [0.05, 5.0], base)
        f, q, k = model(np.ones(3), np.zeros(3))
        assert k == pytest.approx(point, abs=1e-6) and f == pytest.approx(f_rec, abs=1e-6)
    model = cf.bounded_model(f_d, J_F, J_Q, k_d, np.exp(Q0), q_d, [0.05, 0.02, 0.05], [0.05, 5.0])   # from k_d alone
    assert np.abs(model(np.ones(3), np.zeros(3))[0] - F0).max() > 0.05


def test_the_prior_weighs_a_magnitude_by_the_factors_it_needs():
    """Factors (0.3, -0.6, 0) at u = 1 and 0 at u = 0 with sd 0.3: penalty (1 + 4) u^2, between the
    grid's points too (the factors are read linearly there, not the penalty: its chord at 0.55
    would be 0.5 (1.25 + 1.8))."""
    pen = cf.prior_on_magnitude(lambda u: u * np.array([0.3, -0.6, 0.0]), 0.3, grid=11)
    assert pen(0.0) == pytest.approx(0.0) and pen(1.0) == pytest.approx(5.0) and pen(0.5) == pytest.approx(1.25)
    assert pen(0.55) == pytest.approx(5.0 * 0.55 ** 2)
    assert cf.factor_penalty([0.3, 0.0, -0.15], 0.3) == pytest.approx(1.25)


def test_the_prior_is_exact_at_a_node_between_the_grid_points_and_has_its_minimum_off_them():
    """A friction factor that the record needs -0.3 log at u 0.875 and +0.9 at u 1 (a change
    measured at the nodes 0.875 and 1, linear between): it is 0 at u 0.90625, between the 21-point
    grid's 0.9 and 0.95, and the penalty's minimum is there. Read without the node, the factor at
    0.875 is the mean of the grid's 0.85 and 0.9; the penalty read linearly has its minimum on a
    grid point."""
    k = lambda u: np.array([np.interp(u, [0.0, 0.875, 1.0], [0.0, -0.3, 0.9])])  # noqa: E731
    pen = cf.prior_on_magnitude(k, 0.3, grid=21, nodes=[0.875, 1.0])
    assert pen(0.875) == pytest.approx(1.0)
    assert pen(0.9) == pytest.approx((0.06 / 0.3) ** 2)
    us = np.linspace(0.85, 1.0, 601)
    assert us[np.argmin([pen(u) for u in us])] == pytest.approx(0.90625)
    assert cf.prior_on_magnitude(k, 0.3, grid=21)(0.875) == pytest.approx(((-0.3 * 0.85 / 0.875 - 0.06) / 2 / 0.3) ** 2)


def test_a_signature_corrected_through_its_simulation_passes_through_it_and_keeps_u_0():
    """Emulated, the effect moves regime a by +1 at u = 1; simulated at u 0.5 it gives +2 there: the
    corrected signature is +4 u (through the simulation, nothing at u = 0), its spread the
    emulation's; a simulation at u = 0 leaves the emulation as it was."""
    mean = np.array([10.0, 5.0])
    sig = sg.signature([0.0, 1.0], [mean, mean + [1.0, 0.0]], [np.zeros(2), np.array([0.2, 0.1])])
    g = cf.corrected_signature(sig, 0.5, [12.0, 5.0])
    assert g(0.0)[0] == pytest.approx(mean)
    assert g(0.5)[0] == pytest.approx([12.0, 5.0])
    assert g(1.0)[0] == pytest.approx([14.0, 5.0])
    assert g(0.75)[1] == pytest.approx(sig(0.75)[1])
    assert cf.corrected_signature(sig, 0.0, [99.0, 99.0]) is sig


def test_a_penalty_corrected_through_the_simulated_factors_passes_through_them_and_keeps_u_0():
    """The emulated penalty is 4 u^2; the factors a hypothesis' checks settled on at u 0.5 have
    penalty 3 (the emulation's there: 1): corrected, 4 u^2 + 4 u, so 3 at 0.5, 0 at u = 0 and 8 at 1;
    a hypothesis at u = 0 keeps the emulation's."""
    pen = lambda u: 4.0 * u ** 2
    p = cf.corrected_penalty(pen, 0.5, 3.0)
    assert p(0.0) == pytest.approx(0.0) and p(0.5) == pytest.approx(3.0) and p(1.0) == pytest.approx(8.0)
    assert cf.corrected_penalty(pen, 0.0, 99.0) is pen
