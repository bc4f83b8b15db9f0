"""Bad input by class: physically invalid URDFs, entity declarations, oversized runs, a tick that
fails mid-run, pickled result files. Each case must raise the library's own error."""

import json

import numpy as np
import pytest

from fxtrbf import FixedTimeSMC, RobotModel, simulate
from fxtrbf.errors import InvalidParameter, ModelError, ResultFileError, SimulationDiverged
from fxtrbf.robot.paper_arm import paper_arm_urdf
from fxtrbf.sim.reference import QuinticMove
from fxtrbf.sim.result import Result

LINK2_INERTIAL = '<mass value="9.0"/>'


def _urdf(tmp_path, old, new):
    text = paper_arm_urdf()
    assert old in text, old
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, match", [
    (LINK2_INERTIAL, '<mass value="-9.0"/>', "link 'link2' has mass value='-9.0'"),
    (LINK2_INERTIAL, '<mass value="nan"/>', "link 'link2' has mass value='nan'"),
    (LINK2_INERTIAL, '<mass value="heavy"/>', "link 'link2' has mass value='heavy'"),
    ('izz="0.313"', 'izz="-0.313"', "principal moments of inertia"),
    ('izz="0.313"', 'izz="nan"', "has inertia izz='nan'"),
    ('ixx="', 'ixx="5.0" iyy_unused="', "triangle inequality"),
    ('lower="', 'lower="4.0" unused="', "lower limit must not exceed the upper one"),
])
def test_physically_invalid_urdfs_are_refused_naming_the_link(tmp_path, old, new, match):
    with pytest.raises(ModelError, match=match):
        RobotModel.from_urdf(_urdf(tmp_path, old, new))


def test_a_moving_link_without_mass_is_refused(tmp_path):
    text = paper_arm_urdf()
    start = text.index('<link name="link2">')
    inertial = text.index("<inertial>", start)
    end = text.index("</inertial>", inertial) + len("</inertial>")
    path = tmp_path / "massless.urdf"
    path.write_text(text[:inertial] + text[end:])
    with pytest.raises(ModelError, match="not positive definite"):
        RobotModel.from_urdf(path)


def test_entity_declarations_are_refused(tmp_path):
    path = tmp_path / "entity.urdf"
    path.write_text('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaa">]>\n'
                    + paper_arm_urdf().split("?>", 1)[-1])
    with pytest.raises(ModelError, match="DOCTYPE or an entity"):
        RobotModel.from_urdf(path)


def test_an_oversized_run_is_refused_before_any_allocation(paper_arm):
    hold = QuinticMove([0.3, 0.6], [0.3, 0.6], 0.0, 1.0)
    with pytest.raises(InvalidParameter, match="asks for 1e.12 ticks"):
        simulate(paper_arm, FixedTimeSMC(paper_arm), hold, duration=1e9)


class FailsLater(FixedTimeSMC):
    """A controller whose law returns NaN from its 50th tick on."""

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        tau, s, norm = super()._law(q, v, q_d, qd_d, qdd_d, elapsed)
        self.ticks = getattr(self, "ticks", 0) + 1
        return (tau * np.nan if self.ticks > 50 else tau), s, norm


def test_a_tick_that_fails_mid_run_ends_in_simulation_diverged_with_the_record(paper_arm):
    hold = QuinticMove([0.3, 0.6], [0.3, 0.6], 0.0, 1.0)
    with pytest.raises(SimulationDiverged, match="non-finite torque") as caught:
        simulate(paper_arm, FailsLater(paper_arm), hold, duration=1.0)
    record = caught.value.result
    assert len(record) == 50 and np.all(np.isfinite(record.tau))
    assert "controller failed" in record.metadata["diverged"]


def test_result_files_holding_pickled_objects_are_refused(tmp_path, paper_arm):
    hold = QuinticMove([0.3, 0.6], [0.3, 0.6], 0.0, 1.0)
    result = simulate(paper_arm, FixedTimeSMC(paper_arm), hold, duration=0.05)
    path = result.save(tmp_path / "run")
    arrays = {name: getattr(result, name) for name in ("t", "q", "v", "q_d", "qd_d", "qdd_d", "tau",
                                                       "tau_commanded", "s", "weight_norm", "ee",
                                                       "ee_reference", "saturated")}
    arrays["q"] = np.array([{"payload": "object"}] * len(result), dtype=object)
    np.savez(path, **arrays)
    json.loads(path.with_suffix(".json").read_text())  # the metadata is intact
    with pytest.raises(ResultFileError, match="holds pickled Python objects"):
        Result.load(path)
