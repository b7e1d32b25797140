"""The IRb 2000 URDF, generated from the kinematic table.

``models/irb2000.urdf`` is written by ``scripts/generate_urdf.py`` from
:func:`urdf_text`; a test keeps the committed file equal to it.  Each joint's
``<origin>`` is the fixed part of the modified-DH transform,
``RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_offset_i) TransZ(d_i)``, and the
joint turns its child about the child's z axis, so link frame ``link_i`` is DH
frame i and ``tool0`` (welded to ``link_6``) is frame 6 of the table.

Visual geometry follows the arm's real proportions: a pedestal below the
shoulder, the 0.71 m upper arm, the 0.85 m forearm and the wrist.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from irb_drake.model.robot import IRB2000, RobotTable

#: Where the committed model lives in a source checkout.
#: The committed URDF, in a checkout (``scripts/generate_urdf.py`` writes it, a test keeps it equal to
#: :func:`urdf_text`). Commands do not read it: they parse :func:`urdf_text`, so an installed package needs none.
URDF_PATH = Path(__file__).resolve().parents[2] / "models" / "irb2000.urdf"

_ORANGE = "0.95 0.45 0.05 1"
_GREY = "0.25 0.25 0.27 1"
_STEEL = "0.7 0.7 0.72 1"


@dataclass(frozen=True)
class Shape:
    """A visual primitive in its link's frame (m, rad)."""

    kind: str  # "box" (size = x y z), "cylinder" (size = radius length, along z), "sphere"
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    material: str = "orange"


_ALONG_X = (0.0, np.pi / 2, 0.0)  # turns a cylinder's z axis onto x
_ALONG_Y = (np.pi / 2, 0.0, 0.0)  # turns a cylinder's z axis onto y


def _visuals(robot: RobotTable) -> dict[str, tuple[Shape, ...]]:
    a2, a3, d4, d6 = robot.a2_m, robot.a3_m, robot.d4_m, robot.d6_m
    # The forearm tube runs along -y3 (= z4) from 0.06 m behind the elbow axis to where the
    # rolling part (link_4, the last 0.22 m before the wrist centre) begins, overlapping it by 2 cm.
    tube_back, tube_front = 0.06, d4 - 0.20
    return {
        # Base frame at the shoulder: pedestal and foot plate below it.
        "base_link": (
            Shape("box", (0.62, 0.62, 0.05), (0.0, 0.0, -0.735), material="grey"),
            Shape("cylinder", (0.2, 0.5), (0.0, 0.0, -0.46), material="grey"),
        ),
        # Turret turning about z; the joint 2 axis is link_1's -y axis.
        "link_1": (
            Shape("cylinder", (0.23, 0.12), (0.0, 0.0, -0.15)),
            Shape("box", (0.24, 0.2, 0.16), (0.0, 0.0, -0.07)),
            Shape("cylinder", (0.13, 0.36), (0.0, 0.0, 0.0), _ALONG_Y),
        ),
        # Upper arm along link_2's x axis, shoulder to elbow.
        "link_2": (
            Shape("box", (a2, 0.14, 0.12), (a2 / 2, 0.0, 0.0)),
            Shape("cylinder", (0.09, 0.16), (a2, 0.0, 0.0)),
        ),
        # Elbow housing, offset a3 along x3, forearm tube along -y3 (= z4).
        "link_3": (
            Shape("cylinder", (0.1, 0.2), (0.0, 0.0, 0.0)),
            Shape("box", (a3 + 0.12, 0.2, 0.16), (a3 / 2, 0.0, 0.0)),
            Shape("cylinder", (0.08, tube_back + tube_front), (a3, (tube_back - tube_front) / 2, 0.0), _ALONG_Y),
            Shape("box", (0.16, 0.18, 0.2), (a3 - 0.02, 0.14, 0.0), material="grey"),
        ),
        # Forearm end rolling about z4, carrying the wrist fork (joint 5 is along y4).
        "link_4": (
            Shape("cylinder", (0.07, 0.18), (0.0, 0.0, -0.22 + 0.09)),
            Shape("box", (0.08, 0.025, 0.12), (0.0, 0.06, -0.02)),
            Shape("box", (0.08, 0.025, 0.12), (0.0, -0.06, -0.02)),
        ),
        # Wrist housing between the fork arms; the tool points along +y5.
        "link_5": (
            Shape("cylinder", (0.045, 0.095), (0.0, 0.0, 0.0), material="steel"),
            Shape("cylinder", (0.035, d6 - 0.015), (0.0, (d6 - 0.015) / 2, 0.0), _ALONG_Y, "steel"),
        ),
        # Flange at the origin of frame 6, facing along z6.
        "link_6": (Shape("cylinder", (0.05, 0.015), (0.0, 0.0, -0.0075), material="grey"),),
    }


# Rough link masses [kg] (for a MultibodyPlant that also wants dynamics).
_MASS_KG = {"link_1": 60.0, "link_2": 25.0, "link_3": 20.0, "link_4": 8.0, "link_5": 3.0, "link_6": 0.5}


