"""Table 1 of the paper (modified D-H parameters) and the URDF generator.

Two readings of Table 1: the paper frame (:data:`SSRMS_DH`, :data:`BASE_ROTATION`,
c8 = 0.40 m; the default) and the literal one (:data:`SSRMS_DH_TABLE1`, robot
``ssrms-table1``). The URDFs in ``robots/``, the collision capsules (radius c4/2, the paper's
xi_0) and IK-HAN's constants derive from a table. Readings and limits: docs/model.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "BASE_ROTATION",
    "BOOM_RADIUS_M",
    "C8_TABLE1_M",
    "JOINT_LIMIT_RAD",
    "SSRMS_DH",
    "SSRMS_DH_TABLE1",
    "SSRMS_PARAMS_M",
    "SSRMS_PARAMS_TABLE1_M",
    "VELOCITY_LIMIT_RAD_S",
    "CapsuleSpec",
    "DHRow",
    "dh_table",
    "dh_transform",
    "ssrms_capsules",
    "ssrms_urdf",
    "table1_urdf",
    "write_ssrms_urdf",
]

#: c8 as Section V prints it (its second ``c_7``) [m]: the literal reading.
C8_TABLE1_M: float = 0.6245

#: Link parameters of Section V, literal reading [m]; the paper's second ``c_7`` is c8.
SSRMS_PARAMS_TABLE1_M: dict[str, float] = {
    "c0": 0.21,
    "c1": 0.2515,
    "c2": 0.24,
    "c3": 1.5,
    "c4": 0.2265,
    "c5": 1.5,
    "c6": 0.24,
    "c7": 0.2515,
    "c8": C8_TABLE1_M,
}

#: Link parameters of the paper frame [m]: Section V's, c8 = 0.40 (FK(theta_ini) = x_ini).
SSRMS_PARAMS_M: dict[str, float] = {**SSRMS_PARAMS_TABLE1_M, "c8": 0.40}

#: World <- frame 0 of the paper frame: 180 deg about (1, -1, 0)/sqrt 2 (symmetric, its own
#: inverse); ``(x, y, z)_world = (-y, -x, -z)_frame0``.
BASE_ROTATION: np.ndarray = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
BASE_ROTATION.setflags(write=False)

#: Joint position limit, symmetric, every joint [rad] (+-270 deg).
JOINT_LIMIT_RAD: float = math.radians(270.0)
#: Joint velocity limit, every joint [rad/s] (see the module docstring).
VELOCITY_LIMIT_RAD_S: float = 0.35
#: Capsule radius of every link segment [m]: c4 / 2, the paper's xi_0 = a_4 / 2.
BOOM_RADIUS_M: float = SSRMS_PARAMS_M["c4"] / 2.0
#: Effort limit written in the URDF (kinematics only; a placeholder the format requires) [N m].
_EFFORT_LIMIT = 1000.0


@dataclass(frozen=True)
class DHRow:
    """One row of Table 1 (modified D-H).

    Attributes:
        a_m: Link length a_{i-1} [m].
        alpha_rad: Link twist alpha_{i-1} [rad].
        d_m: Link offset d_i [m].
        theta_home_rad: Joint angle theta_i at the home configuration [rad].
    """

    a_m: float
    alpha_rad: float
    d_m: float
    theta_home_rad: float


def dh_table(params: dict[str, float], paper_frame: bool = True) -> tuple[DHRow, ...]:
    """Table 1 for link parameters c0..c8 [m].

    Args:
        params: The link parameters c0..c8 [m].
        paper_frame: ``True``: home angles -90 deg on joint 5 and 180 deg on joint 7 (the
            paper frame); ``False``: as printed (+90 deg on joint 5, 0 on joint 7).

    Returns:
        Rows i = 1..7.
    """
    c = params
    deg = math.radians
    home5, home7 = (deg(-90.0), math.pi) if paper_frame else (deg(90.0), 0.0)
    return (
        DHRow(0.0, deg(-90.0), c["c0"], 0.0),
        DHRow(0.0, deg(90.0), c["c1"], 0.0),
        DHRow(0.0, deg(-90.0), c["c2"], deg(-90.0)),
        DHRow(c["c3"], 0.0, c["c4"], 0.0),
        DHRow(c["c5"], 0.0, c["c6"], home5),
        DHRow(0.0, deg(-90.0), c["c7"], 0.0),
        DHRow(0.0, deg(90.0), c["c8"], home7),
    )


#: Table 1 in the paper frame, rows i = 1..7 (with :data:`BASE_ROTATION`).
SSRMS_DH: tuple[DHRow, ...] = dh_table(SSRMS_PARAMS_M)
#: Table 1 as printed (world = frame 0), c8 = 0.6245 m: the robot ``ssrms-table1``.
SSRMS_DH_TABLE1: tuple[DHRow, ...] = dh_table(SSRMS_PARAMS_TABLE1_M, paper_frame=False)


def dh_transform(row: DHRow, q_rad: float = 0.0) -> np.ndarray:
    """Homogeneous transform of eq. (13) for one row, joint angle ``theta_home + q``.

    Args:
        row: The D-H row.
        q_rad: Joint coordinate added to the home angle [rad].

    Returns:
        The 4x4 transform of frame i in frame i-1.
    """
    theta = row.theta_home_rad + q_rad
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(row.alpha_rad), math.sin(row.alpha_rad)
    return np.array(
        [
            [ct, -st, 0.0, row.a_m],
            [st * ca, ct * ca, -sa, -row.d_m * sa],
            [st * sa, ct * sa, ca, row.d_m * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True)
class CapsuleSpec:
    """A capsule around one link segment, in the frame of the link that carries it.

    Attributes:
        name: Name of the collision element (``link3_boom``...).
        link: Name of the URDF link (= D-H frame) that carries it.
        frame_index: D-H frame index 0..6 of that link (0 is the base).
        start_m: Segment start in the link frame [m].
        end_m: Segment end in the link frame [m].
        radius_m: Capsule radius [m].
    """

    name: str
    link: str
    frame_index: int
    start_m: tuple[float, float, float]
    end_m: tuple[float, float, float]
    radius_m: float

    @property
    def length_m(self) -> float:
        """Distance between the two hemisphere centres [m]."""
        return float(np.linalg.norm(np.subtract(self.end_m, self.start_m)))


def _link_name(i: int) -> str:
    return "base_link" if i == 0 else f"link{i}"


def ssrms_capsules(
    table: tuple[DHRow, ...] = SSRMS_DH, radius_m: float = BOOM_RADIUS_M
) -> tuple[CapsuleSpec, ...]:
    """Capsules around every non-zero segment between consecutive D-H origins.

    The segment from O_i to O_{i+1} is fixed in frame i: first ``a_i`` along x_i (a boom), then
    ``d_{i+1}`` along z_{i+1} = (0, -sin alpha_i, cos alpha_i) (an offset).

    Args:
        table: The D-H table.
        radius_m: Radius of every capsule [m].

    Returns:
        The capsules, base first.
    """
    capsules: list[CapsuleSpec] = []
    for i, row in enumerate(table):  # row i+1 describes frame i+1 in frame i
        link = _link_name(i)
        corner = (row.a_m, 0.0, 0.0)
        if row.a_m != 0.0:
            capsules.append(CapsuleSpec(f"{link}_boom", link, i, (0.0, 0.0, 0.0), corner, radius_m))
        if row.d_m != 0.0:
            raw_end = (
                row.a_m,
                -row.d_m * math.sin(row.alpha_rad),
                row.d_m * math.cos(row.alpha_rad),
            )
            x, y, z = (0.0 if abs(v) < 1e-15 else v for v in raw_end)
            end = (x, y, z)
            capsules.append(CapsuleSpec(f"{link}_offset", link, i, corner, end, radius_m))
    return tuple(capsules)


def _rpy_from_matrix(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation matrix."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.cos(pitch) > 1e-12:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw


def _rotation_z_to(direction: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is ``direction`` (unit)."""
    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _fmt(values: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(repr(0.0 if abs(float(v)) < 1e-15 else float(v)) for v in values)


def ssrms_urdf(
    table: tuple[DHRow, ...] = SSRMS_DH,
    radius_m: float = BOOM_RADIUS_M,
    joint_limit_rad: float = JOINT_LIMIT_RAD,
    velocity_limit_rad_s: float = VELOCITY_LIMIT_RAD_S,
    base_rotation: np.ndarray | None = BASE_ROTATION,
    name: str = "ssrms",
) -> str:
    """The URDF of the arm, generated from the D-H table.

    With a base rotation, a root link ``world`` carries ``base_link`` (frame 0) through the
    fixed joint ``base_joint``, so every frame of the model is in the paper's world. Joint i
    has the fixed origin ``RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i^home) TransZ(d_i)``
    and rotates about its z axis (TransZ and RotZ commute, so the joint angle can
    follow the fixed part). A fixed joint adds the ``tool`` frame on frame 7.

    Capsules are written as cylinders plus a ``<collision_checking><capsule/>`` tag, which
    Pinocchio's URDF reader turns into ``coal.Capsule`` (plain URDF has no capsule).

    Args:
        table: The D-H table.
        radius_m: Capsule radius [m].
        joint_limit_rad: Symmetric joint position limit [rad].
        velocity_limit_rad_s: Joint velocity limit [rad/s].
        base_rotation: World <- frame 0 (3x3); ``None``: the world is frame 0.
        name: The robot name written in the URDF.

    Returns:
        The URDF document as a string (deterministic: the same input gives the same bytes).
    """
    capsules = ssrms_capsules(table, radius_m)
    c8 = table[6].d_m
    reading = "paper frame" if base_rotation is not None else "literal reading"
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Generated by ssrms_compare.model.dh.ssrms_urdf() from Table 1 of the IK-HAN paper",
        f"     (modified D-H, {reading}, Section V parameters, c8 = {c8!r} m). Do not edit",
        "     by hand: run `python -m ssrms_compare.model.dh robots/`. -->",
        f'<robot name="{name}">',
    ]
    if base_rotation is not None:
        rpy = _rpy_from_matrix(np.asarray(base_rotation, dtype=float))
        lines += [
            '  <link name="world"/>',
            '  <joint name="base_joint" type="fixed">',
            '    <parent link="world"/>',
            '    <child link="base_link"/>',
            f'    <origin xyz="0 0 0" rpy="{_fmt(rpy)}"/>',
            "  </joint>",
        ]
    for i in range(len(table) + 1):
        link = _link_name(i)
        own = [c for c in capsules if c.link == link]
        lines.append(f'  <link name="{link}">')
        for cap in own:
            start, end = np.array(cap.start_m), np.array(cap.end_m)
            centre = (start + end) / 2.0
            rpy = _rpy_from_matrix(_rotation_z_to(end - start))
            lines += [
                f'    <collision name="{cap.name}">',
                f'      <origin xyz="{_fmt(centre)}" rpy="{_fmt(rpy)}"/>',
                f'      <geometry><cylinder radius="{cap.radius_m!r}" length="{cap.length_m!r}"/>'
                "</geometry>",
                "    </collision>",
            ]
        if own:
            lines.append("    <collision_checking>")
            lines += [f'      <capsule name="{cap.name}"/>' for cap in own]
            lines.append("    </collision_checking>")
        lines.append("  </link>")
    lines.append('  <link name="tool"/>')
    for i, row in enumerate(table, start=1):
        ca, sa = math.cos(row.alpha_rad), math.sin(row.alpha_rad)
        ct, st = math.cos(row.theta_home_rad), math.sin(row.theta_home_rad)
        rot_x = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        rot_z = np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
        rotation = rot_x @ rot_z
        xyz = (row.a_m, -row.d_m * sa, row.d_m * ca)
        lines += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{_link_name(i - 1)}"/>',
            f'    <child link="{_link_name(i)}"/>',
            f'    <origin xyz="{_fmt(xyz)}" rpy="{_fmt(_rpy_from_matrix(rotation))}"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{-joint_limit_rad!r}" upper="{joint_limit_rad!r}" '
            f'effort="{_EFFORT_LIMIT!r}" velocity="{velocity_limit_rad_s!r}"/>',
            "  </joint>",
        ]
    lines += [
        '  <joint name="tool_joint" type="fixed">',
        f'    <parent link="{_link_name(len(table))}"/>',
        '    <child link="tool"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        "  </joint>",
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def table1_urdf() -> str:
    """The URDF of the literal reading (``robots/ssrms_table1.urdf``, robot ``ssrms-table1``)."""
    return ssrms_urdf(SSRMS_DH_TABLE1, base_rotation=None, name="ssrms-table1")


def write_ssrms_urdf(path: str | Path, table1: bool = False) -> Path:
    """Write :func:`ssrms_urdf` (or :func:`table1_urdf`) to ``path`` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(table1_urdf() if table1 else ssrms_urdf(), encoding="utf-8")
    tmp.replace(path)
    return path


if __name__ == "__main__":  # python -m ssrms_compare.model.dh robots/
    import sys

    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "robots")
    print(write_ssrms_urdf(folder / "ssrms.urdf"))
    print(write_ssrms_urdf(folder / "ssrms_table1.urdf", table1=True))
