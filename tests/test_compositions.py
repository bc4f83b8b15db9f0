"""Compositions (fxtrbf.control.sliding, fxtrbf.control.SlidingMode): today's controllers as
compositions, each part's equation, properties, the validity rules, state, pickling, files, and
the compiled and uncompiled paths.
"""

import json
import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fxtrbf import (
    Composition,
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    RBFParameters,
    SlidingMode,
    SlidingModeControl,
    SMCGains,
    build_controller,
    simulate,
)
from fxtrbf.control import PRESETS as NAMED
from fxtrbf.control.sliding import compensators, reaching_laws, surfaces
from fxtrbf.errors import InvalidParameter, InvalidScenario
from fxtrbf.robot.perturb import add_payload, scale_link_mass
from fxtrbf.sim.reference import QuinticMove, default_sinusoid

TESTS = Path(__file__).parent
SURFACE_NAMES = tuple(surfaces.SURFACES)
LAW_NAMES = tuple(reaching_laws.REACHING_LAWS)


def valid_pairs():
    """Every (surface, law) pair the rules accept."""
    return [(s, r) for s in SURFACE_NAMES for r in LAW_NAMES
            if not (r == "super_twisting" and s == "nonsingular_terminal")]


# ------------------------------------------------------------------ today's controllers, composed
def _plant(robot):
    if robot.name == "ur5":
        return add_payload(robot, "tool0", 2.0)
    return scale_link_mass(robot, "link2", 1.3)


CASES = {
    "fxtsmc": (lambda m: FixedTimeSMC(m, FixedTimeGains(boundary_layer=0.05)),
               lambda: NAMED["fxtsmc"](FixedTimeGains(boundary_layer=0.05))),
    "fxtsmc_inertia": (lambda m: FixedTimeSMC(m, FixedTimeGains(scaling="inertia")),
                       lambda: NAMED["fxtsmc"](FixedTimeGains(scaling="inertia"))),
    "fxtsmc_rbf_residual": (lambda m: FixedTimeSMCRBF(m, rbf=RBFParameters(leakage="sigma", sigma=0.1)),
                            lambda: NAMED["fxtsmc_rbf"](rbf=RBFParameters(leakage="sigma", sigma=0.1))),
    "fxtsmc_rbf_paper": (lambda m: FixedTimeSMCRBF(m, mode="paper"),
                         lambda: NAMED["fxtsmc_rbf"](mode="paper")),
    "smc": (lambda m: SlidingModeControl(m), lambda: NAMED["smc"]()),
    "smc_inertia": (lambda m: SlidingModeControl(m, SMCGains(scaling="inertia")),
                    lambda: NAMED["smc"](SMCGains(scaling="inertia"))),
}


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("robot", ["paper_arm", "ur5"])
def test_a_composed_run_equals_todays_controller(case, robot, request):
    model = request.getfixturevalue(robot)
    old, composition = CASES[case]
    plant, reference = _plant(model), default_sinusoid(model)
    theirs = simulate(plant, old(model), reference, duration=1.5)
    ours = simulate(plant, SlidingMode.from_composition(model, composition()), reference,
                    duration=1.5)
    assert np.max(np.abs(theirs.q - theirs.q_d)) > 1e-6  # the run is not trivially exact
    np.testing.assert_allclose(ours.q, theirs.q, atol=1e-9, rtol=0)
    np.testing.assert_allclose(ours.tau, theirs.tau, atol=1e-9, rtol=0)
    np.testing.assert_allclose(ours.s, theirs.s, atol=1e-9, rtol=0)
    np.testing.assert_allclose(ours.weight_norm, theirs.weight_norm, atol=1e-9, rtol=0)


def test_the_default_composition_is_fxtsmc_with_default_gains(paper_arm):
    ours, theirs = SlidingMode(paper_arm), FixedTimeSMC(paper_arm)
    rng = np.random.default_rng(3)
    for k in range(20):
        state = [rng.normal(size=2) for _ in range(5)]
        np.testing.assert_array_equal(ours.step(k * 1e-3, *state).commanded,
                                      theirs.step(k * 1e-3, *state).commanded)


