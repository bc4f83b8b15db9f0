"""Result files (``Result.load``, ``Result.save``): truncated, tampered, hostile, and valid.

Every case saves one small valid result (a CTC run of ``SHORT`` seconds) and then changes its
``.json`` or ``.npz``; a hostile ``.npz`` member declares an array far larger than its data.
"""

from __future__ import annotations

import functools
import io
import json
import zipfile
from pathlib import Path

import numpy as np

from fxtrbf.errors import InvalidParameter, OutputExists, OutputNotWritable, ResultFileError

from .case import Case, bad, valid
from .common import SHORT, arm, hold, write

ENTRY = "result_files"


@functools.lru_cache(maxsize=1)
def _result():
    from fxtrbf import simulate
    from fxtrbf.control import ComputedTorque

    return simulate(arm(), ComputedTorque(arm()), hold(), duration=SHORT)


def _saved(folder: Path) -> Path:
    """The result saved as ``folder/run.npz`` and ``folder/run.json``; returns the ``.npz``."""
    return _result().save(folder / "run", overwrite=True)


def _load(path: Path):
    from fxtrbf.sim.result import Result

    return Result.load(path)


def _json(edit):
    """A case's call: save, replace the ``.json`` by ``edit(document)`` (a dict, str or bytes)."""

    def call(folder: Path):
        npz = _saved(folder)
        meta = npz.with_suffix(".json")
        new = edit(json.loads(meta.read_text()))
        if isinstance(new, dict):
            new = json.dumps(new)
        write(folder, meta.name, new)
        return _load(npz)

    return call


def _arrays(edit):
    """A case's call: save, rewrite the ``.npz`` with ``edit(arrays)`` (a dict of arrays)."""

    def call(folder: Path):
        npz = _saved(folder)
        with np.load(npz) as archive:
            arrays = {k: archive[k] for k in archive.files}
        arrays = edit(arrays)
        np.savez(npz, **arrays)
        return _load(npz)

    return call


def _npz_bytes(make):
    """A case's call: save, replace the ``.npz`` by ``make(original bytes)``."""

    def call(folder: Path):
        npz = _saved(folder)
        npz.write_bytes(make(npz.read_bytes()))
        return _load(npz)

    return call


def _replaced(name, value):
    def edit(arrays):
        arrays[name] = value(arrays[name]) if callable(value) else value
        return arrays

    return edit


def _declares_huge(count: int):
    """An ``.npz`` whose ``q`` member declares ``(count, 2)`` floats and holds one row of them."""

    def call(folder: Path):
        npz = _saved(folder)
        with np.load(npz) as archive:
            arrays = {k: archive[k] for k in archive.files}
        with zipfile.ZipFile(npz, "w") as archive:
            for name, array in arrays.items():
                buffer = io.BytesIO()
                if name == "q":
                    np.lib.format.write_array_header_1_0(
                        buffer, {"descr": "<f8", "fortran_order": False, "shape": (count, 2)})
                    buffer.write(np.zeros(2).tobytes())
                else:
                    np.lib.format.write_array(buffer, array)
                archive.writestr(f"{name}.npy", buffer.getvalue())
        return _load(npz)

    return call


def _deep_json(depth: int) -> str:
    return '{"format": "fxtrbf-result", "version": 1, "x": ' + "[" * depth + "]" * depth + "}"


