"""SSRMS-type arms: the structural check of a kinematic chain and the geometry IK-HAN needs.

An arm is SSRMS-type (the class of the paper: roll-yaw-pitch shoulder, pitch elbow,
pitch-yaw-roll wrist) when it has 7 revolute joints in series whose axes, at any
configuration, satisfy: 1 and 2 intersect at a right angle, 2 and 3 intersect at a right angle,
3, 4 and 5 are parallel (three distinct lines, so the two booms have non-zero length), 5 and 6
intersect at a right angle, 6 and 7 intersect at a right angle. The offsets along the axes
(c0, c1, c2, c4, c6, c7, c8 of the paper) are free, of either sign, and so is the tool.

:func:`ssrms_geometry` checks a Pinocchio model from the joint axes and points in the world at
``q = 0`` (computed by Pinocchio, so the link frames and axis conventions of the file do not
matter) and extracts an :class:`SsrmsGeometry`: the closed form's D-H chain (the twists of
Table 1, the link parameters c0..c8, the home angles), the base placement (world <- D-H frame
0), the tool (frame 7 <- tool frame) and the sense of joints 3 and 5 relative to joint 4 (a
reversed axis turns the other way: its sign is -1). Within the tolerances
(:class:`SsrmsTolerances`) the arm is idealised to the nearest SSRMS-type one; exactly
SSRMS-type files give the closed form to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import ModelError
from ssrms_compare.model.dh import (
    BASE_ROTATION,
    SSRMS_DH,
    SSRMS_PARAMS_M,
    DHRow,
)

__all__ = [
    "DEFAULT_TOLERANCES",
    "TABLE1_TWISTS_RAD",
    "NotSsrmsTypeError",
    "SsrmsGeometry",
    "SsrmsTolerances",
    "ssrms_geometry",
]

#: The twists alpha_{i-1} of Table 1, rows 1..7 [rad]: the layout the closed form assumes.
TABLE1_TWISTS_RAD: tuple[float, ...] = tuple(row.alpha_rad for row in SSRMS_DH)

_REVOLUTE = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
}


class NotSsrmsTypeError(ModelError):
    """The chain is not SSRMS-type; the message names the first condition that fails."""


@dataclass(frozen=True)
class SsrmsTolerances:
    """How far a chain may be from the SSRMS type and still be treated as one.

    Attributes:
        angle_deg: Largest deviation of two axes from parallel or from perpendicular [deg].
            Default 1e-3 deg (17 micro-rad: a file printing pi/2 to 5 decimals passes).
        distance_m: Largest distance between two axes that must intersect [m]; the smallest
            boom (distance between the parallel axes 3-4 and 4-5) is 10x this. Default 1e-5 m.
    """

    angle_deg: float = 1e-3
    distance_m: float = 1e-5

    def __post_init__(self) -> None:
        for name in ("angle_deg", "distance_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ModelError(f"SSRMS-type tolerance {name} must be finite and > 0, got {value}")


DEFAULT_TOLERANCES = SsrmsTolerances()

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)
_EYE4 = np.eye(4)
_EYE4.setflags(write=False)
_Z = np.array([0.0, 0.0, 1.0])
_Z.setflags(write=False)


@dataclass(frozen=True)
class SsrmsGeometry:
    """Constants of an SSRMS-type arm used by the closed-form solver and the X2 models.

    The closed form works on D-H frames 0..7 laid out as Table 1 (the twists
    :data:`TABLE1_TWISTS_RAD`, a non-zero only on rows 4 and 5). Frames 3 and 5 have the
    elbow orientation e_o (the axis of joint 4) as z; a joint 3 or 5 whose own axis is -e_o has
    sign -1 (its angle turns the frame by ``-q``).

    Attributes:
        table: The D-H table, rows 1..7 (twists, lengths a, signed offsets d, home angles).
        params_m: The link parameters c0..c8 [m] (``None``: the paper frame's).
        base_rotation: World <- D-H frame 0 (3x3).
        base_origin_m: Origin of D-H frame 0 in the world [m].
        tool: (4, 4) pose of D-H frame 7 in the tool frame: ``H_7 = H_tool @ tool``.
        signs: Sense of joints 1..7 relative to the z axes of the D-H frames (+1 or -1).
        elbow_axis_local: e_o in the body frame of joint 4 (``Robot.joint_frame_ids[3]``).
        deviation: Largest deviation from the SSRMS type found by the check: angle [deg] and
            distance [m] (0 for the built-in arms).
    """

    table: tuple[DHRow, ...] = SSRMS_DH
    params_m: dict[str, float] | None = None
    base_rotation: np.ndarray = field(default_factory=lambda: BASE_ROTATION)
    base_origin_m: np.ndarray = field(default_factory=lambda: _ZERO3)
    tool: np.ndarray = field(default_factory=lambda: _EYE4)
    signs: tuple[int, ...] = (1, 1, 1, 1, 1, 1, 1)
    elbow_axis_local: np.ndarray = field(default_factory=lambda: _Z)
    deviation: tuple[float, float] = (0.0, 0.0)

    def c(self, i: int) -> float:
        """Link parameter c_i [m]."""
        params = self.params_m if self.params_m is not None else SSRMS_PARAMS_M
        return params[f"c{i}"]

    @property
    def base_axis(self) -> np.ndarray:
        """e_b, the axis of joint 1 (z of D-H frame 1, independent of q) in the world, unit."""
        alpha = self.table[0].alpha_rad
        z1 = np.array([0.0, -math.sin(alpha), math.cos(alpha)])
        return np.asarray(self.base_rotation, dtype=float) @ z1

    @property
    def elbow_offset_sum_m(self) -> float:
        """D = c2 + c4 + c6 of eq. (31) [m]."""
        return self.c(2) + self.c(4) + self.c(6)


# ----------------------------------------------------------------------------- the check
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _line_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two lines with unit directions a, b, in [0, 90] [deg]."""
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), abs(float(a @ b))))


