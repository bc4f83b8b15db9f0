"""The paper's 2-DoF arm (Table 1): its parameters, its URDF, and its Pinocchio models.

The arm moves in a vertical plane: both joints turn about z, the links lie along x, and gravity
points along the base's -y axis (the potential energy (2) uses ``sin q``, so G (12) is in
``cos q``). URDF carries no gravity, so :func:`paper_arm` sets it on the Pinocchio model.

Two inertia conventions exist (see ``docs/model.md``):

* ``"rigid"``: what the URDF really describes; link 2 is a rigid body turning at ``qd1 + qd2``.
* ``"paper"``: the kinetic energy (1) as printed, ``1/2 I2 qd2^2``, i.e. link 2's own inertia
  acts like a rotor on joint 2. Pinocchio reproduces it with link-2 ``izz = 0`` and
  ``armature[1] = I2``; then M equals eq. (10) exactly.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from ..errors import InvalidParameter
from .description import Description
from .loading import from_urdf_string

Convention = Literal["rigid", "paper"]


@dataclass(frozen=True)
class TwoLinkParameters:
    """Physical parameters of the 2-DoF arm, Table 1 of the paper by default.

    Attributes:
        m1: Mass of link 1 [kg].
        m2: Mass of link 2 [kg].
        l1: Length of link 1 (joint 1 to joint 2) [m].
        l2: Length of link 2 (joint 2 to the end effector) [m].
        r1: Distance from joint 1 to the centre of mass of link 1 [m].
        r2: Distance from joint 2 to the centre of mass of link 2 [m].
        i1: Moment of inertia of link 1 about its centre of mass, z axis [kg m^2].
        i2: Moment of inertia of link 2 about its centre of mass, z axis [kg m^2].
        fv1: Viscous friction of joint 1 [N m s/rad].
        fv2: Viscous friction of joint 2 [N m s/rad].
        g: Gravitational acceleration [m/s^2].
        effort_limit: Torque limit of each joint [N m] (not in the paper; our choice).
        velocity_limit: Speed limit of each joint [rad/s] (not in the paper; our choice).
    """

    m1: float = 15.0
    m2: float = 9.0
    l1: float = 0.5
    l2: float = 0.5
    r1: float = 0.25
    r2: float = 0.25
    i1: float = 0.313
    i2: float = 0.313
    fv1: float = 1.0 / 7.0
    fv2: float = 1.0 / 7.0
    g: float = 9.81
    effort_limit: tuple[float, float] = (400.0, 200.0)
    velocity_limit: tuple[float, float] = (6.0, 6.0)

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            values = value if isinstance(value, tuple) else (value,)
            for v in values:
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                    raise InvalidParameter(
                        f"TwoLinkParameters.{field.name} must be a positive finite number, got {v!r}"
                    )
            # plain floats: the URDF writes their repr (np.float64(2.0) is not a number there)
            floats = tuple(float(v) for v in values)
            object.__setattr__(self, field.name, floats if isinstance(value, tuple) else floats[0])


def paper_arm_urdf(params: TwoLinkParameters | None = None) -> str:
    """Write the URDF of the 2-DoF arm (rigid-body convention).

    Args:
        params: Physical parameters; Table 1 when omitted.

    Returns:
        The URDF document as a string. Links: ``base_link``, ``link1``, ``link2``, ``ee_link``
        (a massless tool frame at the tip of link 2); joints ``joint1``, ``joint2`` (revolute
        about z) and the fixed ``ee_joint``. Friction is in ``<dynamics damping>``.
    """
    p = params or TwoLinkParameters()
    radius = 0.04

    def link(name: str, mass: float, com: float, izz: float, length: float, rgba: str) -> str:
        # A slender body along x: only izz matters for planar motion about z; ixx, iyy are a
        # plausible rod's, kept small and physically consistent (triangle inequality).
        ixx = 0.5 * mass * radius**2
        iyy = izz
        return f"""  <link name="{name}">
    <inertial>
      <origin xyz="{com!r} 0 0" rpy="0 0 0"/>
      <mass value="{mass!r}"/>
      <inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>
    </inertial>
    <visual>
      <origin xyz="{length / 2!r} 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="{radius!r}" length="{length!r}"/></geometry>
      <material name="{name}_colour"><color rgba="{rgba}"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="{1.5 * radius!r}"/></geometry>
      <material name="joint_colour"><color rgba="0.2 0.2 0.2 1"/></material>
    </visual>
  </link>