def _cases() -> list[Case]:
    R = ResultFileError
    n = 2
    cases = [
        bad(ENTRY, "missing", lambda d: _load(d / "none.npz"), R, "not found"),
        bad(ENTRY, "json_missing", lambda d: (_saved(d).with_suffix(".json").unlink(),
                                              _load(d / "run.npz")), R, "run.json not found"),
        bad(ENTRY, "npz_missing", lambda d: (_saved(d).unlink(), _load(d / "run.json")), R,
            "run.npz not found"),
        bad(ENTRY, "path_a_folder", lambda d: _load(d), R, "not found"),
        bad(ENTRY, "path_an_int", lambda d: _load(5), R, "path"),
        bad(ENTRY, "path_none", lambda d: _load(None), R, "path"),
        # the JSON
        bad(ENTRY, "json_truncated", _json(lambda doc: json.dumps(doc)[:40]), R, "not valid JSON"),
        bad(ENTRY, "json_empty", _json(lambda doc: ""), R, "not valid JSON"),
        bad(ENTRY, "json_a_list", _json(lambda doc: "[1, 2]"), R, "not an fxtrbf result"),
        bad(ENTRY, "json_a_string", _json(lambda doc: '"fxtrbf-result"'), R, "not an fxtrbf result"),
        bad(ENTRY, "json_not_utf8", _json(lambda doc: json.dumps(doc).replace(
            "ctc", "c\xe9c").encode("latin-1")), R, "UTF-8"),
        bad(ENTRY, "json_binary", _json(lambda doc: b"\xff\xfe\x00\x01"), R, "UTF-8|JSON"),
        bad(ENTRY, "json_deeply_nested", _json(lambda doc: _deep_json(100_000)), R, "deeply|JSON"),
        bad(ENTRY, "json_format_missing", _json(lambda doc: {k: v for k, v in doc.items()
                                                             if k != "format"}), R,
            "not an fxtrbf result"),
        bad(ENTRY, "json_format_other", _json(lambda doc: {**doc, "format": "other"}), R,
            "not an fxtrbf result"),
        bad(ENTRY, "json_version_99", _json(lambda doc: {**doc, "version": 99}), R, "version 99"),
        bad(ENTRY, "json_version_string", _json(lambda doc: {**doc, "version": "1"}), R,
            "version '1'"),
        bad(ENTRY, "json_dt_string", _json(lambda doc: {**doc, "dt": "fast"}), R, "dt"),
        bad(ENTRY, "json_dt_negative", _json(lambda doc: {**doc, "dt": -1.0}), R, "dt"),
        bad(ENTRY, "json_dt_nan", _json(lambda doc: json.dumps({**doc, "dt": float("nan")})), R,
            "dt"),
        # the arrays
        bad(ENTRY, "npz_truncated", _npz_bytes(lambda b: b[: len(b) // 2]), R, "truncated|cannot"),
        bad(ENTRY, "npz_empty", _npz_bytes(lambda b: b""), R, "cannot be read"),
        bad(ENTRY, "npz_text", _npz_bytes(lambda b: b"q,v\n1,2\n"), R, "cannot be read"),
        bad(ENTRY, "npz_member_missing", _arrays(lambda a: {k: v for k, v in a.items() if k != "q"}),
            R, "q"),
        bad(ENTRY, "npz_pickled_member", _arrays(_replaced("q", np.array([{"a": 1}], dtype=object))),
            R, "pickle|object|cannot"),
        bad(ENTRY, "npz_q_wrong_width", _arrays(_replaced("q", lambda q: np.zeros((len(q), 3)))), R,
            "q has 3 joints"),
        bad(ENTRY, "npz_q_short", _arrays(_replaced("q", lambda q: q[:-1])), R, "q.*shape"),
        bad(ENTRY, "npz_q_1d", _arrays(_replaced("q", lambda q: q[:, 0])), R, "q.*shape"),
        bad(ENTRY, "npz_t_2d", _arrays(_replaced("t", lambda t: t[:, None])), R, "t.*shape"),
        bad(ENTRY, "npz_t_nan", _arrays(_replaced("t", lambda t: np.where(t > 0.02, np.nan, t))), R,
            "'t' has NaN"),
        bad(ENTRY, "npz_t_decreasing", _arrays(_replaced("t", lambda t: t[::-1].copy())), R,
            "t.*increasing"),
        bad(ENTRY, "npz_tau_inf", _arrays(_replaced("tau", lambda x: np.full_like(x, np.inf))), R,
            "'tau' has NaN or inf"),
        bad(ENTRY, "npz_q_strings", _arrays(_replaced("q", lambda q: q.astype(str))), R,
            "q.*numbers|dtype"),
        bad(ENTRY, "npz_q_complex", _arrays(_replaced("q", lambda q: q + 1j)), R, "q.*numbers|dtype"),
        bad(ENTRY, "npz_ee_wrong_width", _arrays(_replaced("ee", lambda e: e[:, :2])), R,
            "ee.*shape"),
        bad(ENTRY, "npz_saturated_floats", _arrays(_replaced("saturated", lambda s: s + 0.5)), R,
            "saturated"),
        bad(ENTRY, "npz_member_declares_1_5_tib", _declares_huge(10**11), R,
            "q.*(declares|larger|truncated)"),
        bad(ENTRY, "npz_member_declares_more_than_it_holds", _declares_huge(1000), R,
            "q.*(declares|larger|truncated)"),
        bad(ENTRY, "npz_zero_joints", _arrays(lambda a: {k: (v[:, :0] if v.ndim == 2 and
                                                           v.shape[1] == n else v)
                                                       for k, v in a.items()}), R, "joint"),
        # saving
        bad(ENTRY, "save_exists", lambda d: (_saved(d), _result().save(d / "run")), OutputExists,
            "exists"),
        bad(ENTRY, "save_into_a_file", lambda d: _result().save(write(d, "file", "x") / "run"),
            OutputNotWritable, "file"),
        bad(ENTRY, "save_metadata_not_json",
            lambda d: _with_metadata({"gains": object()}).save(d / "run"), InvalidParameter,
            "metadata"),
        bad(ENTRY, "save_leaves_nothing_when_metadata_fails",
            lambda d: (_safe_save(d), _load(d / "run")), ResultFileError, "not found"),
        valid(ENTRY, "valid_round_trip", lambda d: _load(_saved(d))),
        valid(ENTRY, "valid_load_by_json", lambda d: (_saved(d), _load(d / "run.json"))),
        valid(ENTRY, "valid_load_by_stem", lambda d: (_saved(d), _load(str(d / "run")))),
        valid(ENTRY, "valid_extra_metadata", _json(lambda doc: {**doc, "note": {"a": [1, 2]}})),
        valid(ENTRY, "valid_nan_end_effector",
              _arrays(_replaced("ee", lambda e: np.full_like(e, np.nan)))),
        valid(ENTRY, "valid_without_dt", _json(lambda doc: {k: v for k, v in doc.items()
                                                          if k != "dt"})),
        valid(ENTRY, "valid_diverged_record", lambda d: _load(_diverged().save(d / "run"))),
        valid(ENTRY, "valid_overwrite", lambda d: (_saved(d), _result().save(d / "run",
                                                                             overwrite=True))),
        valid(ENTRY, "valid_name_with_dots", lambda d: _load(_result().save(d / "gain_1.5"))),
    ]
    return cases


def _with_metadata(extra):
    import dataclasses

    result = _result()
    return dataclasses.replace(result, metadata={**result.metadata, **extra})


def _safe_save(folder: Path) -> None:
    try:
        _with_metadata({"gains": object()}).save(folder / "run")
    except InvalidParameter:
        pass


def _diverged():
    from fxtrbf import simulate
    from fxtrbf.control import ComputedTorque
    from fxtrbf.errors import SimulationDiverged

    try:
        simulate(arm(), ComputedTorque(arm()), hold(), duration=SHORT, q0=[3.0, -3.0])
    except SimulationDiverged as error:
        return error.result
    raise AssertionError("corpus bug: the run was meant to diverge")


CASES: list[Case] = _cases()


def _replay_cases() -> list[Case]:
    """A record that does not match the robot it names: refused before drawing (play, plot)."""
    from fxtrbf.errors import ResultFileError

    def replay(edit):
        def call(folder: Path):
            from fxtrbf.analysis.playback import robot_of

            npz = _saved(folder)
            meta = npz.with_suffix(".json")
            document = json.loads(meta.read_text())
            edit(document)
            write(folder, meta.name, json.dumps(document))
            return robot_of(_load(npz))
        return call

    def other_robot(document):
        document["robot"] = {"kind": "name", "reference": "ur5"}

    def other_frame(document):
        document["ee_frame"] = "no_such_frame"

    return [
        bad(ENTRY, "replay_robot_with_other_joint_count", replay(other_robot), ResultFileError,
            "do not match"),
        bad(ENTRY, "replay_frame_the_robot_lacks", replay(other_frame), ResultFileError,
            "no_such_frame"),
        valid(ENTRY, "replay_valid", replay(lambda document: None)),
    ]


CASES += _replay_cases()