def test_the_automatic_adaptation_gain_is_resolved_as_fxtsmc_rbf_does(ur5):
    rbf = RBFParameters(adaptation_gain=None)
    ours = SlidingMode.from_composition(ur5, NAMED["fxtsmc_rbf"](rbf=rbf), period=4e-3)
    theirs = FixedTimeSMCRBF(ur5, rbf=rbf, period=4e-3)
    assert ours.adaptation_gain == theirs.adaptation_gain
    assert SlidingMode(ur5).adaptation_gain is None


# ------------------------------------------------------------------ each part's equation
def sig(x, p):
    return np.abs(x) ** p * np.sign(x)


def guarded(x, p, guard):
    """sig^p(x), linear inside |x| < guard, and its derivative (numpy statement)."""
    inside = np.abs(x) < guard
    value = np.where(inside, guard ** (p - 1.0) * x, sig(x, p))
    slope = np.where(inside, guard ** (p - 1.0), p * np.abs(np.where(inside, 1.0, x)) ** (p - 1.0))
    return value, slope


def numpy_surface(part, e, e_dot, integral):
    """``(s, d, g)`` of each surface from its printed equation."""
    if isinstance(part, surfaces.Linear):
        return e_dot + part.lam * e, part.lam * e_dot, 1.0
    if isinstance(part, surfaces.Integral):
        lam = part.lam
        return e_dot + 2 * lam * e + lam**2 * integral, 2 * lam * e_dot + lam**2 * e, 1.0
    if isinstance(part, surfaces.Terminal):
        value, slope = guarded(e, part.gamma, part.guard)
        return e_dot + part.beta * value, part.beta * slope * e_dot, 1.0
    if isinstance(part, surfaces.NonsingularTerminal):
        b, rho = part.beta, part.rho
        return (e + sig(e_dot, rho) / b, b / rho * sig(e_dot, 2 - rho),
                rho / b * np.abs(e_dot) ** (rho - 1))
    if isinstance(part, surfaces.FastTerminal):
        value, slope = guarded(e, part.gamma, part.guard)
        return (e_dot + part.alpha * e + part.beta * value,
                (part.alpha + part.beta * slope) * e_dot, 1.0)
    from tests.numpy_laws import surface as fixed_time_surface

    s, d = fixed_time_surface(e, e_dot, part.c1, part.c2, part.mu, part.delta)
    return s, d, 1.0


SURFACE_PARTS = [surfaces.Linear(3.0), surfaces.Integral(2.0),
                 surfaces.Terminal(4.0, 0.7, 0.02), surfaces.NonsingularTerminal(3.0, 1.4),
                 surfaces.FastTerminal(3.0, 2.0, 0.5, 0.02), surfaces.FixedTime(4.0, 2.0, 0.1, 1.7)]


@pytest.mark.parametrize("part", SURFACE_PARTS, ids=lambda p: p.name)
def test_each_surface_equals_its_equation_and_d_is_its_derivative(part):
    rng = np.random.default_rng(11)
    e = np.concatenate([rng.uniform(-1, 1, 40), rng.uniform(-0.015, 0.015, 10), [0.0]])
    e_dot = np.concatenate([rng.uniform(-2, 2, 50), [0.7]])
    acceleration = rng.uniform(-3, 3, e.size)
    integral = rng.uniform(-0.5, 0.5, e.size)
    s, d = part.evaluate(e, e_dot, integral)
    s_np, d_np, g = numpy_surface(part, e, e_dot, integral)
    np.testing.assert_allclose(s, s_np, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d, d_np, rtol=1e-12, atol=1e-12)
    # along e(t) = e + e_dot t + a t^2 / 2 (and its integral), ds/dt = g (e_ddot + d)
    h = 1e-6

    def s_at(t):
        return part.evaluate(e + e_dot * t + acceleration * t**2 / 2, e_dot + acceleration * t,
                             integral + e * t + e_dot * t**2 / 2 + acceleration * t**3 / 6)[0]

    rate = (s_at(h) - s_at(-h)) / (2 * h)
    smooth = e != 0.0  # |e|^(2-mu) (fixed time) is C1 but not C2 at 0: a central difference errs
    np.testing.assert_allclose(rate[smooth], (g * (acceleration + d))[smooth], rtol=1e-5, atol=1e-5)


