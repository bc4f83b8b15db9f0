"""The compiled closed loop runs what the Python loop runs: the same trajectories to 1e-8 rad."""

import importlib
import pkgutil
import warnings

import numpy as np
import pytest

from fxtrbf import (
    ComputedTorque,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
    jit,
    simulate,
)
from fxtrbf.control.base import TorqueSaturationWarning
from fxtrbf.errors import InvalidParameter, SimulationDiverged
from fxtrbf.robot.perturb import LinearRamp, TimeVaryingMass, add_payload, scale_link_mass
from fxtrbf.sim.disturbances import SinusoidalDisturbance, StepDisturbance
from fxtrbf.sim.reference import default_sinusoid
from fxtrbf.sim.sensing import SensorModel

CONTROLLERS = {
    "fxtsmc_rbf": lambda robot: FixedTimeSMCRBF(robot),
    "fxtsmc_rbf_paper": lambda robot: FixedTimeSMCRBF(robot, mode="paper"),
    "fxtsmc": lambda robot: FixedTimeSMC(robot),
    "smc": lambda robot: SlidingModeControl(robot),
    "ctc": lambda robot: ComputedTorque(robot),
}


def both(plant, make, reference, **options):
    """The Python and the compiled run of the same simulation (fresh controllers)."""
    runs = {}
    for loop in ("python", "compiled"):
        controller = make()
        runs[loop] = (simulate(plant, controller, reference, loop=loop, **options), controller)
    return runs["python"], runs["compiled"]


def assert_same(python, compiled, tolerance=1e-8):
    assert python.metadata["loop"] == "python"
    assert compiled.metadata["loop"] == "compiled" and compiled.metadata["loop_fallback"] is None
    assert len(python.t) == len(compiled.t)
    assert np.max(np.abs(python.q - compiled.q)) < tolerance
    assert np.max(np.abs(python.v - compiled.v)) < 1e3 * tolerance
    scale = max(1.0, np.max(np.abs(python.tau)))
    assert np.max(np.abs(python.tau - compiled.tau)) < 1e3 * tolerance * scale
    assert np.max(np.abs(python.s - compiled.s)) < 1e3 * tolerance
    assert np.allclose(python.weight_norm, compiled.weight_norm, rtol=1e-6, atol=1e-9)
    assert np.array_equal(python.saturated, compiled.saturated)
    assert np.max(np.abs(python.ee - compiled.ee)) < 1e-7


@pytest.fixture(scope="module")
def ramp_plant(paper_arm):
    return TimeVaryingMass(paper_arm, paper_arm.link_names[-1], LinearRamp(1.0, 1.3, 0.5, 1.5))


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_every_controller_on_the_paper_arm_with_the_mass_ramp(paper_arm, ramp_plant, kind):
    reference = default_sinusoid(paper_arm)
    (python, _), (compiled, _) = both(ramp_plant, lambda: CONTROLLERS[kind](paper_arm),
                                      reference, duration=2.0)
    assert_same(python, compiled)


@pytest.mark.parametrize("kind", ["fxtsmc_rbf", "fxtsmc", "smc", "ctc"])
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_every_controller_on_six_and_seven_joints_under_a_payload(kind, name, ur5, panda):
    robot = {"ur5": ur5, "panda": panda}[name]
    plant = add_payload(robot, robot.ee_frame, 1.5)
    (python, _), (compiled, _) = both(plant, lambda: CONTROLLERS[kind](robot),
                                      default_sinusoid(robot), duration=1.0)
    assert_same(python, compiled)


SENSORS = {
    "noise": SensorModel(position_noise=1e-4, velocity_noise=1e-3, seed=3),
    "velocity_noise_only": SensorModel(velocity_noise=2e-3, seed=6),
    "encoder_difference": SensorModel(counts_per_revolution=2**16, velocity="difference"),
    "low_pass_delay": SensorModel(position_noise=5e-5, velocity="low_pass", cutoff=80.0,
                                  delay=2, seed=4),
    "levant_jitter": SensorModel(position_noise=2e-5, velocity="levant", lipschitz=80.0,
                                 jitter=2e-4, seed=5),
}


