"""Scenario files: the packaged ones load, and bad files give errors naming key and file."""


import numpy as np
import pytest

from fxtrbf.app.scenario import load_scenario, packaged_scenarios, scenario_path
from fxtrbf.errors import InvalidScenario
from fxtrbf.robot.perturb import TimeVaryingMass


def test_packaged_scenarios_load_and_run():
    assert {"section5", "ur5_payload"} <= set(packaged_scenarios())
    for name in packaged_scenarios():
        scenario = load_scenario(name)
        for spec in scenario.controllers:
            result = scenario.run(spec.name, duration=0.2)
            assert len(result) == 200 and np.all(np.isfinite(result.q)), (name, spec.name)


def test_section5_describes_the_paper_case():
    scenario = load_scenario("section5")
    nominal = scenario.build_nominal()
    plant = scenario.plant.build(nominal)
    assert isinstance(plant, TimeVaryingMass)
    assert plant.mass_factor(0.0) == pytest.approx(1.055)
    assert plant.mass_factor(25.0) == pytest.approx(1.11)
    cases = list(scenario.table_cases())
    assert len(cases) == 10
    assert {factor for _, factor, _ in cases} == {0.9, 1.1}
    row, factor, spec = cases[4]
    assert row.label == "m1, m2, l1, l2" and spec.mass_scale == {"link1": 0.9, "link2": 0.9}
    assert spec.mass_ramp is None  # the documented choice: no ramp in Tables 2-3


def _copy(tmp_path, replace=None, append=""):
    text = scenario_path("section5").read_text()
    if replace:
        old, new = replace
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / "mine.toml"
    path.write_text(text + append)
    return path


@pytest.mark.parametrize(
    "replace, append, match",
    [
        (("duration = 25.0 ", "duraton = 25.0 "), "", r"run\.duration: missing.*not 'duraton'"),
        (("substeps = 1 ", "substep = 1 "), "", r"run\.substep: unknown key"),
        (("dt = 0.001", 'dt = "fast"'), "", r"run\.dt: must be a number"),
        (("dt = 0.001", "dt = -0.001"), "", r"run\.dt: must be > 0"),
        (("radius = 0.2", "radius = 0.0"), "", r"reference\.radius: must be > 0"),
        (("gains = { c1 = 5.0, c2 = 1.0, mu = 0.1,", "gains = { c1 = 5.0, c2 = 1.0, mu = 0.5,"),
         "", r"controllers\.fxtsmc_rbf\.gains: mu must lie in"),
        (("rbf = { nodes = 7,", "rbf = { nodez = 7,"), "",
         r"controllers\.fxtsmc_rbf\.rbf\.nodez: unknown key"),
        (('type = "smc"', 'type = "pid"'), "", r"controllers\.smc\.type: must be one of"),
        (None, "\n[extra]\nx = 1\n", r"extra: unknown key"),
        (("t1 = 25.0", "t1 = 1.0"), "", r"plant\.mass_ramp\.t1: must be > t0"),
    ],
)
def test_bad_scenario_files_name_key_and_file(tmp_path, replace, append, match):
    path = _copy(tmp_path, replace, append)
    with pytest.raises(InvalidScenario, match=match) as caught:
        load_scenario(path)
    assert str(path) in str(caught.value)


def test_missing_scenario_file(tmp_path):
    with pytest.raises(InvalidScenario, match="not found.*section5"):
        load_scenario(tmp_path / "nope.toml")


def test_not_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("name = [unclosed")
    with pytest.raises(InvalidScenario, match="not valid TOML"):
        load_scenario(path)


def test_unknown_link_in_plant_names_the_file(tmp_path):
    path = _copy(tmp_path, ('link = "link2"\nstart', 'link = "link9"\nstart'))
    scenario = load_scenario(path)
    with pytest.raises(InvalidScenario, match="plant.*link9.*valid links"):
        scenario.run("fxtsmc", duration=0.01)


def test_a_copied_file_with_one_change_runs(tmp_path):
    path = _copy(tmp_path, ("adaptation_gain = 3000.0", "adaptation_gain = 10.0"))
    scenario = load_scenario(path)
    assert scenario.controller("fxtsmc_rbf").rbf.adaptation_gain == 10.0
    result = scenario.run("fxtsmc_rbf", duration=0.2)
    assert len(result) == 200 and np.all(np.isfinite(result.q))


PAPER_URDF = scenario_path("section5").parents[4] / "urdf" / "paper_arm.urdf"


def _on_a_urdf(urdf) -> str:
    """The start of a scenario file: a 0.2 s joint sinusoid on the robot of ``urdf``."""
    return f"""
[run]
duration = 0.2
[robot]
urdf = "{urdf}"
[reference]
kind = "joint_sinusoid"
amplitude = [0.1, 0.1]
frequency = [0.5, 0.5]
"""


def test_defaults_of_optional_keys_are_accepted(tmp_path):
    """A URDF robot without gravity, a sinusoid without phase, a payload without com."""
    path = tmp_path / "minimal.toml"
    path.write_text(_on_a_urdf(PAPER_URDF) + """
[[plant.payload]]
link = "link2"
mass = 0.5
[controllers.a]
type = "fxtsmc_rbf"
gains = { smoothing = "add", linear_fractional = false, boundary_layer = 0.05 }
rbf = { normalise_inputs = false, width = 3.0 }
""")
    scenario = load_scenario(path)
    assert scenario.robot.gravity == (0.0, 0.0, -9.81)
    assert scenario.reference.phase == (0.0,)
    assert scenario.plant.payloads[0].com == (0.0, 0.0, 0.0)
    spec = scenario.controller("a")
    assert spec.gains.smoothing == "add" and spec.gains.linear_fractional is False
    assert spec.rbf.normalise_inputs is False
    result = scenario.run("a")
    assert result.metadata["controller_label"] == "a" and result.metadata["mode"] == "residual"


