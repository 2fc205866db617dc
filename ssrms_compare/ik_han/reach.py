"""How far a robot reaches: a cheap bound for every arm, and the reachability of waypoints.

:func:`reach_bound_m` is the sum of the lengths of the links from the first joint to the tool
(the translations of the model's joint placements after the first joint, and the tool frame's
placement): no point the tool can reach is farther than this from the first joint's origin,
whatever the joint angles. It is exact only for a stretched arm, and cheap.

:func:`unreachable_waypoint` is the check of ``experiment.check_reachability`` (on by
default): the closed form of :func:`ssrms_compare.ik_han.queries.unreachable_reason` on the
SSRMS arm (within the joint limits), the reach bound elsewhere (a necessary condition only).

:data:`FAR_POSE_FACTOR`: a target farther than ``FAR_POSE_FACTOR * reach_bound_m(robot)`` from
the first joint is not a pose anyone means; every method refuses it
(:class:`~ssrms_compare.errors.InvalidInputError`, see :mod:`ssrms_compare.methods.base`).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pinocchio as pin

from ssrms_compare.model.robot import Robot

__all__ = [
    "FAR_POSE_FACTOR",
    "REACH_TOLERANCE_M",
    "base_origin_m",
    "explain_unreachable",
    "far_pose_reason",
    "reach_bound_m",
    "unreachable_waypoint",
]

#: A target farther than this many times the reach bound is refused by every method.
FAR_POSE_FACTOR = 1e3
#: The reach bound is widened by this before a waypoint is called out of reach [m].
REACH_TOLERANCE_M = 1e-6


@lru_cache(maxsize=16)
def _reach(model_id: int, robot: Robot) -> tuple[float, tuple[float, float, float]]:
    del model_id  # The cache key: one entry per model.
    model = robot.model
    length = 0.0
    placements = model.jointPlacements  # a copy of the whole list on every access: take one
    for joint in range(2, model.njoints):
        length += float(np.linalg.norm(placements[joint].translation))
    frame = model.frames[robot.tool_frame_id]
    # The tool frame's placement is relative to its parent joint.
    length += float(np.linalg.norm(frame.placement.translation))
    # The first joint's origin at q = 0 is its placement in the world: joint 1 hangs from the
    # universe, and a revolute or prismatic joint at 0 moves nothing (FK of the neutral
    # configuration gives these numbers bit for bit, tested). No pinocchio.Data: one holds
    # n x n x n tensors, seconds to build for the complexity study's long chains.
    if model.parents[1] != 0:
        raise ValueError(f"the first joint of {robot.name!r} does not hang from the universe")
    base = placements[1].translation
    return length, (float(base[0]), float(base[1]), float(base[2]))


def reach_bound_m(robot: Robot) -> float:
    """An upper bound of the distance from the first joint to the tool [m]."""
    return _reach(id(robot.model), robot)[0]


def base_origin_m(robot: Robot) -> tuple[float, float, float]:
    """The first joint's origin at the neutral configuration, world frame [m]."""
    return _reach(id(robot.model), robot)[1]


def _distance_from_base(robot: Robot, position: np.ndarray) -> float:
    base = _reach(id(robot.model), robot)[1]
    # math.hypot does not overflow for large finite coordinates.
    return math.hypot(*(float(position[i]) - base[i] for i in range(3)))


def far_pose_reason(robot: Robot, target: pin.SE3) -> str | None:
    """Why ``target`` is absurdly far (beyond ``FAR_POSE_FACTOR`` reaches), or ``None``."""
    position = target.translation
    if not all(math.isfinite(float(v)) for v in position):
        return None  # check_pose names the non-finite entry
    distance = _distance_from_base(robot, position)
    limit = FAR_POSE_FACTOR * reach_bound_m(robot)
    if distance > limit:
        return (
            f"target position {position.tolist()} is {distance:.3g} m from the base of "
            f"{robot.name!r}, more than {FAR_POSE_FACTOR:g} times its reach "
            f"({reach_bound_m(robot):.4g} m)"
        )
    return None


def explain_unreachable(robot: Robot, target: pin.SE3, detail: str | None = None) -> str:
    """Why a target has no solution, in the user's terms first (the reach), internals after.

    Args:
        robot: The arm.
        target: The pose that was not reached.
        detail: The method's own reason (e.g. IK-HAN's azimuth samples), printed after.
    """
    distance = _distance_from_base(robot, target.translation)
    bound = reach_bound_m(robot)
    if distance > bound + REACH_TOLERANCE_M:
        text = (
            f"beyond the arm's reach of {bound:.4g} m: the target is {distance:.4g} m from the "
            "first joint (the reach is the sum of the link lengths)"
        )
    else:
        text = (
            f"within the arm's reach of {bound:.4g} m ({distance:.4g} m from the first joint), "
            "but no joint angles within the limits put the tool at this pose"
        )
    return f"{text}; details: {detail}" if detail else text


def unreachable_waypoint(robot: Robot, target: pin.SE3) -> str | None:
    """Why ``target`` cannot be reached (``None``: it may be): closed form or reach bound."""
    distance = _distance_from_base(robot, target.translation)
    bound = reach_bound_m(robot)
    if distance > bound + REACH_TOLERANCE_M:
        return explain_unreachable(robot, target)
    if robot.is_ssrms:
        from ssrms_compare.ik_han.queries import unreachable_reason

        reason = unreachable_reason(robot, target)
        return None if reason is None else explain_unreachable(robot, target, reason)
    return None
