"""The tight settling-time bounds: closed form against quadrature, the comparison functions against
the code's law, the bounds against simulation, gains from asked times, and every refusal."""

import argparse
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad

from fxtrbf.app import bound
from fxtrbf.app.scenario import load_controllers
from fxtrbf.control.bounds import (
    ComparisonLaw,
    comparison_times,
    gains_for_settling_time,
    power_pair_time,
    reaching_time_bound,
    settling_time_bound,
    sliding_time_bound,
    tight_bounds,
    tight_reaching_time,
    tight_sliding_time,
)
from fxtrbf.control.fxtsmc import FixedTimeGains, FixedTimeSMC
from fxtrbf.control.sliding.reaching import reaching_law, smoothing_code
from fxtrbf.control.sliding.surface import surface_joint, switching_constants
from fxtrbf.errors import FxtrbfError, InvalidParameter, OutputExists
from fxtrbf.robot.model import RobotModel
from fxtrbf.sim.reference import joint_centre

DEFAULT = FixedTimeGains()


def quadrature(f, low, high):
    """``int_low^high f`` split at the decades 1e-3..1e3 (scipy's quad, not the module's)."""
    points = sorted({low, high, *(10.0**k for k in range(-3, 4) if low < 10.0**k < high)})
    return sum(quad(f, a, b, limit=400, epsabs=1e-14, epsrel=1e-10)[0]
               for a, b in zip(points[:-1], points[1:]))


