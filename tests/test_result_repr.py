"""``repr(Result)`` is one short line, not the dataclass's dump of every array."""

import numpy as np

from fxtrbf.sim.result import REPR_WIDTH, Result


def make_result(ticks: int = 3, joints: int = 2, dt: float = 1e-3, metadata=None) -> Result:
    """A result of zeros (ramps for ``t`` and ``q``) built by hand."""
    per_joint = np.zeros((ticks, joints))
    return Result(
        t=np.arange(ticks) * dt,
        q=np.linspace(0.0, 1.0, ticks * joints).reshape(ticks, joints),
        v=per_joint.copy(),
        q_d=per_joint.copy(),
        qd_d=per_joint.copy(),
        qdd_d=per_joint.copy(),
        tau=per_joint.copy(),
        tau_commanded=per_joint.copy(),
        s=per_joint.copy(),
        weight_norm=np.zeros(ticks),
        ee=np.zeros((ticks, 3)),
        ee_reference=np.zeros((ticks, 3)),
        saturated=np.zeros(ticks, dtype=bool),
        metadata={} if metadata is None else metadata,
    )


def test_repr_of_a_run_names_controller_robot_size_span_and_period():
    # the keys simulate() writes; the plant is the nominal robot itself, so it is not repeated
    result = make_result(25000, metadata={"controller": "fxtsmc_rbf", "robot_name": "paper_arm",
                                          "plant": "paper_arm", "dt": 1e-3})
    assert repr(result) == (
        "Result(fxtsmc_rbf on paper_arm, 25000 ticks x 2 joints, t=0..24.999 s, dt=1 ms)"
    )
    assert str(result) == repr(result)


def test_repr_prefers_the_label_and_the_plant_description():
    result = make_result(4, joints=6, dt=5e-4, metadata={
        "controller": "fxtsmc_rbf", "controller_label": "FxTSMC-RBF", "robot_name": "ur5",
        "plant": "ur5+payload", "plant_description": "+2 kg on tool0", "dt": 5e-4,
    })
    assert repr(result) == (
        "Result(FxTSMC-RBF on ur5 (plant: +2 kg on tool0), 4 ticks x 6 joints, t=0..0.0015 s, "
        "dt=0.5 ms)"
    )


def test_repr_with_empty_metadata_takes_the_period_from_the_times():
    result = make_result(3, dt=2e-3)
    assert repr(result) == "Result(3 ticks x 2 joints, t=0..0.004 s, dt=2 ms)"


def test_repr_of_a_result_without_ticks():
    assert repr(make_result(0)) == "Result(0 ticks x 2 joints)"
    assert repr(make_result(1)) == "Result(1 ticks x 2 joints, t=0..0 s)"


def test_repr_of_a_diverged_run_says_why():
    reason = "the position error reached 1.5 rad > error_bound=1 at t=3.2000 s"
    result = make_result(3201, metadata={"controller": "smc", "robot_name": "paper_arm",
                                         "dt": 1e-3, "diverged": reason})
    # the reason is what gives way when the line is too long
    assert repr(result) == (
        "Result(smc on paper_arm, 3201 ticks x 2 joints, t=0..3.2 s, dt=1 ms, "
        "DIVERGED: the position error reached 1.5 rad >...)"
    )
    result.metadata["diverged"] = "the state became non-finite"
    assert repr(result).endswith(", dt=1 ms, DIVERGED: the state became non-finite)")
    result.metadata["diverged"] = True
    assert repr(result).endswith(", dt=1 ms, DIVERGED)")


def test_repr_stays_one_short_line_with_long_metadata():
    result = make_result(10, metadata={
        "controller_label": "a label that someone wrote at great length " * 4,
        "robot_name": "paper_arm",
        "plant_description": "m(link1) x1.1,\nm(link2) x0.9,\n" * 10,
        "diverged": "the state became non-finite\nat t=0.0090 s " * 5,
    })
    text = repr(result)
    assert "\n" not in text
    assert len(text) <= REPR_WIDTH
    assert text.startswith("Result(a label") and text.endswith(")")
    assert "10 ticks x 2 joints, t=0..0.009 s, dt=1 ms" in text
    # the divergence reason goes first, then the plant and the label are cut short
    assert " on paper_arm (plant: m(link1)...), " in text
    assert text.endswith(", DIVERGED)")
    assert "array" not in text and "[" not in text
