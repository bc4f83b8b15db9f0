"""The values the paper prints in Tables 2-3 (RMSE, units of 1e-3 rad), beside ``reproduce``.

They are keyed by what a table row changes (the links whose mass and length are scaled) and by
the factor, so a scenario with other rows or factors simply has no printed value there ("—").
The paper's Table 2 is the factor 0.9 (-10 %), Table 3 the factor 1.1 (+10 %). The paper's
FxTSMC-RBF is the model-free one (``mode = "paper"``); our residual mode has no printed value.
"""

from __future__ import annotations

#: The paper's reported wall time of one simulation [s] (Section 5.2, MATLAB), by kind.
PAPER_WALL_TIME: dict[str, float] = {"fxtsmc_rbf": 35.86, "fxtsmc": 21.56, "smc": 8.28}

#: The paper's table number for each of its factors.
PAPER_TABLE_NUMBERS: dict[float, int] = {0.9: 2, 1.1: 3}

RowKey = tuple[frozenset[str], frozenset[str]]


def row_key(mass: tuple[str, ...] | list[str], length: tuple[str, ...] | list[str]) -> RowKey:
    """The key of a row: the set of mass-scaled links and the set of length-scaled links."""
    return frozenset(mass), frozenset(length)


_ROWS = {
    "m1, m2": row_key(["link1", "link2"], []),
    "l1, l2": row_key([], ["link1", "link2"]),
    "m1, l1": row_key(["link1"], ["link1"]),
    "m2, l2": row_key(["link2"], ["link2"]),
    "m1, m2, l1, l2": row_key(["link1", "link2"], ["link1", "link2"]),
}

#: Printed ``[e1, e2]`` per row key, factor and controller kind.
PRINTED: dict[RowKey, dict[float, dict[str, tuple[float, float]]]] = {
    _ROWS["m1, m2"]: {
        0.9: {"fxtsmc_rbf": (1.3, 0.47), "fxtsmc": (5.29, 3.07), "smc": (3.89, 13.5)},
        1.1: {"fxtsmc_rbf": (1.54, 0.54), "fxtsmc": (6.1, 3.54), "smc": (3.38, 11.0)},
    },
    _ROWS["l1, l2"]: {
        0.9: {"fxtsmc_rbf": (1.29, 0.46), "fxtsmc": (0.53, 3.07), "smc": (3.94, 14.1)},
        1.1: {"fxtsmc_rbf": (1.55, 0.56), "fxtsmc": (6.09, 3.54), "smc": (3.23, 10.8)},
    },
    _ROWS["m1, l1"]: {
        0.9: {"fxtsmc_rbf": (1.28, 0.51), "fxtsmc": (5.3, 3.31), "smc": (5.04, 6.6)},
        1.1: {"fxtsmc_rbf": (1.57, 0.51), "fxtsmc": (6.11, 3.31), "smc": (3.71, 6.28)},
    },
    _ROWS["m2, l2"]: {
        0.9: {"fxtsmc_rbf": (1.32, 0.43), "fxtsmc": (5.31, 2.86), "smc": (3.9, 14.7)},
        1.1: {"fxtsmc_rbf": (1.53, 0.6), "fxtsmc": (6.1, 3.79), "smc": (2.69, 12.4)},
    },
    _ROWS["m1, m2, l1, l2"]: {
        0.9: {"fxtsmc_rbf": (1.19, 0.43), "fxtsmc": (4.92, 2.86), "smc": (4.78, 16.9)},
        1.1: {"fxtsmc_rbf": (1.68, 0.59), "fxtsmc": (6.52, 3.79), "smc": (3.44, 10.8)},
    },
}

#: Printed values we believe are typos, with the reason (row key, factor, kind).
MARKS: dict[tuple[RowKey, float, str], str] = {
    (_ROWS["l1, l2"], 0.9, "fxtsmc"): "printed e1 = 0.53 is most likely 5.3 (every other row "
                                      "has ~5.3)",
}

def printed_kind(kind: str, mode: str) -> str | None:
    """Which of the paper's controllers a controller of ours corresponds to, or None."""
    if kind == "fxtsmc_rbf":
        return kind if mode == "paper" else None
    return kind if kind in ("fxtsmc", "smc") else None


def printed_value(key: RowKey, factor: float, kind: str, mode: str) -> tuple[float, float] | None:
    """The paper's ``[e1, e2]`` [1e-3 rad] for a row, factor and controller, or None."""
    paper_kind = printed_kind(kind, mode)
    if paper_kind is None:
        return None
    return PRINTED.get(key, {}).get(factor, {}).get(paper_kind)


def mark(key: RowKey, factor: float, kind: str, mode: str) -> str:
    """Our note on a printed value ("" when none)."""
    paper_kind = printed_kind(kind, mode)
    return MARKS.get((key, factor, paper_kind), "") if paper_kind else ""
