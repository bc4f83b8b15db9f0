"""A Section 5.1 run per controller: the whole call and its ticks, optionally against another tree.

    python benchmarks/section51_ticks.py                       # this tree
    python benchmarks/section51_ticks.py --baseline OLD/src    # and another tree, alternated

For each controller of the packaged scenario ``section5`` (FxTSMC-RBF in both modes, FxTSMC,
SMC): the median over 9 runs of one 25 s run at 1 kHz (``Scenario.run``, the whole call: the
arm, the reference, the checks, the compiled loop, the end-effector paths) and of the compiled
calls of its ticks alone (``fxtrbf.sim.closed_loop.run_ticks``, timed around each call), in
milliseconds and microseconds per tick. With ``--baseline`` the same measurement runs in a fresh
interpreter on the other tree's ``src`` folder, alternating with this tree three times, and the
table gives the medians of both and their ratio.
"""

from __future__ import annotations

import statistics
import time

from trees import command_line, median_of

CONTROLLERS = ("fxtsmc_rbf", "fxtsmc_rbf_residual", "fxtsmc", "smc")
REPEATS = 9


def measure() -> dict[str, dict[str, float]]:
    """Per controller: ``call_ms``, ``ticks_ms`` and ``us_per_tick`` (this interpreter's fxtrbf)."""
    from fxtrbf.app.scenario import load_scenario
    from fxtrbf.sim import closed_loop

    scenario = load_scenario("section5")
    ticks = round(scenario.duration / scenario.dt)
    compiled = closed_loop.run_ticks
    spent = [0.0]

    def timed(*args):
        started = time.perf_counter()
        try:
            return compiled(*args)
        finally:
            spent[0] += time.perf_counter() - started

    closed_loop.run_ticks = timed  # the simulator looks it up on the module at each call
    results = {}
    try:
        for name in CONTROLLERS:
            scenario.run(name, duration=1.0)  # kernels loaded, tables of this process built
            calls, loops = [], []
            for _ in range(REPEATS):
                spent[0] = 0.0
                started = time.perf_counter()
                scenario.run(name)
                calls.append(time.perf_counter() - started)
                loops.append(spent[0])
            loop = statistics.median(loops)
            results[name] = {"call_ms": 1e3 * statistics.median(calls), "ticks_ms": 1e3 * loop,
                             "us_per_tick": 1e6 * loop / ticks}
    finally:
        closed_loop.run_ticks = compiled
    return results


def main(argv: list[str] | None = None) -> int:
    measured = command_line(__file__, __doc__.splitlines()[0], measure, argv)
    if measured is None:  # --json: printed
        return 0
    ours, theirs = measured

    header = "| controller | call [ms] | ticks [ms] | per tick [us] |"
    if theirs:
        header += " baseline call [ms] | baseline ticks [ms] | baseline per tick [us] | ticks ratio |"
    print(header)
    print("|---" * (header.count("|") - 1) + "|")
    for name in CONTROLLERS:
        row = (f"| {name} | {median_of(ours, name, 'call_ms'):.1f} | "
               f"{median_of(ours, name, 'ticks_ms'):.1f} | {median_of(ours, name, 'us_per_tick'):.2f} |")
        if theirs:
            before, now = median_of(theirs, name, "ticks_ms"), median_of(ours, name, "ticks_ms")
            row += (f" {median_of(theirs, name, 'call_ms'):.1f} | {before:.1f} | "
                    f"{median_of(theirs, name, 'us_per_tick'):.2f} | {before / now:.2f}x |")
        print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
