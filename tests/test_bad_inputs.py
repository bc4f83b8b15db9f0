"""The bad-input corpus (tests/bad_inputs/): every case raises its fxtrbf error, or is accepted.

One test per case, named ``entry/case``. A bad input must raise the library's own exception of
the class its case states, with a message matching its regex; a valid input must be accepted.
Cases marked ``known`` are failures in files other engineers own: strict xfails, so that the fix
shows up here. ``python benchmarks/bad_inputs.py`` runs the same corpus and counts the outcomes.
"""

import contextlib
import resource
import signal
import warnings

import pytest

from tests.bad_inputs import all_cases, outcome

#: A case that runs longer than this [s] is a hang.
TIME_LIMIT = 30
#: Address space a case may add to this process [bytes]: a case that allocates without bound
#: fails with MemoryError rather than taking the machine's memory.
MEMORY_HEADROOM = 4 * 2**30

CASES = all_cases()


class Hang(BaseException):
    """A case passed its time limit (not an Exception: the classification must not catch it)."""


def _alarm(signum, frame):
    raise Hang(f"the case ran longer than {TIME_LIMIT} s")


@contextlib.contextmanager
def _memory_cap():
    """Lower the soft address-space limit to what the process uses now plus the headroom."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as statm:
        used = int(statm.read().split()[0]) * resource.getpagesize()
    cap = used + MEMORY_HEADROOM
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _param(case):
    marks = [pytest.mark.xfail(strict=True, reason=case.known)] if case.known else []
    return pytest.param(case, id=case.id, marks=marks)


@pytest.mark.parametrize("case", [_param(case) for case in CASES])
def test_case(case, tmp_path):
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(TIME_LIMIT)
    try:
        with warnings.catch_warnings(), _memory_cap():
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


def test_the_benchmark_script_counts_an_entry_point(tmp_path):
    """benchmarks/bad_inputs.py runs the corpus in its worker and writes the counts table."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    process = subprocess.run(
        [sys.executable, str(root / "benchmarks" / "bad_inputs.py"), "--entry", "sensing",
         "--out", str(tmp_path)], cwd=root, capture_output=True, text=True, timeout=300)
    assert process.returncode == 0, process.stderr[-2000:]
    report = (tmp_path / "bad_inputs.md").read_text()
    count = sum(case.entry == "sensing" for case in CASES)
    bad = sum(case.entry == "sensing" and not case.valid for case in CASES)
    assert f"| sensing | {count} ({bad} + {count - bad}) | {bad} | 0 | 0 | 0 | 0 | {count - bad} | 0 |" \
        in report


def test_every_refusal_in_the_corpus_names_what_is_wrong():
    """Each bad case states the words its message must hold (the key, value or file), so that
    test_case checks that every refusal names the problem, not only its class."""
    unnamed = [case.id for case in CASES if not case.valid and not case.match]
    assert unnamed == []
