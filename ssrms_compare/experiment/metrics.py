"""The one measurement of every method's configurations, and the per-method summary.

:class:`StepMeter` measures what a method produced - after the method has run, outside every
clock - with the same functions for every method: the position error (53) and orientation
error (54) of :mod:`ssrms_compare.model.poses`, the minimum clearance of
:class:`ssrms_compare.model.collision.ClearanceQuery`, the Yoshikawa manipulability
``sqrt(det(J J^T))`` of the tool Jacobian, the joint-limit margin, the joint jump
``|q_k - q_{k-1}|`` and the elbow orientation e_o (z of D-H frame 4, SSRMS arm only).

:func:`summarize` turns the per-step columns into one row of ``summary.csv``
(``docs/results_format.md``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from ssrms_compare.model.collision import ClearanceQuery, SphereObstacle
from ssrms_compare.model.poses import orientation_error
from ssrms_compare.model.robot import Robot

__all__ = ["StepMeter", "summarize"]


class StepMeter:
    """Measures configurations of one robot among fixed obstacles.

    Args:
        robot: The robot.
        obstacles: The obstacles of the experiment (empty: no clearance).
    """

    def __init__(self, robot: Robot, obstacles: Iterable[SphereObstacle] = ()) -> None:
        self.robot = robot
        self.obstacles = tuple(obstacles)
        self.clearance = ClearanceQuery(robot, self.obstacles) if self.obstacles else None
        self._data = robot.new_data()
        self._elbow_frame_id = robot.joint_frame_ids[3] if robot.is_ssrms else None
        self._elbow_axis = robot.ssrms.elbow_axis_local if robot.ssrms is not None else None

    def measure(
        self,
        targets: Sequence[pin.SE3],
        qs: np.ndarray,
        q_before: np.ndarray,
        chained: bool = True,
    ) -> dict[str, np.ndarray]:
        """Measure configurations ``qs`` against their targets.

        Args:
            targets: The desired tool poses, N of them.
            qs: The configurations, shape (N, nq) [rad].
            q_before: The configuration before the first row: q0 when tracking, the seed of
                every solve in solve mode [rad].
            chained: Row k's joint jump is ``|q_k - q_{k-1}|`` (tracking); ``False``: it is
                ``|q_k - q_before|`` (solve mode: the distance from the seed).

        Returns:
            Columns: ``pos_err_xyz_m`` (N, 3) (eq. (53), ``p_d - p_e``), ``pos_err_m``,
            ``rot_err_rad`` (full rotation angle), ``min_clearance_m`` (NaN without
            obstacles), ``manipulability``, ``limit_margin_rad``, ``joint_jump_rad`` and
            ``eo`` (N, 3) (NaN on a non-SSRMS robot).
        """
        model, data = self.robot.model, self._data
        tool = self.robot.tool_frame_id
        world_aligned = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        qs = np.asarray(qs, dtype=float)
        n = qs.shape[0]
        pos_err = np.empty((n, 3))
        rot_err = np.empty(n)
        manipulability = np.empty(n)
        clearance = np.full(n, np.nan)
        eo = np.full((n, 3), np.nan)
        for k in range(n):
            q = qs[k]
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            jacobian = pin.getFrameJacobian(model, data, tool, world_aligned)
            manipulability[k] = math.sqrt(max(float(np.linalg.det(jacobian @ jacobian.T)), 0.0))
            actual = data.oMf[tool]
            pos_err[k] = targets[k].translation - actual.translation
            rot_err[k] = orientation_error(targets[k], actual)
            if self._elbow_frame_id is not None:
                eo[k] = data.oMf[self._elbow_frame_id].rotation @ self._elbow_axis
            if self.clearance is not None:
                clearance[k] = self.clearance.min_distance(q)
        q_before = np.asarray(q_before, dtype=float)[None, :]
        previous = np.vstack([q_before, qs[:-1]]) if chained else q_before
        lower, upper = model.lowerPositionLimit, model.upperPositionLimit
        return {
            "pos_err_xyz_m": pos_err,
            "pos_err_m": np.linalg.norm(pos_err, axis=1),
            "rot_err_rad": rot_err,
            "min_clearance_m": clearance,
            "manipulability": manipulability,
            "limit_margin_rad": np.min(np.minimum(qs - lower, upper - qs), axis=1),
            "joint_jump_rad": np.linalg.norm(qs - previous, axis=1),
            "eo": eo,
        }


def _nan_to_none(value: float) -> float | None:
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else value


def solve_success(
    columns: dict[str, np.ndarray], solve_tolerances: tuple[float, float]
) -> np.ndarray:
    """Which solves succeeded: position and rotation within tolerance and q within the limits.

    As in TRAC-IK's benchmark, a solution outside the joint limits is not a success (a method
    that iterates without limits can reach the pose with a joint at 100 rad).

    Args:
        columns: Per-step ``pos_err_m``, ``rot_err_rad`` and ``limit_margin_rad``.
        solve_tolerances: ``(position [m], rotation [rad])``.

    Returns:
        A boolean array, one entry per pose.
    """
    position_tol_m, rotation_tol_rad = solve_tolerances
    return (
        (columns["pos_err_m"] <= position_tol_m)
        & (columns["rot_err_rad"] <= rotation_tol_rad)
        & (columns["limit_margin_rad"] >= 0.0)
    )


def summarize(
    method: str,
    columns: dict[str, np.ndarray],
    solve_tolerances: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """One row of ``summary.csv``.

    Args:
        method: The method name.
        columns: The per-step columns of :meth:`StepMeter.measure` plus ``found``,
            ``step_time_s``, ``iterations`` and the ``extra_<key>`` columns.
        solve_tolerances: ``(position [m], rotation [rad])`` success thresholds in solve mode,
            ``None`` when tracking.

    Returns:
        The row; ``None`` is a missing value (an empty cell).
    """
    pos_mm = columns["pos_err_m"] * 1e3
    rot_deg = np.degrees(columns["rot_err_rad"])
    time_us = columns["step_time_s"] * 1e6
    clearance = columns["min_clearance_m"]
    has_clearance = bool(np.any(np.isfinite(clearance)))
    row: dict[str, Any] = {
        "method": method,
        "n_steps": len(pos_mm),
        "found_rate": float(np.mean(columns["found"])),
        "pos_err_max_mm": float(np.max(pos_mm)),
        "pos_err_mean_mm": float(np.mean(pos_mm)),
        "pos_err_rms_mm": float(np.sqrt(np.mean(pos_mm**2))),
        "rot_err_max_deg": float(np.max(rot_deg)),
        "rot_err_mean_deg": float(np.mean(rot_deg)),
        "step_time_median_us": float(np.median(time_us)),
        "step_time_p95_us": float(np.percentile(time_us, 95)),
        "step_time_max_us": float(np.max(time_us)),
        "collisions": int(np.sum(clearance <= 0.0)) if has_clearance else 0,
        "min_clearance_m": float(np.nanmin(clearance)) if has_clearance else None,
        "max_joint_jump_rad": float(np.max(columns["joint_jump_rad"])),
        "manipulability_min": float(np.min(columns["manipulability"])),
        "limit_margin_min_rad": float(np.min(columns["limit_margin_rad"])),
        "branch_switches": None,
    }
    switches = columns.get("extra_branch_switch")
    if switches is not None:
        row["branch_switches"] = int(np.nansum(np.asarray(switches, dtype=float)))
    if solve_tolerances is not None:
        success = solve_success(columns, solve_tolerances)
        row["success_rate"] = float(np.mean(success))
        row["iterations_median"] = float(np.median(columns["iterations"]))
    return {key: _nan_to_none(value) for key, value in row.items()}
