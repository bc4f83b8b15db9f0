"""Performance metrics, pure functions of a :class:`~fxtrbf.sim.result.Result`.

Windows are ``(t_start, t_end)`` in seconds, inclusive of the start and exclusive of the end;
``None`` means the whole run.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..sim.result import Result
from ..validation import finite_real

Window = tuple[float, float] | None


def _check_result(result: Result) -> None:
    if not isinstance(result, Result):
        raise InvalidParameter(f"result must be a Result (Result.load reads one), got "
                               f"{type(result).__name__}")


def _number(name: str, value: Any, *, positive: bool = False) -> float:
    """``value`` as a finite float (> 0 with ``positive``), or :class:`InvalidParameter`."""
    if not finite_real(value) or (positive and not value > 0):
        raise InvalidParameter(f"{name} must be a finite number{' > 0' if positive else ''}, "
                               f"got {value!r}")
    return float(value)


def window_index(result: Result, window: Window) -> slice | np.ndarray:
    """The samples of ``result`` in ``window`` (``start <= t < end`` [s]; None: all).

    Index its arrays with it: ``result.e[window_index(result, window)]``.

    A slice where the times increase (every simulation's record): a view, not a copy, of the
    arrays, with the same samples in the same order as the boolean mask it stands for (each
    metric 0.75 -> 0.45 ms on a 25 s run); else that boolean mask.

    Raises:
        InvalidParameter: ``result`` is not a Result, or ``window`` is not ``(start, end)``
            with ``start < end``, or holds no sample.
    """
    _check_result(result)
    if window is None:
        return slice(None)
    if isinstance(window, (str, bytes)) or not (isinstance(window, (tuple, list, np.ndarray))
                                                and len(window) == 2):
        raise InvalidParameter(f"window must be (t_start, t_end) in seconds or None (the whole "
                               f"run), got {window!r}")
    start = _number("the window's start", window[0])
    end = float(window[1]) if isinstance(window[1], (int, float)) and window[1] == np.inf else \
        _number("the window's end", window[1])
    if not end > start:
        raise InvalidParameter(f"the window {tuple(window)} s must end after it starts")
    t = result.t
    if len(t) < 2 or np.all(t[1:] > t[:-1]):
        low, high = np.searchsorted(t, (start, end), side="left")
        mask: slice | np.ndarray = slice(int(low), int(high))
        empty = not high > low
    else:
        mask = (t >= start) & (t < end)
        empty = not np.any(mask)
    if empty:
        raise InvalidParameter(
            f"the window {window} s holds no sample of the run ({result.t[0]:.3f} to "
            f"{result.t[-1]:.3f} s)"
        )
    return mask


def _masked(result: Result, name: str, window: Window) -> np.ndarray:
    """The samples of array ``name`` of ``result`` inside ``window`` (both checked first)."""
    mask = window_index(result, window)
    return getattr(result, name)[mask]


def _joint_rows(values: np.ndarray) -> np.ndarray:
    """``(samples, joints)`` values as ``(joints, samples)``, each joint's samples contiguous.

    numpy reduces a ``(samples, joints)`` array over its samples one short row of joints at a
    time, 20-30x slower than along contiguous rows: the metrics of a campaign's 25 s run took
    3.8 ms, most of it there. The per-joint metrics reduce these rows instead.
    """
    return np.ascontiguousarray(values.T)


def _joints(result: Result, name: str, window: Window) -> np.ndarray:
    """:func:`_masked` as :func:`_joint_rows`: ``(joints, samples in the window)``."""
    return _joint_rows(_masked(result, name, window))


def rmse(result: Result, window: Window = None) -> np.ndarray:
    """Root mean square position error per joint [rad] over ``window``."""
    e = _joints(result, "e", window)
    return np.sqrt(np.mean(e**2, axis=1))


def max_error(result: Result, window: Window = None) -> np.ndarray:
    """Largest absolute position error per joint [rad]."""
    return np.max(np.abs(_joints(result, "e", window)), axis=1)


def settling_time(result: Result, tolerance: float, t_start: float = 0.0) -> float:
    """First time [s] after which every joint error stays within ``tolerance`` [rad].

    ``inf`` if the run ends outside the band.
    """
    _check_result(result)
    tolerance = _number("tolerance [rad]", tolerance, positive=True)
    t_start = _number("t_start [s]", t_start)
    after = result.t >= t_start
    outside = np.any(np.abs(_joint_rows(result.e)) > tolerance, axis=0) & after
    if not np.any(outside):
        return float(t_start)
    last = int(np.flatnonzero(outside)[-1])
    return float(result.t[last + 1]) if last + 1 < len(result.t) else float("inf")


def rms_torque(result: Result, window: Window = None) -> np.ndarray:
    """Root mean square applied torque per joint [N m]."""
    tau = _joints(result, "tau", window)
    return np.sqrt(np.mean(tau**2, axis=1))


#: Default cutoff of :func:`high_frequency_power_fraction` [Hz]. The references of the scenarios
#: move below 1 Hz (the section-5 circle takes 20 s, the UR5 sines are 0.2 Hz), so the torque that
#: tracks them has its power well below 20 Hz, more than a decade under the cutoff; chattering at a
#: 1 ms control period lives at up to the 500 Hz Nyquist frequency, more than a decade above it.
DEFAULT_CUTOFF_HZ = 20.0


def _windowed_torque(result: Result, window: Window) -> np.ndarray:
    """The applied torque samples in ``window``, ``(m, n)`` (raises if the window is empty)."""
    return _masked(result, "tau", window)


def torque_change_per_tick(result: Result, window: Window = None) -> np.ndarray:
    """Mean absolute torque change per control tick, per joint [N m].

    ``c_i = 1/(m-1) * sum_{k=1}^{m-1} |tau_i[k] - tau_i[k-1]|`` over the ``m`` samples of the
    window (differences between consecutive samples both inside it). It is the total variation
    of the sampled torque divided by the number of ticks: a square wave of amplitude ``A`` that
    switches sign every tick gives ``2 A``, a smooth torque gives about ``|dtau/dt| * dt``, so it
    falls with the control period unless the torque chatters. :data:`chattering_index` is the
    same function under its older name.

    Reference: the discrete total variation ``TV = sum |u[k+1] - u[k]|`` of the input, used as a
    measure of input smoothness by S. Skogestad, "Simple analytic rules for model reduction and
    PID controller tuning", J. Process Control 13 (2003) 291-309; here per tick.

    Args:
        result: The run.
        window: ``(t_start, t_end)`` [s], start inclusive, end exclusive; ``None`` = whole run.

    Returns:
        ``(n,)`` array [N m]; zeros if the window holds fewer than 2 samples.

    Raises:
        InvalidParameter: The window holds no sample.
    """
    tau = _joint_rows(_windowed_torque(result, window))
    if tau.shape[1] < 2:
        return np.zeros(result.n)
    return np.mean(np.abs(np.diff(tau, axis=1)), axis=1)


#: Older name of :func:`torque_change_per_tick` (the same function object), kept because other
#: modules and users call it; the ``"chattering"`` key of :func:`summary` holds its value.
chattering_index = torque_change_per_tick


def total_variation_rate(result: Result, window: Window = None) -> np.ndarray:
    """Total variation of the applied torque per second, per joint [N m/s].

    ``TV_i / T = sum_{k=1}^{m-1} |tau_i[k] - tau_i[k-1]| / (t[m-1] - t[0])`` over the ``m``
    samples of the window, where the duration ``T`` is the time spanned by the ``m - 1`` changes
    (the first to the last sample of the window; ``(m-1) dt`` for uniform ticks), so the rate
    equals :func:`torque_change_per_tick` divided by ``dt``. Unlike the per-tick value it does
    not depend on the control period for a smooth torque: a sinusoid ``A sin(2 pi f t)`` over
    whole periods gives ``4 A f`` (``4 A`` per period), while chattering of amplitude ``A`` every
    tick gives ``2 A / dt``.

    Reference: the total variation of the input, S. Skogestad, "Simple analytic rules for model
    reduction and PID controller tuning", J. Process Control 13 (2003) 291-309, divided by the
    duration so that windows of different lengths compare.

    Args:
        result: The run.
        window: ``(t_start, t_end)`` [s], start inclusive, end exclusive; ``None`` = whole run.

    Returns:
        ``(n,)`` array [N m/s]; zeros if the window holds fewer than 2 samples.

    Raises:
        InvalidParameter: The window holds no sample.
    """
    mask = window_index(result, window)
    tau, t = result.tau[mask], result.t[mask]
    duration = float(t[-1] - t[0]) if len(t) else 0.0
    if len(tau) < 2 or duration <= 0.0:
        return np.zeros(result.n)
    return np.sum(np.abs(np.diff(_joint_rows(tau), axis=1)), axis=1) / duration


def high_frequency_power_fraction(
    result: Result, window: Window = None, cutoff: float = DEFAULT_CUTOFF_HZ
) -> np.ndarray:
    """Fraction of the power of the torque above ``cutoff`` Hz, per joint (dimensionless, [0, 1]).

    With ``x_i = w * (tau_i - mean(tau_i))`` the mean-removed torque of the window times a Hann
    window ``w`` (``numpy.hanning``), ``X_i = rfft(x_i)`` at the frequencies
    ``f_j = j / (m dt)`` and ``P_ij = c_j |X_ij|^2`` the one-sided power (``c_j = 2``, except 1
    at ``f = 0`` and at the Nyquist bin of an even ``m``, so that ``sum_j P_ij`` is the power of
    ``x_i`` by Parseval's theorem)::

        r_i = sum_{f_j > cutoff} P_ij / sum_j P_ij

    ``A sin(2 pi f1 t) + a sin(2 pi f2 t)`` with ``f1 < cutoff < f2`` gives ``a^2 / (A^2 + a^2)``.
    A joint whose torque is constant over the window (no power left once the mean is removed)
    gives 0, not 0/0. The mean is removed so that a static torque (gravity) does not hide the
    chattering.

    The Hann window is applied because the window of a run seldom holds a whole number of periods
    and the torque of a tracking run drifts: without a taper, the jump between the end and the
    start of the segment (which the DFT treats as periodic) spreads power over every frequency,
    falling only as ``1/f^2``, and a large low-frequency torque would then show as spurious
    "high-frequency" power. The Hann sidelobes fall as ``1/f^6`` in power (F. J. Harris, "On the
    use of windows for harmonic analysis with the discrete Fourier transform", Proc. IEEE 66
    (1978) 51-83). The price: samples near the window ends weigh less, so a chattering burst at
    the very start or end of the window counts less than one in the middle.

    The frequency resolution is ``1 / (m dt)``: a window shorter than a few ``1 / cutoff`` has
    few bins below the cutoff and a coarse split. Chattering as a high-frequency oscillation of
    the control, well above the closed-loop bandwidth: V. Utkin and H. Lee, "Chattering problem in
    sliding mode control systems", IEEE VSS Workshop 2006; A. Levant, "Chattering analysis", IEEE
    Trans. Autom. Control 55 (2010) 1380-1389.

    Args:
        result: The run.
        window: ``(t_start, t_end)`` [s], start inclusive, end exclusive; ``None`` = whole run.
        cutoff: Frequency [Hz] above which power counts as high-frequency (bins at exactly
            ``cutoff`` count as low); ``0 < cutoff < 1 / (2 dt)``. Default
            :data:`DEFAULT_CUTOFF_HZ` = 20 Hz, above the < 1 Hz bandwidth of the references.

    Returns:
        ``(n,)`` array in [0, 1]; zeros if the window holds fewer than 2 samples.

    Raises:
        InvalidParameter: ``cutoff`` is not positive, or at or above the Nyquist frequency
            ``1 / (2 dt)``; or the window holds no sample.
    """
    if isinstance(cutoff, bool) or not isinstance(cutoff, (int, float, np.integer, np.floating)) \
            or not cutoff > 0.0:  # also catches NaN; inf goes on to the Nyquist check
        raise InvalidParameter(f"cutoff must be a positive frequency in Hz, got {cutoff!r}")
    cutoff = float(cutoff) if finite_real(cutoff) else float("inf")
    _check_result(result)
    dt = result.dt
    nyquist = 0.5 / dt if dt > 0 else float("inf")
    if cutoff >= nyquist:
        raise InvalidParameter(
            f"cutoff = {cutoff:g} Hz is at or above the Nyquist frequency 1/(2 dt) = {nyquist:g} Hz "
            f"of the control period dt = {dt:g} s; choose a cutoff below {nyquist:g} Hz"
        )
    tau = _windowed_torque(result, window)
    m = len(tau)
    if m < 2:
        return np.zeros(result.n)
    x = (tau - np.mean(tau, axis=0)) * np.hanning(m)[:, None]
    power = np.abs(np.fft.rfft(x, axis=0)) ** 2
    power[1 : (m + 1) // 2] *= 2.0  # one-sided: every bin but DC and (even m) Nyquist stands for two
    high = np.fft.rfftfreq(m, d=dt) > cutoff
    total = np.sum(power, axis=0)
    constant = np.ptp(tau, axis=0) == 0.0  # rounding in the mean must not give 0/0 noise
    fraction = np.zeros(result.n)
    ok = (total > 0.0) & ~constant
    fraction[ok] = np.sum(power[high][:, ok], axis=0) / total[ok]
    return np.clip(fraction, 0.0, 1.0)


def _interval(result: Result, mask: slice | np.ndarray) -> np.ndarray:
    """The time each windowed sample stands for [s] (its tick's length; the run's dt at the end)."""
    t = result.t
    widths = np.diff(t, append=t[-1] + (result.dt if len(t) > 1 else 0.0))
    return widths[mask]


def mae(result: Result, window: Window = None) -> np.ndarray:
    """Mean absolute position error per joint [rad]."""
    return np.mean(np.abs(_joints(result, "e", window)), axis=1)


def ise(result: Result, window: Window = None) -> np.ndarray:
    """Integral of the squared error per joint, ``sum_k e_k^2 h_k`` [rad^2 s]."""
    mask = window_index(result, window)
    return np.sum(_joint_rows(result.e[mask]) ** 2 * _interval(result, mask), axis=1)


def iae(result: Result, window: Window = None) -> np.ndarray:
    """Integral of the absolute error per joint, ``sum_k |e_k| h_k`` [rad s]."""
    mask = window_index(result, window)
    return np.sum(np.abs(_joint_rows(result.e[mask])) * _interval(result, mask), axis=1)


def itae(result: Result, window: Window = None) -> np.ndarray:
    """Integral of time times absolute error per joint [rad s^2].

    Time is counted from the start of the window (of the run when ``window`` is None), so a
    late window is not weighted by the time before it.
    """
    mask = window_index(result, window)
    elapsed = result.t[mask] - result.t[mask][0]
    return np.sum(elapsed * _interval(result, mask) * np.abs(_joint_rows(result.e[mask])),
                  axis=1)


def control_effort(result: Result, window: Window = None) -> np.ndarray:
    """Control effort per joint, ``integral tau^2 dt`` [N^2 m^2 s]."""
    mask = window_index(result, window)
    return np.sum(_joint_rows(result.tau[mask]) ** 2 * _interval(result, mask), axis=1)


def steady_state_error(result: Result, window: Window = None, fraction: float = 0.1) -> np.ndarray:
    """Mean absolute error per joint over the last ``fraction`` of the window [rad]."""
    if not (finite_real(fraction) and 0 < fraction <= 1):
        raise InvalidParameter(f"fraction must be in (0, 1], got {fraction!r}")
    samples = window_index(result, window)  # checks the result first
    index = np.arange(len(result.t))[samples]
    tail = index[int(np.floor((1 - fraction) * len(index))):]
    return np.mean(np.abs(_joint_rows(result.e[tail])), axis=1)


def overshoot(result: Result, window: Window = None) -> np.ndarray:
    """Overshoot per joint of a set-point move, as a fraction of the move [-].

    The move is ``Delta = q_d(end) - q_d(start)`` over the window; the overshoot is
    ``max(0, max_t sign(Delta) (q(t) - q_d(end))) / |Delta|``. NaN for a joint whose reference
    does not move by more than 1e-9 rad over the window (a tracking task, not a move).
    """
    mask = window_index(result, window)
    q, q_d = result.q[mask], result.q_d[mask]
    move = q_d[-1] - q_d[0]
    beyond = np.max(np.sign(move) * (q - q_d[-1]), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.maximum(beyond, 0.0) / np.abs(move)
    return np.where(np.abs(move) > 1e-9, value, np.nan)


def reaching_time(result: Result, band: float, t_start: float = 0.0) -> np.ndarray:
    """Per joint, the first time [s] after which the sliding variable stays within ``band``.

    ``|s_i| <= band`` [rad/s] from then to the end of the run; ``inf`` if it ends outside.
    """
    _check_result(result)
    band = _number("band [rad/s]", band, positive=True)
    t_start = _number("t_start [s]", t_start)
    after = result.t >= t_start
    times = np.empty(result.n)
    for joint in range(result.n):
        outside = (np.abs(result.s[:, joint]) > band) & after
        if not np.any(outside):
            times[joint] = float(t_start)
            continue
        last = int(np.flatnonzero(outside)[-1])
        times[joint] = float(result.t[last + 1]) if last + 1 < len(result.t) else np.inf
    return times


def time_saturated(result: Result, window: Window = None) -> float:
    """Time during which the torque was clipped at an effort limit [s]."""
    return float(np.sum(_masked(result, "saturated", window)) * result.dt)


def summary(result: Result, window: Window = None, tolerance: float = 1e-2) -> dict[str, Any]:
    """All metrics of a run as a JSON-ready dict.

    ``"chattering"`` is :func:`torque_change_per_tick` under its older key, kept for
    compatibility (it equals ``"torque_change_per_tick"``); the high-frequency power fraction
    uses the default cutoff :data:`DEFAULT_CUTOFF_HZ`, or ``None`` when the run's Nyquist
    frequency is not above it.

    Args:
        result: The run.
        window: ``(t_start, t_end)`` [s] for every windowed metric; ``None`` = whole run.
        tolerance: Error band of :func:`settling_time` [rad]; the band of
            :func:`reaching_time` is ``10 * tolerance`` [rad/s].

    Returns:
        Metric name to value (lists per joint, floats for scalars).
    """
    change = torque_change_per_tick(result, window).tolist()  # raises first on an empty window
    resolvable = result.dt <= 0 or DEFAULT_CUTOFF_HZ < 0.5 / result.dt
    hf_fraction = high_frequency_power_fraction(result, window).tolist() if resolvable else None
    return {
        "rmse": rmse(result, window).tolist(),
        "mae": mae(result, window).tolist(),
        "max_error": max_error(result, window).tolist(),
        "ise": ise(result, window).tolist(),
        "iae": iae(result, window).tolist(),
        "itae": itae(result, window).tolist(),
        "overshoot": overshoot(result, window).tolist(),
        "steady_state_error": steady_state_error(result, window).tolist(),
        "settling_time": settling_time(result, tolerance),
        "reaching_time": reaching_time(result, 10 * tolerance).tolist(),
        "rms_torque": rms_torque(result, window).tolist(),
        "control_effort": control_effort(result, window).tolist(),
        "chattering": change,
        "torque_change_per_tick": list(change),
        "total_variation_rate": total_variation_rate(result, window).tolist(),
        "high_frequency_power_fraction": hf_fraction,
        "time_saturated": time_saturated(result, window),
    }


#: The columns of :func:`table`: metric of :func:`summary`, how its joints are reduced to one
#: number, and the unit.
TABLE_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("rmse", "rms", "rad"), ("mae", "mean", "rad"), ("max_error", "max", "rad"),
    ("ise", "sum", "rad^2 s"), ("iae", "sum", "rad s"), ("itae", "sum", "rad s^2"),
    ("overshoot", "max", "rad"), ("steady_state_error", "max", "rad"),
    ("settling_time", "max", "s"), ("reaching_time", "max", "s"),
    ("rms_torque", "rms", "N m"), ("control_effort", "sum", "N^2 m^2 s"),
    ("torque_change_per_tick", "mean", "N m"), ("total_variation_rate", "mean", "N m/s"),
    ("high_frequency_power_fraction", "mean", "-"), ("time_saturated", "max", "s"),
)


def table(results: Any, window: Window = None, tolerance: float = 1e-2) -> list[dict[str, Any]]:
    """Every metric of every run, one row per run: the metric suite as a table.

    Each row holds ``run`` (the key in ``results``), ``controller`` (its label) and one number
    per column of :data:`TABLE_COLUMNS`: the metric of :func:`summary`, reduced over the joints
    as the column says (``rms``: the root mean square, e.g. the RMSE over all joints; ``sum``;
    ``mean``; ``max``; a joint that never settles or reaches gives ``inf``). The per-joint values
    are in :func:`summary`.

    Args:
        results: Run name to :class:`~fxtrbf.sim.result.Result` (a dict).
        window: ``(t_start, t_end)`` [s] for every windowed metric; None: the whole run.
        tolerance: As in :func:`summary`.

    Raises:
        InvalidParameter: ``results`` is not a dict of Results, or a window or tolerance is bad.
    """
    if not isinstance(results, dict) or not all(isinstance(r, Result) for r in results.values()):
        raise InvalidParameter("results must be a dict of run name to Result (what simulate "
                               f"returns), got {type(results).__name__}")
    reduce: dict[str, Callable[[np.ndarray], Any]] = {
        "rms": lambda x: np.sqrt(np.mean(np.square(x))), "mean": np.mean, "sum": np.sum,
        "max": np.max}
    rows = []
    for name, result in results.items():
        found = summary(result, window, tolerance)
        row: dict[str, Any] = {"run": str(name),
                               "controller": str(result.metadata.get("controller_label", name))}
        for metric, how, _ in TABLE_COLUMNS:
            value = found[metric]
            row[metric] = None if value is None else float(reduce[how](np.asarray(value, float)))
        rows.append(row)
    return rows