def dh_joint_origin(robot: RobotTable, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Translation [m] and rotation of joint i's fixed offset (0-based i)."""
    row = robot.dh[i]
    ca, sa = np.cos(row.alpha_rad), np.sin(row.alpha_rad)
    ct, st = np.cos(row.theta_offset_rad), np.sin(row.theta_offset_rad)
    rot_x = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    rot_z = np.array([[ct, -st, 0], [st, ct, 0], [0, 0, 1]])
    rotation = rot_x @ rot_z
    translation = np.array([row.a_m, 0.0, 0.0]) + rotation @ np.array([0.0, 0.0, row.d_m])
    return translation, rotation


def roll_pitch_yaw(rotation: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw [rad] of a rotation ``Rz(y) Ry(p) Rx(r)``."""
    pitch = np.arcsin(np.clip(-rotation[2, 0], -1.0, 1.0))
    if abs(np.cos(pitch)) > 1e-9:
        roll = np.arctan2(rotation[2, 1], rotation[2, 2])
        yaw = np.arctan2(rotation[1, 0], rotation[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = np.arctan2(-rotation[0, 1], rotation[1, 1])
    return np.array([roll, pitch, yaw])


def _fmt(values) -> str:
    out = []
    for v in values:
        v = 0.0 if abs(v) < 1e-15 else float(v)
        out.append(repr(v).removesuffix(".0"))
    return " ".join(out)


def _geometry(shape: Shape) -> str:
    if shape.kind == "box":
        return f'<box size="{_fmt(shape.size)}"/>'
    if shape.kind == "cylinder":
        return f'<cylinder radius="{_fmt(shape.size[:1])}" length="{_fmt(shape.size[1:])}"/>'
    if shape.kind == "sphere":
        return f'<sphere radius="{_fmt(shape.size)}"/>'
    raise ValueError(f"unknown shape kind {shape.kind!r}")


def _link(name: str, shapes: tuple[Shape, ...]) -> list[str]:
    lines = [f'  <link name="{name}">']
    if name in _MASS_KG:
        mass = _MASS_KG[name]
        inertia = 0.02 * mass  # a ~0.2 m radius of gyration, enough for a well-posed plant
        lines += [
            "    <inertial>",
            f'      <mass value="{_fmt([mass])}"/>',
            f'      <inertia ixx="{_fmt([inertia])}" ixy="0" ixz="0" iyy="{_fmt([inertia])}" '
            f'iyz="0" izz="{_fmt([inertia])}"/>',
            "    </inertial>",
        ]
    for shape in shapes:
        lines += [
            "    <visual>",
            f'      <origin xyz="{_fmt(shape.xyz)}" rpy="{_fmt(shape.rpy)}"/>',
            f"      <geometry>{_geometry(shape)}</geometry>",
            f'      <material name="{shape.material}"/>',
            "    </visual>",
        ]
    lines.append("  </link>")
    return lines


def urdf_text(robot: RobotTable = IRB2000) -> str:
    """The URDF of ``robot`` as a string (what ``models/irb2000.urdf`` holds)."""
    visuals = _visuals(robot)
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Generated by scripts/generate_urdf.py from irb_drake/model/robot.py; do not edit. -->",
        "<!-- ABB IRb 2000, modified-DH table of Chiaverini, Siciliano, Egeland (1994). -->",
        "<!-- base_link is the paper's base frame at the shoulder; tool0 is frame 6 (flange). -->",
        f'<robot name="{robot.name}">',
        f'  <material name="orange"><color rgba="{_ORANGE}"/></material>',
        f'  <material name="grey"><color rgba="{_GREY}"/></material>',
        f'  <material name="steel"><color rgba="{_STEEL}"/></material>',
    ]
    lines += _link("base_link", visuals["base_link"])
    for i in range(6):
        lines += _link(f"link_{i + 1}", visuals[f"link_{i + 1}"])
    lines += ['  <link name="tool0"/>']
    for i in range(6):
        translation, rotation = dh_joint_origin(robot, i)
        parent = "base_link" if i == 0 else f"link_{i}"
        lines += [
            f'  <joint name="joint_{i + 1}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link_{i + 1}"/>',
            f'    <origin xyz="{_fmt(translation)}" rpy="{_fmt(roll_pitch_yaw(rotation))}"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_fmt([robot.q_min_rad[i]])}" upper="{_fmt([robot.q_max_rad[i]])}" '
            f'velocity="{_fmt([robot.qdot_max_rad_s[i]])}" effort="1000"/>',
            "  </joint>",
        ]
    lines += [
        '  <joint name="tool0_joint" type="fixed">',
        '    <parent link="link_6"/>',
        '    <child link="tool0"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        "  </joint>",
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


def add_irb2000(plant, robot: RobotTable = IRB2000, urdf: str | None = None):
    """Parse the IRb 2000 into a MultibodyPlant and weld ``base_link`` to the world.

    ``urdf`` is URDF text; by default the text generated from ``robot`` (equal
    to the committed ``models/irb2000.urdf``). Returns the model instance.
    """
    from pydrake.multibody.parsing import Parser

    parser = Parser(plant)
    (instance,) = parser.AddModelsFromString(urdf if urdf is not None else urdf_text(robot), "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", instance))
    return instance
