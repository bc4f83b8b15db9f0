"""The fixed-time surface (13)-(24): continuity, derivatives, finiteness."""


import numpy as np
import pytest

from fxtrbf.control.sliding.surface import f_and_h as f_and_h_scalar
from fxtrbf.control.sliding.surface import switching_constants
from fxtrbf.control.sliding.surfaces import FixedTime
from fxtrbf.errors import InvalidParameter


def f_and_h(e, mu, ka, kb):
    """The compiled scalar f (16), h (17) over an array of errors."""
    return np.array([f_and_h_scalar(float(x), mu, ka, kb) for x in e]).T

MUS = [0.01, 0.1, 0.3]


@pytest.mark.parametrize("mu", MUS)
def test_f_and_h_are_continuous_at_mu(mu):
    ka, kb = switching_constants(mu)
    eps = 1e-10
    for side in (1.0, -1.0):
        inner = f_and_h(np.array([side * (mu - eps)]), mu, ka, kb)
        outer = f_and_h(np.array([side * (mu + eps)]), mu, ka, kb)
        np.testing.assert_allclose(inner[0], outer[0], atol=1e-8)
        np.testing.assert_allclose(inner[1], outer[1], atol=1e-7)


@pytest.mark.parametrize("mu", MUS)
def test_h_is_the_derivative_of_f_on_both_branches(mu):
    ka, kb = switching_constants(mu)
    rng = np.random.default_rng(0)
    inside = rng.uniform(-0.95 * mu, 0.95 * mu, 50)
    outside = np.concatenate([rng.uniform(1.05 * mu, 3, 25), -rng.uniform(1.05 * mu, 3, 25)])
    for e in (inside, outside):
        step = 1e-7
        numeric = (f_and_h(e + step, mu, ka, kb)[0] - f_and_h(e - step, mu, ka, kb)[0]) / (2 * step)
        np.testing.assert_allclose(f_and_h(e, mu, ka, kb)[1], numeric, rtol=1e-6, atol=1e-6)


def test_surface_derivative_along_a_smooth_trajectory():
    surface = FixedTime(np.array([3.0, 1.5]), np.array([2.0, 0.7]), mu=0.1, delta=1.7)
    t = np.linspace(0, 2, 20001)
    e = np.stack([0.4 * np.cos(3 * t), 0.25 * np.sin(2 * t) - 0.05], axis=1)
    e_dot = np.stack([-1.2 * np.sin(3 * t), 0.5 * np.cos(2 * t)], axis=1)
    e_ddot = np.stack([-3.6 * np.cos(3 * t), -1.0 * np.sin(2 * t)], axis=1)
    s, d = zip(*(surface.evaluate(a, b) for a, b in zip(e, e_dot)))
    s, d = np.array(s), np.array(d)
    s_dot_numeric = np.gradient(s, t, axis=0)
    # central differences are second order where s is smooth; h(e) has a cusp at e = 0
    # (|e|^(1-mu)), where a difference quotient is not accurate: leave out |e| < 1e-2 there
    smooth = np.abs(e[1:-1]) > 1e-2
    error = np.abs(s_dot_numeric[1:-1] - (e_ddot + d)[1:-1])
    assert error[smooth].max() < 1e-4


def test_true_derivative_of_sig_delta_is_used():
    """(20)/(24) as printed drop the factor delta; ours keeps it."""
    surface = FixedTime(np.array([1e-9]), np.array([1.0]), mu=0.1, delta=2.0)
    _, d = surface.evaluate(np.array([0.5]), np.array([1.0]))
    h = f_and_h(np.array([0.5]), 0.1, *switching_constants(0.1))[1][0]
    assert d[0] == pytest.approx(2.0 * 0.5 + 1e-9 * h)


@pytest.mark.parametrize("e", [0.0, 0.1, -0.1, 1e-300, 5.0])
def test_surface_is_finite_at_zero_and_at_mu(e):
    surface = FixedTime(np.array([2.0]), np.array([1.0]), mu=0.1, delta=1.5)
    s, d = surface.evaluate(np.array([e]), np.array([0.3]))  # uncompiled too: test_uncompiled.py
    assert np.all(np.isfinite(s)) and np.all(np.isfinite(d))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mu": 0.0}, "mu must lie"),
        ({"mu": 0.4}, "mu must lie"),
        ({"delta": 1.0}, "delta must be > 1"),
        ({"c1": np.array([0.0, 1.0])}, "c1 must be > 0"),
        ({"c2": np.array([1.0, -1.0])}, "c2 must be > 0"),
    ],
)
def test_invalid_surface_parameters(kwargs, match):
    args = {"c1": np.array([1.0, 1.0]), "c2": np.array([1.0, 1.0]), "mu": 0.1, "delta": 1.5}
    args.update(kwargs)
    with pytest.raises(InvalidParameter, match=match):
        FixedTime(**args)