def _closest_on_first(p1: np.ndarray, u1: np.ndarray, p2: np.ndarray, u2: np.ndarray):
    """The point of line 1 nearest line 2 (lines not parallel) and the distance between them."""
    n = np.cross(u1, u2)
    nn = float(n @ n)
    d = p2 - p1
    t = float(np.cross(d, u2) @ n) / nn
    gap = abs(float(d @ n)) / math.sqrt(nn)
    return p1 + t * u1, gap


def _perpendicular_part(v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    return v - float(v @ axis) * axis


def _frame(x: np.ndarray | None, y: np.ndarray | None, z: np.ndarray) -> np.ndarray:
    """Rotation with the given z and one of x or y (made orthonormal)."""
    z = _unit(z)
    if x is not None:
        x = _unit(_perpendicular_part(x, z))
        y = np.cross(z, x)
    else:
        assert y is not None
        y = _unit(_perpendicular_part(y, z))
        x = np.cross(y, z)
    return np.column_stack([x, y, z])


def _free_x(rotation: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The axis of ``rotation`` most perpendicular to z, as the x of a frame with that z."""
    k = int(np.argmax([np.linalg.norm(_perpendicular_part(rotation[:, i], z)) for i in range(3)]))
    return rotation[:, k]


def _axes_at_zero(model: pin.Model) -> tuple[list[np.ndarray], list[np.ndarray], pin.Data]:
    """Unit axes and a point of every joint axis in the world at q = 0."""
    data = model.createData()
    q0 = np.zeros(model.nq)
    pin.computeJointJacobians(model, data, q0)
    pin.framesForwardKinematics(model, data, q0)
    axes, points = [], []
    for j in range(1, model.njoints):
        column = data.J[:, model.joints[j].idx_v]
        axes.append(_unit(np.array(column[3:])))
        points.append(np.array(data.oMi[j].translation))
    return axes, points, data


def _check_layout(model: pin.Model, tool_frame_id: int) -> None:
    kinds = [model.joints[j].shortname() for j in range(1, model.njoints)]
    revolute = sum(kind in _REVOLUTE for kind in kinds)
    extra = sorted({kind for kind in kinds if kind not in _REVOLUTE})
    if revolute != 7:
        other = (
            f" (and {len(kinds) - revolute} other joint(s): {', '.join(extra)})" if extra else ""
        )
        raise NotSsrmsTypeError(f"7 revolute joints needed, found {revolute}{other}")
    if extra:
        raise NotSsrmsTypeError(
            f"7 revolute joints and no other needed, found {len(kinds) - revolute} other "
            f"joint(s) ({', '.join(extra)}): lock them (load_urdf(locked_joints=...), --lock)"
        )
    for j in range(2, model.njoints):
        if model.parents[j] != j - 1:
            raise NotSsrmsTypeError(
                f"the joints are not one serial chain (joint {j} is not after {j - 1})"
            )
    if model.frames[tool_frame_id].parentJoint != 7:
        raise NotSsrmsTypeError(
            f"tool frame {model.frames[tool_frame_id].name!r} is not on the link of joint 7"
        )


def ssrms_geometry(
    model: pin.Model, tool_frame: str, tolerances: SsrmsTolerances = DEFAULT_TOLERANCES
) -> SsrmsGeometry:
    """Check that a model is an SSRMS-type arm and extract its closed-form geometry.

    Args:
        model: The kinematic model (only the arm's joints).
        tool_frame: The end-effector frame.
        tolerances: How far from parallel, perpendicular and intersecting the axes may be.

    Returns:
        The geometry (frames, offsets, home angles, base and tool) of the idealised arm.

    Raises:
        NotSsrmsTypeError: one line naming the first condition that fails and by how much.
    """
    if not model.existFrame(tool_frame):
        raise ModelError(f"the model has no frame named {tool_frame!r}")
    tool_id = model.getFrameId(tool_frame)
    _check_layout(model, tool_id)
    u, p, data = _axes_at_zero(model)
    angle_tol, dist_tol = tolerances.angle_deg, tolerances.distance_m
    worst_angle = 0.0
    for i, j, want in ((1, 2, 90), (2, 3, 90), (3, 4, 0), (4, 5, 0), (5, 6, 90), (6, 7, 90)):
        angle = _line_angle_deg(u[i - 1], u[j - 1])
        deviation = abs(angle - want)
        worst_angle = max(worst_angle, deviation)
        if deviation > angle_tol:
            what = "perpendicular" if want == 90 else "parallel"
            raise NotSsrmsTypeError(
                f"joints {i} and {j} are not {what}: {angle:.4g}° between their axes "
                f"(tolerance {angle_tol:g}°)"
            )
    worst_gap = 0.0
    meets: dict[tuple[int, int], np.ndarray] = {}
    for i, j in ((1, 2), (2, 3), (5, 6), (6, 7)):
        point, gap = _closest_on_first(p[i - 1], u[i - 1], p[j - 1], u[j - 1])
        worst_gap = max(worst_gap, gap)
        if gap > dist_tol:
            raise NotSsrmsTypeError(
                f"the axes of joints {i} and {j} do not intersect: {gap:.4g} m apart "
                f"(tolerance {dist_tol:g} m)"
            )
        meets[(i, j)] = point
    e_b, a2, e_o, a6, e_e = u[0], u[1], u[3], u[5], u[6]
    signs = (1, 1, 1 if u[2] @ e_o > 0 else -1, 1, 1 if u[4] @ e_o > 0 else -1, 1, 1)
    # Points of the closed form (docstring of ik_han.closed_form), idealised onto the axes.
    o1 = meets[(1, 2)]
    o2 = meets[(2, 3)]
    o3 = o2 + float((p[2] - o2) @ e_o) * e_o  # joint 3's own point, on the ideal axis 3
    boom1 = _perpendicular_part(p[3] - o3, e_o)
    o4 = o3 + boom1 + float((p[3] - o3) @ e_o) * e_o
    o5 = meets[(5, 6)]
    boom2 = _perpendicular_part(o5 - o4, e_o)
    for k, boom in ((3, boom1), (4, boom2)):
        length = float(np.linalg.norm(boom))
        if length <= 10.0 * dist_tol:
            raise NotSsrmsTypeError(
                f"the axes of joints {k} and {k + 1} coincide ({length:.3g} m apart): the "
                "elbow needs two booms of non-zero length"
            )
    o6 = meets[(6, 7)]
    tool_world = data.oMf[tool_id]
    o7 = o6 + float((np.array(tool_world.translation) - o6) @ e_e) * e_e
    # Frame 0: y = e_b, x from the frame joint 1 is attached to, origin on axis 1.
    parent = data.oMf[model.frames[model.getFrameId(model.names[1])].parentFrame]
    parent_origin = np.array(parent.translation)
    o0 = o1 + float((parent_origin - o1) @ e_b) * e_b
    x0 = _unit(_perpendicular_part(_free_x(np.array(parent.rotation), e_b), e_b))
    frames = [
        np.column_stack([x0, e_b, np.cross(x0, e_b)]),
        _frame(None, -a2, e_b),
        _frame(None, e_o, a2),
        _frame(boom1, None, e_o),
        _frame(boom2, None, e_o),
        _frame(None, a6, e_o),
        _frame(None, -e_e, a6),
        _frame(_free_x(np.array(tool_world.rotation), e_e), None, e_e),
    ]
    origins = [o0, o1, o2, o3, o4, o5, o6, o7]
    c = {
        "c0": float((o1 - o0) @ e_b),
        "c1": float((o2 - o1) @ a2),
        "c2": float((o3 - o2) @ e_o),
        "c3": float(np.linalg.norm(boom1)),
        "c4": float((o4 - o3) @ e_o),
        "c5": float(np.linalg.norm(boom2)),
        "c6": float((o5 - o4) @ e_o),
        "c7": float((o6 - o5) @ a6),
        "c8": float((o7 - o6) @ e_e),
    }
    a = (0.0, 0.0, 0.0, c["c3"], c["c5"], 0.0, 0.0)
    d = (c["c0"], c["c1"], c["c2"], c["c4"], c["c6"], c["c7"], c["c8"])
    rows = []
    for i in range(7):
        alpha = TABLE1_TWISTS_RAD[i]
        ca, sa = math.cos(alpha), math.sin(alpha)
        rot_x = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        rot_z = rot_x.T @ frames[i].T @ frames[i + 1]
        rows.append(DHRow(a[i], alpha, d[i], math.atan2(rot_z[1, 0], rot_z[0, 0])))
    frame7 = np.eye(4)
    frame7[:3, :3] = frames[7]
    frame7[:3, 3] = origins[7]
    tool = np.linalg.inv(tool_world.homogeneous) @ frame7
    joint4_body = data.oMf[_body_frame_of_joint(model, 4)].rotation
    return SsrmsGeometry(
        table=tuple(rows),
        params_m=c,
        base_rotation=_readonly(frames[0]),
        base_origin_m=_readonly(o0),
        tool=_readonly(_clean(tool)),
        signs=signs,
        elbow_axis_local=_readonly(np.asarray(joint4_body).T @ e_o),
        deviation=(worst_angle, worst_gap),
    )


def _body_frame_of_joint(model: pin.Model, joint_id: int) -> int:
    """The frame :class:`~ssrms_compare.model.robot.Robot` takes for a joint (its child body)."""
    for fid, frame in enumerate(model.frames):
        if frame.parentJoint == joint_id and frame.type == pin.FrameType.BODY:
            return fid
    return model.getFrameId(model.names[joint_id])


def _clean(m: np.ndarray) -> np.ndarray:
    out = np.array(m, dtype=float)
    out[np.abs(out) < 1e-15] = 0.0
    return out


def _readonly(m: np.ndarray) -> np.ndarray:
    out = np.array(m, dtype=float)
    out.setflags(write=False)
    return out
