"""Controllers: convergence with the exact model, the RBF sign, s = 0, saturation, bad input."""

import warnings

import numpy as np
import pytest

from fxtrbf.control import (
    ComputedTorque,
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
    TorqueSaturationWarning,
)
from fxtrbf.control.bounds import reaching_time_bound, settling_time_bound, sliding_time_bound
from fxtrbf.control.sliding.rbf import RBFParameters
from fxtrbf.control.sliding.reaching import unit_direction
from fxtrbf.errors import InvalidParameter, InvalidState, SimulationDiverged
from fxtrbf.robot.model import RobotModel
from fxtrbf.sim.reference import QuinticMove
from fxtrbf.sim.simulator import simulate

Q_HOLD = np.array([0.3, 0.6])


def hold(q):
    return QuinticMove(q, q, 0.0, 1.0)


@pytest.mark.parametrize("seed, size", [(0, 0.02), (1, 0.3), (2, 0.45), (3, 0.45)])
def test_fxtsmc_with_exact_model_reaches_s_0_and_mu_within_the_bounds(paper_arm, seed, size):
    gains = FixedTimeGains()
    e0 = np.random.default_rng(seed).uniform(-size, size, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TorqueSaturationWarning)
        result = simulate(paper_arm, FixedTimeSMC(paper_arm, gains), hold(Q_HOLD),
                          duration=10.0, q0=Q_HOLD + e0)
    s_norm = np.linalg.norm(result.s, axis=1)
    reached = np.flatnonzero(s_norm <= gains.boundary_layer)
    t_reach = result.t[reached[0]]
    outside = np.flatnonzero(np.any(np.abs(result.e) > gains.mu, axis=1))
    t_settle = result.t[outside[-1] + 1] if len(outside) else 0.0
    assert t_reach < reaching_time_bound(gains, 2)
    assert t_settle < settling_time_bound(gains, 2)
    assert np.abs(result.e[-1]).max() < 1e-6
    assert s_norm[-1] < 1e-5


def test_bounds_scale_as_the_lemma_says():
    """(51) is inversely proportional to the reaching gains, (55) to the surface gains, and
    (44) is their sum; the weakest joint decides."""
    base = FixedTimeGains()
    fast = FixedTimeGains(k1=40.0, k2=40.0, c1=10.0, c2=2.0)
    assert reaching_time_bound(fast, 3) == pytest.approx(reaching_time_bound(base, 3) / 2)
    assert sliding_time_bound(fast, 3) == pytest.approx(sliding_time_bound(base, 3) / 2)
    assert settling_time_bound(base, 3) == pytest.approx(
        reaching_time_bound(base, 3) + sliding_time_bound(base, 3))
    weakest = FixedTimeGains(k1=(20.0, 80.0), k2=(80.0, 20.0))
    assert reaching_time_bound(weakest, 2) == pytest.approx(reaching_time_bound(base, 2))


@pytest.mark.parametrize("name", ["paper_arm", "ur5", "panda"])
def test_default_gains_transfer_between_robots(name):
    robot = RobotModel.load(name)
    q = 0.5 * (robot.lower_position_limit + robot.upper_position_limit) * 0.5 + 0.1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TorqueSaturationWarning)
        fxtsmc = simulate(robot, FixedTimeSMC(robot), hold(q), duration=3.0, q0=q + 0.2)
        result = simulate(robot, FixedTimeSMCRBF(robot), hold(q), duration=5.0, q0=q + 0.2)
    assert np.abs(fxtsmc.e[-1]).max() < 1e-6
    assert np.abs(result.e[-1]).max() < 1e-5
    chatter = np.mean(np.abs(np.diff(result.tau[-500:], axis=0)))
    assert chatter < 1e-3


def test_torque_gains_of_the_paper_arm_are_refused_on_ur5(ur5, paper_arm):
    """Gains in N m that suit the 2-DoF arm do not suit UR5's wrist (1/1000 of the inertia):
    the sampled loop would be unstable at 1 kHz, and the controller says so."""
    k = float(np.min(np.diag(paper_arm.mass(paper_arm.neutral()))))  # ~0.88 kg m^2 (joint 2)
    raw = FixedTimeGains(k1=20 * k, k2=20 * k, k3=2 * k, boundary_layer=0.05, scaling="none")
    FixedTimeSMC(paper_arm, raw)  # fine on the arm they were made for
    with pytest.raises(InvalidParameter, match="control period 1 ms is too long for ur5"):
        FixedTimeSMC(ur5, raw)
    scaled = FixedTimeSMC(ur5, FixedTimeGains(boundary_layer=0.05))  # as accelerations
    assert scaled.fastest_rate * scaled.period < 2.0