@pytest.mark.parametrize("replace, match", [
    (("smoothing", 'smoothing = "min"'), r"gains: smoothing must be one of max, add"),
    (("linear", "linear_fractional = 1"), r"gains: linear_fractional must be true or false"),
    (("factors", "factors = [0.9, 0.9]"), r"tables\.factors: must be distinct"),
    (("factors", "factors = []"), r"tables\.factors: needs at least one factor"),
])
def test_new_keys_are_checked(tmp_path, replace, match):
    key, line = replace
    text = scenario_path("section5").read_text()
    if key == "factors":
        text = text.replace("factors = [0.9, 1.1]", line)
    else:
        text = text.replace("boundary_layer = 0.05, scaling", f"boundary_layer = 0.05, {line}, scaling", 1)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidScenario, match=match):
        load_scenario(path)


@pytest.mark.parametrize("replace, match", [
    (('name = "section5"', 'name = "../escape"'), r"name: '../escape' becomes part of output"),
    (('name = "section5"', 'name = "/tmp/abs"'), r"name: '/tmp/abs' becomes part of output"),
    (("[controllers.smc]", '[controllers."../smc"]'), r"controllers\.\.\./smc: '\.\./smc' becomes"),
])
def test_names_that_would_leave_the_output_folder_are_refused(tmp_path, replace, match):
    path = _copy(tmp_path, replace)
    with pytest.raises(InvalidScenario, match=match):
        load_scenario(path)


def test_a_plant_built_again_is_a_new_copy_of_the_same_perturbed_model():
    # a process builds each perturbed model once (a study's trials share their training plants)
    # and hands out copies: changing one plant changes no other, and another nominal model
    # gets plants of its own
    from fxtrbf.app.scenario.spec import PlantSpec

    scenario = load_scenario("section5")
    nominal = scenario.build_nominal()
    q = np.array([0.3, -0.7])
    spec = PlantSpec(mass_scale={"link2": 1.3}, length_scale={"link1": 0.9}, friction=(0.1, 0.2))
    first, second = spec.build(nominal), spec.build(nominal)
    assert first is not second and np.array_equal(first.mass(q), second.mass(q))
    assert not np.allclose(first.mass(q), nominal.mass(q))
    _scale_mass(first, 2, 2.0)  # in place: plants share no model
    assert not np.allclose(first.mass(q), second.mass(q))
    assert np.array_equal(spec.build(nominal).mass(q), second.mass(q))
    other = scenario.build_nominal()
    _scale_mass(other, 1, 1.5)
    assert not np.allclose(spec.build(other).mass(q), second.mass(q))
    assert np.array_equal(spec.build(nominal).friction, second.friction)
    # specs that differ in a digit numpy's printing drops are other plants
    close = PlantSpec(friction=np.array([0.1, 0.5 + 1e-9]))
    assert not np.array_equal(PlantSpec(friction=np.array([0.1, 0.5])).build(nominal).friction,
                              close.build(nominal).friction)
    # the ramp of Section 5.1 starts from the static model each time, whatever a run left
    ramp = scenario.plant.mass_ramp
    ramped = PlantSpec(mass_scale={"link2": 1.3}, mass_ramp=ramp)
    ramped.build(nominal).at(25.0)  # a run's end
    expected = TimeVaryingMass(PlantSpec(mass_scale={"link2": 1.3}).build(nominal), ramp.link,
                               ramp.factor())
    assert np.array_equal(ramped.build(nominal).at(0.0).mass(q), expected.at(0.0).mass(q))


def _scale_mass(robot, joint: int, factor: float) -> None:
    """Edit ``robot``'s own model in place, as a ``TimeVaryingMass`` edits its copy."""
    robot._model.inertias[joint].mass *= factor


def test_the_runs_of_a_process_share_the_nominal_model_until_its_urdf_changes(tmp_path):
    # built once per process (campaigns, studies and reproduce run many times on it); a URDF
    # edited between two runs is read again
    import os
    import shutil

    urdf = tmp_path / "arm.urdf"
    shutil.copy(PAPER_URDF, urdf)
    path = tmp_path / "arm.toml"
    path.write_text(_on_a_urdf(urdf) + '[controllers.a]\ntype = "fxtsmc"\n')
    scenario = load_scenario(path)
    nominal, reference = scenario.nominal_and_reference()
    assert scenario.nominal_and_reference() == (nominal, reference)  # the same objects
    assert scenario.nominal_and_reference()[0] is nominal
    q = np.array([0.2, -0.4])
    heavier = urdf.read_text().replace('<mass value="', '<mass value="2', 1)
    assert heavier != urdf.read_text()
    urdf.write_text(heavier)
    os.utime(urdf, ns=(os.stat(urdf).st_atime_ns, os.stat(urdf).st_mtime_ns + 10**9))
    edited = scenario.nominal_and_reference()[0]
    assert edited is not nominal and not np.allclose(edited.mass(q), nominal.mass(q))
    assert np.array_equal(scenario.run("a").q_d, load_scenario(path).run("a").q_d)
