"""Every reference's velocity is the time derivative of its position, its acceleration that of
its velocity, checked by finite differences with tolerances from Taylor remainder bounds.

The analytic references (:class:`QuinticMove`, :class:`JointSinusoid`, :class:`TwoLinkCircle`)
are checked by central differences at seeded random times, including times inside their holds
and fade-ins and times whose stencil straddles a phase boundary, and by integrating the
velocity and acceleration over a dense grid (which also finds jumps the random times miss).
The tabulated references (:class:`Tabulated`, :class:`CartesianCircle`: samples on a uniform
grid, linearly interpolated, with central-difference velocities and accelerations) are
checked at the scale of their grid: against the sampled function, at mid-segment, and for
continuity across the knots.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from fxtrbf.robot.model import RobotModel
from fxtrbf.sim.reference import (
    CartesianCircle,
    JointSinusoid,
    QuinticMove,
    Reference,
    Tabulated,
    TwoLinkCircle,
)

EPS = np.finfo(float).eps

#: Central-difference step for the analytic references [s]: small enough that the truncation
#: terms below are far under a 1 % error of a derivative, large enough that rounding is too.
DELTA = 1e-5

#: Grid of the dense checks (integrals, derivative bounds) [s].
DENSE = 1e-3


# ---------------------------------------------------------------------------- analytic cases
class Case:
    """An analytic reference with the times it is checked over.

    Args:
        build: Makes the reference.
        span: Interval of the random times [s].
        boundaries: Times where the motion law changes (start or end of a hold or fade-in) [s].
        holds: Intervals ``(start, end)`` where the reference is at rest [s].
    """

    def __init__(self, build, span, boundaries=(), holds=()):
        self.build, self.span = build, span
        self.boundaries, self.holds = tuple(boundaries), tuple(holds)


ANALYTIC = {
    "quintic": Case(
        lambda: QuinticMove([0.0, 1.0, -0.3], [1.0, -0.5, 0.4], t0=0.5, duration=2.0),
        (-0.5, 3.5), (0.5, 2.5), ((-math.inf, 0.5), (2.5, math.inf)),
    ),
    "quintic_fast": Case(
        lambda: QuinticMove([0.2], [-0.4], t0=0.0, duration=0.15),
        (-0.1, 0.3), (0.0, 0.15), ((-math.inf, 0.0), (0.15, math.inf)),
    ),
    "sinusoid_fade_in": Case(
        lambda: JointSinusoid([0.1, -0.2, 0.3], [0.3, 0.2, 0.1], [0.5, 0.8, 1.1],
                              phase=[0.0, 1.0, -2.0], fade_in=0.7),
        (-0.3, 4.0), (0.0, 0.7), ((-math.inf, 0.0),),
    ),
    "sinusoid_plain": Case(
        lambda: JointSinusoid([0.0, 0.5], 0.4, [2.0, 0.0], phase=0.3, fade_in=0.0),
        (-1.0, 3.0),
    ),
    "circle": Case(
        lambda: TwoLinkCircle(hold=1.0, duration=4.0),
        (0.0, 6.0), (1.0, 5.0), ((-math.inf, 1.0), (5.0, math.inf)),
    ),
    "circle_elbow_down": Case(
        lambda: TwoLinkCircle(centre=(0.3, -0.6), radius=0.15, hold=0.3, duration=1.5,
                              start_angle=2.0, elbow=-1),
        (0.0, 2.5), (0.3, 1.8), ((-math.inf, 0.3), (1.8, math.inf)),
    ),
    # the tool point crosses the negative x axis, the branch cut of atan2(y, x)
    "circle_across_negative_x": Case(
        lambda: TwoLinkCircle(centre=(-0.55, 0.05), radius=0.2, hold=0.5, duration=3.0),
        (0.0, 4.0), (0.5, 3.5), ((-math.inf, 0.5), (3.5, math.inf)),
    ),
}


def random_times(case: Case, seed: int, count: int = 300) -> np.ndarray:
    """Uniform times over the span, plus times at and around each phase boundary.

    Within ``3 * DELTA`` of a boundary the difference stencil straddles it.
    """
    rng = np.random.default_rng(seed)
    parts = [rng.uniform(*case.span, count)]
    for boundary in case.boundaries:
        parts += [
            [boundary],
            boundary + rng.uniform(-3 * DELTA, 3 * DELTA, 20),
            boundary + rng.choice([-1, 1], 20) * rng.uniform(1e-4, 1e-1, 20),
        ]
    return np.concatenate(parts)


def third_derivative_bounds(reference: Reference, start: float, stop: float):
    """Bounds on ``|q'''|`` per joint, one from the velocity alone, one from the acceleration.

    ``Delta^2 qd / h^2`` and ``Delta qdd / h`` on a 1 ms grid are averages of ``q'''`` over
    at most two steps, so they do not exceed ``max |q'''|``; the factor 2 covers the peak
    the grid misses. Each check below takes its bound from a quantity it does not test, so
    a wrong value cannot widen its own tolerance.

    Returns:
        ``(from_qd, from_qdd)`` [rad/s^3], each ``(n,)``.
    """
    times = np.arange(start - 2 * DENSE, stop + 2 * DENSE, DENSE)
    _, qd, qdd = reference.tabulate(times)
    from_qd = 2 * np.abs(np.diff(qd, 2, axis=0)).max(axis=0) / DENSE**2
    from_qdd = 2 * np.abs(np.diff(qdd, axis=0)).max(axis=0) / DENSE
    return from_qd, from_qdd


def roundoff(values: np.ndarray, step: float) -> np.ndarray:
    """Rounding error of a central difference of ``values`` with ``step``, per joint.

    The values carry errors of a few ulps of their magnitude (64 ulps allowed: trigonometric
    and inverse-kinematics formulas), divided by ``2 step``.
    """
    return 64 * EPS * np.maximum(1.0, np.abs(values).max(axis=0)) / step


@pytest.mark.parametrize("name", ANALYTIC)
def test_analytic_derivatives_match_central_differences(name):
    case = ANALYTIC[name]
    reference = case.build()
    times = random_times(case, seed=sum(map(ord, name)))
    m3_from_qd, m3_from_qdd = third_derivative_bounds(reference, times.min(), times.max())
    q, qd, qdd = reference.tabulate(times)
    q_plus, qd_plus, _ = reference.tabulate(times + DELTA)
    q_minus, qd_minus, _ = reference.tabulate(times - DELTA)
    # q is C^2 with a bounded, piecewise continuous q''' (it jumps where a quintic blend starts
    # or ends), so Taylor's remainder gives |(q(t+d) - q(t-d)) / 2d - qd(t)| <= d^2/6 max|q'''|
    # whether or not the stencil straddles a boundary.
    tol_qd = DELTA**2 / 6 * m3_from_qdd + roundoff(q, DELTA)
    # qd(t+d) - qd(t-d) - 2 d qdd(t) = int_0^d (d - s) (q'''(t+s) - q'''(t-s)) ds, at most
    # d^2 max|q'''| in size even across a jump of q''': the error is at most d/2 max|q'''|.
    tol_qdd = DELTA / 2 * m3_from_qd + roundoff(qd, DELTA)
    fd_qd = (q_plus - q_minus) / (2 * DELTA)
    fd_qdd = (qd_plus - qd_minus) / (2 * DELTA)
    assert np.all(np.abs(fd_qd - qd) <= tol_qd), np.abs(fd_qd - qd).max(axis=0) / tol_qd
    assert np.all(np.abs(fd_qdd - qdd) <= tol_qdd), np.abs(fd_qdd - qdd).max(axis=0) / tol_qdd


@pytest.mark.parametrize("name", ANALYTIC)
def test_analytic_position_and_velocity_are_integrals(name):
    """Over every 1 ms of the span, ``q`` changes by the integral of ``qd`` (no jumps)."""
    case = ANALYTIC[name]
    reference = case.build()
    times = np.arange(case.span[0], case.span[1], DENSE)
    m3_from_qd, m3_from_qdd = third_derivative_bounds(reference, *case.span)
    q, qd, qdd = reference.tabulate(times)
    # trapezoid rule on one step h: |int f - h (f(a) + f(a+h)) / 2| <= h^3/12 max|f''|, with
    # f = qd, f'' = q''' (valid for f'' bounded and piecewise continuous)
    error_q = np.diff(q, axis=0) - DENSE * (qd[1:] + qd[:-1]) / 2
    tol_q = DENSE**3 / 12 * m3_from_qdd + 64 * EPS * np.maximum(1, np.abs(q).max(axis=0))
    assert np.all(np.abs(error_q) <= tol_q), np.abs(error_q).max(axis=0) / tol_q
    # for f = qdd only f' = q''' is bounded (q'''' is a delta where q''' jumps): the Peano
    # kernel (s - h/2) then bounds the error by h^2/4 max|q'''|
    error_qd = np.diff(qd, axis=0) - DENSE * (qdd[1:] + qdd[:-1]) / 2
    tol_qd = DENSE**2 / 4 * m3_from_qd + 64 * EPS * np.maximum(1, np.abs(qd).max(axis=0))
    assert np.all(np.abs(error_qd) <= tol_qd), np.abs(error_qd).max(axis=0) / tol_qd


@pytest.mark.parametrize("name", [n for n, c in ANALYTIC.items() if c.holds])
def test_analytic_reference_is_at_rest_in_its_holds(name):
    case = ANALYTIC[name]
    reference = case.build()
    rng = np.random.default_rng(7)
    for start, end in case.holds:
        low = max(start, case.span[0] - 1.0)
        high = min(end, case.span[1] + 1.0)
        # the hold value is the value at the hold's inner end (q is continuous there)
        edge = end if math.isfinite(end) else start
        times = np.concatenate([rng.uniform(low, high, 50), [edge]])
        q, qd, qdd = reference.tabulate(times)
        q_edge, _, _ = reference.sample(edge)
        np.testing.assert_allclose(q, np.broadcast_to(q_edge, q.shape), rtol=0, atol=1e-13)
        np.testing.assert_array_equal(qd, 0.0)
        np.testing.assert_array_equal(qdd, 0.0)


# -------------------------------------------------------------------------- tabulated cases
STEP = 0.01
KNOTS = 301
AMPLITUDE = np.array([0.4, 0.25])
OMEGA = 2 * math.pi * np.array([0.9, 1.7])
PHASE = np.array([0.3, -1.1])


def smooth(times: np.ndarray, order: int) -> np.ndarray:
    """The ``order``-th derivative of ``AMPLITUDE sin(OMEGA t + PHASE)``, ``(len(times), 2)``."""
    angle = OMEGA * np.asarray(times, float)[:, None] + PHASE + order * math.pi / 2
    return AMPLITUDE * OMEGA**order * np.sin(angle)


def bound(order: int) -> np.ndarray:
    """``max |d^order/dt^order smooth|`` per joint."""
    return AMPLITUDE * OMEGA**order


def sampled() -> Tabulated:
    return Tabulated(STEP, smooth(np.arange(KNOTS) * STEP, 0))


def test_tabulated_matches_the_sampled_function():
    """At the knots and between them, to the accuracy of the differences and interpolation."""
    table = sampled()
    end = (KNOTS - 1) * STEP
    rng = np.random.default_rng(11)
    times = np.concatenate([table.grid, rng.uniform(0, end, 500)])
    q, qd, qdd = table.tabulate(times)
    h = STEP
    # linear interpolation of f: error <= h^2/8 max|f''| (exact at the knots)
    assert np.all(np.abs(q - smooth(times, 0)) <= h**2 / 8 * bound(2) + 4 * EPS)
    # qd at the knots: central differences err by <= h^2/6 max|q'''|, the one-sided second
    # order ones at both ends by <= h^2/3 max|q'''|; interpolating adds <= h^2/8 max|q'''|
    tol = (h**2 / 3 + h**2 / 8) * bound(3)
    assert np.all(np.abs(qd - smooth(times, 1)) <= tol)
    # qdd at knots 2..N-3 is (q[k+2] - 2 q[k] + q[k-2]) / (2h)^2, error <= (2h)^2/12 max|q''''|;
    # nearer the ends it differences the end errors of qd (O(h^2)) once more: first order,
    # measured 0.75 h max|q'''| at the end knot
    inside = (times >= 2 * h) & (times <= end - 2 * h)
    tol_inside = (h**2 / 3 + h**2 / 8) * bound(4)
    tol_ends = h * bound(3) + h**2 * bound(4)
    error = np.abs(qdd - smooth(times, 2))
    assert np.all(error[inside] <= tol_inside)
    assert np.all(error[~inside] <= tol_ends)


def assert_mid_segment_derivatives(table: Tabulated, m3, m4, boundaries=(), *, seed=0):
    """Central differences at the middle of random grid segments, against ``qd`` and ``qdd``.

    Inside a segment ``q`` is linear, so its difference quotient with a stencil inside the
    segment (``h/4`` here) is the chord ``(q[k+1] - q[k]) / h`` whatever the stencil; the
    interpolated ``qd`` at the middle is the mean of two central differences. The two differ
    by ``-Delta^3 q[k-1] / 4h``, at most ``h^2/4 max|q'''|``. The same holds for ``qd`` and
    ``qdd``: ``-(Delta^4 q[k-2] + Delta^4 q[k-1]) / 8h^2``, at most ``h^2/4 max|q''''|`` where
    ``q`` is smooth, and ``h/2 max|q'''|`` where ``q'''`` jumps inside the stencil (a phase
    boundary within ``3h``). Only segments whose stencils use central differences are drawn
    (``2 <= k <= N - 4``); the end values come from one-sided ones.

    Args:
        table: The reference.
        m3: Bound on ``|q'''|`` per joint [rad/s^3].
        m4: Bound on ``|q''''|`` per joint away from the boundaries [rad/s^4].
        boundaries: Times where ``q'''`` may jump [s].
        seed: Seed of the segment choice.
    """
    h = table.step
    rng = np.random.default_rng(seed)
    k = rng.choice(np.arange(2, len(table.grid) - 4), size=min(400, len(table.grid) - 6),
                   replace=False)
    middle = (k + 0.5) * h
    delta = h / 4
    q, qd, qdd = table.tabulate(middle)
    q_plus, qd_plus, _ = table.tabulate(middle + delta)
    q_minus, qd_minus, _ = table.tabulate(middle - delta)
    fd_qd = (q_plus - q_minus) / (2 * delta)
    fd_qdd = (qd_plus - qd_minus) / (2 * delta)
    # rounding: q and qd are at most a few ulps off, and the table differences them once
    # (qd) or twice (qdd) with step h on top of this difference with step delta
    rounding_qd = 64 * EPS * np.maximum(1, np.abs(table.q).max(axis=0)) / (h * delta)
    rounding_qdd = rounding_qd / h
    tol_qd = h**2 / 4 * m3 + rounding_qd
    near = np.zeros(len(middle), dtype=bool)
    for boundary in boundaries:
        near |= np.abs(middle - boundary) < 3 * h
    tol_qdd = np.where(near[:, None], h / 2 * m3, h**2 / 4 * m4) + rounding_qdd
    assert np.all(np.abs(fd_qd - qd) <= tol_qd), np.abs(fd_qd - qd).max(axis=0) / tol_qd
    assert np.all(np.abs(fd_qdd - qdd) <= tol_qdd), (np.abs(fd_qdd - qdd) / tol_qdd).max(axis=0)


def test_tabulated_derivatives_match_differences_at_mid_segment():
    assert_mid_segment_derivatives(sampled(), bound(3), bound(4), seed=3)


def assert_continuous_across_knots(table: Tabulated, *, seed: int = 0):
    """``q``, ``qd`` and ``qdd`` are all interpolated linearly: continuous at every knot.

    Just before and after an interior knot (and, for good measure, random times between
    knots) each differs from its value there by at most the offset times the steepest slope
    of its interpolant (``max |Delta x| / h``). (The slope of ``q`` itself jumps at the
    knots: the scheme promises no more than C^0 for ``q``, ``qd`` and ``qdd`` each.)
    """
    h = table.step
    rng = np.random.default_rng(seed)
    knots = np.concatenate([table.grid[1:-1], rng.uniform(h, table.grid[-1] - h, 200)])
    offset = 1e-6 * h
    at = table.tabulate(knots)
    before = table.tabulate(knots - offset)
    after = table.tabulate(knots + offset)
    for x, x_before, x_after in zip(at, before, after, strict=True):
        slope = np.abs(np.diff(x, axis=0)).max(axis=0) / h
        tol = 1.01 * offset * slope + 4 * EPS * np.maximum(1, np.abs(x).max(axis=0))
        assert np.all(np.abs(x_before - x) <= tol)
        assert np.all(np.abs(x_after - x) <= tol)


def test_tabulated_is_continuous_across_knots():
    assert_continuous_across_knots(sampled())


def test_tabulated_holds_its_end_values_at_rest_outside_the_grid():
    table = sampled()
    end = table.grid[-1]
    rng = np.random.default_rng(5)
    for times, value in ((rng.uniform(-2, -1e-9, 40), table.q[0]),
                         (end + rng.uniform(1e-9, 2, 40), table.q[-1])):
        q, qd, qdd = table.tabulate(times)
        np.testing.assert_array_equal(q, np.broadcast_to(value, q.shape))
        np.testing.assert_array_equal(qd, 0.0)
        np.testing.assert_array_equal(qdd, 0.0)


# ------------------------------------------------------------------------- cartesian circles
HOLD, DURATION, RADIUS = 0.5, 3.0, 0.1
PAPER_START = np.array([0.2, 1.8])
UR5_START = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])


