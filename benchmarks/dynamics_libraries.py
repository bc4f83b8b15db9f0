"""Pinocchio vs adam-robotics (numpy and JAX backends) for the arm dynamics, and a JAX closed loop.

A measurement for a decision (see ``benchmarks/results/dynamics_libraries.md``), not part of the
package: it needs packages that fxtrbf does not depend on, so run it in a scratch venv outside
the repo::

    python3 -m venv /tmp/cmpvenv && . /tmp/cmpvenv/bin/activate
    pip install pin example-robot-data example-robot-data-loaders adam-robotics jax jaxlib
    pip install liecasadi            # only for --part casadi: adam.casadi imports it undeclared
    python benchmarks/dynamics_libraries.py --part all --json /tmp/dynamics_libraries.json

(``example-robot-data`` 6 no longer ships its Python module; ``example-robot-data-loaders``
brings it back, and pins ``example-robot-data`` to its own version, 5.0.0.) The whole run takes
about 6 minutes on 2 cores; each ``--part`` can be run alone, one at a time on a shared machine:

* ``size``: MiB on disk of jax, jaxlib, adam-robotics and what they pulled in (summed from the
  wheels' RECORD files);
* ``agree``: max difference of adam's M and h from Pinocchio's ``crba`` / ``nonLinearEffects``
  (and of M^-1 (tau - h) from ``pin.aba``) at 5 random states, float64, relative to the largest
  entry of Pinocchio's;
* ``percall``: median per-call cost from Python [us] of ``pin.rnea``, ``pin.aba``, ``pin.crba``
  and of adam's mass matrix, bias force, fixed-base forward dynamics (M, h and a solve) and
  floating-base ABA, numpy backend and JAX backend (``jax.jit``, warmed up, ``block_until_ready``;
  the first call's time is reported as ``[compile s]``);
* ``casadi``: the same for adam's casadi backend (its ``*_fun()`` SX functions, default options);
* ``loop``: a closed loop in one jitted ``jax.lax.scan``: per 1 ms step a computed-torque PD
  controller (adam's inverse dynamics, ``M(q) a + h(q, qd)``), then one RK4 step with the torque
  held (4 forward dynamics, each adam's M and h and ``jnp.linalg.solve``), the RK4 stages in an
  inner ``lax.scan`` (``rolled``, see :func:`build_jax_loop`). Trace+lower, XLA compile and first
  run times, and the run time after compile (median and min of 5); the same loop in plain
  Python on Pinocchio (``pin.rnea`` controller, 4 ``pin.aba``) for reference, and the largest
  difference of the two trajectories. Panda and UR5 for 1 s (1000 steps), the repo's 2-DoF
  ``urdf/paper_arm.urdf`` for 25 s (25 000 steps). ``loop_unrolled``: the step written out
  (5 copies of adam's graph in the scan body); use it with ``--loop-robots paper_arm`` only;
* ``cold``: import time of jax and adam.jax (3 fresh processes each) and the Panda loop's time to
  first result in a fresh process, without and with JAX's persistent compilation cache.

Robots: Panda (``example_robot_data`` ``panda``, the two finger joints locked at 0 with
``pinocchio.buildReducedModel``; for adam a copy of the same URDF with the finger joints made
``fixed``, because adam 0.5.0 cannot build a model that has prismatic joints at all, see
``adam_urdf``), UR5 (``ur5``), and the repo's 2-DoF arm (gravity along -y). adam's models are
floating-base: the base is held at the identity with zero velocity and the arm block ``[6:, 6:]``
of M and ``[6:]`` of h are used. adam's gravity is set to Pinocchio's.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("JAX_PLATFORMS", "cpu")
REPO = Path(__file__).resolve().parents[1]
PAPER_ARM_URDF = REPO / "urdf" / "paper_arm.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
DT = 1e-3
KP, KD = 100.0, 20.0


# --------------------------------------------------------------------------------------------
# models
# --------------------------------------------------------------------------------------------
def load_robot(name: str):
    """(pinocchio model, URDF path for adam, joint names) of ``name``; arm joints only."""
    import pinocchio as pin

    if name == "paper_arm":
        model = pin.buildModelFromUrdf(str(PAPER_ARM_URDF))
        model.gravity.linear = np.array([0.0, -9.81, 0.0])
        return model, str(PAPER_ARM_URDF), [str(n) for n in list(model.names)[1:]]
    from example_robot_data import robots_loader

    loader = {"panda": robots_loader.PandaLoader, "ur5": robots_loader.UR5Loader}[name]()
    full = loader.robot.model
    urdf = loader.df_path
    if name == "panda":
        lock = [full.getJointId(j) for j in FINGERS]
        model = pin.buildReducedModel(full, lock, pin.neutral(full))
        urdf = adam_urdf(urdf)
    else:
        model = full
    return model, urdf, [str(n) for n in list(model.names)[1:]]


def adam_urdf(path: str) -> str:
    """A copy of the Panda URDF with the finger joints ``fixed`` (= locked at 0).

    adam 0.5.0 builds the motion subspace of a prismatic joint by stacking three scalars with
    three length-3 zero vectors (``std_joint.py``, ``motion_subspace``), which fails in both the
    numpy and the JAX backend, for every joint of the URDF, actuated or not.
    """
    text = Path(path).read_text()
    for j in FINGERS:
        text, n = re.subn(rf'(<joint name="{j}" type=")prismatic(")', r"\1fixed\2", text)
        assert n == 1, j
    out = Path(os.environ.get("TMPDIR", "/tmp")) / "dynamics_libraries_panda_fixed_fingers.urdf"
    out.write_text(text)
    return str(out)


def adam_kindyn(backend: str, urdf: str, joints: list[str], model):
    import importlib

    g = np.concatenate([np.asarray(model.gravity.linear), np.zeros(3)])
    mod = importlib.import_module(f"adam.{backend}")
    if backend == "jax":
        import jax.numpy as jnp

        return mod.KinDynComputations(urdf, joints, gravity=jnp.asarray(g))
    return mod.KinDynComputations(urdf, joints, gravity=g)


def nominal(name: str, n: int) -> np.ndarray:
    return {
        "panda": np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
        "ur5": np.array([0.0, -1.571, 1.571, 0.0, 1.571, 0.0]),
        "paper_arm": np.array([0.5, 0.5]),
    }[name][:n]


def init_jax():
    import jax

    jax.config.update("jax_enable_x64", True)
    return jax


# --------------------------------------------------------------------------------------------
# timing
# --------------------------------------------------------------------------------------------
def per_call_us(f, budget_s: float = 1.0, repeats: int = 25) -> float:
    """Median over ``repeats`` batches of the mean per-call time [us]; about ``budget_s`` in all."""
    f()
    t0 = time.perf_counter()
    f()
    once = max(time.perf_counter() - t0, 1e-7)
    inner = max(1, int(budget_s / repeats / once))
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        for _ in range(inner):
            f()
        samples.append((time.perf_counter_ns() - t0) / inner / 1e3)
    return statistics.median(samples)


# --------------------------------------------------------------------------------------------
# part: per-call cost
# --------------------------------------------------------------------------------------------
def part_percall(robots) -> dict:
    import pinocchio as pin

    jax = init_jax()
    import jax.numpy as jnp

    out = {}
    rng = np.random.default_rng(0)
    for name in robots:
        model, urdf, joints = load_robot(name)
        data = model.createData()
        n = model.nv
        q, v, a, tau = (rng.uniform(-1, 1, n) for _ in range(4))
        res = {
            "pin.rnea": per_call_us(lambda: pin.rnea(model, data, q, v, a)),
            "pin.aba": per_call_us(lambda: pin.aba(model, data, q, v, tau)),
            "pin.crba": per_call_us(lambda: pin.crba(model, data, q)),
        }
        H, vb = np.eye(4), np.zeros(6)
        kn = adam_kindyn("numpy", urdf, joints, model)

        def np_fd():
            M = kn.mass_matrix(H, q)[6:, 6:]
            h = kn.bias_force(H, q, vb, v)[6:]
            return np.linalg.solve(M, tau - h)

        res["adam-numpy mass_matrix"] = per_call_us(lambda: kn.mass_matrix(H, q), 2.0, 15)
        res["adam-numpy bias_force"] = per_call_us(lambda: kn.bias_force(H, q, vb, v), 2.0, 15)
        res["adam-numpy fd (M, h, solve)"] = per_call_us(np_fd, 2.0, 15)
        try:  # singular where the root link has no inertia (the 2-DoF arm's base_link)
            res["adam-numpy aba (floating base)"] = per_call_us(
                lambda: kn.aba(H, q, vb, v, tau), 2.0, 15)
        except np.linalg.LinAlgError as exc:
            res["adam-numpy aba (floating base)"] = repr(exc)

        kj = adam_kindyn("jax", urdf, joints, model)
        Hj, vbj = jnp.eye(4), jnp.zeros(6)
        fns = {
            "adam-jax mass_matrix": jax.jit(lambda q: kj.mass_matrix(Hj, q)[6:, 6:]),
            "adam-jax bias_force": jax.jit(lambda q, v: kj.bias_force(Hj, q, vbj, v)[6:]),
            "adam-jax fd (M, h, solve)": jax.jit(lambda q, v, t: jnp.linalg.solve(
                kj.mass_matrix(Hj, q)[6:, 6:], t - kj.bias_force(Hj, q, vbj, v)[6:])),
            "adam-jax aba (floating base)": jax.jit(
                lambda q, v, t: kj.aba(Hj, q, vbj, v, t)),
        }
        args = {
            "adam-jax mass_matrix": (jnp.asarray(q),),
            "adam-jax bias_force": (jnp.asarray(q), jnp.asarray(v)),
            "adam-jax fd (M, h, solve)": (jnp.asarray(q), jnp.asarray(v), jnp.asarray(tau)),
            "adam-jax aba (floating base)": (jnp.asarray(q), jnp.asarray(v), jnp.asarray(tau)),
        }
        for key, fn in fns.items():
            x = args[key]
            t0 = time.perf_counter()
            jax.block_until_ready(fn(*x))
            res[key + " [compile s]"] = time.perf_counter() - t0
            res[key] = per_call_us(lambda: jax.block_until_ready(fn(*x)))
        out[name] = {k: round(val, 3) if isinstance(val, float) else val
                     for k, val in res.items()}
        print(name, json.dumps(out[name], indent=1), flush=True)
    return out


def part_casadi(robots) -> dict:
    """adam's casadi backend: its SX functions (default options, no C code generation)."""
    out = {}
    rng = np.random.default_rng(0)
    for name in robots:
        model, urdf, joints = load_robot(name)
        n = model.nv
        q, v = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        H, vb = np.eye(4), np.zeros(6)
        t0 = time.perf_counter()
        kc = adam_kindyn("casadi", urdf, joints, model)
        Mf, hf = kc.mass_matrix_fun(), kc.bias_force_fun()
        build = time.perf_counter() - t0
        Mc = np.asarray(Mf(H, q))[6:, 6:]
        import pinocchio as pin

        data = model.createData()
        Mp = pin.crba(model, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        out[name] = {
            "adam-casadi build model + functions s": round(build, 3),
            "adam-casadi mass_matrix_fun": round(per_call_us(lambda: Mf(H, q)), 3),
            "adam-casadi bias_force_fun": round(per_call_us(lambda: hf(H, q, vb, v)), 3),
            "adam-casadi M rel diff": float(np.abs(Mc - Mp).max() / np.abs(Mp).max()),
        }
        print(name, out[name], flush=True)
    return out


# --------------------------------------------------------------------------------------------
# part: agreement
# --------------------------------------------------------------------------------------------
def part_agree(robots, states: int = 5) -> dict:
    import pinocchio as pin

    jax = init_jax()
    import jax.numpy as jnp

    out = {}
    for name in robots:
        model, urdf, joints = load_robot(name)
        data = model.createData()
        n = model.nv
        kn = adam_kindyn("numpy", urdf, joints, model)
        kj = adam_kindyn("jax", urdf, joints, model)
        Hj, vbj = jnp.eye(4), jnp.zeros(6)
        mh_j = jax.jit(lambda q, v: (kj.mass_matrix(Hj, q)[6:, 6:],
                                     kj.bias_force(Hj, q, vbj, v)[6:]))
        rng = np.random.default_rng(1)
        worst = {}
        for _ in range(states):
            q = rng.uniform(-np.pi, np.pi, n)
            v = rng.uniform(-2, 2, n)
            tau = rng.uniform(-20, 20, n)
            Mp = pin.crba(model, data, q)
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            hp = pin.nonLinearEffects(model, data, q, v)
            ap = pin.aba(model, data, q, v, tau)
            cands = {
                "numpy": (np.asarray(kn.mass_matrix(np.eye(4), q))[6:, 6:],
                          np.asarray(kn.bias_force(np.eye(4), q, np.zeros(6), v))[6:]),
                "jax": tuple(np.asarray(x) for x in mh_j(q, v)),
            }
            for backend, (M, h) in cands.items():
                a = np.linalg.solve(M, tau - h)
                for key, x, ref in (("M", M, Mp), ("h", h, hp), ("fd vs pin.aba", a, ap)):
                    rel = np.abs(x - ref).max() / np.abs(ref).max()
                    k = f"{backend} {key}"
                    worst[k] = max(worst.get(k, 0.0), float(rel))
        out[name] = worst
        print(name, worst, flush=True)
    return out


# --------------------------------------------------------------------------------------------
# part: closed loop
# --------------------------------------------------------------------------------------------
def reference(q0, t, xp):
    """q_r = q0 + 0.3 sin(w t + phase) per joint, and its two derivatives."""
    n = q0.shape[0]
    w = xp.asarray(2 * np.pi * 0.5 * (1 + 0.1 * np.arange(n)))
    ph = xp.asarray(0.3 * np.arange(n))
    s, c = xp.sin(w * t + ph), xp.cos(w * t + ph)
    return q0 + 0.3 * s, 0.3 * w * c, -0.3 * w * w * s


def build_jax_loop(kj, q0: np.ndarray, steps: int, variant: str = "rolled"):
    """A jitted function (q, qd) -> (q trajectory, torque trajectory) over ``steps`` 1 ms steps.

    ``unrolled``: the step written out, the controller's M, h and the 4 RK4 stages' forward
    dynamics: adam's M and h traced 5 times into the scan body. ``rolled``: the 4 RK4 stages in
    an inner ``lax.scan``, so adam's M and h are traced once; the controller takes stage 1's M
    and h (the same state, (q, qd)), so a step evaluates M and h 4 times instead of 5 and the
    trajectory is the same. (Tracing/lowering adam's graph grows faster than linearly with the
    number of copies: the unrolled Panda loop did not compile within 500 s.)
    """
    jax = init_jax()
    import jax.numpy as jnp

    H, vb = jnp.eye(4), jnp.zeros(6)
    q0j = jnp.asarray(q0)

    def M_h(q, qd):
        return kj.mass_matrix(H, q)[6:, 6:], kj.bias_force(H, q, vb, qd)[6:]

    def fd(q, qd, tau):
        M, h = M_h(q, qd)
        return jnp.linalg.solve(M, tau - h)

    def a_desired(q, qd, t):
        qr, qdr, qddr = reference(q0j, t, jnp)
        return qddr + KD * (qdr - qd) + KP * (qr - q)

    def step_unrolled(carry, k):
        q, qd = carry
        a_des = a_desired(q, qd, k * DT)
        M, h = M_h(q, qd)
        tau = M @ a_des + h                                  # computed torque = adam's ID
        k1q, k1v = qd, fd(q, qd, tau)
        k2q = qd + 0.5 * DT * k1v
        k2v = fd(q + 0.5 * DT * k1q, k2q, tau)
        k3q = qd + 0.5 * DT * k2v
        k3v = fd(q + 0.5 * DT * k2q, k3q, tau)
        k4q = qd + DT * k3v
        k4v = fd(q + DT * k3q, k4q, tau)
        q = q + DT / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + DT / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        return (q, qd), (q, tau)

    stage_c = jnp.array([0.0, 0.5, 0.5, 1.0])
    stage_b = jnp.array([1.0, 2.0, 2.0, 1.0]) / 6
    stage_first = jnp.array([True, False, False, False])

    def step_rolled(carry, k):
        q, qd = carry
        a_des = a_desired(q, qd, k * DT)

        def stage(c_in, coef):
            kq, kv, accq, accv, tau = c_in
            c, b, first = coef
            qs, vs = q + c * DT * kq, qd + c * DT * kv
            M, h = M_h(qs, vs)
            tau = jnp.where(first, M @ a_des + h, tau)       # stage 1 is at (q, qd): the ID
            kv = jnp.linalg.solve(M, tau - h)
            return (vs, kv, accq + b * vs, accv + b * kv, tau), None

        z = jnp.zeros_like(q)
        (_, _, accq, accv, tau), _ = jax.lax.scan(
            stage, (z, z, z, z, z), (stage_c, stage_b, stage_first))
        q, qd = q + DT * accq, qd + DT * accv
        return (q, qd), (q, tau)

    step = {"unrolled": step_unrolled, "rolled": step_rolled}[variant]

    @jax.jit
    def run(q, qd):
        _, (qs, taus) = jax.lax.scan(step, (q, qd), jnp.arange(steps, dtype=jnp.float64))
        return qs, taus

    return run


def pin_loop(model, q0: np.ndarray, q: np.ndarray, qd: np.ndarray, steps: int):
    """The same loop in plain Python on Pinocchio: rnea controller, 4 pin.aba per RK4 step."""
    import pinocchio as pin

    data = model.createData()
    qs = np.empty((steps, model.nv))
    for k in range(steps):
        qr, qdr, qddr = reference(q0, k * DT, np)
        a_des = qddr + KD * (qdr - qd) + KP * (qr - q)
        tau = pin.rnea(model, data, q, qd, a_des).copy()
        k1v = pin.aba(model, data, q, qd, tau).copy()
        k2q = qd + 0.5 * DT * k1v
        k2v = pin.aba(model, data, q + 0.5 * DT * qd, k2q, tau).copy()
        k3q = qd + 0.5 * DT * k2v
        k3v = pin.aba(model, data, q + 0.5 * DT * k2q, k3q, tau).copy()
        k4q = qd + DT * k3v
        k4v = pin.aba(model, data, q + DT * k3q, k4q, tau).copy()
        q = q + DT / 6 * (qd + 2 * k2q + 2 * k3q + k4q)
        qd = qd + DT / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        qs[k] = q
    return qs


def loop_case(name: str, steps: int, variant: str, runs: int = 5) -> dict:
    jax = init_jax()
    import jax.numpy as jnp

    model, urdf, joints = load_robot(name)
    n = model.nv
    q0 = nominal(name, n)
    qi, qdi = q0 + 0.05, np.zeros(n)
    kj = adam_kindyn("jax", urdf, joints, model)
    run = build_jax_loop(kj, q0, steps, variant)
    qj, qdj = jnp.asarray(qi), jnp.asarray(qdi)
    t0 = time.perf_counter()
    lowered = run.lower(qj, qdj)
    t1 = time.perf_counter()
    print(f"{name} {variant}: trace+lower {t1 - t0:.1f} s", flush=True)
    compiled = lowered.compile()
    t2 = time.perf_counter()
    print(f"{name} {variant}: XLA compile {t2 - t1:.1f} s", flush=True)
    jax.block_until_ready(compiled(qj, qdj))
    t3 = time.perf_counter()
    walls = []
    for _ in range(runs):
        s = time.perf_counter()
        qs, taus = jax.block_until_ready(run(qj, qdj))
        walls.append(time.perf_counter() - s)
    res = {
        "steps": steps, "variant": variant,
        "trace+lower s": t1 - t0, "XLA compile s": t2 - t1, "first run s": t3 - t2,
        "first call total s": t3 - t0,
        f"run ms (median of {runs})": 1e3 * statistics.median(walls),
        "run ms min": 1e3 * min(walls),
    }
    qs = np.asarray(qs)
    ref_steps = min(steps, 25000)
    s = time.perf_counter()
    qp = pin_loop(model, q0, qi, qdi, ref_steps)
    res["pinocchio python loop ms"] = 1e3 * (time.perf_counter() - s)
    res["pinocchio loop steps"] = ref_steps
    res["max |q_jax - q_pin| rad"] = float(np.abs(qs[:ref_steps] - qp).max())
    res["final tracking error rad"] = float(np.abs(qs[-1] - reference(q0, steps * DT, np)[0]).max())
    print(name, json.dumps(res, indent=1), flush=True)
    return res


def part_loop(robots, variant: str) -> dict:
    out = {}
    for name in robots:
        steps = 25000 if name == "paper_arm" else 1000
        out[f"{name} {variant}"] = loop_case(name, steps, variant)
    return out


# --------------------------------------------------------------------------------------------
# part: cold start and install size
# --------------------------------------------------------------------------------------------
IMPORT_SNIPPET = (
    "import time; t=time.perf_counter(); import jax; import jax.numpy as jnp; "
    "t1=time.perf_counter(); jnp.zeros(3).block_until_ready(); t2=time.perf_counter(); "
    "import adam.jax; t3=time.perf_counter(); "
    "print(t1-t, t2-t1, t3-t2)"
)


def part_cold(cache_dir: str) -> dict:
    out = {"import jax s": [], "first jnp op s": [], "import adam.jax s": []}
    for _ in range(3):
        r = subprocess.run([sys.executable, "-c", IMPORT_SNIPPET], capture_output=True,
                           text=True, check=True)
        a, b, c = map(float, r.stdout.split())
        out["import jax s"].append(a)
        out["first jnp op s"].append(b)
        out["import adam.jax s"].append(c)
    for label, cache in (("no cache", None), ("cache cold", cache_dir), ("cache warm", cache_dir)):
        cmd = [sys.executable, __file__, "--part", "_coldloop"]
        if cache:
            cmd += ["--cache", cache]
        s = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True, check=True)
        total = time.perf_counter() - s
        inner = json.loads(r.stdout.strip().splitlines()[-1])
        inner["process wall s"] = total
        out[f"panda loop, fresh process, {label}"] = inner
    print(json.dumps(out, indent=1), flush=True)
    return out