def numpy_law(part, s, nu):
    phi = part.boundary_layer
    sat = np.clip(s / phi, -1, 1) if phi > 0 else np.sign(s)
    if isinstance(part, reaching_laws.ConstantRate):
        return part.k * sat
    if isinstance(part, reaching_laws.Exponential):
        return part.k * sat + part.kd * s
    if isinstance(part, reaching_laws.PowerRate):
        return part.k * guarded(s, part.power, phi)[0] if phi > 0 else part.k * sig(s, part.power)
    if isinstance(part, reaching_laws.SuperTwisting):
        return part.k1 * np.sqrt(np.abs(s)) * sat + nu
    from tests.numpy_laws import reaching

    return reaching(s, part.k1, part.k2, part.k3, part.v1, part.v2, phi, part.smoothing,
                    part.linear_fractional)


LAW_PARTS = [reaching_laws.ConstantRate(3.0, 0.1), reaching_laws.ConstantRate(3.0, 0.0),
             reaching_laws.Exponential(2.0, 7.0, 0.1), reaching_laws.PowerRate(4.0, 0.6, 0.1),
             reaching_laws.PowerRate(4.0, 0.6, 0.0), reaching_laws.SuperTwisting(5.0, 9.0, 0.1),
             reaching_laws.SuperTwisting(5.0, 9.0, 0.0),
             reaching_laws.FixedTime(3.0, 4.0, 2.0, 1.7, 0.4, 0.1)]


@pytest.mark.parametrize("part", LAW_PARTS, ids=lambda p: f"{p.name}-{p.boundary_layer}")
def test_each_reaching_law_equals_its_equation(part):
    rng = np.random.default_rng(12)
    for _ in range(30):
        s = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-0.1, 0.1, 2), [0.0]])
        nu = rng.normal(size=5)
        np.testing.assert_allclose(part.evaluate(s, nu), numpy_law(part, s, nu), rtol=1e-12,
                                   atol=1e-14)


def test_power_rate_and_super_twisting_are_continuous_at_the_layer():
    for part in (reaching_laws.PowerRate(4.0, 0.6, 0.1), reaching_laws.ConstantRate(3.0, 0.1)):
        inside, outside = part.evaluate(np.array([0.1 - 1e-12])), part.evaluate(np.array([0.1]))
        assert abs(inside[0] - outside[0]) < 1e-9


def test_the_observer_step_is_chen_et_al_s_filter():
    """With the true acceleration a + delta, delta_hat follows l (delta - delta_hat)."""
    gain, dt, delta = 40.0, 1e-3, np.array([2.0, -1.0])
    estimate, previous_v, v = np.zeros(2), np.zeros(2), np.zeros(2)
    commanded = np.array([0.5, 0.3])
    compensators.advance_observer(estimate, previous_v, v, commanded, gain, 0.0)
    for _ in range(300):
        v = v + dt * (commanded + delta)  # the plant: q_ddot = a + delta
        compensators.advance_observer(estimate, previous_v, v, commanded, gain, dt)
    expected = delta * (1 - (1 - gain * dt) ** 300)
    np.testing.assert_allclose(estimate, expected, rtol=1e-9)