@functools.cache
def paper_circle() -> CartesianCircle:
    """A circle in the plane of the planar arm (normal +z), elbow up: a :class:`TwoLinkCircle`."""
    robot = RobotModel.load("paper_arm")
    return CartesianCircle(robot, PAPER_START, radius=RADIUS, normal=(0.0, 0.0, 1.0),
                           hold=HOLD, duration=DURATION)


def paper_circle_exact() -> TwoLinkCircle:
    """The same circle by analytic IK.

    The circle's centre is ``start + RADIUS * u`` with ``u = +y`` here; it starts at the
    point at angle ``-pi/2`` from the centre and turns counter-clockwise.
    """
    robot = RobotModel.load("paper_arm")
    centre = robot.frame_position(PAPER_START)[:2] + [0.0, RADIUS]
    return TwoLinkCircle(0.5, 0.5, centre, RADIUS, HOLD, DURATION, start_angle=-math.pi / 2)


@functools.cache
def ur5_circle() -> CartesianCircle:
    """A circle for a redundant arm (6 joints, 3D position): null-space motion."""
    robot = RobotModel.load("ur5")
    return CartesianCircle(robot, UR5_START, radius=RADIUS, normal=(1.0, 0.0, 0.0),
                           hold=HOLD, duration=DURATION)


