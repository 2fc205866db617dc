"""The one iterate-to-tolerance loop of the position-level ``solve`` of jpi, ik-clo, qp and pink.

Every iteration evaluates the tool pose at ``q``, stops when the pose error meets the options'
tolerances (:func:`within_tolerance`: position [m] and rotation angle [rad], eqs. (53)-(54),
strictly below) or the budget ``max_iterations`` is spent, and otherwise asks the method for
the next ``q``. A method supplies two callables:

* ``evaluate(q) -> (tool_pose, context)``: the kinematics at ``q`` (``context`` is whatever the
  update needs: the Jacobian, collision rows, the time the iteration started...);
* ``advance(q, tool_pose, context) -> q_next | str``: the next configuration, or a string
  saying why the loop must stop (a QP not solved).

``iterations`` counts the updates made (0: the seed already met the tolerances).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import numpy as np
import pinocchio as pin

from ssrms_compare.methods._differential import pose_error_norms

__all__ = [
    "Iterated",
    "SolveOptions",
    "iterate_to_tolerance",
    "within_tolerance",
]

Context = TypeVar("Context")


class SolveOptions(Protocol):
    """The ``solve`` fields shared by the options of ``jpi``, ``qp``, ``ik-clo`` and ``pink``."""

    @property
    def position_tolerance_m(self) -> float:
        """``solve`` stops when the position error is below this [m]..."""

    @property
    def orientation_tolerance_rad(self) -> float:
        """... and the rotation angle below this [rad]."""

    @property
    def max_iterations(self) -> int:
        """The iteration budget."""


def within_tolerance(
    position_error_m: float, orientation_error_rad: float, options: SolveOptions
) -> bool:
    """Whether a pose error meets the ``solve`` tolerances of ``options`` (strictly below)."""
    return (
        position_error_m < options.position_tolerance_m
        and orientation_error_rad < options.orientation_tolerance_rad
    )


@dataclass(frozen=True)
class Iterated:
    """Where the loop ended.

    Attributes:
        q: The last configuration [rad] (the one whose errors are below).
        converged: Whether its pose error met the tolerances.
        iterations: Updates made.
        position_error_m: Position error at ``q`` [m].
        orientation_error_rad: Rotation angle at ``q`` [rad].
        failure: Why ``advance`` stopped the loop, or ``None``.
    """

    q: np.ndarray
    converged: bool
    iterations: int
    position_error_m: float
    orientation_error_rad: float
    failure: str | None = None

    def error_extras(self) -> dict[str, Any]:
        """``position_error_m`` and ``orientation_error_rad`` as ``StepResult.extras``."""
        return {
            "position_error_m": self.position_error_m,
            "orientation_error_rad": self.orientation_error_rad,
        }


def iterate_to_tolerance(
    target: pin.SE3,
    q_seed: np.ndarray,
    options: SolveOptions,
    evaluate: Callable[[np.ndarray], tuple[pin.SE3, Context]],
    advance: Callable[[np.ndarray, pin.SE3, Context], np.ndarray | str],
) -> Iterated:
    """Iterate from ``q_seed`` [rad] until ``target`` is met or ``max_iterations`` are spent.

    Args:
        target: The desired tool pose.
        q_seed: The start [rad].
        options: Tolerances and budget.
        evaluate: ``q -> (tool_pose, context)``.
        advance: ``(q, tool_pose, context) -> next q``, or a reason to stop.
    """
    q = q_seed
    position_error = orientation_error = math.inf
    converged = False
    failure: str | None = None
    iteration = 0
    for iteration in range(options.max_iterations + 1):
        tool_pose, context = evaluate(q)
        position_error, orientation_error = pose_error_norms(tool_pose, target)
        converged = within_tolerance(position_error, orientation_error, options)
        if converged or iteration == options.max_iterations:
            break
        step = advance(q, tool_pose, context)
        if isinstance(step, str):
            failure = step
            break
        q = step
    return Iterated(
        q=q,
        converged=bool(converged),
        iterations=iteration,
        position_error_m=position_error,
        orientation_error_rad=orientation_error,
        failure=failure,
    )