@pytest.mark.parametrize("sensor", SENSORS)
def test_every_sensor_model(ur5, sensor):
    plant = add_payload(ur5, "tool0", 1.0)
    (python, _), (compiled, _) = both(plant, lambda: FixedTimeSMCRBF(ur5), default_sinusoid(ur5),
                                      duration=1.0, sensing=SENSORS[sensor])
    assert_same(python, compiled)
    assert python.metadata["sensing"] == compiled.metadata["sensing"] is not None


def test_disturbances_and_substeps(paper_arm):
    disturbances = [SinusoidalDisturbance([3.0, 1.0], 2.0), StepDisturbance(0.5, t0=0.3),
                    SinusoidalDisturbance(0.7, 5.0)]
    plant = scale_link_mass(paper_arm, paper_arm.link_names[-1], 1.2)
    (python, _), (compiled, _) = both(plant, lambda: FixedTimeSMCRBF(paper_arm),
                                      default_sinusoid(paper_arm), duration=1.0,
                                      disturbances=disturbances, substeps=3)
    assert_same(python, compiled)
    # and the disturbances matter: without them the run differs
    quiet = simulate(plant, FixedTimeSMCRBF(paper_arm), default_sinusoid(paper_arm), duration=1.0,
                     substeps=3)
    assert np.max(np.abs(quiet.q - compiled.q)) > 1e-6


def test_the_controller_is_left_as_the_python_ticks_leave_it(ur5):
    (python, a), (compiled, b) = both(add_payload(ur5, "tool0", 2.0), lambda: FixedTimeSMCRBF(ur5),
                                      default_sinusoid(ur5), duration=0.5)
    assert np.allclose(a.weights, b.weights, rtol=1e-7, atol=1e-12)
    assert a._last_time == b._last_time == python.t[-1]
    assert np.allclose(a.last_output.torque, b.last_output.torque, atol=1e-7)
    assert a.saturated_ticks == b.saturated_ticks
    # the next tick of a user's own loop continues from there, in both
    state = (python.t[-1] + 1e-3, python.q[-1], python.v[-1], python.q_d[-1], python.qd_d[-1],
             python.qdd_d[-1])
    assert np.allclose(a.update(*state).torque, b.update(*state).torque, atol=1e-6)


def test_saturation_is_counted_and_warned_once(paper_arm):
    robot = paper_arm.modified(lambda model: setattr(model, "effortLimit", np.full(2, 28.0)))
    plant = scale_link_mass(robot, robot.link_names[-1], 1.5)
    caught = {}
    for loop in ("python", "compiled"):
        controller = FixedTimeSMC(robot)
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            result = simulate(plant, controller, default_sinusoid(robot), duration=1.0, loop=loop,
                              check_limits=False)
        caught[loop] = ([w for w in record if issubclass(w.category, TorqueSaturationWarning)],
                        controller.saturated_ticks, result)
    (py_warnings, py_count, py_result), (c_warnings, c_count, c_result) = caught.values()
    assert py_count == c_count > 0
    assert len(py_warnings) == len(c_warnings) == 1
    assert str(py_warnings[0].message) == str(c_warnings[0].message)
    assert_same(py_result, c_result)


def test_a_diverging_run_stops_at_the_same_tick_with_the_same_reason(paper_arm):
    plant = scale_link_mass(paper_arm, paper_arm.link_names[-1], 3.0)
    errors = {}
    for loop in ("python", "compiled"):
        with pytest.raises(SimulationDiverged) as caught:
            simulate(plant, FixedTimeSMC(paper_arm), default_sinusoid(paper_arm), duration=3.0,
                     error_bound=0.01, loop=loop)
        errors[loop] = caught.value
    python, compiled = errors["python"], errors["compiled"]
    assert len(python.result.t) == len(compiled.result.t) < 3000
    assert python.result.metadata["diverged"] == compiled.result.metadata["diverged"]
    assert np.max(np.abs(python.result.q - compiled.result.q)) < 1e-8


