"""What the runner and other methods may ask of the SSRMS geometry, in closed form.

The answers come from the all-branch closed form of IK-HAN (the joint angles of eqs. 18-28 on the
circle of elbow orientations of eqs. 29-38, compiled in :mod:`ssrms_compare.ik_han`), but
callers ask this module, never a method's internals:

* :func:`all_branch_solutions`: the exact solutions of the 8 branches at one elbow orientation;
* :func:`nearest_configuration`: the exact solution within the limits nearest a reference;
* :func:`unreachable_reason`: why a pose has no solution within the limits (``None``: it has);
* :func:`branch_of`: the branch 0..7 of a configuration;
* :func:`elbow_circle`: the circle of elbow orientations of a target.

The implementations are :mod:`ssrms_compare.ik_han.geometry` (one pose, one elbow orientation)
and :mod:`ssrms_compare.ik_han.analytic` (searches over every azimuth and branch). They are
imported on first call, so importing this module does not load numba (a command that never
asks the geometry starts without it); the kernels compile, or load from the cache, then.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ssrms_compare.model.robot import Robot

if TYPE_CHECKING:
    from ssrms_compare.ik_han.geometry import ElbowCircle

__all__ = [
    "all_branch_solutions",
    "branch_of",
    "elbow_circle",
    "nearest_configuration",
    "unreachable_reason",
]


def all_branch_solutions(
    robot: Robot, target: pin.SE3, e_o: np.ndarray
) -> list[tuple[np.ndarray | None, int]]:
    """The closed-form solution of each of the 8 branches at elbow orientation ``e_o``.

    The angles are in (-pi, pi], without joint limits.

    Args:
        robot: The SSRMS-type robot.
        target: Tool pose in the world.
        e_o: Unit elbow orientation (the common axis of joints 3-5), on the target's circle.

    Returns:
        For each branch in order, ``(q, status)``: ``q`` [rad] or ``None`` with a status code
        (:data:`ssrms_compare.ik_han.closed_form.STATUS_TEXT` says what it means).
    """
    from ssrms_compare.ik_han import geometry

    return geometry.solve_all_branches(robot, target, e_o)


def nearest_configuration(robot: Robot, target: pin.SE3, q_ref: np.ndarray) -> np.ndarray:
    """The exact IK solution within the joint limits nearest to ``q_ref`` [rad].

    Args:
        robot: The SSRMS-type robot.
        target: Tool pose in the world.
        q_ref: Reference configuration [rad].

    Raises:
        UnreachableTargetError: no solution (the message says why).
        MethodNotApplicableError: the robot is not SSRMS-type.
    """
    from ssrms_compare.ik_han import analytic

    return analytic.nearest_configuration(robot, target, q_ref)


def unreachable_reason(robot: Robot, target: pin.SE3) -> str | None:
    """Why ``target`` has no IK solution within the limits, or ``None`` when it has one.

    Raises:
        MethodNotApplicableError: the robot is not SSRMS-type.
    """
    from ssrms_compare.ik_han import analytic

    return analytic.unreachable_reason(robot, target)


def branch_of(robot: Robot, q: np.ndarray) -> int:
    """The branch 0..7 of configuration ``q`` [rad] (a singular sign counts as +1)."""
    from ssrms_compare.ik_han import geometry

    return geometry.branch_of(robot, q)


def elbow_circle(robot: Robot, target: pin.SE3) -> ElbowCircle | None:
    """The elbow-orientation circle of ``target``, or ``None`` when it has none."""
    from ssrms_compare.ik_han import geometry

    return geometry.elbow_circle(robot, target)