def _coldloop(cache: str | None) -> None:
    t0 = time.perf_counter()
    jax = init_jax()
    if cache:
        jax.config.update("jax_compilation_cache_dir", cache)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    import jax.numpy as jnp

    t1 = time.perf_counter()
    model, urdf, joints = load_robot("panda")
    kj = adam_kindyn("jax", urdf, joints, model)
    q0 = nominal("panda", 7)
    run = build_jax_loop(kj, q0, 1000, "rolled")
    t2 = time.perf_counter()
    x = (jnp.asarray(q0 + 0.05), jnp.zeros(7))
    lowered = run.lower(*x)
    t3 = time.perf_counter()
    compiled = lowered.compile()
    t4 = time.perf_counter()
    jax.block_until_ready(compiled(*x))
    t5 = time.perf_counter()
    print(json.dumps({"imports s": t1 - t0, "models s": t2 - t1, "trace+lower s": t3 - t2,
                      "XLA compile (or cache load) s": t4 - t3, "first run s": t5 - t4,
                      "first call s": t5 - t2}))


def part_size() -> dict:
    from importlib import metadata

    dists = ["jax", "jaxlib", "ml_dtypes", "opt_einsum", "scipy", "adam-robotics", "casadi",
             "array-api-compat", "urdfdom-py", "prettytable", "wcwidth", "PyYAML", "lxml"]
    out = {}
    for d in dists:
        try:
            dist = metadata.distribution(d)
        except metadata.PackageNotFoundError:
            continue
        total = 0
        for f in dist.files or []:
            p = Path(dist.locate_file(f))
            if p.is_file():
                total += p.stat().st_size
        out[f"{d} {dist.version}"] = round(total / 2**20, 1)
    print(json.dumps(out, indent=1), flush=True)
    return out


