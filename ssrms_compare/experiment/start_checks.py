"""Warnings (not errors) about the start of a tracking run, recorded in the manifest.

* the start configuration inside an obstacle (negative clearance at t = 0);
* a first waypoint farther from the start pose than the joint velocity limits can move the
  tool in the time to it: a lower bound, so the warning is certain when given. Each joint
  moves the tool at most ``v_max_i * L`` (``L``, :func:`~ssrms_compare.ik_han.reach.reach_bound_m`,
  bounds the distance from any joint to the tool) and turns it at most ``v_max_i``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ssrms_compare.ik_han.reach import reach_bound_m
from ssrms_compare.model.collision import ClearanceQuery, SphereObstacle
from ssrms_compare.model.poses import orientation_error
from ssrms_compare.model.robot import Robot

__all__ = ["start_warnings"]


def start_warnings(
    robot: Robot,
    q_start: np.ndarray,
    start_pose: pin.SE3,
    first_target: pin.SE3,
    first_time_s: float,
    obstacles: Sequence[SphereObstacle],
) -> list[str]:
    """The warnings about a tracking run's start (empty when there is nothing to say).

    Args:
        robot: The robot.
        q_start: q0 [rad].
        start_pose: FK of q0.
        first_target: The first waypoint.
        first_time_s: Time from the start to the first waypoint [s].
        obstacles: The run's obstacles.
    """
    warnings = []
    if obstacles:
        clearance = ClearanceQuery(robot, obstacles)(np.asarray(q_start, dtype=float))
        closest = clearance.closest
        if closest is not None and closest.distance_m < 0.0:
            warnings.append(
                f"the start configuration q0 is inside obstacle {closest.obstacle!r} (link "
                f"{closest.link}, clearance {closest.distance_m * 1e3:.0f} mm at t = 0)"
            )
    limits = np.asarray(robot.velocity_limit_rad_s, dtype=float)
    if first_time_s > 0 and limits.size and np.all(np.isfinite(limits)) and np.all(limits > 0):
        distance_m = float(np.linalg.norm(first_target.translation - start_pose.translation))
        angle_rad = float(orientation_error(first_target, start_pose))
        max_speed_m_s = float(limits.sum()) * reach_bound_m(robot)
        max_turn_rad_s = float(limits.sum())
        needs = []
        if distance_m > max_speed_m_s * first_time_s:
            needs.append(f"{distance_m / first_time_s:.3g} m/s (at most {max_speed_m_s:.3g})")
        if angle_rad > max_turn_rad_s * first_time_s:
            needs.append(
                f"{math.degrees(angle_rad) / first_time_s:.3g} deg/s "
                f"(at most {math.degrees(max_turn_rad_s):.3g})"
            )
        if needs:
            warnings.append(
                f"the first waypoint is {distance_m:.3g} m and {math.degrees(angle_rad):.3g} deg "
                f"from the start pose, {first_time_s:.3g} s after it: the tool would need "
                f"{' and '.join(needs)}, more than the joint velocity limits allow (a tracking "
                f"method must jump)"
            )
    return warnings