# ------------------------------------------------------------------ properties
def test_super_twisting_reaches_s_zero_in_finite_time_on_a_double_integrator():
    """s_dot = -r(s) + delta(t), |delta_dot| <= 1: twisting ends at s = 0 exactly, linear laws do not."""
    def run(part, twisting):
        dt, s, nu = 1e-4, np.array([1.0]), np.zeros(1)
        k2 = np.array([part.k2]) if twisting else None
        trace = []
        for k in range(int(4.0 / dt)):
            t = k * dt
            if twisting:
                reaching_laws.advance_twist(nu, s, k2, part.boundary_layer, dt if k else 0.0)
            s = s + dt * (-part.evaluate(s, nu) + math.sin(t) + 0.5)
            trace.append(abs(s[0]))
        return np.array(trace)

    twist = run(reaching_laws.SuperTwisting(k1=3.0, k2=2.0, boundary_layer=0.0), True)
    linear = run(reaching_laws.Exponential(k=1e-9, kd=10.0, boundary_layer=1.0), False)
    settled = (np.flatnonzero(twist > 1e-4)[-1] + 1) * 1e-4  # |s| < 1e-4 from then on
    assert settled < 3.0, "no finite-time convergence"
    assert np.max(twist[-10000:]) < 1e-5  # and it stays: the integral absorbs delta
    assert np.max(linear[-20000:]) > 0.01  # a linear law keeps s ~ delta / kd


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_the_integral_surface_removes_a_constant_disturbance_steady_error(paper_arm):
    from fxtrbf.sim.disturbances import StepDisturbance

    hold = QuinticMove([0.3, 0.6], [0.3, 0.6], 0.0, 1.0)
    push = [StepDisturbance([20.0, 5.0], t0=0.2)]
    errors = {}
    for name in ("linear", "integral"):
        controller = SlidingMode(paper_arm, name, reaching_laws.Exponential(2.0, 20.0, 0.05))
        result = simulate(paper_arm, controller, hold, duration=6.0, disturbances=push)
        errors[name] = np.max(np.abs(result.q - result.q_d)[result.t > 5.0])
    assert errors["linear"] > 1e-3  # s held at -delta / kd: a steady error
    assert errors["integral"] < 1e-3 * errors["linear"]


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_the_observer_learns_a_constant_disturbance(paper_arm):
    from fxtrbf.sim.disturbances import StepDisturbance

    hold = QuinticMove([0.3, 0.6], [0.3, 0.6], 0.0, 1.0)
    torque = np.array([20.0, 5.0])
    controller = SlidingMode(paper_arm, "linear", reaching_laws.Exponential(2.0, 20.0, 0.05),
                             compensators.DisturbanceObserver(30.0))
    nominal = SlidingMode(paper_arm, "linear", reaching_laws.Exponential(2.0, 20.0, 0.05))
    result = simulate(paper_arm, controller, hold, duration=3.0,
                      disturbances=[StepDisturbance(torque, t0=0.2)])
    plain = simulate(paper_arm, nominal, hold, duration=3.0,
                     disturbances=[StepDisturbance(torque, t0=0.2)])
    expected = np.linalg.solve(paper_arm.mass(result.q[-1]), torque)  # delta = M^-1 tau_d
    np.testing.assert_allclose(controller.disturbance_estimate, expected, rtol=1e-2)
    assert np.max(np.abs(result.q - result.q_d)[-500:]) < 0.05 * np.max(
        np.abs(plain.q - plain.q_d)[-500:])


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
@pytest.mark.parametrize("surface, reaching", valid_pairs())
def test_every_valid_pair_tracks_on_the_paper_arm(paper_arm, surface, reaching):
    controller = SlidingMode(paper_arm, surface, reaching, "nominal")
    result = simulate(scale_link_mass(paper_arm, "link2", 1.2), controller,
                      default_sinusoid(paper_arm), duration=2.0)
    assert np.max(np.abs(result.q - result.q_d)[result.t > 1.0]) < 0.05


