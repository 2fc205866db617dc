"""The compiled fast path of the result contract of :mod:`ssrms_compare.methods._guard`.

Two predicates, each the arithmetic of the Python checks it stands for (no ``fastmath``):

* :func:`target_ok`: the pose is finite, its rotation orthonormal (the Gram and handedness
  tests of :func:`ssrms_compare.model.poses.check_pose`) and it is not absurdly far from the
  base (:func:`ssrms_compare.ik_han.reach.far_pose_reason`);
* :func:`target_and_q_ok`: :func:`target_ok` of the pose and :func:`all_finite` of the seed
  (a solve's two input checks in one call);
* :func:`result_code`: the joints are finite, within their limits, and the tool pose at them
  is within the found tolerances of the target;
* :func:`chain_result_code`: the same, with the tool pose computed here from the joints for a
  serial chain of single-axis revolute joints (:func:`chain_pose`, Pinocchio's composition
  ``oMi = oMi_parent * jointPlacement * R_axis(q_i)`` then the tool frame's placement), so
  the check costs one call and no Pinocchio pass.

They only ever say "certainly fine": any other answer, and every answer near a threshold,
sends the caller to the Python checks, which decide and word the message. So the fast path
cannot change a decision, only skip work when the decision is clear.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

__all__ = [
    "JUDGE_LIMITS",
    "JUDGE_NONFINITE",
    "JUDGE_OK",
    "RESULT_FAR",
    "RESULT_LIMITS",
    "RESULT_NONFINITE",
    "RESULT_OK",
    "all_finite",
    "chain_judge",
    "chain_pose",
    "chain_result_code",
    "pose_errors",
    "result_code",
    "target_and_q_ok",
    "target_ok",
]

RESULT_OK = 0
RESULT_NONFINITE = 1
RESULT_LIMITS = 2
#: Missing the target by more than the tolerances, or within the margin of one.
RESULT_FAR = 3

_njit: Any = numba.njit  # ``_nrt`` is a private keyword its type stubs do not list
#: Compiled, cached on disk (one file: numba's own invalidation is exact), without numba's
#: runtime (the functions only read the arrays they are given).
_compiled = _njit(cache=True, _nrt=False)

#: A decision closer than this to a threshold is left to the Python checks [relative].
_MARGIN = 1e-9


@_compiled
def all_finite(values: np.ndarray) -> bool:
    """Whether every entry of the 1-D array is finite."""
    for i in range(values.shape[0]):  # noqa: SIM110 - numba compiles the loop, not all()
        if not math.isfinite(values[i]):
            return False
    return True


@_compiled
def target_ok(homogeneous: np.ndarray, base: np.ndarray, far_limit_m: float) -> bool:
    """Whether the 4x4 pose passes ``check_target`` for certain.

    Args:
        homogeneous: The target as a 4x4 homogeneous matrix.
        base: The first joint's origin [m].
        far_limit_m: ``FAR_POSE_FACTOR * reach_bound_m`` [m].
    """
    h = homogeneous
    for i in range(3):
        for j in range(4):
            if not math.isfinite(h[i, j]):
                return False
    for i in range(3):
        for j in range(3):
            if abs(h[i, j]) > 1.0 + 1e-6:
                return False
    dx = h[0, 3] - base[0]
    dy = h[1, 3] - base[1]
    dz = h[2, 3] - base[2]
    if math.sqrt(dx * dx + dy * dy + dz * dz) > far_limit_m * (1.0 - _MARGIN):
        return False
    # Columns c0, c1, c2 of the rotation, the dot products of check_pose in its order.
    g00 = h[0, 0] * h[0, 0] + h[1, 0] * h[1, 0] + h[2, 0] * h[2, 0]
    g11 = h[0, 1] * h[0, 1] + h[1, 1] * h[1, 1] + h[2, 1] * h[2, 1]
    g22 = h[0, 2] * h[0, 2] + h[1, 2] * h[1, 2] + h[2, 2] * h[2, 2]
    g01 = h[0, 0] * h[0, 1] + h[1, 0] * h[1, 1] + h[2, 0] * h[2, 1]
    g02 = h[0, 0] * h[0, 2] + h[1, 0] * h[1, 2] + h[2, 0] * h[2, 2]
    g12 = h[0, 1] * h[0, 2] + h[1, 1] * h[1, 2] + h[2, 1] * h[2, 2]
    gram = max(abs(g00 - 1.0), abs(g11 - 1.0), abs(g22 - 1.0), abs(g01), abs(g02), abs(g12))
    if gram > 1e-6 * (1.0 - _MARGIN):
        return False
    cross0 = h[1, 0] * h[2, 1] - h[2, 0] * h[1, 1]
    cross1 = h[2, 0] * h[0, 1] - h[0, 0] * h[2, 1]
    cross2 = h[0, 0] * h[1, 1] - h[1, 0] * h[0, 1]
    return cross0 * h[0, 2] + cross1 * h[1, 2] + cross2 * h[2, 2] > 0.0


@_compiled
def target_and_q_ok(
    homogeneous: np.ndarray, base: np.ndarray, far_limit_m: float, q: np.ndarray
) -> bool:
    """:func:`target_ok` of the 4x4 pose and :func:`all_finite` of the joints ``q``."""
    return target_ok(homogeneous, base, far_limit_m) and all_finite(q)


@_compiled
def result_code(q: np.ndarray, bounds: np.ndarray, reached: np.ndarray, target: np.ndarray) -> int:
    """:data:`RESULT_OK` when a found result certainly keeps the contract, else why not.

    Args:
        q: The joints [rad].
        bounds: (3, n): the lower limits minus the limit tolerance, the upper limits plus it
            [rad], and in its last row the found position tolerance [m] and rotation
            tolerance [rad] (first two entries).
        reached: 4x4 tool pose at ``q``.
        target: 4x4 target pose.
    """
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return RESULT_NONFINITE
    for i in range(q.shape[0]):
        if not (q[i] >= bounds[0, i] and q[i] <= bounds[1, i]):
            return RESULT_LIMITS
    position_tolerance_m = bounds[2, 0]
    rotation_tolerance_rad = bounds[2, 1]
    dx = target[0, 3] - reached[0, 3]
    dy = target[1, 3] - reached[1, 3]
    dz = target[2, 3] - reached[2, 3]
    if math.sqrt(dx * dx + dy * dy + dz * dz) > position_tolerance_m * (1.0 - _MARGIN):
        return RESULT_FAR
    # trace(R_target R_reached^T) = sum_ij Rt_ij Rr_ij; angle = 2 atan2(|v|, |w|) of the
    # quaternion, |v| = sqrt(3 - trace) / 2 and |w| = sqrt(1 + trace) / 2.
    trace = 0.0
    for i in range(3):
        for j in range(3):
            trace += target[i, j] * reached[i, j]
    angle = 2.0 * math.atan2(math.sqrt(max(3.0 - trace, 0.0)), math.sqrt(max(1.0 + trace, 0.0)))
    if not angle < rotation_tolerance_rad - 1e-6:
        return RESULT_FAR
    return RESULT_OK


@_compiled
def chain_pose(q: np.ndarray, placements: np.ndarray, axes: np.ndarray, pose: np.ndarray) -> None:
    """The tool pose of a serial chain of revolute joints at ``q``, into ``pose`` (4x4).

    Args:
        q: The joints [rad]; joint ``i`` (of ``axes.shape[0]``) turns by ``q[i]``.
        placements: (k + 1, 4, 4): each joint's placement in its parent's frame (Pinocchio's
            ``jointPlacements``), then the tool frame's placement in the last joint's frame.
        axes: (k,): each joint's axis, 0, 1 or 2 (x, y, z).
        pose: Out: the 4x4 tool pose in the world frame.
    """
    for i in range(4):
        for j in range(4):
            pose[i, j] = 1.0 if i == j else 0.0
    count = axes.shape[0]
    for k in range(count + 1):
        m = placements[k]
        # pose = pose * m (rotation, then translation p + R t).
        for i in range(3):
            r0 = pose[i, 0]
            r1 = pose[i, 1]
            r2 = pose[i, 2]
            pose[i, 3] += r0 * m[0, 3] + r1 * m[1, 3] + r2 * m[2, 3]
            pose[i, 0] = r0 * m[0, 0] + r1 * m[1, 0] + r2 * m[2, 0]
            pose[i, 1] = r0 * m[0, 1] + r1 * m[1, 1] + r2 * m[2, 1]
            pose[i, 2] = r0 * m[0, 2] + r1 * m[1, 2] + r2 * m[2, 2]
        if k == count:
            break
        # pose = pose * R_axis(q[k]): the two columns other than the axis turn.
        c = math.cos(q[k])
        s = math.sin(q[k])
        a = (axes[k] + 1) % 3
        b = (axes[k] + 2) % 3
        for i in range(3):
            ca = pose[i, a]
            cb = pose[i, b]
            pose[i, a] = c * ca + s * cb
            pose[i, b] = c * cb - s * ca


@_compiled
def chain_result_code(
    q: np.ndarray,
    bounds: np.ndarray,
    placements: np.ndarray,
    axes: np.ndarray,
    pose: np.ndarray,
    target: np.ndarray,
) -> int:
    """:func:`result_code` with the tool pose from :func:`chain_pose` (written to ``pose``).

    ``q`` must have ``bounds.shape[1]`` entries; another length is :data:`RESULT_NONFINITE`
    (the caller's Python checks then word it).
    """
    if q.shape[0] != bounds.shape[1]:
        return RESULT_NONFINITE
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return RESULT_NONFINITE
    chain_pose(q, placements, axes, pose)
    return result_code(q, bounds, pose, target)


#: :func:`chain_judge`: finite and within the limits (the errors are in ``out``).
JUDGE_OK = 0
#: :func:`chain_judge`: a joint is not finite, or ``q`` has another length (no errors).
JUDGE_NONFINITE = 1
#: :func:`chain_judge`: finite, a joint outside its limits (the errors are in ``out``).
JUDGE_LIMITS = 2


@_compiled
def pose_errors(reached: np.ndarray, target: np.ndarray, out: np.ndarray) -> None:
    """The position error [m] and rotation angle [rad] of ``reached`` from ``target`` (4x4).

    The measures of :func:`ssrms_compare.model.poses.orientation_error` and of numpy's norm,
    with the same operations in another order (equal to rounding, not bit for bit): the
    angle is ``2 atan2(|v|, |w|)`` of the quaternion of ``R_target R_reached^T``, that
    quaternion by Eigen's conversion (Pinocchio's ``Quaternion(R)``), which keeps the small
    angles a trace formula loses.

    Args:
        reached: The 4x4 pose reached.
        target: The 4x4 target pose.
        out: Out: ``[position error, rotation angle]``.
    """
    dx = target[0, 3] - reached[0, 3]
    dy = target[1, 3] - reached[1, 3]
    dz = target[2, 3] - reached[2, 3]
    out[0] = math.sqrt(dx * dx + dy * dy + dz * dz)
    # m = R_target R_reached^T, entry by entry
    m00 = target[0, 0] * reached[0, 0] + target[0, 1] * reached[0, 1] + target[0, 2] * reached[0, 2]
    m01 = target[0, 0] * reached[1, 0] + target[0, 1] * reached[1, 1] + target[0, 2] * reached[1, 2]
    m02 = target[0, 0] * reached[2, 0] + target[0, 1] * reached[2, 1] + target[0, 2] * reached[2, 2]
    m10 = target[1, 0] * reached[0, 0] + target[1, 1] * reached[0, 1] + target[1, 2] * reached[0, 2]
    m11 = target[1, 0] * reached[1, 0] + target[1, 1] * reached[1, 1] + target[1, 2] * reached[1, 2]
    m12 = target[1, 0] * reached[2, 0] + target[1, 1] * reached[2, 1] + target[1, 2] * reached[2, 2]
    m20 = target[2, 0] * reached[0, 0] + target[2, 1] * reached[0, 1] + target[2, 2] * reached[0, 2]
    m21 = target[2, 0] * reached[1, 0] + target[2, 1] * reached[1, 1] + target[2, 2] * reached[1, 2]
    m22 = target[2, 0] * reached[2, 0] + target[2, 1] * reached[2, 1] + target[2, 2] * reached[2, 2]
    # Eigen's quaternion of a rotation matrix (the largest of w, x, y, z first)
    trace = m00 + m11 + m22
    if trace > 0.0:
        t = math.sqrt(trace + 1.0)
        w = 0.5 * t
        t = 0.5 / t
        x = (m21 - m12) * t
        y = (m02 - m20) * t
        z = (m10 - m01) * t
    elif m11 > m00 and m22 <= m11:
        t = math.sqrt(m11 - m22 - m00 + 1.0)
        y = 0.5 * t
        t = 0.5 / t
        w = (m02 - m20) * t
        z = (m21 + m12) * t
        x = (m01 + m10) * t
    elif m22 > max(m00, m11):
        t = math.sqrt(m22 - m00 - m11 + 1.0)
        z = 0.5 * t
        t = 0.5 / t
        w = (m10 - m01) * t
        x = (m02 + m20) * t
        y = (m12 + m21) * t
    else:
        t = math.sqrt(m00 - m11 - m22 + 1.0)
        x = 0.5 * t
        t = 0.5 / t
        w = (m21 - m12) * t
        y = (m10 + m01) * t
        z = (m20 + m02) * t
    out[1] = 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


@_compiled
def chain_judge(
    q: np.ndarray,
    limits: np.ndarray,
    placements: np.ndarray,
    axes: np.ndarray,
    target: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """A peer's answer measured in one call: :data:`JUDGE_OK`, ``_NONFINITE`` or ``_LIMITS``.

    The tool pose by :func:`chain_pose`, the errors by :func:`pose_errors` and the limits
    compared as they are (no tolerance). Unlike the guard's predicates this one decides: the
    caller compares the errors to its tolerances. (Few arguments: each costs the call.)

    Args:
        q: The joints [rad] (``limits.shape[1]`` of them, else :data:`JUDGE_NONFINITE`).
        limits: (2, n): the lower and the upper joint limits [rad].
        placements: As :func:`chain_pose`.
        axes: As :func:`chain_pose`.
        target: The 4x4 target pose.
        scratch: (5, 4), out: the tool pose at ``q`` in rows 0-3, then the position error
            [m] and the rotation angle [rad] in ``scratch[4, 0]`` and ``scratch[4, 1]``.
    """
    if q.shape[0] != limits.shape[1]:
        return JUDGE_NONFINITE
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return JUDGE_NONFINITE
    pose = scratch[:4]
    chain_pose(q, placements, axes, pose)
    pose_errors(pose, target, scratch[4])
    for i in range(q.shape[0]):
        if not (q[i] >= limits[0, i] and q[i] <= limits[1, i]):
            return JUDGE_LIMITS
    return JUDGE_OK