def test_a_period_too_long_is_refused_for_every_controller(panda):
    tight = FixedTimeGains(boundary_layer=0.05)
    for make in (lambda: FixedTimeSMC(panda, tight, period=0.05),
                 lambda: FixedTimeSMC(panda, period=0.2),  # the default layer: a slower loop
                 lambda: SlidingModeControl(panda, period=0.05),
                 lambda: FixedTimeSMC(panda, FixedTimeGains(boundary_layer=0.05, scaling="inertia"),
                                      period=0.05),
                 lambda: FixedTimeSMCRBF(panda, rbf=RBFParameters(adaptation_gain=400.0),
                                         period=0.02),  # refused for its adaptation
                 lambda: ComputedTorque(panda, period=0.3)):
        with pytest.raises(InvalidParameter, match="too long|too large for a 20 ms period"):
            make()


def test_the_period_check_is_right_about_divergence(paper_arm):
    """Just inside the bound the loop settles; well outside it, it diverges."""
    gains = FixedTimeGains(k3=20.0, boundary_layer=0.01)
    rate = FixedTimeSMC(paper_arm, gains, period=1e-6).fastest_rate
    q = np.array([0.3, 0.6])
    inside = simulate(paper_arm, FixedTimeSMC(paper_arm, gains, period=1.5 / rate), hold(q),
                      duration=2.0, q0=q + 0.01)
    assert np.abs(inside.e[-1]).max() < 1e-4
    with pytest.raises(InvalidParameter, match="too long"):
        FixedTimeSMC(paper_arm, gains, period=2.5 / rate)


def test_paper_mode_learns_gravity_while_holding(paper_arm):
    rbf = RBFParameters(adaptation_gain=200.0)
    tight = FixedTimeGains(boundary_layer=0.05, scaling="inertia")
    controller = FixedTimeSMCRBF(paper_arm, tight, rbf, mode="paper")
    result = simulate(paper_arm, controller, hold(Q_HOLD), duration=20.0)
    assert np.abs(result.e[-2000:]).max() < 1e-3
    eta = -paper_arm.gravity(result.q[-1])  # eta (26) at rest on the reference
    np.testing.assert_allclose(controller.estimate, eta, rtol=0.02)
    assert np.abs(result.e).max() > 5 * np.abs(result.e[-2000:]).max()  # it did have to learn


def _lyapunov_run(robot, sign, steps=3000, dt=1e-4):
    """Residual mode on the exact model plus an unknown torque W*^T phi(x) that the net can fit.

    Returns V3 (56) along the run: 1/2 s^T M s + 1/2 tr(W~^T F_W^-1 W~).
    """
    gains = FixedTimeGains(scaling="none", k1=5.0, k2=5.0, k3=0.5, boundary_layer=0.05)
    rbf = RBFParameters(adaptation_gain=2.0, sign=sign)
    controller = FixedTimeSMCRBF(robot, gains, rbf, mode="residual", period=dt)
    w_star = np.random.default_rng(7).normal(0, 20.0, controller.network.weights.shape)
    q, v = Q_HOLD + np.array([0.05, -0.05]), np.zeros(2)
    zero = np.zeros(2)
    values = []
    for k in range(steps):
        x = np.concatenate((q - Q_HOLD, v, Q_HOLD, zero, zero))
        phi = controller.network.features(x)
        w_tilde = w_star - controller.network.weights
        s = controller.surface.evaluate(q - Q_HOLD, v)[0]
        values.append(0.5 * s @ robot.mass(q) @ s + 0.5 * np.sum(w_tilde**2) / 2.0)
        tau = controller.step(k * dt, q, v, Q_HOLD, zero, zero).torque + w_star.T @ phi
        a = robot.forward_dynamics(q, v, tau)
        v = v + dt * a
        q = q + dt * v
    return np.array(values)


def test_lyapunov_function_does_not_increase_with_the_corrected_sign(paper_arm):
    v3 = _lyapunov_run(paper_arm, "lyapunov")
    assert np.max(np.diff(v3)) <= 1e-6 * v3[0]
    assert v3[-1] < v3[0]


def test_printed_sign_of_eq_34_makes_v3_grow(paper_arm):
    v3 = _lyapunov_run(paper_arm, "printed")
    assert v3[-1] > v3[0] + 1.0
    assert np.mean(np.diff(v3) > 0) > 0.9


