"""The per-tick interface: elapsed-time adaptation, repeated and backward ticks, preview."""

import numpy as np
import pytest

from fxtrbf.control import (
    ComputedTorque,
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
)
from fxtrbf.control.sliding.rbf import RBFParameters
from fxtrbf.errors import InvalidState

Q = np.array([0.3, 0.6])
ZERO = np.zeros(2)
RBF = RBFParameters(adaptation_gain=3000.0)
TIGHT = FixedTimeGains(boundary_layer=0.05)  # fast adaptation needs a steep robust term


def _tick(controller, t, offset=0.02):
    return controller.update(t, Q + offset, np.array([0.1, -0.2]), Q, ZERO, ZERO)


def test_a_repeated_tick_gives_the_same_output_and_advances_nothing(paper_arm):
    controller = FixedTimeSMCRBF(paper_arm, TIGHT, RBF)
    for k in range(5):
        _tick(controller, k * 1e-3)
    first, again = _tick(controller, 5e-3), _tick(controller, 5e-3)
    np.testing.assert_array_equal(first.torque, again.torque)
    np.testing.assert_array_equal(first.sliding_variable, again.sliding_variable)
    assert first.weight_norm == again.weight_norm > 0


def test_a_late_tick_integrates_the_time_that_passed(paper_arm):
    """Two ticks 2 ms apart learn what three ticks 1 ms apart learn at the same (held) state."""
    steady, late = FixedTimeSMCRBF(paper_arm, TIGHT, RBF), FixedTimeSMCRBF(paper_arm, TIGHT, RBF)
    for t in (0.0, 1e-3, 2e-3):
        expected = _tick(steady, t)
    for t in (0.0, 2e-3):
        got = _tick(late, t)
    np.testing.assert_allclose(got.torque, expected.torque, rtol=1e-12)
    np.testing.assert_allclose(late.weights, steady.weights, rtol=1e-12)
    once = FixedTimeSMCRBF(paper_arm, TIGHT, RBF)
    _tick(once, 0.0)
    _tick(once, 1e-3)
    assert np.linalg.norm(once.weights) == pytest.approx(0.5 * np.linalg.norm(late.weights))


@pytest.mark.parametrize("make", [FixedTimeSMC, FixedTimeSMCRBF, SlidingModeControl, ComputedTorque])
def test_a_backward_tick_is_refused_until_reset(paper_arm, make):
    controller = make(paper_arm)
    _tick(controller, 1.0)
    with pytest.raises(InvalidState, match="time went backward"):
        _tick(controller, 0.5)
    controller.reset()
    assert np.all(np.isfinite(_tick(controller, 0.5).torque))


def test_preview_changes_nothing(paper_arm):
    controller = FixedTimeSMCRBF(paper_arm, TIGHT, RBF)
    for k in range(3):
        _tick(controller, k * 1e-3)
    weights, last = controller.weights, controller.last_output
    preview = controller.preview(3e-3, Q + 0.02, np.array([0.1, -0.2]), Q, ZERO, ZERO)
    np.testing.assert_array_equal(controller.weights, weights)
    assert controller.last_output is last
    real = _tick(controller, 3e-3)
    np.testing.assert_array_equal(preview.torque, real.torque)
    assert not np.array_equal(controller.weights, weights)  # the real tick did advance


def test_the_output_is_the_callers_to_keep(paper_arm):
    controller = FixedTimeSMC(paper_arm)
    first = _tick(controller, 0.0, offset=0.02)
    kept = first.sliding_variable.copy()
    _tick(controller, 1e-3, offset=-0.05)
    np.testing.assert_array_equal(first.sliding_variable, kept)
    with pytest.raises(AttributeError):
        first.torque = ZERO  # type: ignore[misc]
