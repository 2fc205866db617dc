"""Searches over every azimuth and branch: the nearest configuration and reachability.

* :func:`nearest_configuration`: the exact solution within the joint limits nearest a reference
  (how experiments pick their start);
* :func:`unreachable_reason`: why a pose has no solution within the limits (``None``: it has);
* :func:`failure_reason`: the one-line reason of a failed step or search, from its ``info``.

Both searches are one compiled call of :mod:`ssrms_compare.ik_han.solver`. Other parts of the
toolkit ask :mod:`ssrms_compare.ik_han.queries`, which calls this module.
"""

from __future__ import annotations

import math
import weakref

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import MethodNotApplicableError, UnreachableTargetError
from ssrms_compare.ik_han import layout, solver
from ssrms_compare.ik_han.closed_form import STATUS_TEXT, target_circle
from ssrms_compare.ik_han.geometry import KinematicConstants, kinematic_constants, not_ssrms_reason
from ssrms_compare.ik_han.search import FALLBACK_GRID_POINTS
from ssrms_compare.model.poses import check_pose
from ssrms_compare.model.robot import Robot

__all__ = [
    "NEAREST_GRID_POINTS",
    "check_robot",
    "failure_reason",
    "nearest_configuration",
    "unreachable_reason",
]

#: Grid size of :func:`nearest_configuration` per branch.
NEAREST_GRID_POINTS: int = 1440

#: What each candidate status means (the closed form's, then the search's own).
_STATUS_TEXT = {
    **STATUS_TEXT,
    layout.STATUS_JOINT_LIMITS: "a joint outside its limits",
    layout.STATUS_COLLISION: "collision (X2: d <= xi_0)",
}

_SearchConstants = tuple[np.ndarray, KinematicConstants]
_SEARCH_CACHE: weakref.WeakKeyDictionary[Robot, dict[tuple[int, float], _SearchConstants]] = (
    weakref.WeakKeyDictionary()
)


def failure_reason(info: np.ndarray, constants: np.ndarray) -> str:
    """Why a step or search found nothing, from its ``info`` (the ``I_*`` layout).

    Args:
        info: The ``info`` array of the failed step (result, wrist distance, status counts).
        constants: The search's ``constants`` (the ``K_*`` layout; c0..c8 first).
    """
    result = int(info[layout.I_RESULT])
    if result == layout.RESULT_NO_CIRCLE:
        offset_sum = abs(constants[2] + constants[4] + constants[6])
        return (
            f"target out of reach: the wrist point O6 is {info[layout.I_WRIST_DISTANCE]:.6g} m "
            f"from the shoulder point O1, not more than |D| = |c2 + c4 + c6| = {offset_sum:.6g} m, "
            "so no elbow orientation satisfies eq. (31)"
        )
    counts = info[layout.I_COUNTS : layout.I_COUNTS + 8]
    total = int(np.sum(counts))
    parts = [
        f"{int(n)} {_STATUS_TEXT.get(status, f'status {status}')}"
        for status, n in enumerate(counts)
        if n > 0 and status != 0
    ]
    return (
        f"no feasible elbow orientation on any of the 8 branches: of {total} azimuth samples, "
        + ", ".join(parts)
    )


def check_robot(robot: Robot) -> None:
    """Raise :class:`MethodNotApplicableError` unless ``robot`` is SSRMS-type."""
    reason = not_ssrms_reason(robot)
    if reason is not None:
        raise MethodNotApplicableError(reason)


def _search_constants(robot: Robot, grid_points: int, tolerance_rad: float) -> _SearchConstants:
    """Constants of the searches of this module, built once per robot.

    The searches score the joint distance to a reference, not the fitness, so only the link
    parameters and the grid matter (no task is switched on: X2 would need obstacles).
    """
    per_robot = _SEARCH_CACHE.setdefault(robot, {})
    key = (grid_points, tolerance_rad)
    if key not in per_robot:
        kinematics = kinematic_constants(robot)
        constants = layout.solver_constants(
            kinematics.c, grid_points=grid_points, refine_tolerance_rad=tolerance_rad
        )
        per_robot[key] = (constants, kinematics)
    return per_robot[key]


def nearest_configuration(robot: Robot, target: pin.SE3, q_ref: np.ndarray) -> np.ndarray:
    """The exact IK solution within the joint limits nearest to ``q_ref``.

    Searches every azimuth and all 8 branches (a grid of :data:`NEAREST_GRID_POINTS` azimuths
    per branch, refined by golden section) for the smallest Euclidean distance
    ``|q - q_ref|``, each angle taken in its representation nearest ``q_ref`` within limits.
    Experiments can pick their start this way (``start.q_ref``); the paper's cases start at
    theta_ini itself (``start.q0``), which is x_ini to 0.9 mm in the paper frame.

    Args:
        robot: The SSRMS-type robot.
        target: Tool pose.
        q_ref: Reference configuration [rad].

    Returns:
        The configuration [rad], exact to rounding.

    Raises:
        UnreachableTargetError: no solution (the message says why).
        MethodNotApplicableError: the robot is not SSRMS-type.
        InvalidInputError: a non-finite target or q_ref.
    """
    check_robot(robot)
    check_pose(target)
    q_ref = np.array(robot.check_q(q_ref, "q_ref"), dtype=float)  # writable, contiguous
    constants, k = _search_constants(robot, NEAREST_GRID_POINTS, 1e-12)
    out_q = np.empty(7)
    counts = np.zeros(8)
    H = k.to_frame0(target.homogeneous)
    cost = solver.nearest_solution(
        H, q_ref, constants, k.fixed, k.offsets, k.lower, k.upper, out_q, counts
    )
    if not math.isfinite(cost) or cost < 0.0:
        raise UnreachableTargetError(unreachable_reason(robot, target) or "no solution found")
    return out_q


def unreachable_reason(robot: Robot, target: pin.SE3) -> str | None:
    """Why ``target`` has no IK solution within the limits, or ``None`` when it has one.

    A target is unreachable when its wrist point is too close to the shoulder (no circle of
    elbow orientations, eq. 31) or when no azimuth on any branch is feasible (sampled on a grid
    of :data:`~ssrms_compare.ik_han.search.FALLBACK_GRID_POINTS` azimuths per branch, then
    golden section between the samples on how far the elbow triangle is from closing, since
    near the boundary the feasible arc is narrower than the grid step). The steps of ik-han
    and ik-han-grid and :func:`nearest_configuration` run the same scan when their own grids
    find nothing, so they find a solution within the limits exactly when this says ``None``.

    Raises:
        MethodNotApplicableError: the robot is not SSRMS-type.
        InvalidInputError: a non-finite target.
    """
    check_robot(robot)
    check_pose(target)
    constants, k = _search_constants(robot, FALLBACK_GRID_POINTS, 1e-9)
    counts = np.zeros(8)
    H = k.to_frame0(target.homogeneous)
    has_circle = solver.feasibility_scan(H, constants, k.fixed, k.offsets, k.lower, k.upper, counts)
    info = np.full(layout.INFO_COUNT, np.nan)
    if not has_circle:
        circle = np.empty(6)
        target_circle(H, constants[:9], circle)
        info[layout.I_RESULT] = layout.RESULT_NO_CIRCLE
        info[layout.I_WRIST_DISTANCE] = circle[5]
        return failure_reason(info, constants)
    if counts[0] > 0:
        return None
    info[layout.I_RESULT] = layout.RESULT_NO_FEASIBLE
    info[layout.I_COUNTS : layout.I_COUNTS + 8] = counts
    return failure_reason(info, constants)