# ------------------------------------------------------------------ the rules
@pytest.mark.parametrize("make, match", [
    (lambda: Composition("nonsingular_terminal", "super_twisting"), "relative degree one"),
    (lambda: Composition(compensator="none", scaling="mass_matrix"), "model-free"),
    (lambda: Composition(compensator=compensators.RBF("paper"), scaling="mass_matrix"),
     "model-free"),
    (lambda: Composition(compensator="observer", scaling="inertia"), "mass_matrix"),
    (lambda: Composition(surface="sliding"), "unknown surface 'sliding'; choose one of linear"),
    (lambda: Composition(reaching=3.0), "reaching law must be one of"),
    (lambda: Composition(compensator=surfaces.Linear()), "compensator must be one of"),
    (lambda: Composition(scaling="joint"), "scaling must be one of"),
    (lambda: surfaces.Terminal(gamma=1.0), r"gamma must lie in \(0, 1\)"),
    (lambda: surfaces.FastTerminal(gamma=0.0), r"gamma must lie in \(0, 1\)"),
    (lambda: surfaces.Terminal(guard=0.0), "guard must be a positive"),
    (lambda: surfaces.NonsingularTerminal(rho=2.0), r"rho must lie in \(1, 2\)"),
    (lambda: surfaces.NonsingularTerminal(beta=-1.0), "beta must be > 0"),
    (lambda: surfaces.FixedTime(mu=0.5), "mu must lie in"),
    (lambda: surfaces.Linear(lam=0.0), "lam must be > 0"),
    (lambda: reaching_laws.PowerRate(power=1.0), r"power must lie in \(0, 1\)"),
    (lambda: reaching_laws.SuperTwisting(k2=float("nan")), "k2 must be > 0"),
    (lambda: reaching_laws.Exponential(boundary_layer=-1.0), "boundary_layer must be >= 0"),
    (lambda: reaching_laws.FixedTime(v2=1.0), r"v2 must lie in \(0, 1\)"),
    (lambda: compensators.DisturbanceObserver(gain=0.0), "observer gain must be a positive"),
    (lambda: compensators.RBF(mode="hybrid"), "mode must be 'residual' or 'paper'"),
])
def test_invalid_parts_and_combinations_are_refused(make, match):
    with pytest.raises(InvalidParameter, match=match):
        make()


def test_what_needs_the_period_or_the_model_is_refused_by_the_controller(paper_arm):
    with pytest.raises(InvalidParameter, match="observer gain 3000 1/s is too large"):
        SlidingMode(paper_arm, "linear", "exponential", compensators.DisturbanceObserver(3000.0))
    with pytest.raises(InvalidParameter, match="control period 1 ms is too long"):
        SlidingMode(paper_arm, "linear", reaching_laws.Exponential(k=50.0, boundary_layer=0.01))
    with pytest.raises(InvalidParameter, match="2 numbers|one per joint"):
        SlidingMode(paper_arm, surfaces.Linear(lam=(1.0, 2.0, 3.0)))
    with pytest.raises(InvalidParameter, match="RobotModel"):
        SlidingMode("paper_arm")


def test_the_super_twisting_integral_mode_enters_the_period_check(paper_arm):
    """sqrt(k2 / phi) alone (k1 tiny) makes a 1 ms loop unstable: refused."""
    SlidingMode(paper_arm, "linear", reaching_laws.SuperTwisting(1e-3, 100.0, 0.05))
    with pytest.raises(InvalidParameter, match="too long"):
        SlidingMode(paper_arm, "linear", reaching_laws.SuperTwisting(1e-3, 5e4, 0.01))


# ------------------------------------------------------------------ state, pickling, files
def _stateful(model):
    return SlidingMode(model, "integral", "super_twisting",
                       compensators.RBF("residual", RBFParameters(adaptation_gain=50.0)))


def _ticks(controller, start, count, seed=4):
    rng = np.random.default_rng(seed)
    return [controller.step((start + k) * 1e-3, *[rng.normal(0, 0.3, controller.n)
                                                   for _ in range(5)]).commanded
            for k in range(count)]


def test_pickled_controllers_continue_where_they_were(paper_arm):
    for controller in (_stateful(paper_arm),
                       SlidingMode(paper_arm, "linear", "exponential", "observer")):
        _ticks(controller, 0, 30)
        copy = pickle.loads(pickle.dumps(controller))
        np.testing.assert_array_equal(np.array(_ticks(copy, 30, 20)),
                                      np.array(_ticks(controller, 30, 20)))


