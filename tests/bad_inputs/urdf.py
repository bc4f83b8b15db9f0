"""URDF loading: ``RobotModel.from_urdf``, ``from_urdf_string`` and ``RobotModel.load``.

Most cases are the paper's arm with one change (``edited``); the structural ones (trees, mimic
and floating joints) are small documents written here.
"""

from __future__ import annotations

from pathlib import Path

from fxtrbf.errors import InvalidState, LinkNotFound, ModelError, RobotNotFound

from .case import Case, bad, valid
from .common import edited, paper_urdf, write

ENTRY = "urdf"

LINK2_MASS = '<mass value="9.0"/>'
LINK2_INERTIA = 'ixx="0.007200000000000001" ixy="0" ixz="0" iyy="0.313" iyz="0" izz="0.313"'
JOINT2_LIMIT = 'lower="-3.141592653589793" upper="3.141592653589793" effort="200.0" velocity="6.0"'


def _link(name: str, mass: float = 1.0, visual: str = "") -> str:
    return (f'<link name="{name}"><inertial><origin xyz="0.1 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>'
            f'{visual}</link>')


def _joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" effort="10" velocity="2"/>' if kind in (
        "revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>{limit}{extra}</joint>')


def document(*parts: str, name: str = "probe") -> str:
    """A URDF document of the given links and joints."""
    return f'<?xml version="1.0"?>\n<robot name="{name}">' + "".join(parts) + "</robot>\n"


#: A serial arm of two links, a base and a tool.
CHAIN = document('<link name="base"/>', _link("l1"), _link("l2"), '<link name="tool"/>',
                 _joint("j1", "base", "l1"), _joint("j2", "l1", "l2"),
                 _joint("tool_joint", "l2", "tool", "fixed"))
#: A tree: two branches from one link.
TREE = document('<link name="base"/>', _link("l1"), _link("left"), _link("right"),
                _joint("j1", "base", "l1"), _joint("jl", "l1", "left"), _joint("jr", "l1", "right"))


def _from_file(text: str | bytes, name: str = "arm.urdf", **options):
    def call(folder: Path):
        from fxtrbf import RobotModel

        return RobotModel.from_urdf(write(folder, name, text), **options)

    return call


def _from_string(text, **options):
    def call(folder: Path):
        from fxtrbf import RobotModel

        return RobotModel.from_urdf_string(text, **options)

    return call


def _load(name, **options):
    def call(folder: Path):
        from fxtrbf import RobotModel

        return RobotModel.load(name, **options)

    return call


def _arm(old: str, new: str) -> str:
    return edited(paper_urdf(), old, new)


def _joint2(old: str, new: str) -> str:
    """The paper's arm with ``old`` replaced by ``new`` inside the element of joint2."""
    text = paper_urdf()
    start = text.index('<joint name="joint2"')
    end = text.index("</joint>", start)
    return text[:start] + edited(text[start:end], old, new) + text[end:]