def test_printed_sign_diverges_in_closed_loop(paper_arm):
    rbf = RBFParameters(adaptation_gain=200.0, sign="printed")
    controller = FixedTimeSMCRBF(paper_arm, rbf=rbf, mode="paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TorqueSaturationWarning)
        with pytest.raises(SimulationDiverged) as caught:
            simulate(paper_arm, controller, hold(Q_HOLD), duration=20.0, error_bound=0.5)
    assert len(caught.value.result) > 0


@pytest.mark.parametrize(
    "controller_type", [FixedTimeSMC, FixedTimeSMCRBF, SlidingModeControl, ComputedTorque]
)
@pytest.mark.parametrize("e", [0.0, 0.1, -0.1])
def test_no_nan_at_s_0_e_0_and_e_mu(paper_arm, controller_type, e):
    controller = controller_type(paper_arm)
    q_d = Q_HOLD.copy()
    q = q_d + e
    v = np.zeros(2)
    tau = controller(0.0, q, v, q_d, v, v)  # tests/test_uncompiled.py: no division by zero
    assert np.all(np.isfinite(tau))


def test_s_is_zero_on_the_reference_and_the_robust_term_vanishes(paper_arm):
    controller = FixedTimeSMC(paper_arm, FixedTimeGains(boundary_layer=0.0))
    zero = np.zeros(2)
    tau = controller(0.0, Q_HOLD, zero, Q_HOLD, zero, zero)
    np.testing.assert_allclose(controller.last_output.sliding_variable, 0.0)
    np.testing.assert_allclose(tau, paper_arm.gravity(Q_HOLD), atol=1e-12)


def test_unit_direction_with_and_without_boundary_layer():
    s = np.array([3e-3, 4e-3])
    np.testing.assert_allclose(unit_direction(s, 0.0), [0.6, 0.8])
    np.testing.assert_allclose(unit_direction(s, 0.05), s / 0.05)
    np.testing.assert_allclose(unit_direction(s, 0.05, "add"), s / (0.005 + 0.05))
    np.testing.assert_allclose(unit_direction(10 * s, 0.01), [0.6, 0.8])  # outside the layer
    np.testing.assert_allclose(unit_direction(np.zeros(2), 0.0), 0.0)


def test_saturation_clips_warns_and_counts(paper_arm):
    controller = FixedTimeSMC(paper_arm)
    zero = np.zeros(2)
    with pytest.warns(TorqueSaturationWarning, match="joint1"):
        tau = controller(0.0, Q_HOLD + 3.0, zero, Q_HOLD, zero, zero)
    assert np.all(np.abs(tau) <= paper_arm.effort_limit)
    assert controller.last_output.saturated and controller.saturated_ticks == 1
    assert np.abs(controller.last_output.commanded[0]) > paper_arm.effort_limit[0]
    controller.reset()
    assert controller.saturated_ticks == 0


def test_weights_can_be_saved_and_restored(paper_arm, tmp_path):
    controller = FixedTimeSMCRBF(paper_arm, mode="paper")
    simulate(paper_arm, controller, hold(Q_HOLD), duration=0.5)
    saved = controller.save_state(tmp_path / "weights.npz")
    weights = controller.weights
    other = FixedTimeSMCRBF(paper_arm, mode="paper")
    other.load_state(saved)
    np.testing.assert_array_equal(other.weights, weights)
    zero = np.zeros(2)
    q = Q_HOLD + 0.01
    controller.set_state(controller.get_state())  # a restored state restarts the clock
    np.testing.assert_allclose(other(0.0, q, zero, Q_HOLD, zero, zero),
                               controller(0.0, q, zero, Q_HOLD, zero, zero))
    with pytest.raises(InvalidParameter, match="shape"):
        other.set_state({"weights": np.zeros((3, 3))})


def test_controllers_share_one_interface(paper_arm):
    """On the reference at rest, with the exact model, every law reduces to gravity
    compensation; off it, every law pushes the error back (the torque beyond gravity opposes e)."""
    zero = np.zeros(2)
    gravity = paper_arm.gravity(Q_HOLD)
    for controller in (FixedTimeSMC(paper_arm), FixedTimeSMCRBF(paper_arm),
                       SlidingModeControl(paper_arm), ComputedTorque(paper_arm)):
        on = controller.update(0.0, Q_HOLD, zero, Q_HOLD, zero, zero)
        np.testing.assert_allclose(on.torque, gravity, atol=1e-9)
        np.testing.assert_allclose(on.sliding_variable, 0.0, atol=1e-12)
        controller.reset()
        off = controller.update(0.0, Q_HOLD + 0.01, zero, Q_HOLD, zero, zero)
        restoring = paper_arm.inverse_dynamics(Q_HOLD + 0.01, zero, zero) - off.torque
        assert np.all(np.linalg.solve(paper_arm.mass(Q_HOLD), restoring) > 0), type(controller)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: FixedTimeGains(mu=0.5), "mu must lie"),
        (lambda: FixedTimeGains(mu=-0.1), "mu must lie"),
        (lambda: FixedTimeGains(delta=0.9), "delta must be > 1"),
        (lambda: FixedTimeGains(v1=1.0), "v1 must be > 1"),
        (lambda: FixedTimeGains(v2=1.0), r"v2 must lie in \(0, 1\)"),
        (lambda: FixedTimeGains(v2=0.0), r"v2 must lie in \(0, 1\)"),
        (lambda: FixedTimeGains(k1=-1.0), "k1 must be > 0"),
        (lambda: FixedTimeGains(k3=(1.0, 0.0)), "k3 must be > 0"),
        (lambda: FixedTimeGains(boundary_layer=-1.0), "boundary_layer"),
        (lambda: RBFParameters(width=0.0), "width"),
        (lambda: RBFParameters(adaptation_gain=-1.0), "adaptation_gain"),
        (lambda: RBFParameters(nodes=0), "nodes"),
        (lambda: RBFParameters(widths=(1.0, -1.0)), "widths"),
    ],
)
def test_invalid_parameters_name_themselves(make, match):
    with pytest.raises(InvalidParameter, match=match):
        make()