def test_get_state_set_state_and_reset(paper_arm):
    controller = _stateful(paper_arm)
    _ticks(controller, 0, 40)
    state = controller.get_state()
    assert set(state) == {"integral", "twist", "weights", "fingerprint"}
    assert np.any(state["integral"] != 0) and np.any(state["twist"] != 0)
    other = _stateful(paper_arm)
    other.set_state(state)
    controller._last_time = None  # both restart their clock
    np.testing.assert_array_equal(np.array(_ticks(other, 100, 5)),
                                  np.array(_ticks(controller, 100, 5)))
    controller.reset()
    assert not any(np.any(v != 0) for k, v in controller.get_state().items() if k != "fingerprint")
    with pytest.raises(InvalidParameter, match="another controller"):
        SlidingMode(paper_arm, "linear", "super_twisting",
                    compensators.RBF("residual", RBFParameters(adaptation_gain=50.0))
                    ).set_state(state)
    with pytest.raises(InvalidParameter, match="must hold"):
        other.set_state({"integral": np.zeros(2)})
    with pytest.raises(InvalidParameter, match="finite array"):
        other.set_state({**state, "twist": np.full(2, np.nan)})
    assert SlidingMode(paper_arm, "linear", "exponential").get_state() == {}


def test_preview_changes_no_state(paper_arm):
    controller = _stateful(paper_arm)
    _ticks(controller, 0, 10)
    before = {k: v.copy() for k, v in controller.get_state().items()}
    controller.preview(0.5, *[np.full(2, 0.2)] * 5)
    after = controller.get_state()
    for key in before:
        np.testing.assert_array_equal(before[key], after[key])


def test_registry_builds_a_composition_and_refuses_an_rbf_argument(paper_arm):
    composition = Composition("fast_terminal", "power_rate", "observer")
    controller = build_controller("sliding_mode", paper_arm, gains=composition)
    assert controller.composition == composition
    assert controller.label == "sliding_mode (fast_terminal + power_rate + observer)"
    with pytest.raises(InvalidParameter, match="RBF settings in its compensator"):
        build_controller("sliding_mode", paper_arm, rbf=RBFParameters())
    with pytest.raises(InvalidParameter, match="Composition"):
        build_controller("sliding_mode", paper_arm, gains=FixedTimeGains())


SCENARIO = """
[controllers.composed]
type = "sliding_mode"
label = "composed"
scaling = "none"
surface = { type = "fixed_time", c1 = 5.0, c2 = 1.0, mu = 0.1, delta = 1.5 }
compensator = { type = "rbf", mode = "paper", nodes = 7, width = 3.0, adaptation_gain = 3000.0 }

[controllers.composed.reaching]
type = "fixed_time"
k1 = [120.0, 20.0]
k2 = [120.0, 20.0]
k3 = [12.0, 2.0]
boundary_layer = 0.05
"""


def _section5_with(tmp_path, extra):
    from importlib import resources

    text = (resources.files("fxtrbf") / "app" / "scenarios" / "section5.toml").read_text()
    text = text.replace("[tables]", extra + "\n[tables]", 1)
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_a_scenario_file_runs_a_composition_equal_to_fxtsmc_rbf(tmp_path):
    from fxtrbf.app.scenario import load_scenario

    scenario = load_scenario(_section5_with(tmp_path, SCENARIO))
    ours, theirs = scenario.run("composed", duration=6.0), scenario.run("fxtsmc_rbf", duration=6.0)
    np.testing.assert_allclose(ours.q, theirs.q, atol=1e-9, rtol=0)
    assert ours.metadata["gains"]["compensator"]["type"] == "rbf"
    json.dumps(ours.metadata["gains"])