def versions() -> dict:
    from importlib import metadata

    out = {"python": sys.version.split()[0]}
    for d in ("pin", "example-robot-data", "adam-robotics", "jax", "jaxlib", "numpy", "casadi"):
        try:
            out[d] = metadata.version(d)
        except metadata.PackageNotFoundError:
            out[d] = None
    out["OPENBLAS_CORETYPE"] = os.environ.get("OPENBLAS_CORETYPE")
    out["cpu"] = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo")
                       if ln.startswith("model name")), None)
    out["cores"] = os.cpu_count()
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--part", default="all",
                   choices=["all", "percall", "casadi", "agree", "loop", "loop_unrolled", "cold", "size",
                            "_coldloop"])
    p.add_argument("--robots", default="panda,ur5,paper_arm", help="for percall, casadi, agree")
    p.add_argument("--loop-robots", default="panda,ur5,paper_arm")
    p.add_argument("--json", help="append the results to this JSON file")
    p.add_argument("--cache", help="(internal) persistent compilation cache dir")
    a = p.parse_args()
    if a.part == "_coldloop":
        _coldloop(a.cache)
        return
    robots = a.robots.split(",")
    loop_robots = a.loop_robots.split(",")
    res: dict = {"versions": versions()}
    parts = ["size", "agree", "percall", "casadi", "loop", "cold"] if a.part == "all" else [a.part]
    for part in parts:
        if part == "percall":
            res[part] = part_percall(robots)
        elif part == "agree":
            res[part] = part_agree(robots)
        elif part == "casadi":
            res[part] = part_casadi(robots)
        elif part == "loop":
            res["loop"] = part_loop(loop_robots, "rolled")
        elif part == "loop_unrolled":  # the Panda does not compile within 500 s: 2-DoF only
            res["loop"] = part_loop(loop_robots, "unrolled")
        elif part == "cold":
            import tempfile

            res[part] = part_cold(tempfile.mkdtemp(prefix="jaxcache_"))
        elif part == "size":
            res[part] = part_size()
    if a.json:
        old = json.loads(Path(a.json).read_text()) if Path(a.json).exists() else {}
        for key, val in res.items():  # merge one level down: a part run for one robot
            if isinstance(val, dict) and isinstance(old.get(key), dict):
                old[key].update(val)
            else:
                old[key] = val
        Path(a.json).write_text(json.dumps(old, indent=1))


if __name__ == "__main__":
    main()
