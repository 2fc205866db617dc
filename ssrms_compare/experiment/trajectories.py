"""Desired tool trajectories: lines with slerp, holds, the circle of eq. (55), random poses.

Segments laid end to end in time (:class:`LineSegment`, :class:`HoldSegment`,
:class:`CircleSegment`) are sampled every ``dt`` by :func:`sample_trajectory`: waypoint k is
the pose at ``t_k = k dt`` (k = 1..N; the start pose at t = 0 is not a waypoint).
:func:`waypoint_count` is the one check of a time step. Readings of eq. (55): docs/experiments.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.model.robot import Robot
from ssrms_compare.model.values import ValueCheckError, positive

__all__ = [
    "CircleSegment",
    "HoldSegment",
    "LineSegment",
    "Segment",
    "Waypoints",
    "base_axis",
    "interpolate_pose",
    "normal_orientation",
    "random_configurations",
    "sample_trajectory",
    "waypoint_count",
]

#: Largest position jump [m] and rotation jump [rad] allowed where two segments meet.
JUNCTION_TOLERANCE: float = 1e-6


def interpolate_pose(start: pin.SE3, end: pin.SE3, fraction: float) -> pin.SE3:
    """Position linear, orientation by slerp (shortest arc), at ``fraction`` in [0, 1].

    Args:
        start: Pose at fraction 0.
        end: Pose at fraction 1.
        fraction: Where between them [-].
    """
    s = min(1.0, max(0.0, float(fraction)))
    q_start = pin.Quaternion(start.rotation)
    q_end = pin.Quaternion(end.rotation)
    rotation = q_start.slerp(s, q_end).normalized().toRotationMatrix()
    return pin.SE3(rotation, (1.0 - s) * start.translation + s * end.translation)


def normal_orientation(
    normal: Sequence[float], base_axis_in_world: Sequence[float] | np.ndarray
) -> np.ndarray:
    """The paper's target orientation from a normal: columns ``[x, y, z]`` with ``z = n``.

    ``x = (e_b x n) / |e_b x n|``, ``y = n x x``, ``z = n`` (``n`` normalised).

    Args:
        normal: The target normal ``n`` in the world (normalised here).
        base_axis_in_world: The base axis ``e_b`` in the world.

    Returns:
        A 3x3 rotation matrix (``rotation_tool_to_world``).

    Raises:
        InvalidInputError: a zero normal, or a normal parallel to the base axis.
    """
    n = np.asarray(normal, dtype=float)
    e_b = np.asarray(base_axis_in_world, dtype=float)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0.0:
        raise InvalidInputError(f"normal must be 3 finite numbers, not all 0, got {n.tolist()}")
    n = n / np.linalg.norm(n)
    x = np.cross(e_b, n)
    if np.linalg.norm(x) < 1e-9:
        raise InvalidInputError(
            f"normal {n.tolist()} is parallel to the base axis {e_b.tolist()}: e_b x n = 0"
        )
    x /= np.linalg.norm(x)
    y = np.cross(n, x)
    return np.column_stack([x, y, n])


def base_axis(robot: Robot) -> np.ndarray:
    """e_b: the axis of joint 1 in the world (z of frame 1; it does not depend on q)."""
    return robot.joint_frames(np.zeros(robot.nq))[0].rotation[:, 2].copy()


@dataclass(frozen=True)
class LineSegment:
    """Straight line to ``to`` (position linear in time, orientation by slerp).

    Attributes:
        end_s: Time of arrival [s] (absolute).
        to: Pose at arrival; ``None`` to end where the next segment (a circle) starts.
    """

    end_s: float
    to: pin.SE3 | None = None

    kind = "line"


@dataclass(frozen=True)
class HoldSegment:
    """Keep the last pose until ``end_s`` [s]."""

    end_s: float

    kind = "hold"


@dataclass(frozen=True)
class CircleSegment:
    """``p(tau) = center + cos_axis cos(w tau) + sin_axis sin(w tau)`` at a fixed orientation.

    Attributes:
        end_s: Time the segment ends [s] (absolute).
        center_m: Centre c [m].
        cos_axis_m: a [m] (the circle starts at ``c + a``).
        sin_axis_m: b [m].
        angular_rate_rad_s: w [rad/s] (the paper's f_omega).
        rotation: Orientation of the tool (3x3); ``None`` keeps the orientation the segment
            starts with.
    """

    end_s: float
    center_m: tuple[float, float, float]
    cos_axis_m: tuple[float, float, float]
    sin_axis_m: tuple[float, float, float]
    angular_rate_rad_s: float
    rotation: np.ndarray | None = None

    kind = "circle"

    def position(self, tau_s: float) -> np.ndarray:
        """Position [m] at ``tau_s`` [s] after the segment started."""
        phase = self.angular_rate_rad_s * tau_s
        return (
            np.asarray(self.center_m)
            + np.asarray(self.cos_axis_m) * math.cos(phase)
            + np.asarray(self.sin_axis_m) * math.sin(phase)
        )

    def start_pose(self, previous_rotation: np.ndarray) -> pin.SE3:
        """The pose at ``tau = 0``."""
        rotation = previous_rotation if self.rotation is None else self.rotation
        return pin.SE3(np.array(rotation), self.position(0.0))


Segment = LineSegment | HoldSegment | CircleSegment


@dataclass(frozen=True)
class Waypoints:
    """Sampled desired tool poses.

    Attributes:
        times_s: Time of every waypoint [s], shape (N,).
        poses: The desired poses (``transform_tool_to_world``), N of them.
        segment_index: Index of the segment every waypoint belongs to, shape (N,).
    """

    times_s: np.ndarray
    poses: tuple[pin.SE3, ...]
    segment_index: np.ndarray

    def __len__(self) -> int:
        return len(self.poses)

    def homogeneous(self) -> np.ndarray:
        """Every pose as a 4x4 matrix, shape (N, 4, 4)."""
        return np.array([pose.homogeneous for pose in self.poses])


def _junction_gap(a: pin.SE3, b: pin.SE3) -> tuple[float, float]:
    gap_m = float(np.linalg.norm(a.translation - b.translation))
    gap_rad = float(np.linalg.norm(pin.log3(a.rotation.T @ b.rotation)))
    return gap_m, gap_rad


def waypoint_count(duration_s: float, dt_s: float) -> int:
    """The number of waypoints ``duration_s / dt_s``, which must be a whole number >= 1.

    The one check of a time step (configs and :func:`sample_trajectory`).

    Raises:
        InvalidInputError: ``dt_s`` not a finite number > 0, or ``duration_s`` not a multiple
            of it (to 1e-9 relative).
    """
    try:
        dt_s = positive(dt_s)
    except ValueCheckError:
        raise InvalidInputError(f"dt_s must be a finite number > 0 [s], got {dt_s!r}") from None
    count = round(duration_s / dt_s)
    if count < 1 or abs(count * dt_s - duration_s) > 1e-9 * max(1.0, duration_s):
        raise InvalidInputError(
            f"the last end_s ({duration_s} s) must be a multiple of dt_s ({dt_s} s)"
        )
    return count


def sample_trajectory(
    segments: Sequence[Segment], start: pin.SE3, dt_s: float, name: str = "trajectory"
) -> Waypoints:
    """Sample segments laid end to end every ``dt_s``.

    Args:
        segments: The segments, in time order.
        start: The pose at ``t = 0`` [SE3].
        dt_s: Time step [s]; the last ``end_s`` must be a multiple of it.
        name: What to call the trajectory in error messages (``segments[2]``...).

    Returns:
        Waypoints at ``t_k = k dt_s``, ``k = 1..N``.

    Raises:
        InvalidInputError: no segment, times not increasing, a duration that is not a multiple
            of ``dt_s``, a line without ``to`` not followed by a circle, or a jump where two
            segments meet.
    """
    if not segments:
        raise InvalidInputError(f"{name}: no segment")
    starts_s: list[float] = []
    previous_end = 0.0
    for index, segment in enumerate(segments):
        if not (math.isfinite(segment.end_s) and segment.end_s > previous_end):
            raise InvalidInputError(
                f"{name}: segments[{index}].end_s must be > {previous_end} [s] "
                f"(segments are laid end to end), got {segment.end_s!r}"
            )
        starts_s.append(previous_end)
        previous_end = segment.end_s
    duration_s = segments[-1].end_s
    try:
        count = waypoint_count(duration_s, dt_s)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{name}: {exc}") from None

    # The pose every segment starts and ends with.
    start_poses: list[pin.SE3] = []
    end_poses: list[pin.SE3] = []
    current = start
    for index, segment in enumerate(segments):
        if isinstance(segment, CircleSegment):
            circle_start = segment.start_pose(current.rotation)
            gap_m, gap_rad = _junction_gap(current, circle_start)
            if gap_m > JUNCTION_TOLERANCE or gap_rad > JUNCTION_TOLERANCE:
                raise InvalidInputError(
                    f"{name}: segments[{index}] (circle) starts {gap_m:.6g} m and "
                    f"{gap_rad:.6g} rad away from where the previous segment ends; end the "
                    f"previous line where the circle starts (omit its 'to')"
                )
            start_poses.append(circle_start)
            tau_end = segment.end_s - starts_s[index]
            current = pin.SE3(circle_start.rotation, segment.position(tau_end))
        elif isinstance(segment, LineSegment):
            start_poses.append(current)
            if segment.to is not None:
                current = segment.to
            else:
                following = segments[index + 1] if index + 1 < len(segments) else None
                if not isinstance(following, CircleSegment):
                    raise InvalidInputError(
                        f"{name}: segments[{index}] (line) has no 'to'; that is only allowed "
                        f"when the next segment is a circle (the line then ends at its start)"
                    )
                current = following.start_pose(current.rotation)
        elif isinstance(segment, HoldSegment):
            start_poses.append(current)
        else:
            raise InvalidInputError(f"{name}: segments[{index}] is not a segment: {segment!r}")
        end_poses.append(current)

    times = np.arange(1, count + 1, dtype=float) * dt_s
    ends = np.array([segment.end_s for segment in segments])
    # A waypoint at exactly the end of a segment belongs to that segment.
    which = np.minimum(np.searchsorted(ends + 1e-9, times, side="left"), len(segments) - 1)
    poses: list[pin.SE3] = []
    for t, index in zip(times, which, strict=True):
        segment = segments[index]
        t0, t1 = starts_s[index], segment.end_s
        if isinstance(segment, LineSegment):
            poses.append(
                interpolate_pose(start_poses[index], end_poses[index], (t - t0) / (t1 - t0))
            )
        elif isinstance(segment, HoldSegment):
            poses.append(pin.SE3(start_poses[index]))
        else:
            poses.append(pin.SE3(start_poses[index].rotation, segment.position(t - t0)))
    return Waypoints(times_s=times, poses=tuple(poses), segment_index=which.astype(int))


def random_configurations(
    robot: Robot, count: int, rng: np.random.Generator, margin_rad: float = 0.0
) -> np.ndarray:
    """``count`` configurations uniform within the joint limits (shrunk by ``margin_rad``).

    Their forward kinematics are reachable poses by construction (the TRAC-IK benchmark
    style). Self-collisions are not excluded: the arm model has none.

    Returns:
        Shape (count, nq) [rad].
    """
    if count < 1:
        raise InvalidInputError(f"count must be >= 1, got {count}")
    lower = robot.lower_rad + margin_rad
    upper = robot.upper_rad - margin_rad
    if np.any(lower >= upper):
        raise InvalidInputError(f"margin_rad {margin_rad} leaves no range within the limits")
    return rng.uniform(lower, upper, size=(count, robot.nq))
