"""The compiled equations against their independent numpy statement (tests/numpy_laws.py).

Tick by tick at seeded random states (including s = 0 and |e| = mu exactly) and along whole
closed-loop trajectories, for every mode, scaling, boundary-layer variant, leakage and sign.
tests/test_uncompiled.py runs the tick-by-tick cases again with FXTRBF_DISABLE_JIT=1.
"""

import warnings

import numpy as np
import pytest

from fxtrbf.control import (
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
    SMCGains,
    TorqueSaturationWarning,
)
from fxtrbf.control.sliding.rbf import RBFParameters
from fxtrbf.robot.perturb import scale_link_mass
from fxtrbf.sim.reference import JointSinusoid
from fxtrbf.sim.simulator import simulate

from .numpy_laws import NumpyFixedTime, NumpySMC

GAIN_VARIANTS = {  # a tight layer, so that every branch of the law is visited
    "exact": FixedTimeGains(boundary_layer=0.0),
    "max": FixedTimeGains(boundary_layer=0.05),
    "add": FixedTimeGains(boundary_layer=0.05, smoothing="add"),
    "unit_only": FixedTimeGains(boundary_layer=0.05, linear_fractional=False),
}
RBF_VARIANTS = {
    "plain": RBFParameters(),
    "sigma": RBFParameters(leakage="sigma", sigma=0.5),
    "e": RBFParameters(leakage="e", sigma=0.3),
    "printed": RBFParameters(sign="printed"),
    "raw_inputs": RBFParameters(normalise_inputs=False, width=3.0),
}


def _states(model, rng, count):
    centre = 0.5 * (np.maximum(model.lower_position_limit, -3) + np.minimum(model.upper_position_limit, 3))
    n = model.n
    for k in range(count):
        q_d, qd_d, qdd_d = centre + rng.normal(0, 0.3, n), rng.normal(size=n), rng.normal(size=n)
        q, v = q_d + rng.normal(0, 0.2, n), qd_d + rng.normal(0, 0.5, n)
        if k % 3 == 0:
            q, v = q_d.copy(), qd_d.copy()  # s = 0
        elif k % 3 == 1:
            q = q_d + 0.1 * np.where(np.arange(n) % 2, -1.0, 1.0)  # |e| = mu exactly
        yield q, v, q_d, qd_d, qdd_d


def _tick_by_tick(ours, theirs, model, seed=5, count=150):
    rng = np.random.default_rng(seed)
    for k, state in enumerate(_states(model, rng, count)):
        t = k * 1e-3
        a, b = ours.step(t, *state), theirs.step(t, *state)
        np.testing.assert_allclose(a.commanded, b.commanded, atol=1e-9, rtol=1e-12)
        np.testing.assert_allclose(a.sliding_variable, b.sliding_variable, atol=1e-12)
        assert a.weight_norm == pytest.approx(b.weight_norm, rel=1e-10, abs=1e-12)


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
@pytest.mark.parametrize("variant", GAIN_VARIANTS)
@pytest.mark.parametrize("scaling", ["mass_matrix", "inertia", "none"])
def test_fxtsmc_tick_equals_the_numpy_laws(paper_arm, variant, scaling):
    gains = FixedTimeGains(**{**GAIN_VARIANTS[variant].__dict__, "scaling": scaling})
    _tick_by_tick(FixedTimeSMC(paper_arm, gains), NumpyFixedTime(paper_arm, gains), paper_arm)


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
@pytest.mark.parametrize("rbf", RBF_VARIANTS)
@pytest.mark.parametrize("mode, scaling", [("paper", "inertia"), ("paper", "none"),
                                           ("residual", "mass_matrix"), ("residual", "inertia")])
@pytest.mark.parametrize("variant", ["exact", "max", "add", "unit_only"])
def test_fxtsmc_rbf_tick_equals_the_numpy_laws(paper_arm, rbf, mode, scaling, variant):
    gains = FixedTimeGains(**{**GAIN_VARIANTS[variant].__dict__, "scaling": scaling})
    params = RBF_VARIANTS[rbf]
    _tick_by_tick(FixedTimeSMCRBF(paper_arm, gains, params, mode),
                  NumpyFixedTime(paper_arm, gains, params, mode), paper_arm)


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
@pytest.mark.parametrize("scaling", ["mass_matrix", "inertia", "none"])
def test_smc_tick_equals_the_numpy_law(panda, scaling):
    gains = SMCGains(scaling=scaling, kd=20.0 if scaling != "none" else 2.0,
                     k=2.0 if scaling != "none" else 0.2)
    _tick_by_tick(SlidingModeControl(panda, gains), NumpySMC(panda, gains), panda, seed=9)


@pytest.mark.parametrize("make", [
    lambda m, rbf: (FixedTimeSMC(m), NumpyFixedTime(m)),
    lambda m, rbf: (FixedTimeSMC(m, FixedTimeGains(scaling="inertia", smoothing="add")),
                    NumpyFixedTime(m, FixedTimeGains(scaling="inertia", smoothing="add"))),
    lambda m, rbf: (FixedTimeSMCRBF(m, mode="paper"), NumpyFixedTime(m, None, RBFParameters(), "paper")),
    lambda m, rbf: (FixedTimeSMCRBF(m, rbf=rbf), NumpyFixedTime(m, None, rbf)),
    lambda m, rbf: (SlidingModeControl(m), NumpySMC(m)),
], ids=["fxtsmc", "fxtsmc_add", "rbf_paper", "rbf_residual_e", "smc"])
@pytest.mark.parametrize("robot", ["paper_arm", "panda"])
def test_closed_loop_trajectories_equal_the_numpy_laws(make, robot, request):
    model = request.getfixturevalue(robot)
    ours, theirs = make(model, RBFParameters(leakage="e", sigma=0.5))
    q0 = 0.5 * (model.lower_position_limit + model.upper_position_limit) + 0.1
    reference = JointSinusoid(q0, 0.2, 0.5, fade_in=0.2)
    plant = scale_link_mass(model, model.link_names[-1], 1.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TorqueSaturationWarning)
        runs = [simulate(plant, c, reference, duration=1.0, q0=q0 + 0.05) for c in (ours, theirs)]
    np.testing.assert_allclose(runs[0].tau, runs[1].tau, atol=1e-9, rtol=0)
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-9, rtol=0)
    np.testing.assert_allclose(runs[0].s, runs[1].s, atol=1e-9, rtol=0)
    np.testing.assert_allclose(runs[0].weight_norm, runs[1].weight_norm, atol=1e-9, rtol=1e-9)
    assert np.abs(runs[0].q - runs[0].q_d).max() > 1e-4  # the comparison is not trivial