def grid_bounds(table: Tabulated, boundaries, stride: int = 16):
    """Bounds on ``|q'''|`` and on ``|q''''|`` away from ``boundaries``, from the table.

    Differences at a stride of 16 steps (32 ms, against a motion over seconds) resolve the
    trajectory but not grid-level noise, which a bound from the finest differences would
    take in; the factor 2 covers what the coarse grid misses. Stencils with a boundary
    inside (where ``q''''`` is a delta) are left out of the fourth-order bound.

    Returns:
        ``(m3, m4)`` per joint.
    """
    h = stride * table.step
    coarse_t, coarse_q = table.grid[::stride], table.q[::stride]
    m3 = 2 * np.abs(np.diff(coarse_q, 3, axis=0)).max(axis=0) / h**3
    fourth = np.diff(coarse_q, 4, axis=0)
    clear = np.ones(len(fourth), dtype=bool)
    for boundary in boundaries:
        clear &= (coarse_t[:-4] > boundary) | (coarse_t[4:] < boundary)
    m4 = 2 * np.abs(fourth[clear]).max(axis=0) / h**4
    return m3, m4


def exact_table(exact: Reference, step: float, count: int) -> Tabulated:
    """``exact`` sampled on the grid of a table (for its derivative bounds)."""
    return Tabulated(step, exact.tabulate(np.arange(count) * step)[0])