def test_noise_drawn_chunk_by_chunk_is_the_noise_drawn_tick_by_tick(ur5):
    sensing = SensorModel(position_noise=1e-4, velocity_noise=1e-3, seed=8)
    plant = add_payload(ur5, "tool0", 1.0)
    (python, _), (compiled, _) = both(plant, lambda: FixedTimeSMCRBF(ur5), default_sinusoid(ur5),
                                      duration=0.5, sensing=sensing, progress=lambda f: None)
    assert_same(python, compiled)  # 100 chunks of 5 ticks, each with its own draws


def test_a_run_stopped_between_chunks_leaves_the_controller_as_its_ticks_did(ur5):
    controller = FixedTimeSMC(ur5)

    def stop(fraction):
        if fraction >= 0.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate(ur5, controller, default_sinusoid(ur5), duration=1.0, progress=stop)
    assert controller.last_output is not None and 0.45 <= controller._last_time < 0.55


def test_progress_is_reported_from_the_compiled_loop(ur5):
    seen = []
    result = simulate(ur5, FixedTimeSMC(ur5), default_sinusoid(ur5), duration=0.5,
                      progress=seen.append)
    assert result.metadata["loop"] == "compiled"
    assert 50 <= len(seen) <= 102 and seen[-1] == 1.0 and seen == sorted(seen)


class OwnLaw(FixedTimeSMC):
    """A user's subclass with a law of its own: the compiled loop cannot know it."""

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        tau, s, norm = super()._law(q, v, q_d, qd_d, qdd_d, elapsed)
        return 0.5 * tau, s, norm


class OwnStep(FixedTimeSMC):
    """A subclass that changes the tick around the law: the compiled loop would skip it."""

    def step(self, t, q, v, q_d, qd_d, qdd_d):
        out = super().step(t, q, v, q_d, qd_d, qdd_d)
        return out._replace(torque=out.torque + 5.0)


def test_what_has_no_compiled_form_runs_in_python_and_says_why(paper_arm, ur5):
    reference = default_sinusoid(paper_arm)
    cases = {
        "OwnLaw": dict(controller=OwnLaw(paper_arm)),
        "own step": dict(controller=OwnStep(paper_arm)),
        "disturbance": dict(disturbances=[lambda t: np.array([0.1, 0.0])]),
        "plant": dict(plant=TimeVaryingMass(paper_arm, paper_arm.link_names[-1],
                                            lambda t: 1.0 + 0.1 * t)),
    }
    for words, case in cases.items():
        controller = case.get("controller") or FixedTimeSMC(paper_arm)
        plant = case.get("plant", paper_arm)
        options = {"disturbances": case.get("disturbances", ())}
        result = simulate(plant, controller, reference, duration=0.2, **options)
        assert result.metadata["loop"] == "python"
        assert words in result.metadata["loop_fallback"]
        with pytest.raises(InvalidParameter, match=f"loop='compiled'.*{words}"):
            simulate(plant, controller, reference, duration=0.2, loop="compiled", **options)
    halved = simulate(paper_arm, OwnLaw(paper_arm), reference, duration=0.2)
    plain = simulate(paper_arm, FixedTimeSMC(paper_arm), reference, duration=0.2)
    assert not np.allclose(halved.tau, plain.tau)  # its own law did run


def test_loop_is_checked(paper_arm):
    with pytest.raises(InvalidParameter, match="loop must be one of auto, compiled, python"):
        simulate(paper_arm, FixedTimeSMC(paper_arm), default_sinusoid(paper_arm), duration=0.1,
                 loop="fast")


SURFACES = ("linear", "integral", "terminal", "nonsingular_terminal", "fast_terminal", "fixed_time")
LAWS = ("constant_rate", "exponential", "power_rate", "fixed_time", "super_twisting")
COMPOSITIONS = [(s, r, c) for s in SURFACES for r in LAWS for c in ("nominal", "rbf")
                if not (r == "super_twisting" and s == "nonsingular_terminal")]