@pytest.mark.parametrize("table, match", [
    ('surface = { type = "sliding" }', "surface.type: must be one of linear"),
    ('surface = { type = "linear", lam = -1.0 }', "lam must be > 0"),
    ('surface = { type = "linear", beta = 1.0 }', "surface.beta: unknown key"),
    ('reaching = { type = "super_twisting" }\nsurface = { type = "nonsingular_terminal" }',
     "relative degree one"),
    ('compensator = { type = "observer", mode = "paper" }', "mode: applies only"),
    ('compensator = { type = "rbf", nodes = 0 }', "nodes must be an integer"),
    ('gains = { lam = 1.0 }', "gains: unknown key"),
    ('scaling = "joint"', "scaling: must be one of"),
    ('compensator = "rbf"', "must be a table"),
])
def test_bad_composition_tables_name_the_key(tmp_path, table, match):
    from fxtrbf.app.scenario import load_scenario

    extra = f'[controllers.bad]\ntype = "sliding_mode"\n{table}\n'
    with pytest.raises(InvalidScenario, match=match):
        load_scenario(_section5_with(tmp_path, extra))


# ------------------------------------------------------------------ compiled and uncompiled
PROBE = """
import json, numpy as np, warnings
warnings.simplefilter("ignore")
from fxtrbf import RobotModel, SlidingMode, RBFParameters
from fxtrbf.control.sliding import compensators, surfaces, reaching_laws
robot = RobotModel.load("paper_arm")
out = {}
for s in surfaces.SURFACES:
    for r in reaching_laws.REACHING_LAWS:
        if s == "nonsingular_terminal" and r == "super_twisting":
            continue
        for c in ("nominal", "observer", "rbf", "none"):
            part = compensators.RBF("residual", RBFParameters(adaptation_gain=50.0)) if c == "rbf" else c
            ctrl = SlidingMode(robot, s, r, part)
            rng = np.random.default_rng(7)
            rows = []
            for k in range(12):
                q_d = np.array([0.3, 0.6]) + rng.normal(0, 0.2, 2)
                state = (q_d + rng.normal(0, 0.05, 2), rng.normal(0, 0.5, 2), q_d,
                         rng.normal(size=2), rng.normal(size=2))
                if k == 3:
                    state = (q_d, state[3], q_d, state[3], state[4])  # s = 0, e = 0
                o = ctrl.step(k * 1e-3, *state)
                rows.append(list(o.commanded) + list(o.sliding_variable) + [o.weight_norm])
            out[f"{s}/{r}/{c}"] = rows
print(json.dumps(out))
"""


def test_the_compiled_and_uncompiled_ticks_agree():
    def run(disable):
        env = {**os.environ, "FXTRBF_DISABLE_JIT": "1" if disable else "0"}
        done = subprocess.run([sys.executable, "-c", PROBE], cwd=TESTS.parent, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-3000:]
        return json.loads(done.stdout)

    compiled, plain = run(False), run(True)
    assert set(compiled) == set(plain) and len(compiled) == 29 * 4
    for key in compiled:
        np.testing.assert_allclose(compiled[key], plain[key], rtol=1e-10, atol=1e-9, err_msg=key)


# ------------------------------------------------------------------ the docs page
def _page_blocks(kind):
    import re

    return re.findall(rf"```{kind}\n(.*?)```", (TESTS.parent / "docs" / "compositions.md").read_text(),
                      re.S)


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_the_compositions_page_runs_as_written(tmp_path, capsys):
    (block,) = _page_blocks("python")
    namespace: dict = {}
    exec(compile(block, "docs/compositions.md", "exec"), namespace)
    result = namespace["result"]
    assert np.max(np.abs(result.q - result.q_d)[result.t > 1.8]) < 0.01  # it settles on the payload
    assert "integral + super_twisting + nominal" in capsys.readouterr().out


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_the_compositions_page_scenario_tables_load_and_run(tmp_path):
    from fxtrbf.app.scenario import load_scenario

    (block,) = _page_blocks("toml")
    scenario = load_scenario(_section5_with(tmp_path, block))
    for name in ("integral_twisting", "paper_as_composition"):
        result = scenario.run(name, duration=0.5)
        assert np.all(np.isfinite(result.tau))
