"""The control laws restated with vectorised numpy, independently of fxtrbf's compiled equations.

fxtrbf writes each equation once, as a compiled scalar loop (fxtrbf.control.sliding.surface,
fxtrbf.control.sliding.reaching, fxtrbf.control.sliding.rbf, the controllers' ticks). This module
is the independent check: the same laws, from the paper's equations and the public gain
dataclasses, in array form. Only the network's layout (offset, scale, centres, widths: set-up,
not an equation) is taken from fxtrbf.
"""

from __future__ import annotations

import math

import numpy as np

from fxtrbf.control import Controller, FixedTimeGains, SMCGains
from fxtrbf.control.sliding.rbf import RBFNetwork, RBFParameters


def sig(x, power):
    """``|x|^p sign(x)`` (15)."""
    return np.abs(x) ** power * np.sign(x)


def switching_constants(mu):
    """``K_a, K_b`` (18)."""
    denominator = 1.0 - mu - mu * math.log(mu)
    return (-1.0 - math.log(mu)) / denominator, mu ** (-2.0 * mu) / denominator


def f_and_h(e, mu):
    """f (16) and h = df/de (17), vectorised; both branches on safe arguments."""
    ka, kb = switching_constants(mu)
    a = np.abs(e)
    a_out = np.maximum(a, mu)
    mu_a = mu**a
    f_in = ka * a ** (2.0 - mu) * np.sign(e) + kb * mu_a * e
    h_in = ka * (2.0 - mu) * a ** (1.0 - mu) + kb * (a * math.log(mu) + 1.0) * mu_a
    return (np.where(a < mu, f_in, a_out ** (1.0 - mu) * np.sign(e)),
            np.where(a < mu, h_in, (1.0 - mu) * a_out ** (-mu)))


def surface(e, e_dot, c1, c2, mu, delta):
    """``s`` (19) and ``d`` with ``s_dot = e_ddot + d`` (20), derivative of sig^delta included."""
    f, h = f_and_h(e, mu)
    s = e_dot + c1 * f + c2 * sig(e, delta)
    d = (c1 * h + c2 * delta * np.abs(e) ** (delta - 1.0)) * e_dot
    return s, d


def reaching(s, k1, k2, k3, v1, v2, phi, smoothing="max", linear_fractional=True):
    """The robust term of (25) with the boundary-layer variants."""
    norm = np.linalg.norm(s)
    denominator = norm + phi if smoothing == "add" else max(norm, phi)
    unit = s / denominator if denominator > 0 else np.zeros_like(s)
    fractional = sig(s, v2)
    if linear_fractional and phi > 0:
        fractional = np.where(np.abs(s) < phi, phi ** (v2 - 1.0) * s, fractional)
    return k1 * sig(s, v1) + k2 * fractional + k3 * unit


def apparent_inertia(model):
    """``D_i = 1 / (M(q_0)^-1)_ii``."""
    return 1.0 / np.diag(np.linalg.inv(model.mass(model.neutral())))


class NumpyFixedTime(Controller):
    """FxTSMC (no ``rbf``) or FxTSMC-RBF (25)-(35) in numpy, as an fxtrbf Controller."""

    kind = "numpy_fixed_time"

    def __init__(self, model, gains: FixedTimeGains | None = None,
                 rbf: RBFParameters | None = None, mode="residual", period=1e-3):
        super().__init__(model, period)
        g = gains or (FixedTimeGains(scaling="inertia") if mode == "paper" else FixedTimeGains())
        n = model.n
        self.g, self.mode = g, mode
        self.c1, self.c2 = (np.broadcast_to(np.asarray(x, float), (n,)) for x in (g.c1, g.c2))
        self.D = np.ones(n) if g.scaling == "none" else apparent_inertia(model)
        torque = np.ones(n) if g.scaling == "mass_matrix" else self.D
        self.k1, self.k2, self.k3 = (torque * np.broadcast_to(np.asarray(x, float), (n,))
                                     for x in (g.k1, g.k2, g.k3))
        self.rbf = rbf
        if rbf is not None:
            self.net = RBFNetwork(rbf, model.lower_position_limit, model.upper_position_limit,
                                  model.velocity_limit)
            self.W = np.zeros((self.net.nodes, n))
            gain = 400.0 if rbf.adaptation_gain is None else rbf.adaptation_gain  # the default
            self.rate = gain * (1.0 if rbf.sign == "lyapunov" else -1.0)
        self.previous = None

    def reset(self):
        super().reset()
        if self.rbf is not None:
            self.W[:] = 0.0
        self.previous = None

    def features(self, x):
        z = (x - self.net.offset) * self.net.inverse_scale
        return np.exp(-np.sum((z - self.net.centres) ** 2, axis=1) / (2 * self.net.widths**2))

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        g = self.g
        estimate = np.zeros(self.n)
        if self.rbf is not None:
            if self.previous is not None and elapsed > 0:
                phi, s_prev = self.previous
                leak = {"none": 0.0, "sigma": self.rbf.sigma,
                        "e": self.rbf.sigma * np.linalg.norm(s_prev)}[self.rbf.leakage]
                self.W = self.W + elapsed * (self.rate * np.outer(phi, s_prev * self.D) - leak * self.W)
            phi = self.features(np.concatenate((q - q_d, v - qd_d, q_d, qd_d, qdd_d)))  # (30)
            estimate = self.W.T @ phi  # (28)
        s, d = surface(q - q_d, v - qd_d, self.c1, self.c2, g.mu, g.delta)
        robust = reaching(s, self.k1, self.k2, self.k3, g.v1, g.v2, g.boundary_layer,
                          g.smoothing, g.linear_fractional)
        if self.rbf is not None:
            self.previous = (phi, s)
        if g.scaling == "mass_matrix":
            tau = self.model.inverse_dynamics(q, v, qdd_d - d - robust) - estimate
        else:
            tau = -robust - estimate
            if self.mode == "residual":
                tau = tau + self.model.inverse_dynamics(q, v, qdd_d - d)
        weight_norm = float(np.linalg.norm(self.W)) if self.rbf is not None else 0.0
        return tau, s, weight_norm


class NumpySMC(Controller):
    """Conventional SMC with a boundary layer (Slotine & Li), in numpy."""

    kind = "numpy_smc"

    def __init__(self, model, gains: SMCGains | None = None, period=1e-3):
        super().__init__(model, period)
        g = self.g = gains or SMCGains()
        n = model.n
        scale = np.ones(n) if g.scaling in ("none", "mass_matrix") else apparent_inertia(model)
        self.lam = np.broadcast_to(np.asarray(g.lam, float), (n,))
        self.kd = scale * np.broadcast_to(np.asarray(g.kd, float), (n,))
        self.k = scale * np.broadcast_to(np.asarray(g.k, float), (n,))

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        e, e_dot = q - q_d, v - qd_d
        s = e_dot + self.lam * e
        robust = self.kd * s + self.k * np.clip(s / self.g.boundary_layer, -1.0, 1.0)
        a_ref = qdd_d - self.lam * e_dot
        if self.g.scaling == "mass_matrix":
            return self.model.inverse_dynamics(q, v, a_ref - robust), s, 0.0
        return self.model.inverse_dynamics(q, v, a_ref) - robust, s, 0.0