# ---------------------------------------------------------------------------- closed form
@pytest.mark.parametrize("seed", range(6))
def test_the_closed_form_is_the_integral(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(0.1, 30.0, 2)
    p, q = rng.uniform(0.0, 0.95), rng.uniform(1.05, 3.0)
    f = lambda x: 1.0 / (a * x**p + b * x**q)  # noqa: E731
    m_p, m_q = (1 - p) / (q - p), (q - 1) / (q - p)
    gamma_form = math.gamma(m_p) * math.gamma(m_q) / ((q - p) * a**m_q * b**m_p)
    assert power_pair_time(a, p, b, q) == pytest.approx(quadrature(f, 0, math.inf), rel=1e-8)
    assert power_pair_time(a, p, b, q) == pytest.approx(gamma_form, rel=1e-12)
    low, high = sorted(rng.uniform(0.01, 50.0, 2))
    assert power_pair_time(a, p, b, q, low, high) == pytest.approx(quadrature(f, low, high), rel=1e-8)
    assert power_pair_time(a, p, b, q, high) == pytest.approx(quadrature(f, high, math.inf), rel=1e-8)


def test_the_ratio_is_a_over_b_not_b_over_a():
    """(a/b)^m_p: with (b/a)^m_p (a transcription seen in the issue) the time would grow with b."""
    a, p, b, q = 5.0, 0.9, 1.0, 1.5
    m_p, m_q = (1 - p) / (q - p), (q - 1) / (q - p)
    wrong = math.gamma(m_p) * math.gamma(m_q) / (a * (q - p)) * (b / a) ** m_p
    exact = quadrature(lambda x: 1 / (a * x**p + b * x**q), 0, math.inf)
    assert power_pair_time(a, p, b, q) == pytest.approx(exact, rel=1e-9)
    assert abs(wrong - exact) > 0.4 * exact
    assert power_pair_time(a, p, 2 * b, q) < power_pair_time(a, p, b, q)


def test_the_sliding_bound_is_the_closed_form_of_52():
    """Above mu the surface is c1 sig^(1-mu) + c2 sig^delta: (55)'s tight form, far below (55)."""
    g = DEFAULT
    expected = quadrature(lambda e: 1 / (g.c1 * e ** (1 - g.mu) + g.c2 * e**g.delta), g.mu, math.inf)
    assert tight_sliding_time(g, 3) == pytest.approx(expected, rel=1e-9)
    assert tight_sliding_time(g, 3) == pytest.approx(1.1612045365, rel=1e-9)
    assert tight_sliding_time(g, 3) < sliding_time_bound(g, 3) / 6
    assert tight_sliding_time(g, 3, 2.0) == pytest.approx(
        quadrature(lambda e: 1 / (5 * e**0.9 + e**1.5), 0.1, 2.0), rel=1e-9)
    # below mu the blend of (16) is linear at 0: |e| = 0 is reached only asymptotically (54)
    ka, kb = switching_constants(g.mu)
    inner = quadrature(lambda e: 1 / (g.c1 * (ka * e**1.9 + kb * g.mu**e * e) + g.c2 * e**1.5),
                       0.01, 0.1)
    assert tight_sliding_time(g, 1, 0.1, 0.01) == pytest.approx(inner, rel=1e-8)
    assert tight_sliding_time(g, 1, 1.0, 0.0) == math.inf


def test_the_paper_bounds_stay_as_printed():
    assert reaching_time_bound(DEFAULT, 2) == pytest.approx(2 / (20 * 2**-0.25 * 0.5) + 2 / (20 * 0.5))
    assert sliding_time_bound(DEFAULT, 2) == pytest.approx(2 / (5 * 0.1) + 2 / (1 * 0.5))
    assert settling_time_bound(DEFAULT, 2) == pytest.approx(8.4378414230)


# ---------------------------------------------------------------------------- comparison functions
LAWS = [FixedTimeGains(), FixedTimeGains(boundary_layer=0.05, smoothing="add"),
        FixedTimeGains(linear_fractional=False, k1=(20.0, 30.0, 5.0), k2=(8.0, 20.0, 20.0)),
        FixedTimeGains(boundary_layer=0.0, k3=(1.0, 3.0, 2.0))]


def law_of(gains, s):
    """The code's reaching law (25) at ``s``: the compiled kernel the controller runs."""
    n = len(s)
    out = np.empty(n)
    k = [np.broadcast_to(np.asarray(getattr(gains, name), float), (n,)).copy()
         for name in ("k1", "k2", "k3")]
    reaching_law(np.asarray(s, float), *k, gains.v1, gains.v2, gains.boundary_layer,
                 smoothing_code(gains.smoothing), gains.linear_fractional, out)
    return out


@pytest.mark.parametrize("gains", LAWS)
def test_the_comparison_functions_bound_the_code_law(gains):
    """``s . r(s) / ||s|| >= F(||s||)``, ``|r_i(s)| >= f_i(|s_i|, R)`` for R >= ||s||, random s."""
    law = ComparisonLaw.of(gains, 3)
    rng = np.random.default_rng(1)
    for _ in range(300):
        s = rng.standard_normal(3) * 10.0 ** rng.uniform(-3, 2)
        s[rng.random(3) < 0.2] = 0.0
        norm = float(np.linalg.norm(s))
        if norm == 0:
            continue
        r = law_of(gains, s)
        assert s @ r / norm >= law.vector_rate(norm) * (1 - 1e-12)
        big = norm * rng.uniform(1, 3)
        assert np.all(np.abs(r) >= law.joint_rate(np.abs(s), big) * (1 - 1e-12) - 1e-300)


def test_for_one_joint_the_comparison_is_the_law_and_the_surface():
    law = ComparisonLaw.of(DEFAULT, 1)
    for x in (1e-3, 0.5, 1.0, 3.0, 200.0):
        assert law.vector_rate(x) == pytest.approx(law_of(DEFAULT, [x])[0], rel=1e-14)
    ka, kb = switching_constants(DEFAULT.mu)
    for e in (0.0, 0.01, 0.0999, 0.1, 0.7, 12.0):
        s, _ = surface_joint(e, 0.0, 5.0, 1.0, DEFAULT.mu, ka, kb, DEFAULT.delta)
        assert law.surface_rate(np.array([e]))[0] == pytest.approx(s, rel=1e-14, abs=1e-300)


# ---------------------------------------------------------------------------- against simulation
def test_the_reaching_bound_is_attained_by_the_scalar_system():
    """RK4 on the code's law for one joint, from 50 and 1e4 rad/s: the quadrature's time."""
    def crossing(s0):
        t, s = 0.0, s0
        rate = lambda x: law_of(DEFAULT, [x])[0]  # noqa: E731
        while True:
            h = 2e-3 * s / rate(s)
            k1 = -rate(s)
            k2 = -rate(s + 0.5 * h * k1)
            k3 = -rate(s + 0.5 * h * k2)
            nxt = s + h * (k1 + 2 * k2 + 2 * k3 - rate(s + h * k3)) / 6
            if nxt <= DEFAULT.boundary_layer:
                return t + h * (s - DEFAULT.boundary_layer) / (s - nxt)
            t, s = t + h, nxt

    for s0 in (50.0, 1e4):
        assert crossing(s0) == pytest.approx(tight_reaching_time(DEFAULT, 1, s0), rel=1e-6)
    assert tight_reaching_time(DEFAULT, 1, 1e4) < tight_reaching_time(DEFAULT, 1)
    tail = tight_reaching_time(DEFAULT, 1) - tight_reaching_time(DEFAULT, 1, 1e4)
    assert tail == pytest.approx(2 / (DEFAULT.k1 * 1e4**0.5), rel=0.05)  # int_1e4^inf dr/(k1 r^1.5)


def test_the_bounds_hold_on_a_one_joint_arm_and_are_its_times(ur5):
    """For one joint the comparison system is the closed loop: equal within the 1 ms hold."""
    one = RobotModel.load("ur5", locked_joints=ur5.joint_names[1:])
    q = joint_centre(one)
    for e0 in (0.3, -1.0, 3.0):
        times = comparison_times(DEFAULT, [e0])
        reach, settle, _ = bound.measure(one, DEFAULT, q, np.array([e0]), period=1e-3,
                                         duration=times.settle + 0.1)
        assert abs(reach - times.reach) <= 2e-3
        assert abs(settle - times.settle) <= 2e-3


def test_the_bounds_hold_on_the_paper_arm(paper_arm):
    result = bound.sweep(paper_arm, DEFAULT, 8)
    tight = tight_bounds(DEFAULT, 2)
    for run in result.runs:
        assert run.settle <= run.bound.settle + 3e-3
        assert run.reach <= run.bound.reach + 3e-3
        assert run.settle < tight.settle and run.reach < tight.reach
        assert run.bound.settle > 0.97 * run.settle - 1e-3  # and tight: within the hold
    assert sum(run.torque_limited for run in result.runs) == 2
    assert 0 < result.allowed_box < np.pi


def test_the_bounds_over_every_start(paper_arm):
    tight = tight_bounds(DEFAULT, 2)
    assert tight.reach == pytest.approx(0.0866, abs=2e-4)
    assert tight.settle == pytest.approx(tight.sliding_lub, abs=1e-4)  # the reaching hides
    assert tight.reaching_lub >= tight.reach
    assert tight.settle >= comparison_times(DEFAULT, [50.0, -50.0]).settle
    assert tight.settle < settling_time_bound(DEFAULT, 2) / 7
    no_layer = FixedTimeGains(boundary_layer=0.0)
    assert tight_bounds(no_layer, 2).reach == pytest.approx(tight_reaching_time(no_layer, 2, target=0.0),
                                                           rel=0.05)


def test_time_scales_as_one_over_the_gains():
    """k1, k2, k3 times 3: every reaching time / 3; c1, c2 times 3: (52) / 3. k1, k2 alone: not."""
    fast = FixedTimeGains(k1=60.0, k2=60.0, k3=6.0)
    assert tight_reaching_time(fast, 2) == pytest.approx(tight_reaching_time(DEFAULT, 2) / 3, rel=1e-9)
    assert tight_bounds(fast, 2).reach == pytest.approx(tight_bounds(DEFAULT, 2).reach / 3, rel=1e-6)
    partial = FixedTimeGains(k1=60.0, k2=60.0)
    assert tight_reaching_time(partial, 2) > 1.005 * tight_reaching_time(DEFAULT, 2) / 3
    steep = FixedTimeGains(c1=15.0, c2=3.0)
    assert tight_sliding_time(steep, 2) == pytest.approx(tight_sliding_time(DEFAULT, 2) / 3, rel=1e-12)


# ---------------------------------------------------------------------------- gains from times
def test_gains_meet_the_asked_times_in_simulation(paper_arm):
    q = joint_centre(paper_arm)
    gains = gains_for_settling_time(0.05, 0.15, 2, largest_error=1.0)
    assert tight_bounds(gains, 2).reach == pytest.approx(0.04, rel=1e-6)  # 10 ms for the hold
    assert comparison_times(gains, [1.0, 1.0]).settle == pytest.approx(0.19, rel=1e-6)
    assert gains.k1 / DEFAULT.k1 == pytest.approx(gains.k3 / DEFAULT.k3)
    assert gains.c1 / DEFAULT.c1 == pytest.approx(gains.c2 / DEFAULT.c2)
    for e0 in ([1.0, 1.0], [1.0, -1.0], [-0.4, 0.9]):
        _, settle, _ = bound.measure(paper_arm, gains, q, np.array(e0), period=1e-3, duration=0.4)
        assert 0.1 < settle <= 0.2
    every = gains_for_settling_time(0.05, 0.15, 2, margin=0.0)
    assert tight_bounds(every, 2).settle == pytest.approx(0.2, rel=1e-6)


BAD_TIMES = ["0.1", None, [0.1], True, np.bool_(True), 1j, math.nan, math.inf, -0.1, 0.0]


@pytest.mark.parametrize("value", BAD_TIMES)
def test_bad_times_are_refused(value):
    with pytest.raises(InvalidParameter):
        gains_for_settling_time(value, 0.1, 2)
    with pytest.raises(InvalidParameter):
        gains_for_settling_time(0.1, value, 2)


@pytest.mark.parametrize("call", [
    lambda: gains_for_settling_time(0.1, 0.1, 0),
    lambda: gains_for_settling_time(0.1, 0.1, 2.0),
    lambda: gains_for_settling_time(0.1, 0.1, True),
    lambda: gains_for_settling_time(0.1, 0.1, "2"),
    lambda: gains_for_settling_time(0.1, 0.1, 2, base="defaults"),
    lambda: gains_for_settling_time(0.1, 0.1, 2, base=FixedTimeGains(scaling="none")),
    lambda: gains_for_settling_time(0.1, 0.1, 2, period=0.0),
    lambda: gains_for_settling_time(0.1, 0.1, 2, period=math.nan),
    lambda: gains_for_settling_time(0.1, 0.1, 2, period=math.inf),
    lambda: gains_for_settling_time(0.1, 0.1, 2, robot="ur5"),
    lambda: gains_for_settling_time(0.1, 0.1, 2, reference=[0.0, 0.0]),
    lambda: gains_for_settling_time(0.1, 0.1, 2, largest_error=-1.0),
    lambda: gains_for_settling_time(0.1, 0.1, 2, largest_error=0.0),
    lambda: gains_for_settling_time(0.1, 0.1, 2, largest_error=math.nan),
    lambda: gains_for_settling_time(0.1, 0.1, 2, largest_error=[1.0, 1.0, 1.0]),
    lambda: gains_for_settling_time(0.1, 0.1, 2, largest_error="1"),
    lambda: gains_for_settling_time(0.1, 0.1, 2, margin=-1e-3),
    lambda: gains_for_settling_time(0.009, 0.1, 2),  # nothing left after the 10 ms margin
    lambda: power_pair_time(1.0, 1.2, 1.0, 1.5),
    lambda: power_pair_time(-1.0, 0.5, 1.0, 1.5),
    lambda: power_pair_time(1.0, 0.5, 1.0, 1.5, 2.0, 1.0),
    lambda: tight_reaching_time(DEFAULT, 2, s0=math.nan),
    lambda: tight_reaching_time(DEFAULT, 2, s0=-1.0),
    lambda: tight_sliding_time(DEFAULT, 2, e0="1"),
    lambda: comparison_times(DEFAULT, [math.inf, 0.0]),
    lambda: comparison_times(DEFAULT, ["a"]),
    lambda: comparison_times(DEFAULT, [1.0, 1.0], s0=[1.0]),
    lambda: tight_bounds(FixedTimeGains(scaling="inertia"), 2),
])
def test_bad_inputs_are_refused(call):
    with pytest.raises(InvalidParameter):
        call()


def test_a_robot_of_another_size_is_refused(paper_arm):
    with pytest.raises(InvalidParameter, match="2 joints"):
        gains_for_settling_time(0.1, 0.1, 6, robot=paper_arm)


def test_times_the_sampled_loop_cannot_run_are_refused_with_the_shortest(paper_arm):
    """reach 5.5 ms - 5 ms of margin: k x 173, a slope of 3800 1/s at s = 0: dt x rate > 2."""
    with pytest.raises(InvalidParameter, match="period check.*shortest with this split is reach") as error:
        gains_for_settling_time(0.0055, 0.01, 2, robot=paper_arm, margin=0.005)
    shortest = float(str(error.value).split("is reach ")[1].split(" s")[0])
    assert 0.0055 < shortest < 0.0075
    gains = gains_for_settling_time(shortest, shortest * 0.01 / 0.0055, 2, robot=paper_arm,
                                    margin=0.005)
    FixedTimeSMC(paper_arm, gains)  # passes FixedTimeSMC's own check
    fast = FixedTimeGains(k1=20 * 173.0, k2=20 * 173.0, k3=2 * 173.0)
    with pytest.raises(InvalidParameter, match="too long"):
        FixedTimeSMC(paper_arm, fast)  # the same rule refuses the gains asked for


def test_times_beyond_the_effort_limits_are_refused_with_the_shortest(ur5):
    q = joint_centre(ur5)
    with pytest.raises(InvalidParameter, match="effort limit.*shortest") as error:
        gains_for_settling_time(0.1, 0.3, 6, robot=ur5, reference=q, largest_error=0.3)
    message = str(error.value)
    reach = float(message.split("is reach ")[1].split(" s")[0])
    slide = float(message.split("slide ")[-1].split(" s")[0])
    gains = gains_for_settling_time(reach, slide, 6, robot=ur5, reference=q, largest_error=0.3)
    torque, _ = bound.starting_torque(FixedTimeSMC(ur5, gains, saturate=False), q, 0.3)
    assert np.all(np.abs(torque) <= ur5.effort_limit)
    assert np.max(np.abs(torque) / ur5.effort_limit) > 0.9  # the shortest uses the limits


# ---------------------------------------------------------------------------- the command
def parse(argv):
    parser = argparse.ArgumentParser(prog="fxtrbf")
    bound.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_the_command_prints_the_table_and_writes_gains(tmp_path, capsys):
    out = tmp_path / "out"
    args = parse(["bound", "paper_arm", "--reach", "0.05", "--slide", "0.15", "--samples", "4",
                  "--out", str(out)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert args.func(args) == 0
    lines = capsys.readouterr().out.splitlines()
    settling = next(line for line in lines if line.startswith("settling"))
    written = gains_for_settling_time(0.05, 0.15, 2)
    assert f"{settling_time_bound(written, 2):.4f}" in settling  # the paper's (44) of the gains
    assert "0.1900" in settling  # and the tight bound
    (spec,) = load_controllers(out / "gains.toml")
    assert spec.kind == "fxtsmc"
    assert spec.gains == gains_for_settling_time(0.05, 0.15, 2, robot=RobotModel.load("paper_arm"),
                                                 reference=joint_centre(RobotModel.load("paper_arm")))
    again = parse(["bound", str(out / "gains.toml").replace("gains.toml", "x"), "--samples", "0"])
    with pytest.raises(FxtrbfError):  # not a robot
        again.func(again)
    with pytest.raises(OutputExists):  # never over an earlier output
        args.func(args)
    reread = parse(["bound", "paper_arm", "--gains", str(out / "gains.toml"), "--samples", "0"])
    assert reread.func(reread) == 0
    assert "0.0400" in capsys.readouterr().out  # the tight reach of the written gains


@pytest.mark.parametrize("argv", [
    ["bound", "paper_arm", "--reach", "0.1"],
    ["bound", "paper_arm", "--out", "x"],
    ["bound", "paper_arm", "--samples", "-1"],
    ["bound", "paper_arm", "--reach", "nan", "--slide", "0.1"],
    ["bound", "paper_arm", "--reach", "-1", "--slide", "0.1"],
    ["bound", "paper_arm", "--reach", "0.1", "--slide", "0.1", "--largest-error", "0"],
])
def test_the_command_refuses_bad_arguments(argv):
    args = parse(argv)
    with pytest.raises(InvalidParameter):
        args.func(args)