COMPOSITIONS += [("integral", "super_twisting", "observer"), ("linear", "exponential", "none")]


@pytest.mark.parametrize(("surface", "reaching", "compensator"), COMPOSITIONS)
def test_every_composition(paper_arm, surface, reaching, compensator):
    from fxtrbf import SlidingMode

    scaling = "inertia" if compensator == "none" else "mass_matrix"
    plant = scale_link_mass(paper_arm, paper_arm.link_names[-1], 1.2)
    reference = default_sinusoid(paper_arm)
    (python, _), (compiled, _) = both(
        plant, lambda: SlidingMode(paper_arm, surface=surface, reaching=reaching,
                                   compensator=compensator, scaling=scaling),
        reference, duration=0.5, q0=reference.sample(0.0)[0] + 0.02)
    assert_same(python, compiled)


@pytest.mark.skipif(not jit.ENABLED, reason="the compiler is off")
def test_every_kernel_compiles_without_reference_counting():
    """No kernel allocates, so none is compiled with numba's runtime (fxtrbf.jit, ``_nrt``).

    With it, every row view and every array passed on to a kernel cost an atomic reference-count
    increment and decrement, 43 % of a Section 5.1 tick; a kernel written with ``numba.njit``
    instead of :func:`fxtrbf.jit.jit`, or a change of its options, brings them back.
    """
    from numba.core.registry import CPUDispatcher

    import fxtrbf

    kernels = {}
    for info in pkgutil.walk_packages(fxtrbf.__path__, "fxtrbf."):
        if info.name.startswith("fxtrbf.app"):  # no kernel there (tests/test_architecture.py)
            continue
        try:
            module = importlib.import_module(info.name)
        except ImportError:  # an optional dependency (MuJoCo, franky) that is not installed
            continue
        for value in vars(module).values():
            if isinstance(value, CPUDispatcher):
                kernels[f"{value.py_func.__module__}.{value.py_func.__name__}"] = value
    for kernel in ("fxtrbf.sim.closed_loop.run_ticks", "fxtrbf.hardware.safety.state_guard",
                   "fxtrbf.analysis.plots._distances_to_segments"):
        assert kernel in kernels
    assert len(kernels) > 60
    counted = sorted(name for name, kernel in kernels.items()
                     if kernel.targetoptions.get("_nrt", True))
    assert not counted, f"kernels compiled with reference counting: {counted}"


@pytest.mark.skipif(not jit.ENABLED, reason="the compiler is off")
def test_the_kernels_of_a_tick_are_inlined_into_the_loop():
    """What the compiled tick calls is inlined (``@jit(inline=True)``), where that is cheap.

    A numba call hands over every array it takes, field by field: with these as calls a
    Section 5.1 tick took 1.2-1.7x longer (docs/performance.md). The RK4 step and a spatial
    arm's algorithms stay calls (inlined, their copies compile for much longer).
    """
    from fxtrbf.control import saturation, sliding_mode
    from fxtrbf.control.sliding import rbf, reaching_laws
    from fxtrbf.robot import rigid_body
    from fxtrbf.sim import closed_loop, integrator, sensing

    inlined = [closed_loop.law_tick, sliding_mode.sliding_mode_tick, sliding_mode.torque_terms,
               rbf.network_advance, rbf.network_estimate, rbf.network_input, rbf.features,
               rbf.network_output, rbf.advance_weights, reaching_laws.reaching_value,
               sensing.sense, saturation.clip_in_place, integrator.rk4_point,
               integrator.rk4_finish, integrator.state_error, rigid_body.inverse_dynamics_of,
               rigid_body.forward_dynamics_of, rigid_body.planar_forward_dynamics]
    called = [closed_loop.rk4_substep, closed_loop.run_ticks,
              rigid_body.spatial_inverse_dynamics, rigid_body.spatial_forward_dynamics]
    assert [k.py_func.__name__ for k in inlined
            if k.targetoptions.get("inline") != "always"] == []
    assert [k.py_func.__name__ for k in called if k.targetoptions.get("inline") == "always"] == []