def test_gains_of_the_wrong_length(paper_arm):
    with pytest.raises(InvalidParameter, match="one per joint"):
        FixedTimeSMC(paper_arm, FixedTimeGains(c1=(1.0, 2.0, 3.0)))


def test_rbf_centres_of_the_wrong_dimension(paper_arm):
    rbf = RBFParameters(centres=((0.0,) * 4, (1.0,) * 4))
    with pytest.raises(InvalidParameter, match=r"\(J, 10\)"):
        FixedTimeSMCRBF(paper_arm, rbf=rbf)


def test_bad_state_to_a_controller(paper_arm):
    controller = FixedTimeSMC(paper_arm)
    zero = np.zeros(2)
    with pytest.raises(InvalidState, match="q has NaN"):
        controller(0.0, [np.nan, 0.0], zero, zero, zero, zero)
    with pytest.raises(InvalidState, match="shape"):
        controller(0.0, zero, [0.0], zero, zero, zero)
    with pytest.raises(InvalidState, match="finite time"):
        controller(float("nan"), zero, zero, zero, zero, zero)


def test_bad_period(paper_arm):
    with pytest.raises(InvalidParameter, match="period"):
        FixedTimeSMC(paper_arm, period=0.0)


def test_saved_state_is_refused_by_a_controller_it_does_not_fit(paper_arm, panda, tmp_path):
    controller = FixedTimeSMCRBF(paper_arm, mode="paper")
    simulate(paper_arm, controller, hold(Q_HOLD), duration=0.2)
    path = controller.save_state(tmp_path / "weights.npz")
    for other, what in ((FixedTimeSMCRBF(paper_arm), "mode: saved 'paper', here 'residual'"),
                        (FixedTimeSMCRBF(paper_arm, mode="paper", rbf=RBFParameters(width=2.0)),
                         "layout"),
                        (FixedTimeSMCRBF(panda, mode="paper"), "joint_names")):
        with pytest.raises(InvalidParameter, match=what):
            other.load_state(path)
    same_layout = FixedTimeSMCRBF(paper_arm, mode="paper", rbf=RBFParameters(adaptation_gain=10.0))
    same_layout.load_state(path)  # other gains, same meaning of the weights
    np.testing.assert_array_equal(same_layout.weights, controller.weights)


@pytest.mark.parametrize("make", [FixedTimeSMC, FixedTimeSMCRBF, SlidingModeControl, ComputedTorque])
def test_controllers_survive_a_pickle_mid_run(ur5, make):
    import pickle

    controller = make(ur5)
    q, zero = ur5.neutral(), np.zeros(6)
    for k in range(5):
        controller.update(k * 1e-3, q + 0.01, zero, q, zero, zero)
    copy = pickle.loads(pickle.dumps(controller))
    for k in range(5, 8):
        a = controller.update(k * 1e-3, q + 0.02, zero, q, zero, zero)
        b = copy.update(k * 1e-3, q + 0.02, zero, q, zero, zero)
        np.testing.assert_array_equal(a.torque, b.torque)
    assert copy.model.unchecked is not controller.model.unchecked


def test_the_features_along_many_inputs_are_those_of_each_input(paper_arm):
    network = FixedTimeSMCRBF(paper_arm, rbf=RBFParameters(nodes=7)).network
    xs = np.random.default_rng(3).normal(0.0, 0.5, (40, 10))
    along = network.features_along(xs)
    assert along.shape == (40, network.nodes)
    for x, row in zip(xs, along):
        assert np.array_equal(row, network.features(x))  # the same kernel, bit for bit
    for bad in (xs[:, :9], xs[0], np.where(xs > 1.0, np.nan, xs)):
        with pytest.raises(InvalidParameter, match="network's inputs must be finite rows of 10"):
            network.features_along(bad)
