"""The bad-input corpus (tests/bad_inputs/): every case raises its fxtrbf error, or is accepted.

One test per case, named ``entry/case``. A bad input must raise the library's own exception of
the class its case states, with a message matching its regex; a valid input must be accepted.
Cases marked ``known`` are failures in files other engineers own: strict xfails, so that the fix
shows up here. ``python benchmarks/bad_inputs.py`` runs the same corpus and counts the outcomes.
"""

import signal
import warnings

import pytest

from tests.bad_inputs import all_cases, outcome

#: A case that runs longer than this [s] is a hang.
TIME_LIMIT = 30

CASES = all_cases()


class Hang(BaseException):
    """A case passed its time limit (not an Exception: the classification must not catch it)."""


def _alarm(signum, frame):
    raise Hang(f"the case ran longer than {TIME_LIMIT} s")


def _param(case):
    marks = [pytest.mark.xfail(strict=True, reason=case.known)] if case.known else []
    return pytest.param(case, id=case.id, marks=marks)


@pytest.mark.parametrize("case", [_param(case) for case in CASES])
def test_case(case, tmp_path):
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(TIME_LIMIT)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # reference adjustments, saturation: not the point
            result = outcome(case, tmp_path)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    expected = "accepted" if case.valid else f"clear error ({case.raises.__name__})"
    assert result.passed, f"{case.id}: expected {expected}, got {result.kind}: {result.detail}"


def test_every_entry_point_has_bad_and_valid_cases():
    from tests.bad_inputs import ENTRY_POINTS

    for entry, _ in ENTRY_POINTS:
        kinds = {case.valid for case in CASES if case.entry == entry}
        assert kinds == {True, False}, f"{entry}: needs both bad and valid cases"