def _file_cases() -> list[Case]:
    text = paper_urdf()
    cases = [
        bad(ENTRY, "file_missing", lambda d: _load_path(d / "nowhere.urdf"), ModelError, "not found"),
        bad(ENTRY, "file_is_a_folder", lambda d: _load_path(d), ModelError, "not found"),
        bad(ENTRY, "path_is_an_int", lambda d: _load_path(5), ModelError, "path"),
        bad(ENTRY, "path_is_none", lambda d: _load_path(None), ModelError, "path"),
        bad(ENTRY, "empty_file", _from_file(""), ModelError, "not valid XML"),
        bad(ENTRY, "plain_text", _from_file("this is not a robot"), ModelError, "not valid XML"),
        bad(ENTRY, "binary_garbage", _from_file(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR"), ModelError,
            "UTF-8|not valid XML"),
        bad(ENTRY, "latin1_bytes", _from_file(text.replace("fxtrbf_paper_arm", "bras_\xe9")
                                              .encode("latin-1")), ModelError, "not UTF-8"),
        bad(ENTRY, "truncated_xml", _from_file(text[: len(text) // 2]), ModelError, "not valid XML"),
        bad(ENTRY, "root_not_robot", _from_file('<?xml version="1.0"?><sdf version="1.6"/>'),
            ModelError, "root element <sdf>"),
        bad(ENTRY, "entity_declaration",
            _from_file('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaa">]>\n'
                       + text.split("?>", 1)[1]), ModelError, "DOCTYPE or an entity"),
        bad(ENTRY, "billion_laughs",
            _from_file('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">'
                       + "".join(f'<!ENTITY a{i} "' + f"&a{i - 1};" * 10 + '">' for i in range(1, 9))
                       .replace("&a0;", "&a;") + ']>\n<robot name="&a8;"/>'),
            ModelError, "DOCTYPE or an entity"),
        bad(ENTRY, "external_entity",
            _from_file('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY x SYSTEM '
                       '"file:///etc/passwd">]>\n<robot name="&x;"/>'),
            ModelError, "DOCTYPE or an entity"),
        bad(ENTRY, "no_joint", _from_file(document(_link("only"))), ModelError, "no movable joint"),
        bad(ENTRY, "only_fixed_joints",
            _from_file(document('<link name="base"/>', _link("l1"), _joint("j", "base", "l1", "fixed"))),
            ModelError, "no movable joint"),
        bad(ENTRY, "floating_joint",
            _from_file(document('<link name="world"/>', _link("body"), _joint("float", "world", "body",
                                                                             "floating"))),
            ModelError, "'float' is floating"),
        bad(ENTRY, "planar_joint",
            _from_file(document('<link name="world"/>', _link("body"), _joint("plane", "world", "body",
                                                                             "planar"))),
            ModelError, "'plane' is planar"),
        bad(ENTRY, "unknown_joint_type",
            _from_file(document('<link name="base"/>', _link("l1"), _joint("j", "base", "l1", "ball"))),
            ModelError, "Pinocchio cannot read|ball"),
        bad(ENTRY, "mimic_joint",
            _from_file(edited(CHAIN, '<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-1" '
                                     'upper="1" effort="10" velocity="2"/></joint><joint name="tool',
                              '<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" '
                              'effort="10" velocity="2"/><mimic joint="j1"/></joint><joint name="tool')),
            ModelError, "'j2' mimics another joint"),
        bad(ENTRY, "tree_without_chain", _from_file(TREE), ModelError, "is a tree.*candidate tips"),
        bad(ENTRY, "child_link_missing",
            _from_file(document('<link name="base"/>', _joint("j", "base", "ghost"))), ModelError,
            "ghost"),
        bad(ENTRY, "two_roots",
            _from_file(document('<link name="a"/>', '<link name="b"/>', _link("l1"),
                                _joint("j", "a", "l1"))), ModelError,
            "root links"),
        bad(ENTRY, "joint_named_like_a_link", _from_file(edited(text, 'joint name="joint2"',
                                                               'joint name="link1"')),
            ModelError, "names both a joint and a link"),
        bad(ENTRY, "duplicate_link", _from_file(edited(text, '<link name="ee_link"/>',
                                                      '<link name="ee_link"/><link name="ee_link"/>')),
            ModelError, "ee_link"),
    ]
    # inertial parameters of a moving link (the "physically invalid URDFs accepted")
    for name, old, new, match in (
        ("mass_negative", LINK2_MASS, '<mass value="-9.0"/>', "mass value='-9.0'"),
        ("mass_nan", LINK2_MASS, '<mass value="nan"/>', "mass value='nan'"),
        ("mass_inf", LINK2_MASS, '<mass value="inf"/>', "mass value='inf'"),
        ("mass_text", LINK2_MASS, '<mass value="heavy"/>', "mass value='heavy'"),
        ("mass_huge", LINK2_MASS, '<mass value="1e400"/>', "mass value='1e400'"),
        ("mass_zero", LINK2_MASS + '\n      <inertia ixx="0.007200000000000001" ixy="0" ixz="0" '
                                   'iyy="0.313" iyz="0" izz="0.313"/>',
         '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
         "not positive definite"),
        ("inertia_negative", 'izz="0.313"/>\n    </inertial>\n    <visual>\n      <origin xyz="0.25 0 0" '
                             'rpy="0 1.5707963267948966 0"/>\n      <geometry><cylinder radius="0.04" '
                             'length="0.5"/></geometry>\n      <material name="link2',
         'izz="-0.313"/>\n    </inertial>\n    <visual>\n      <origin xyz="0.25 0 0" '
         'rpy="0 1.5707963267948966 0"/>\n      <geometry><cylinder radius="0.04" '
         'length="0.5"/></geometry>\n      <material name="link2', "principal moments"),
        ("inertia_nan", LINK2_INERTIA, LINK2_INERTIA.replace('izz="0.313"', 'izz="nan"'),
         "inertia izz='nan'"),
        ("inertia_text", LINK2_INERTIA, LINK2_INERTIA.replace('ixy="0"', 'ixy="zero"'),
         "inertia ixy='zero'"),
        ("inertia_indefinite", LINK2_INERTIA, LINK2_INERTIA.replace('ixy="0"', 'ixy="5"'),
         "principal moments"),
        ("inertia_missing", "<inertia " + LINK2_INERTIA + "/>", "", "link2.*no <inertia>"),
        ("inertia_missing_izz", LINK2_INERTIA, LINK2_INERTIA.replace(' izz="0.313"', ""),
         "link2.*izz"),
        ("mass_missing", LINK2_MASS, "", "link2.*no <mass>"),
        ("mass_grams_as_kg", LINK2_MASS, '<mass value="9e9"/>', "link2.*units"),
        ("inertial_origin_two_numbers", '"link2">\n    <inertial>\n      <origin xyz="0.25 0 0"',
         '"link2">\n    <inertial>\n      <origin xyz="0.25 0"', "link2.*inertial origin xyz"),
        ("inertia_triangle", LINK2_INERTIA, LINK2_INERTIA.replace('ixx="0.007200000000000001"',
                                                                  'ixx="5.0"'), "triangle inequality"),
    ):
        cases.append(bad(ENTRY, name, _from_file(_arm(old, new)), ModelError, match))
    # joint limits, axis, origin, damping of joint2
    for name, old, new, match in (
        ("limit_lower_above_upper", 'lower="-3.141592653589793"', 'lower="4.0"',
         "lower limit must not exceed"),
        ("limit_nan", 'upper="3.141592653589793"', 'upper="nan"', "joint2.*upper"),
        ("limit_text", 'upper="3.141592653589793"', 'upper="high"', "joint2.*upper"),
        ("velocity_negative", 'velocity="6.0"', 'velocity="-6.0"', "joint2.*velocity"),
        ("velocity_nan", 'velocity="6.0"', 'velocity="nan"', "joint2.*velocity"),
        ("effort_negative", 'effort="200.0"', 'effort="-200"', "joint2.*effort"),
        ("effort_nan", 'effort="200.0"', 'effort="nan"', "joint2.*effort"),
        ("axis_zero", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', "joint2.*axis"),
        ("axis_nan", '<axis xyz="0 0 1"/>', '<axis xyz="nan 0 1"/>', "joint2.*axis"),
        ("axis_text", '<axis xyz="0 0 1"/>', '<axis xyz="up"/>', "joint2.*axis"),
        ("axis_two_numbers", '<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>', "joint2.*axis"),
        ("origin_nan", 'xyz="0.5 0 0"', 'xyz="nan 0 0"', "joint2.*origin"),
        ("origin_inf_rpy", 'rpy="0 0 0"', 'rpy="inf 0 0"', "joint2.*origin"),
        ("damping_negative", 'damping="0.14285714285714285"', 'damping="-1"', "joint2.*damping"),
        ("damping_nan", 'damping="0.14285714285714285"', 'damping="nan"', "joint2.*damping"),
        ("coulomb_friction_negative", 'friction="0"', 'friction="-1"', "joint2.*friction"),
    ):
        cases.append(bad(ENTRY, name, _from_file(_joint2(old, new)), ModelError, match))
    return cases


def _load_path(path):
    from fxtrbf import RobotModel

    return RobotModel.from_urdf(path)


def _option_cases() -> list[Case]:
    text = paper_urdf()
    arm = lambda **options: _from_file(text, **options)  # noqa: E731
    chain = lambda **options: _from_file(CHAIN, **options)  # noqa: E731
    return [
        bad(ENTRY, "gravity_short", arm(gravity=(0, -9.81)), ModelError, "gravity"),
        bad(ENTRY, "gravity_nan", arm(gravity=(0, float("nan"), 0)), ModelError, "gravity"),
        bad(ENTRY, "gravity_inf", arm(gravity=(0, float("inf"), 0)), ModelError, "gravity"),
        bad(ENTRY, "gravity_strings", arm(gravity=("0", "-9.81", "0")), ModelError, "gravity"),
        bad(ENTRY, "gravity_bools", arm(gravity=(True, False, True)), ModelError, "gravity"),
        bad(ENTRY, "gravity_complex", arm(gravity=(0, -9.81j, 0)), ModelError, "gravity"),
        bad(ENTRY, "gravity_huge_int", arm(gravity=(0, 10**400, 0)), ModelError, "gravity"),
        bad(ENTRY, "gravity_1e300", arm(gravity=(0, -1e300, 0)), ModelError, "gravity"),
        bad(ENTRY, "gravity_text", arm(gravity="down"), ModelError, "gravity"),
        bad(ENTRY, "gravity_none", arm(gravity=None), ModelError, "gravity"),
        bad(ENTRY, "package_dirs_int", arm(package_dirs=5), ModelError, "package_dirs"),
        bad(ENTRY, "package_dirs_bare_string", arm(package_dirs="meshes"), ModelError,
            "package_dirs"),
        bad(ENTRY, "locked_unknown", arm(locked_joints=["nope"]), LinkNotFound, "no joint 'nope'"),
        bad(ENTRY, "locked_bare_string", arm(locked_joints="joint1"), ModelError, "locked_joints"),
        bad(ENTRY, "locked_int", arm(locked_joints=[5]), LinkNotFound, "no joint 5"),
        bad(ENTRY, "locked_everything", arm(locked_joints=["joint1", "joint2"]), ModelError,
            "leaves no movable joint"),
        bad(ENTRY, "ee_frame_unknown", arm(ee_frame="nope"), LinkNotFound, "no frame 'nope'"),
        bad(ENTRY, "ee_frame_int", arm(ee_frame=5), LinkNotFound, "no frame 5"),
        bad(ENTRY, "friction_short", arm(friction=[0.1]), InvalidState, "friction"),
        bad(ENTRY, "friction_negative", arm(friction=[-0.1, 0.1]), ModelError, "friction"),
        bad(ENTRY, "friction_nan", arm(friction=[float("nan"), 0.1]), InvalidState,
            "friction"),
        bad(ENTRY, "friction_strings", arm(friction=["0.1", "0.1"]), InvalidState,
            "friction"),
        bad(ENTRY, "base_without_tip", chain(base="base"), ModelError, "give both base and tip"),
        bad(ENTRY, "tip_without_base", chain(tip="l2"), ModelError, "give both base and tip"),
        bad(ENTRY, "base_unknown", chain(base="nope", tip="l2"), LinkNotFound, "no link 'nope'"),
        bad(ENTRY, "tip_unknown", chain(base="base", tip="nope"), LinkNotFound, "no link 'nope'"),
        bad(ENTRY, "tip_above_base", chain(base="l2", tip="l1"), ModelError, "not below"),
        bad(ENTRY, "base_equals_tip", chain(base="l1", tip="l1"), ModelError, "no joint between"),
        bad(ENTRY, "base_int", chain(base=5, tip="l2"), LinkNotFound, "no link 5"),
        bad(ENTRY, "tree_tip_unknown", _from_file(TREE, base="base", tip="nope"), LinkNotFound,
            "nope.*valid links"),
    ]


def _string_cases() -> list[Case]:
    text = paper_urdf()
    return [
        bad(ENTRY, "string_bytes", _from_string(text.encode()), ModelError, "as a string"),
        bad(ENTRY, "string_none", _from_string(None), ModelError, "as a string"),
        bad(ENTRY, "string_empty", _from_string(""), ModelError, "not valid XML"),
        bad(ENTRY, "string_a_path", _from_string("robots/arm.urdf"), ModelError, "not valid XML"),
        bad(ENTRY, "string_entity", _from_string('<!DOCTYPE robot [<!ENTITY a "b">]><robot name="&a;"/>'),
            ModelError, "DOCTYPE"),
        bad(ENTRY, "string_negative_mass", _from_string(edited(text, LINK2_MASS, '<mass value="-1"/>')),
            ModelError, "mass"),
        bad(ENTRY, "string_gravity_nan", _from_string(text, gravity=(0, float("nan"), 0)), ModelError,
            "gravity"),
        bad(ENTRY, "string_ee_frame_unknown", _from_string(text, ee_frame="nope"), LinkNotFound,
            "nope.*valid frames"),
        bad(ENTRY, "string_tree", _from_string(TREE), ModelError, "tree"),
        bad(ENTRY, "string_friction_negative", _from_string(text, friction=[-1, 0]), ModelError,
            "friction"),
    ]


def _load_cases() -> list[Case]:
    return [
        bad(ENTRY, "load_unknown", _load("nope"), RobotNotFound, "unknown robot 'nope'.*ur5"),
        bad(ENTRY, "load_int", _load(5), RobotNotFound, "unknown robot 5"),
        bad(ENTRY, "load_none", _load(None), RobotNotFound, "unknown robot None"),
        bad(ENTRY, "load_list", _load(["ur5"]), RobotNotFound, "unknown robot"),
        bad(ENTRY, "load_empty", _load(""), RobotNotFound, "unknown robot ''"),
        bad(ENTRY, "load_paper_arm_with_tip", _load("paper_arm", base="base_link", tip="ee_link"),
            ModelError, "already a 2-joint arm"),
        bad(ENTRY, "load_paper_arm_locked", _load("paper_arm", locked_joints=["joint1"]), ModelError,
            "already a 2-joint arm"),
        bad(ENTRY, "load_ur5_locked_unknown", _load("ur5", locked_joints=["nope"]), LinkNotFound,
            "no joint 'nope'"),
        bad(ENTRY, "load_ur5_locked_bare_string", _load("ur5", locked_joints="elbow_joint"),
            ModelError, "locked_joints"),
        bad(ENTRY, "load_ur5_tip_only", _load("ur5", tip="tool0"), ModelError, "give both base and tip"),
        bad(ENTRY, "load_ur5_base_only", _load("ur5", base="base_link"), ModelError,
            "give both base and tip"),
        bad(ENTRY, "load_ur5_tip_unknown", _load("ur5", base="base_link", tip="nope"), LinkNotFound,
            "no link 'nope'"),
    ]


def _valid_cases() -> list[Case]:
    text = paper_urdf()
    mesh = ('<visual><geometry><mesh filename="package://nowhere/meshes/l1.stl"/></geometry>'
            '</visual>')
    return [
        valid(ENTRY, "valid_paper_arm_file", _from_file(text)),
        valid(ENTRY, "valid_paper_arm_string", _from_string(text)),
        valid(ENTRY, "valid_chain", _from_file(CHAIN)),
        valid(ENTRY, "valid_chain_of_a_tree", _from_file(TREE, base="base", tip="left")),
        valid(ENTRY, "valid_continuous_joint", _from_file(edited(CHAIN, 'type="revolute"',
                                                                'type="continuous"'))),
        valid(ENTRY, "valid_continuous_string", _from_string(edited(CHAIN, 'type="revolute"',
                                                                   'type="continuous"'))),
        valid(ENTRY, "valid_prismatic", _from_file(edited(CHAIN, 'type="revolute"', 'type="prismatic"'))),
        valid(ENTRY, "valid_missing_meshes",
              _from_file(document('<link name="base"/>', _link("l1", visual=mesh), _link("l2"),
                                  _joint("j1", "base", "l1"), _joint("j2", "l1", "l2")))),
        valid(ENTRY, "valid_missing_package_dir", _from_file(text, package_dirs=["/nonexistent"])),
        valid(ENTRY, "valid_mimic_locked",
              _from_file(edited(CHAIN, '<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-1" '
                                       'upper="1" effort="10" velocity="2"/></joint><joint name="tool',
                                '<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" '
                                'effort="10" velocity="2"/><mimic joint="j1"/></joint><joint name="tool'),
                         locked_joints=["j2"])),
        valid(ENTRY, "valid_zero_velocity_placeholder",
              _from_file(_arm(JOINT2_LIMIT, JOINT2_LIMIT.replace('velocity="6.0"', 'velocity="0"')))),
        valid(ENTRY, "valid_zero_effort_placeholder",
              _from_file(_arm(JOINT2_LIMIT, JOINT2_LIMIT.replace('effort="200.0"', 'effort="0"')))),
        valid(ENTRY, "valid_massless_end_link", _from_file(CHAIN)),
        valid(ENTRY, "valid_gravity_list", _from_file(text, gravity=[0.0, -9.81, 0.0])),
        valid(ENTRY, "valid_gravity_ints", _from_file(text, gravity=(0, 0, -10))),
        valid(ENTRY, "valid_gravity_zero", _from_file(text, gravity=(0, 0, 0))),
        valid(ENTRY, "valid_locked_none", _from_file(text, locked_joints=None)),
        valid(ENTRY, "valid_path_string", lambda d: _load_path(str(write(d, "arm.urdf", text)))),
        valid(ENTRY, "valid_load_paper_arm", _load("paper_arm")),
        valid(ENTRY, "valid_load_paper_convention", _load("paper_arm_paper_convention")),
        valid(ENTRY, "valid_load_ur5", _load("ur5")),
        valid(ENTRY, "valid_load_ur5_chain", _load("ur5", base="base_link", tip="wrist_3_link")),
    ]


#: A one-triangle ASCII STL mesh.
STL = ("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\n"
       "endloop\nendfacet\nendsolid t\n")


def _geometry(mesh: str, files: dict[str, str | bytes] | None = None, **options):
    """The paper's arm with a joint sphere drawn by ``mesh``; its geometry built for playback."""

    def call(folder: Path):
        from fxtrbf import RobotModel

        for name, content in (files or {}).items():
            write(folder, name, content)
        text = edited(paper_urdf(), '<geometry><sphere radius="0.06"/></geometry>',
                      f'<geometry><mesh filename="{mesh}"/></geometry>')
        robot = RobotModel.from_urdf(write(folder, "arm.urdf", text), **options)
        return robot.visual_and_collision_models()

    return call


def _geometry_cases() -> list[Case]:
    return [
        bad(ENTRY, "playback_mesh_missing", _geometry("package://nowhere/joint.stl"), ModelError,
            "meshes cannot be loaded.*could not be found"),
        bad(ENTRY, "playback_mesh_corrupt",
            _geometry("meshes/joint.stl", {"meshes/joint.stl": b"\x00\x01 not a mesh"}), ModelError,
            "meshes cannot be loaded"),
        bad(ENTRY, "playback_mesh_wrong_package_dir",
            lambda d: _geometry("package://mine/joint.stl", {"pkg/mine/joint.stl": STL},
                                package_dirs=[d / "elsewhere"])(d), ModelError, "package_dirs"),
        valid(ENTRY, "playback_valid_primitives",
              lambda d: _load_path(write(d, "arm.urdf", paper_urdf())).visual_and_collision_models()),
        valid(ENTRY, "playback_valid_mesh_in_package",
              lambda d: _geometry("package://mine/joint.stl", {"pkg/mine/joint.stl": STL},
                                  package_dirs=[d / "pkg"])(d)),
    ]


CASES: list[Case] = (_file_cases() + _option_cases() + _string_cases() + _load_cases()
                     + _valid_cases() + _geometry_cases())
