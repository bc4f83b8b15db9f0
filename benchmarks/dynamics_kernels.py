"""The compiled rigid-body kernels per arm, timed inside a compiled loop (as the closed loop calls them).

    python benchmarks/dynamics_kernels.py                       # this tree
    python benchmarks/dynamics_kernels.py --baseline OLD/src    # and another tree, alternated

For the paper's arm (2 joints), UR5 (6) and Panda (7): one forward dynamics (RNEA bias, CRBA,
Cholesky; the plain-array kernel the closed loop calls where the tree has one), one RNEA and one
CRBA, each the median of 7 loops of 100 000 calls at 64 random
states, in microseconds per call. With ``--baseline`` the same measurement runs in a fresh
interpreter on the other tree's ``src`` folder (its kernels compiled or loaded from its own
cache), alternating with this tree three times, and the table gives both and their ratio.
"""

from __future__ import annotations

import statistics
import time

from trees import command_line, median_of

ARMS = ("paper_arm", "ur5", "panda")
REPS = 100_000


def measure() -> dict[str, dict[str, float]]:
    """Microseconds per call of each kernel on each arm (this interpreter's fxtrbf)."""
    import numpy as np
    from numba import njit

    from fxtrbf import RobotModel
    from fxtrbf.robot import rigid_body

    if hasattr(rigid_body, "forward_dynamics_of"):  # the plain-array kernel the closed loop calls
        plain_kernel = rigid_body.forward_dynamics_of

        @njit
        def forward(bodies, scale, qs, v, tau, work, out, reps):  # pragma: no cover - compiled
            table, links, gravity = bodies.table, bodies.links, bodies.gravity
            state, matrix, zeros = work.state, work.mass_matrix, work.zeros
            total = 0.0
            for k in range(reps):
                plain_kernel(table, links, gravity, scale, qs[k % qs.shape[0]], v, tau, state,
                             matrix, zeros, out)
                total += out[0]
            return total
    else:  # a tree from before the plain-array kernels: the one it has
        @njit
        def forward(bodies, scale, qs, v, tau, work, out, reps):  # pragma: no cover - compiled
            total = 0.0
            for k in range(reps):
                rigid_body.forward_dynamics(bodies, scale, qs[k % qs.shape[0]], v, tau, work, out)
                total += out[0]
            return total

    @njit
    def inverse(bodies, scale, qs, v, a, work, out, reps):  # pragma: no cover - compiled
        total = 0.0
        for k in range(reps):
            rigid_body.rnea(bodies, scale, qs[k % qs.shape[0]], v, a, work, out)
            total += out[0]
        return total

    @njit
    def mass(bodies, scale, qs, work, out, reps):  # pragma: no cover - compiled
        total = 0.0
        for k in range(reps):
            rigid_body.mass_matrix(bodies, scale, qs[k % qs.shape[0]], work, out)
            total += out[0, 0]
        return total

    def per_call(kernel, *args) -> float:
        kernel(*args[:-1], 10)
        times = []
        for _ in range(7):
            started = time.perf_counter()
            kernel(*args)
            times.append(time.perf_counter() - started)
        return 1e6 * statistics.median(times) / REPS

    results = {}
    for name in ARMS:
        robot = RobotModel.paper_arm() if name == "paper_arm" else RobotModel.load(name)
        n = robot.n
        bodies, work = rigid_body.body_arrays(robot), rigid_body.workspace(n)
        rng = np.random.default_rng(0)
        qs, v, tau = rng.uniform(-1, 1, (64, n)), rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        scale, out = np.full(n, 1.1), np.zeros(n)
        results[name] = {
            "forward_dynamics": per_call(forward, bodies, scale, qs, v, tau, work, out, REPS),
            "rnea": per_call(inverse, bodies, scale, qs, v, tau, work, out, REPS),
            "crba": per_call(mass, bodies, scale, qs, work, np.zeros((n, n)), REPS),
        }
    return results


def main(argv: list[str] | None = None) -> int:
    measured = command_line(__file__, __doc__.splitlines()[0], measure, argv)
    if measured is None:  # --json: printed
        return 0
    ours, theirs = measured

    header = "| arm | kernel | this tree [us] |" + (" baseline [us] | ratio |" if theirs else "")
    print(header)
    print("|---" * (header.count("|") - 1) + "|")
    for arm in ARMS:
        for kernel in ("forward_dynamics", "rnea", "crba"):
            now = median_of(ours, arm, kernel)
            row = f"| {arm} | {kernel} | {now:.3f} |"
            if theirs:
                before = median_of(theirs, arm, kernel)
                row += f" {before:.3f} | {before / now:.2f}x |"
            print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