def test_cartesian_circle_on_the_planar_arm_is_the_two_link_circle():
    table, exact = paper_circle(), paper_circle_exact()
    h = table.step
    boundaries = (HOLD, HOLD + DURATION)
    m3_from_qd, m3_from_qdd = third_derivative_bounds(exact, 0.0, table.grid[-1])
    _, m4 = grid_bounds(exact_table(exact, h, len(table.grid)), boundaries)
    q, qd, qdd = table.tabulate(table.grid)
    q_exact, qd_exact, qdd_exact = exact.tabulate(table.grid)
    # IK stops within 1e-10 m; the arm's Jacobian at these poses maps that to < 1e-9 rad
    ik = 1e-9
    assert np.all(np.abs(q - q_exact) <= ik)
    # qd: central differences <= h^2/6 max|q'''|, one-sided at the ends <= h^2/3; IK
    # errors differenced with step h add <= ik / h
    assert np.all(np.abs(qd - qd_exact) <= h**2 / 3 * m3_from_qdd + ik / h)
    # qdd: the wide second difference (step 2h) <= (2h)^2/12 max|q''''| where smooth and
    # <= 2h/3 max|q'''| across a jump of q''' (a phase boundary within 2h, or the grid's
    # ends, where the differences are one-sided); IK errors add <= ik / h^2
    near = np.zeros(len(table.grid), dtype=bool)
    for boundary in (*boundaries, 0.0, table.grid[-1]):
        near |= np.abs(table.grid - boundary) < 3 * h
    tol = np.where(near[:, None], 2 * h / 3 * m3_from_qd, h**2 / 3 * m4) + ik / h**2
    assert np.all(np.abs(qdd - qdd_exact) <= tol), (np.abs(qdd - qdd_exact) / tol).max(axis=0)


