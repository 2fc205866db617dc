"""The closed form for a :class:`~ssrms_compare.model.robot.Robot`: the Python API.

The compiled kernels of :mod:`ssrms_compare.ik_han.closed_form` work on arrays; this module
builds those arrays from a robot (:func:`kinematic_constants`, checked against the layout of
Table 1) and answers the questions of one pose in Python types: the circle of elbow
orientations of a target (:func:`elbow_circle`), the joint angles of one branch or of all 8
at an elbow orientation (:func:`solve_branch`, :func:`solve_all_branches`) and the branch of a
configuration (:func:`branch_of`). Other parts of the toolkit ask
:mod:`ssrms_compare.ik_han.queries`, which calls this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, ModelError
from ssrms_compare.ik_han.closed_form import (
    BRANCH_COUNT,
    STATUS_FEASIBLE,
    branch_frames,
    joint_angles,
    paper_basis,
    prepare_frames,
    target_circle,
)
from ssrms_compare.ik_han.forward import branch_of_frames, forward_frames
from ssrms_compare.model.dh import SSRMS_DH
from ssrms_compare.model.poses import check_pose
from ssrms_compare.model.robot import Robot

__all__ = [
    "ElbowCircle",
    "KinematicConstants",
    "axis_frames",
    "branch_of",
    "branch_signs",
    "elbow_circle",
    "kinematic_constants",
    "not_ssrms_reason",
    "solve_all_branches",
    "solve_branch",
]


def not_ssrms_reason(robot: Robot) -> str | None:
    """Why IK-HAN's closed form does not apply to ``robot``, or ``None`` when it does.

    The structural check's line (:mod:`ssrms_compare.model.ssrms_type`) when the robot has one.
    """
    if robot.is_ssrms:
        return None
    why = getattr(robot, "not_ssrms_reason", None)
    detail = f": {why}" if why else ""
    return (
        "IK-HAN solves SSRMS-type arms in closed form from the elbow orientation (joints 3-5 "
        f"parallel, docs/own_arm.md); robot {robot.name!r} is not SSRMS-type{detail}"
    )


@dataclass(frozen=True)
class KinematicConstants:
    """The arrays the compiled solver needs, built once per robot.

    Attributes:
        c: Link parameters c0..c8 [m].
        fixed: (7, 3, 3) ``RotX(alpha_{i-1}) RotZ(theta_i^home) S_i`` per joint, S_i =
            diag(1, s_i, s_i) for the joint's sign s_i (:attr:`SsrmsGeometry.signs`).
        offsets: (7, 4) origin of frame i in frame i-1 [m], then the sign s_i of joint i.
        lower: Lower joint limits [rad].
        upper: Upper joint limits [rad].
        base: (3, 3) world <- D-H frame 0 (the compiled code works in frame 0).
        base_origin: (3,) origin of D-H frame 0 in the world [m].
        tool: (4, 4) D-H frame 7 in the tool frame (``H_7 = H_tool @ tool``).
    """

    c: np.ndarray
    fixed: np.ndarray
    offsets: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    base: np.ndarray
    base_origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))

    def to_frame0(self, H_world: np.ndarray) -> np.ndarray:
        """A 4x4 world tool pose as D-H frame 7 in D-H frame 0, C-contiguous."""
        H = np.array(H_world, dtype=float)
        H[:3, 3] -= self.base_origin
        H[:3, :] = self.base.T @ H[:3, :]
        if self._has_tool:
            H = H @ self.tool
        return np.ascontiguousarray(H)

    @property
    def _has_tool(self) -> bool:
        return not np.array_equal(self.tool, np.eye(4))

    def points_to_frame0(self, points_world: np.ndarray) -> np.ndarray:
        """(N, 3) world points in D-H frame 0."""
        points = np.asarray(points_world, dtype=float) - self.base_origin
        return np.ascontiguousarray(points @ self.base)

    @property
    def limits_cover_atan2_range(self) -> bool:
        """Whether every angle in [-pi, pi] is within limits (then limits never bind)."""
        return bool(np.all(self.lower <= -math.pi) and np.all(self.upper >= math.pi))


#: The twists alpha_{i-1} the closed form assumes (Table 1) [rad]. The home angles are free:
#: they enter only through ``fixed`` (the angle is measured from the turned frame), so both
#: readings (joint 5 at +-90 deg, joint 7 at 0 or 180 deg) use the same kernels.
_TWISTS = tuple(row.alpha_rad for row in SSRMS_DH)


def kinematic_constants(robot: Robot) -> KinematicConstants:
    """The solver constants of an SSRMS-type robot.

    Raises:
        ModelError: the robot is not SSRMS-type or its D-H table is not laid out as Table 1
            (the closed form depends on the twists and on which a are zero; lengths, home
            angles and the base rotation are taken from the model).
    """
    if not robot.is_ssrms or robot.ssrms is None:
        raise ModelError(f"robot {robot.name!r} is not SSRMS-type: no elbow-orientation solver")
    table = robot.ssrms.table
    twists = tuple(row.alpha_rad for row in table)
    a_ok = all(row.a_m == 0.0 for k, row in enumerate(table) if k not in (3, 4))
    if len(table) != 7 or not np.allclose(twists, _TWISTS, atol=1e-12) or not a_ok:
        raise ModelError(
            f"robot {robot.name!r}: the D-H table is not laid out as Table 1 of the paper"
        )
    geometry = robot.ssrms
    c = np.array([geometry.c(i) for i in range(9)], dtype=float)
    fixed = np.empty((7, 3, 3))
    offsets = np.empty((7, 4))
    for i, row in enumerate(table):
        ca, sa = math.cos(row.alpha_rad), math.sin(row.alpha_rad)
        ct, st = math.cos(row.theta_home_rad), math.sin(row.theta_home_rad)
        rot_x = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        rot_z = np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
        sign = float(geometry.signs[i])
        fixed[i] = rot_x @ rot_z @ np.diag([1.0, sign, sign])
        offsets[i] = (row.a_m, -row.d_m * sa, row.d_m * ca, sign)
    return KinematicConstants(
        c=c,
        fixed=fixed,
        offsets=offsets,
        lower=robot.lower_rad.astype(float),
        upper=robot.upper_rad.astype(float),
        base=np.array(geometry.base_rotation, dtype=float),
        base_origin=np.array(geometry.base_origin_m, dtype=float),
        tool=np.array(geometry.tool, dtype=float),
    )


@dataclass(frozen=True)
class ElbowCircle:
    """The circle of feasible-by-eq.-(31) elbow orientations of a target.

    Attributes:
        axis: Unit vector p = [O6 - O1].
        d: Distance of the circle plane from the origin, D / |O6 - O1|.
        radius: rho = sqrt(1 - d^2).
        wrist_distance_m: |O6 - O1| [m].
        reference: Unit r of the azimuth (the paper's e_r0 direction).
        binormal: s = axis x r.
    """

    axis: np.ndarray
    d: float
    radius: float
    wrist_distance_m: float
    reference: np.ndarray
    binormal: np.ndarray

    def orientation(self, azimuth_rad: float) -> np.ndarray:
        """e_o at an azimuth [rad] measured from ``reference``."""
        return self.d * self.axis + self.radius * (
            math.cos(azimuth_rad) * self.reference + math.sin(azimuth_rad) * self.binormal
        )

    def azimuth(self, e_o: np.ndarray) -> float:
        """Azimuth of e_o in [0, 2 pi) [rad]."""
        return float(np.arctan2(e_o @ self.binormal, e_o @ self.reference) % (2.0 * math.pi))


def elbow_circle(robot: Robot, target: pin.SE3) -> ElbowCircle | None:
    """The elbow-orientation circle of ``target`` with the paper's azimuth reference.

    Axis, reference and binormal are in the world; the azimuth reference e_r0 = [p_y, -p_x, 0]
    of eq. (35) is taken in D-H frame 0 (it only shifts the reported azimuth).

    Returns:
        ``None`` when the target has no circle (|O6 - O1| <= c2 + c4 + c6).
    """
    constants = kinematic_constants(robot)
    H = constants.to_frame0(check_pose(target).homogeneous)
    circle = np.empty(6)
    if not target_circle(H, constants.c, circle):
        return None
    basis = np.empty(6)
    paper_basis(circle, basis)
    B = constants.base
    return ElbowCircle(
        axis=B @ circle[:3],
        d=float(circle[3]),
        radius=float(circle[4]),
        wrist_distance_m=float(circle[5]),
        reference=B @ basis[:3],
        binormal=B @ basis[3:],
    )


def branch_signs(branch: int) -> tuple[int, int, int]:
    """The (shoulder, elbow, wrist) signs +-1 of a branch number 0..7."""
    if not 0 <= branch < BRANCH_COUNT:
        raise InvalidInputError(f"branch must be in 0..7, got {branch!r}")
    return tuple(-1 if branch & bit else 1 for bit in (1, 2, 4))  # type: ignore[return-value]


def solve_branch(
    robot: Robot, target: pin.SE3, e_o: np.ndarray, branch: int
) -> tuple[np.ndarray | None, int]:
    """The closed-form joint angles of one branch, in (-pi, pi], without joint limits.

    Args:
        robot: An SSRMS-type robot.
        target: Tool pose.
        e_o: Elbow orientation in the world; must satisfy eq. (31) for the target (see
            :func:`elbow_circle`).
        branch: 0..7.

    Returns:
        ``(q, status)``; q is ``None`` unless the status is :data:`STATUS_FEASIBLE`.
    """
    branch_signs(branch)
    constants = kinematic_constants(robot)
    H = constants.to_frame0(check_pose(target).homogeneous)
    e_o = np.asarray(e_o, dtype=float).reshape(3)
    if not np.all(np.isfinite(e_o)) or abs(np.linalg.norm(e_o) - 1.0) > 1e-9:
        raise InvalidInputError(f"e_o must be a finite unit 3-vector, got {e_o.tolist()}")
    e_o = np.ascontiguousarray(constants.base.T @ e_o)
    frames = np.empty((8, 3, 3))
    origins = np.empty((8, 3))
    plane = np.empty(17)
    prepare_frames(H, constants.c, frames, origins)
    status = int(branch_frames(e_o, branch, H, constants.c, frames, origins, plane))
    if status != STATUS_FEASIBLE:
        return None, status
    q = np.empty(7)
    joint_angles(frames, constants.fixed, q)
    return q, status


def solve_all_branches(
    robot: Robot, target: pin.SE3, e_o: np.ndarray
) -> list[tuple[np.ndarray | None, int]]:
    """:func:`solve_branch` for the 8 branches, in branch order."""
    return [solve_branch(robot, target, e_o, b) for b in range(BRANCH_COUNT)]


def branch_of(robot: Robot, q: np.ndarray) -> int:
    """The branch 0..7 of configuration ``q`` [rad] (a singular sign counts as +1)."""
    constants = kinematic_constants(robot)
    q = robot.check_q(q)
    frames = np.empty((8, 3, 3))
    origins = np.empty((8, 3))
    forward_frames(q, constants.fixed, constants.offsets, frames, origins)
    return int(branch_of_frames(frames, origins, constants.c))


def axis_frames(robot: Robot, q: np.ndarray | None = None) -> np.ndarray:
    """Frames of the joint axes and the tool in the world: (8, 4, 4).

    Frames 1..7 have z along the axis of joint i (its positive sense) and the origin on it
    (D-H frames 1..7, with y and z turned for a joint of sign -1); the last is the tool frame.
    For the built-in arms they are :meth:`Robot.joint_frames`.

    Args:
        robot: An SSRMS-type robot.
        q: Joint angles [rad]; ``None``: 0.
    """
    constants = kinematic_constants(robot)
    q = np.zeros(7) if q is None else robot.check_q(q)
    frames = np.empty((8, 3, 3))
    origins = np.empty((8, 3))
    forward_frames(q, constants.fixed, constants.offsets, frames, origins)
    out = np.empty((8, 4, 4))
    for i in range(1, 8):
        sign = constants.offsets[i - 1, 3]
        H = np.eye(4)
        H[:3, :3] = constants.base @ frames[i] @ np.diag([1.0, sign, sign])
        H[:3, 3] = constants.base @ origins[i] + constants.base_origin
        out[i - 1] = H
    frame7 = np.eye(4)
    frame7[:3, :3] = constants.base @ frames[7]
    frame7[:3, 3] = constants.base @ origins[7] + constants.base_origin
    out[7] = frame7 @ np.linalg.inv(constants.tool)
    return out
