"""Metrics (``fxtrbf.analysis.metrics``) of a saved run: windows, tolerances, bands, cutoffs, results."""

from __future__ import annotations

from fxtrbf import metrics
from fxtrbf.errors import InvalidParameter

from .case import Case, bad, valid
from .result_files import _result

ENTRY = "metrics"

NAN, INF = float("nan"), float("inf")

WINDOWED = ("rmse", "max_error", "rms_torque", "torque_change_per_tick", "total_variation_rate",
            "high_frequency_power_fraction", "mae", "ise", "iae", "itae", "control_effort",
            "steady_state_error", "overshoot", "time_saturated", "summary")
BAD_WINDOWS = (("string", "all"), ("one_number", (0.01,)), ("three_numbers", (0.0, 0.01, 0.02)),
               ("reversed", (0.04, 0.01)), ("empty", (0.01, 0.01)), ("nan", (NAN, 0.04)),
               ("strings", ("0", "1")), ("none_inside", (None, 0.04)), ("outside_the_run", (5, 6)),
               ("a_number", 0.04), ("bools", (False, True)))


def _cases() -> list[Case]:
    cases = []
    for name in WINDOWED:
        function = getattr(metrics, name)
        for label, window in BAD_WINDOWS:
            cases.append(bad(ENTRY, f"{name}_window_{label}",
                             lambda d, f=function, w=window: f(_result(), w), InvalidParameter,
                             "window"))
        cases += [
            bad(ENTRY, f"{name}_result_a_path", lambda d, f=function: f("run.npz"), InvalidParameter,
                "Result"),
            valid(ENTRY, f"{name}_valid_whole_run", lambda d, f=function: f(_result())),
            valid(ENTRY, f"{name}_valid_window", lambda d, f=function: f(_result(), (0.01, 0.04))),
            valid(ENTRY, f"{name}_valid_open_end", lambda d, f=function: f(_result(), (0.01, INF))),
        ]
    for name, key in (("settling_time", "tolerance"), ("reaching_time", "band")):
        function = getattr(metrics, name)
        for label, value in (("zero", 0.0), ("negative", -0.01), ("nan", NAN), ("string", "0.01"),
                             ("bool", True), ("none", None)):
            cases.append(bad(ENTRY, f"{name}_{key}_{label}",
                             lambda d, f=function, v=value: f(_result(), v), InvalidParameter, key))
        for label, value in (("nan", NAN), ("string", "0"), ("inf", INF)):
            cases.append(bad(ENTRY, f"{name}_t_start_{label}",
                             lambda d, f=function, v=value: f(_result(), 0.01, v), InvalidParameter,
                             "t_start"))
        cases.append(valid(ENTRY, f"{name}_valid", lambda d, f=function: f(_result(), 0.01, 0.01)))
    for label, value in (("zero", 0.0), ("nan", NAN), ("string", "20"), ("bool", True),
                         ("above_nyquist", 600.0)):
        cases.append(bad(ENTRY, f"high_frequency_power_fraction_cutoff_{label}",
                         lambda d, v=value: metrics.high_frequency_power_fraction(_result(),
                                                                                  cutoff=v),
                         InvalidParameter, "cutoff"))
    for label, value in (("zero", 0.0), ("above_one", 1.5), ("nan", NAN), ("string", "0.1")):
        cases.append(bad(ENTRY, f"steady_state_error_fraction_{label}",
                         lambda d, v=value: metrics.steady_state_error(_result(), fraction=v),
                         InvalidParameter, "fraction"))
    for label, window in BAD_WINDOWS:
        cases.append(bad(ENTRY, f"table_window_{label}",
                         lambda d, w=window: metrics.table({"run": _result()}, w),
                         InvalidParameter, "window"))
    for label, make in (("a_list", lambda: [_result()]), ("a_result", _result),
                        ("a_path_inside", lambda: {"a": "run.npz"}), ("none", lambda: None)):
        cases.append(bad(ENTRY, f"table_results_{label}",
                         lambda d, m=make: metrics.table(m()), InvalidParameter,
                         "dict of run name to Result"))
    cases += [valid(ENTRY, "table_valid", lambda d: metrics.table({"a": _result(), "b": _result()})),
              valid(ENTRY, "table_valid_window",
                    lambda d: metrics.table({"a": _result()}, (0.01, 0.04))),
              valid(ENTRY, "table_valid_empty", lambda d: metrics.table({}))]
    return cases


CASES: list[Case] = _cases()