@pytest.mark.parametrize("build", [paper_circle, ur5_circle], ids=["paper_arm", "ur5"])
def test_cartesian_circle_derivatives_match_differences_at_mid_segment(build):
    table = build()
    boundaries = (HOLD, HOLD + DURATION)
    m3, m4 = grid_bounds(table, boundaries)
    assert_mid_segment_derivatives(table, m3, m4, boundaries, seed=17)


@pytest.mark.parametrize("build", [paper_circle, ur5_circle], ids=["paper_arm", "ur5"])
def test_cartesian_circle_is_continuous_and_at_rest_in_its_holds(build):
    table = build()
    assert_continuous_across_knots(table)
    start = table.q[0]
    rng = np.random.default_rng(23)
    # before the circle starts (and before t = 0) the arm holds q_start; the last knots of the
    # hold see the motion in their central differences, so stop 2 steps short of it
    times = rng.uniform(-1.0, HOLD - 2 * table.step, 50)
    q, qd, qdd = table.tabulate(times)
    np.testing.assert_array_equal(q, np.broadcast_to(start, q.shape))
    np.testing.assert_allclose(qd, 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qdd, 0.0, rtol=0, atol=1e-12)
    # after its end the table holds its last row, at rest
    q, qd, qdd = table.tabulate(table.grid[-1] + rng.uniform(1e-9, 1.0, 20))
    np.testing.assert_array_equal(q, np.broadcast_to(table.q[-1], q.shape))
    np.testing.assert_array_equal(qd, 0.0)
    np.testing.assert_array_equal(qdd, 0.0)


# ------------------------------------------------------------------------ sample vs tabulate
SAMPLED = {name: case.build for name, case in ANALYTIC.items()}
SAMPLED.update(tabulated=sampled, cartesian_paper_arm=paper_circle, cartesian_ur5=ur5_circle)


@pytest.mark.parametrize("name", SAMPLED)
def test_sample_equals_tabulate(name):
    reference = SAMPLED[name]()
    rng = np.random.default_rng(29)
    for t in np.concatenate([rng.uniform(-1.0, 6.0, 20), [0.0, HOLD]]):
        one = reference.sample(t)
        table = reference.tabulate(np.array([t]))
        for x, row in zip(one, table, strict=True):
            assert x.shape == (reference.n,)
            np.testing.assert_array_equal(x, row[0])