"""

    def joint(name: str, parent: str, child: str, x: float, k: int) -> str:
        return f"""  <joint name="{name}" type="revolute">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{x!r} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="{-math.pi!r}" upper="{math.pi!r}" effort="{p.effort_limit[k]!r}" \
velocity="{p.velocity_limit[k]!r}"/>
    <dynamics damping="{(p.fv1, p.fv2)[k]!r}" friction="0"/>
  </joint>
"""

    return (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by fxtrbf.robot.paper_arm.paper_arm_urdf; do not edit by hand.\n"
        "     The 2-DoF arm of Table 1. Gravity (not part of URDF) is 9.81 m/s^2 along -y. -->\n"
        '<robot name="fxtrbf_paper_arm">\n'
        '  <link name="base_link">\n'
        "    <visual>\n"
        '      <origin xyz="0 0 -0.05" rpy="0 0 0"/>\n'
        f'      <geometry><cylinder radius="{2.5 * radius!r}" length="0.1"/></geometry>\n'
        '      <material name="base_colour"><color rgba="0.5 0.5 0.5 1"/></material>\n'
        "    </visual>\n"
        "  </link>\n"
        + joint("joint1", "base_link", "link1", 0.0, 0)
        + link("link1", p.m1, p.r1, p.i1, p.l1, "0.12 0.47 0.71 1")
        + joint("joint2", "link1", "link2", p.l1, 1)
        + link("link2", p.m2, p.r2, p.i2, p.l2, "1.0 0.5 0.05 1")
        + '  <joint name="ee_joint" type="fixed">\n'
        '    <parent link="link2"/>\n'
        '    <child link="ee_link"/>\n'
        f'    <origin xyz="{p.l2!r} 0 0" rpy="0 0 0"/>\n'
        "  </joint>\n"
        '  <link name="ee_link"/>\n'
        "</robot>\n"
    )


def write_paper_arm_urdf(path: str | Path, params: TwoLinkParameters | None = None) -> Path:
    """Write :func:`paper_arm_urdf` to ``path`` and return the path."""
    path = Path(path)
    path.write_text(paper_arm_urdf(params))
    return path


def paper_arm_description(
    params: TwoLinkParameters | None = None, convention: Convention = "rigid"
) -> Description:
    """Describe the Pinocchio model of the 2-DoF arm, gravity along -y (``RobotModel.paper_arm``).

    Args:
        params: Physical parameters; Table 1 when omitted.
        convention: ``"rigid"`` (the URDF as it is) or ``"paper"`` (link-2 ``izz = 0`` plus
            armature ``I2`` on joint 2, so that M is eq. (10) as printed).

    Returns:
        The :class:`~fxtrbf.robot.description.Description` of a model named ``paper_arm`` with
        end-effector frame ``ee_link``, with a Pinocchio model of its own: the URDF is parsed
        once per process for each ``(params, convention)`` (2 ms of each Section 5.1 run
        otherwise), and each call gets a copy.
    """
    p = TwoLinkParameters() if params is None else params
    if not isinstance(p, TwoLinkParameters):
        raise InvalidParameter(f"params must be a TwoLinkParameters (or None: Table 1), got "
                               f"{type(p).__name__}: {p!r}")
    if convention not in ("rigid", "paper"):
        raise InvalidParameter(f"convention must be 'rigid' or 'paper', got {convention!r}")
    described = _parsed(p, convention)
    return dataclasses.replace(described, model=pin.Model(described.model))


@functools.lru_cache(maxsize=8)
def _parsed(p: TwoLinkParameters, convention: Convention) -> Description:
    """:func:`paper_arm_description` parsed; its model is never handed out (callers copy it)."""
    described = from_urdf_string(
        paper_arm_urdf(p),
        name="paper_arm",
        gravity=(0.0, -p.g, 0.0),
        ee_frame="ee_link",
    )
    if convention == "paper":
        model = pin.Model(described.model)
        _move_link2_inertia_to_rotor(p.i2)(model)
        described = dataclasses.replace(described, model=model, name="paper_arm[paper]")
    return described


def _move_link2_inertia_to_rotor(i2: float):
    """Edit that turns the rigid arm into the paper's convention: izz of link 2 -> armature."""
    def edit(model: pin.Model) -> None:
        joint = model.getJointId("joint2")
        body = model.inertias[joint]
        rotational = np.array(body.inertia)
        rotational[2, 2] -= i2
        model.inertias[joint] = pin.Inertia(body.mass, body.lever, rotational)
        model.armature[model.joints[joint].idx_v] += i2

    return edit
