"""Experiment configurations: TOML files read with tomllib, validated into frozen dataclasses.

:func:`load_config` reads one file and checks everything that can be checked without running:
TOML syntax, every key (an unknown key is an error, so a typo never passes silently), every
type and range, method names against the registry and method options against each method's
``Options`` (:func:`ssrms_compare.methods.base.build_options`). Every error is one
:class:`~ssrms_compare.errors.ConfigError` line naming the file, the key and the value::

    experiments/x.toml: key 'trajectory.dt_s' must be a number > 0 [s], got -0.1

What needs the robot (the start configuration, reachability of the waypoints) is checked by
the runner before it writes anything (:func:`ssrms_compare.experiment.runner.plan_experiment`).

The schema (every table and key) is documented in ``docs/experiments.md``. Poses are the
paper's ``[x, y, z, eta0, etax, etay, etaz]`` (scalar-first quaternion); because the paper
prints its quaternions to 4 digits, a quaternion within 1e-3 of unit norm is accepted and
normalised (:data:`ssrms_compare.model.poses.ROUNDED_QUATERNION_TOLERANCE`), and the resolved
(normalised) value is what the run manifest records. The same holds for a circle's normal.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ssrms_compare.errors import ConfigError, SsrmsCompareError
from ssrms_compare.experiment.trajectories import (
    CircleSegment,
    HoldSegment,
    LineSegment,
    Segment,
    normal_orientation,
)
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.dh import BOOM_RADIUS_M
from ssrms_compare.model.paper import THETA_INI
from ssrms_compare.model.poses import ROUNDED_QUATERNION_TOLERANCE, pose_from_paper

__all__ = [
    "PAPER_THETA_INI",
    "ROBOTS",
    "CircleConfig",
    "ExperimentConfig",
    "HoldConfig",
    "LineConfig",
    "PosesConfig",
    "SafetyConfig",
    "StartConfig",
    "TrajectoryConfig",
    "config_to_dict",
    "load_config",
    "parse_config",
]

#: The paper's theta_ini (Section V) [rad]: the reference of the start configuration of the
#: paper cases and the seed of the random-poses benchmark (the home q = 0 is singular).
PAPER_THETA_INI: tuple[float, ...] = THETA_INI

#: Robots a config can name, with their number of joints.
ROBOTS: dict[str, int] = {"ssrms": 7, "panda": 7}


# ---------------------------------------------------------------------- the dataclasses
@dataclass(frozen=True)
class StartConfig:
    """Where a tracking experiment starts (``[start]``).

    Attributes:
        pose: The start pose ``[x, y, z, eta0, etax, etay, etaz]`` (quaternion normalised);
            ``None`` when the start is ``q0`` alone (the pose is then FK(q0)).
        q_ref: Reference configuration [rad]: without ``q0`` the start is the IK-HAN solution
            of ``pose`` nearest to it (``nearest_configuration``).
        q0: Explicit start configuration [rad]; overrides the nearest solution.
        wrap_to_pi: Move every joint of the nearest solution by a multiple of 2 pi into
            (-pi, pi] (same pose, farthest from the +-270 deg limits); see docs/experiments.md.
    """

    pose: tuple[float, ...] | None = None
    q_ref: tuple[float, ...] | None = None
    q0: tuple[float, ...] | None = None
    wrap_to_pi: bool = True


@dataclass(frozen=True)
class LineConfig:
    """``kind = "line"``: to ``to`` at ``end_s`` (``to = None``: to the next circle's start)."""

    end_s: float
    to: tuple[float, ...] | None = None
    kind: Literal["line"] = "line"

    def build(self, base_axis: np.ndarray) -> Segment:
        """The trajectory segment (``base_axis`` is unused by a line)."""
        del base_axis  # Unused: a line has no normal.
        to = None if self.to is None else pose_from_paper(self.to, "to", normalize=True)
        return LineSegment(self.end_s, to)


@dataclass(frozen=True)
class HoldConfig:
    """``kind = "hold"``: keep the last pose until ``end_s``."""

    end_s: float
    kind: Literal["hold"] = "hold"

    def build(self, base_axis: np.ndarray) -> Segment:
        """The trajectory segment."""
        del base_axis  # Unused: a hold has no normal.
        return HoldSegment(self.end_s)


@dataclass(frozen=True)
class CircleConfig:
    """``kind = "circle"``: ``p = center + cos_axis cos(w tau) + sin_axis sin(w tau)``.

    Attributes:
        end_s: End time [s].
        center_m: Centre [m].
        cos_axis_m: Vector multiplying cos [m].
        sin_axis_m: Vector multiplying sin [m].
        angular_rate_rad_s: w [rad/s].
        normal: Orientation from a normal (z = n, x = e_b x n normalised, y = n x x).
        orientation: Orientation as a quaternion ``[w, x, y, z]``.
            Neither: keep the orientation the circle starts with.
    """

    end_s: float
    center_m: tuple[float, float, float]
    cos_axis_m: tuple[float, float, float]
    sin_axis_m: tuple[float, float, float]
    angular_rate_rad_s: float
    normal: tuple[float, float, float] | None = None
    orientation: tuple[float, float, float, float] | None = None
    kind: Literal["circle"] = "circle"

    def build(self, base_axis: np.ndarray) -> Segment:
        """The trajectory segment; ``base_axis`` is e_b for an orientation from ``normal``."""
        rotation = None
        if self.normal is not None:
            rotation = normal_orientation(self.normal, base_axis)
        elif self.orientation is not None:
            rotation = pose_from_paper((0.0, 0.0, 0.0, *self.orientation), normalize=True).rotation
        return CircleSegment(
            self.end_s,
            self.center_m,
            self.cos_axis_m,
            self.sin_axis_m,
            self.angular_rate_rad_s,
            rotation,
        )


SegmentConfig = LineConfig | HoldConfig | CircleConfig


@dataclass(frozen=True)
class TrajectoryConfig:
    """``[trajectory]``: the time step and the segments laid end to end.

    Attributes:
        dt_s: Time between waypoints [s] (the ``dt`` every method's ``step`` gets).
        segments: The segments in time order.
    """

    dt_s: float
    segments: tuple[SegmentConfig, ...]

    @property
    def duration_s(self) -> float:
        """End of the last segment [s]."""
        return self.segments[-1].end_s

    @property
    def n_steps(self) -> int:
        """Number of waypoints."""
        return round(self.duration_s / self.dt_s)


@dataclass(frozen=True)
class PosesConfig:
    """``[poses]`` of a solve-mode benchmark: reachable poses from random configurations.

    Attributes:
        count: Number of poses.
        q_seed: The seed configuration every method starts every solve from [rad].
        position_tolerance_m: Success threshold on the position error [m].
        rotation_tolerance_rad: Success threshold on the orientation error [rad].
        margin_rad: The random configurations are drawn within the limits shrunk by this [rad].
    """

    count: int
    q_seed: tuple[float, ...]
    position_tolerance_m: float = 1e-6
    rotation_tolerance_rad: float = 1e-6
    margin_rad: float = 0.0


@dataclass(frozen=True)
class SafetyConfig:
    """``[safety]``: the paper's collision distance xi_0 and safety margin xi.

    Attributes:
        collision_distance_m: xi_0 [m]; the paper's a_4 / 2 = c4 / 2 = 0.11325 m, the radius
            of the link capsules, so a clearance of 0 from the coal query is ``d_i = xi_0``.
        safety_margin_m: xi [m]: where a method's avoidance term becomes active.
    """

    collision_distance_m: float = BOOM_RADIUS_M
    safety_margin_m: float = 0.05


@dataclass(frozen=True)
class ExperimentConfig:
    """One experiment, validated.

    Attributes:
        name: Experiment name (the file stem unless ``experiment.name`` is given).
        description: One line saying what it reproduces.
        robot: ``ssrms`` or ``panda``.
        mode: ``track`` (one ``step`` per waypoint) or ``solve`` (one ``solve`` per pose).
        methods: ``"all"`` (every registered method that applies) or the names to run.
        seed: Seed of the random poses and of every method with a ``seed`` option.
        check_reachability: Check every waypoint with IK-HAN's ``unreachable_reason``.
        start: ``[start]`` (track mode).
        trajectory: ``[trajectory]`` (track mode).
        poses: ``[poses]`` (solve mode).
        obstacles: ``[[obstacles]]``.
        safety: ``[safety]``.
        method_options: ``[options.<method>]`` tables, as given (validated).
        path: The file it was read from (``None`` when built in code).
    """

    name: str
    description: str = ""
    robot: Literal["ssrms", "panda"] = "ssrms"
    mode: Literal["track", "solve"] = "track"
    methods: Literal["all"] | tuple[str, ...] = "all"
    seed: int = 0
    check_reachability: bool = False
    start: StartConfig | None = None
    trajectory: TrajectoryConfig | None = None
    poses: PosesConfig | None = None
    obstacles: tuple[SphereObstacle, ...] = ()
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    method_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    path: str | None = None

    def options_for(self, method: str) -> dict[str, Any]:
        """The options the config gives ``method`` (a copy; empty when none)."""
        return dict(self.method_options.get(method, {}))

    @property
    def where(self) -> str:
        """How error messages name the config (its path, or ``<name>``)."""
        return self.path if self.path is not None else f"<config {self.name}>"

    def replace(self, **changes: Any) -> ExperimentConfig:
        """A copy with some fields changed (``seed=``, ``methods=``...)."""
        return dataclasses.replace(self, **changes)


# ---------------------------------------------------------------------- reading
_MISSING = object()


class _Table:
    """One TOML table being read: typed getters that name file and key, unknown-key check."""

    def __init__(self, where: str, data: Any, key: str) -> None:
        self.where = where
        self.key = key
        if not isinstance(data, dict):
            raise self.error(f"must be a table, got {_shown(data)}", key)
        self.data = data
        self.used: set[str] = set()

    def path(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def error(self, problem: str, key: str | None = None) -> ConfigError:
        return ConfigError(f"{self.where}: key '{key if key is not None else self.key}' {problem}")

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is _MISSING:
                others = [key for key in self.data if key not in self.used]
                close = difflib.get_close_matches(name, others, n=1, cutoff=0.5)
                hint = f" (found unknown key '{self.path(close[0])}': a typo?)" if close else ""
                raise self.error(f"is missing{hint}", self.path(name))
            return default
        return self.data[name]

    def get(self, name: str, check: Callable[[Any], Any], what: str, default: Any = _MISSING):
        """The value of ``name`` checked by ``check``; ``default`` when absent."""
        if name not in self.data and default is not _MISSING:
            self.used.add(name)
            return default
        value = self.raw(name)
        try:
            return check(value)
        except (TypeError, ValueError, SsrmsCompareError) as exc:
            detail = f" ({exc})" if str(exc) else ""
            raise self.error(
                f"must be {what}, got {_shown(value)}{detail}", self.path(name)
            ) from None

    def table(self, name: str, default: dict[str, Any] | None = None) -> _Table:
        """The sub-table ``name``; ``default`` (a table) when absent, else an error."""
        value = self.raw(name, _MISSING if default is None else default)
        return _Table(self.where, value, self.path(name))

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            valid = ", ".join(sorted(self.used)) or "none"
            where = f"[{self.key}]" if self.key else "the top level"
            raise ConfigError(
                f"{self.where}: unknown key '{self.path(unknown[0])}' "
                f"(valid keys in {where}: {valid})"
            )


def _shown(value: Any) -> str:
    """A value as TOML writes it (``true``, ``"fast"``, ``[0.3, 1.0]``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_shown(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise TypeError("")
    return float(value)


def _positive(value: Any) -> float:
    number = _number(value)
    if number <= 0:
        raise ValueError("")
    return number


def _non_negative(value: Any) -> float:
    number = _number(value)
    if number < 0:
        raise ValueError("")
    return number


def _integer(minimum: int) -> Callable[[Any], int]:
    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise TypeError("")
        return value

    return check


def _boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise TypeError("")
    return value


def _string(value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError("")
    return value


def _choice(*options: str) -> Callable[[Any], str]:
    def check(value: Any) -> str:
        if value not in options:
            raise ValueError("")
        return value

    return check


def _vector(length: int) -> Callable[[Any], tuple[float, ...]]:
    def check(value: Any) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != length:
            raise TypeError("")
        return tuple(_number(v) for v in value)

    return check


def _pose(value: Any) -> tuple[float, ...]:
    numbers = _vector(7)(value)
    return tuple(float(v) for v in pose_to_paper_normalised(numbers))


def pose_to_paper_normalised(pose: tuple[float, ...]) -> np.ndarray:
    """A printed pose with its quaternion normalised (sign kept as given)."""
    pose_from_paper(pose, normalize=True)  # raises on a norm off 1 by more than 1e-3
    arr = np.array(pose, dtype=float)
    arr[3:] /= np.linalg.norm(arr[3:])
    return arr


def _unit_vector(value: Any) -> tuple[float, float, float]:
    numbers = np.array(_vector(3)(value))
    norm = float(np.linalg.norm(numbers))
    if abs(norm - 1.0) > ROUNDED_QUATERNION_TOLERANCE:
        raise ValueError(f"norm {norm:.9g}, tolerance {ROUNDED_QUATERNION_TOLERANCE:g}")
    return tuple(float(v) for v in numbers / norm)


def _quaternion(value: Any) -> tuple[float, float, float, float]:
    numbers = _vector(4)(value)
    pose = pose_to_paper_normalised((0.0, 0.0, 0.0, *numbers))
    return tuple(float(v) for v in pose[3:])


_POSE = "a pose [x, y, z, eta0, etax, etay, etaz] with a quaternion of norm 1 (to 1e-3)"


def _read_start(table: _Table, n_joints: int) -> StartConfig:
    joints = f"a list of {n_joints} numbers [rad]"
    start = StartConfig(
        pose=table.get("pose", _pose, _POSE, None),
        q_ref=table.get("q_ref", _vector(n_joints), joints, None),
        q0=table.get("q0", _vector(n_joints), joints, None),
        wrap_to_pi=table.get("wrap_to_pi", _boolean, "true or false", True),
    )
    table.finish()
    if start.q0 is None and start.pose is None:
        raise table.error("needs 'q0', or 'pose' and 'q_ref' (start at the nearest solution)")
    if start.q0 is None and start.q_ref is None:
        raise table.error(
            "has 'pose' but neither 'q0' nor 'q_ref': give 'q_ref' to start at the IK-HAN "
            "solution nearest to it, or an explicit 'q0'",
            table.path("q_ref"),
        )
    return start


def _read_segment(table: _Table) -> SegmentConfig:
    kind = table.get("kind", _choice("line", "hold", "circle"), "one of line, hold, circle")
    end_s = table.get("end_s", _positive, "a number > 0 [s]")
    segment: SegmentConfig
    if kind == "line":
        segment = LineConfig(end_s=end_s, to=table.get("to", _pose, _POSE, None))
    elif kind == "hold":
        segment = HoldConfig(end_s=end_s)
    else:
        vector = "a list of 3 numbers [m]"
        segment = CircleConfig(
            end_s=end_s,
            center_m=table.get("center_m", _vector(3), vector),
            cos_axis_m=table.get("cos_axis_m", _vector(3), vector),
            sin_axis_m=table.get("sin_axis_m", _vector(3), vector),
            angular_rate_rad_s=table.get("angular_rate_rad_s", _number, "a number [rad/s]"),
            normal=table.get("normal", _unit_vector, "a unit vector (to 1e-3)", None),
            orientation=table.get(
                "orientation", _quaternion, "a quaternion [w, x, y, z] of norm 1 (to 1e-3)", None
            ),
        )
        if segment.normal is not None and segment.orientation is not None:
            raise table.error("has both 'normal' and 'orientation': give one")
    table.finish()
    return segment


def _read_trajectory(table: _Table) -> TrajectoryConfig:
    dt_s = table.get("dt_s", _positive, "a number > 0 [s]")
    raw = table.raw("segments")
    if not isinstance(raw, list) or not raw:
        raise table.error(
            f"must be a non-empty array of tables ([[trajectory.segments]]), got {_shown(raw)}",
            table.path("segments"),
        )
    segments = []
    previous_end = 0.0
    for index, item in enumerate(raw):
        segment = _read_segment(_Table(table.where, item, f"{table.path('segments')}[{index}]"))
        if segment.end_s <= previous_end:
            raise ConfigError(
                f"{table.where}: key '{table.path('segments')}[{index}].end_s' must be later "
                f"than the previous segment's end ({previous_end} s), got {_shown(segment.end_s)}"
            )
        previous_end = segment.end_s
        segments.append(segment)
    table.finish()
    trajectory = TrajectoryConfig(dt_s=dt_s, segments=tuple(segments))
    count = trajectory.duration_s / dt_s
    if abs(count - round(count)) > 1e-9 * max(1.0, count):
        raise ConfigError(
            f"{table.where}: key '{table.path('segments')}[{len(segments) - 1}].end_s' must be "
            f"a multiple of dt_s = {dt_s} s, got {_shown(trajectory.duration_s)}"
        )
    for index, segment in enumerate(segments):
        if isinstance(segment, LineConfig) and segment.to is None:
            following = segments[index + 1] if index + 1 < len(segments) else None
            if not isinstance(following, CircleConfig):
                raise ConfigError(
                    f"{table.where}: key '{table.path('segments')}[{index}].to' is missing "
                    f"(a line may omit it only when a circle follows: it then ends at the "
                    f"circle's start)"
                )
    return trajectory


def _read_poses(table: _Table, n_joints: int) -> PosesConfig:
    poses = PosesConfig(
        count=table.get("count", _integer(1), "an integer >= 1"),
        q_seed=table.get("q_seed", _vector(n_joints), f"a list of {n_joints} numbers [rad]"),
        position_tolerance_m=table.get("position_tolerance_m", _positive, "a number > 0 [m]", 1e-6),
        rotation_tolerance_rad=table.get(
            "rotation_tolerance_rad", _positive, "a number > 0 [rad]", 1e-6
        ),
        margin_rad=table.get("margin_rad", _non_negative, "a number >= 0 [rad]", 0.0),
    )
    table.finish()
    return poses


def _read_obstacles(root: _Table) -> tuple[SphereObstacle, ...]:
    raw = root.raw("obstacles", [])
    if not isinstance(raw, list):
        raise root.error(
            f"must be an array of tables ([[obstacles]]), got {_shown(raw)}", "obstacles"
        )
    obstacles = []
    for index, item in enumerate(raw):
        table = _Table(root.where, item, f"obstacles[{index}]")
        name = table.get("name", _string, "a string", f"obstacle{index + 1}")
        center = table.get("center_m", _vector(3), "a list of 3 numbers [m]")
        radius = table.get("radius_m", _non_negative, "a number >= 0 [m]")
        table.finish()
        obstacles.append(SphereObstacle(center, radius, name))
    names = [ob.name for ob in obstacles]
    for index, name in enumerate(names):
        if name in names[:index]:
            raise ConfigError(
                f"{root.where}: key 'obstacles[{index}].name' must be unique, got {_shown(name)}"
            )
    return tuple(obstacles)


def _read_methods(table: _Table) -> Literal["all"] | tuple[str, ...]:
    from ssrms_compare.methods import get_method_class

    value = table.raw("methods", "all")
    if value == "all":
        return "all"
    if not isinstance(value, list) or not value or not all(isinstance(name, str) for name in value):
        raise table.error(
            f'must be "all" or a non-empty list of method names, got {_shown(value)}',
            table.path("methods"),
        )
    for name in value:
        try:
            get_method_class(name)
        except SsrmsCompareError as exc:
            raise ConfigError(f"{table.where}: key '{table.path('methods')}': {exc}") from None
    if len(set(value)) != len(value):
        raise table.error(f"lists a method twice: {value!r}", table.path("methods"))
    return tuple(value)


def _read_method_options(root: _Table) -> dict[str, dict[str, Any]]:
    from ssrms_compare.methods import get_method_class
    from ssrms_compare.methods.base import build_options

    table = root.table("options", {})
    result: dict[str, dict[str, Any]] = {}
    for name in table.data:
        options = table.raw(name)
        key = table.path(name)
        if not isinstance(options, dict):
            raise table.error(f"must be a table of options, got {_shown(options)}", key)
        try:
            cls = get_method_class(name)
        except SsrmsCompareError as exc:
            raise ConfigError(f"{table.where}: key '{key}': {exc}") from None
        try:
            build_options(cls.Options, options, name)
        except SsrmsCompareError as exc:
            raise ConfigError(f"{table.where}: key '{key}': {exc}") from None
        result[name] = dict(options)
    return result


def parse_config(data: dict[str, Any], where: str, stem: str = "experiment") -> ExperimentConfig:
    """Validate an experiment config given as the dict of its TOML (sweeps edit that dict).

    Args:
        data: The parsed TOML.
        where: What to name in error messages (the file).
        stem: The default experiment name (the file's stem).

    Returns:
        The validated config.

    Raises:
        ConfigError: as :func:`load_config`.
    """
    root = _Table(where, data, "")
    experiment = root.table("experiment")
    robot = experiment.get("robot", _choice(*ROBOTS), f"one of {', '.join(ROBOTS)}", "ssrms")
    n_joints = ROBOTS[robot]
    mode = experiment.get("mode", _choice("track", "solve"), "one of track, solve", "track")
    config_fields: dict[str, Any] = {
        "name": experiment.get("name", _string, "a string", stem),
        "description": experiment.get("description", _string, "a string", ""),
        "robot": robot,
        "mode": mode,
        "methods": _read_methods(experiment),
        "seed": experiment.get("seed", _integer(0), "an integer >= 0", 0),
        "check_reachability": experiment.get(
            "check_reachability", _boolean, "true or false", False
        ),
    }
    experiment.finish()
    if config_fields["check_reachability"] and robot != "ssrms":
        raise experiment.error(
            "must be false for robot "
            f"{robot!r}: the reachability check is IK-HAN's (SSRMS arm only), got true",
            experiment.path("check_reachability"),
        )

    for name, wanted in (("start", "track"), ("trajectory", "track"), ("poses", "solve")):
        if root.has(name) and mode != wanted:
            raise ConfigError(
                f"{where}: key '{name}' is not used in {mode} mode (it belongs to {wanted} mode)"
            )
    if mode == "track":
        config_fields["start"] = _read_start(root.table("start"), n_joints)
        config_fields["trajectory"] = _read_trajectory(root.table("trajectory"))
    else:
        config_fields["poses"] = _read_poses(root.table("poses"), n_joints)

    config_fields["obstacles"] = _read_obstacles(root)
    safety = root.table("safety", {})
    config_fields["safety"] = SafetyConfig(
        collision_distance_m=safety.get(
            "collision_distance_m", _non_negative, "a number >= 0 [m]", BOOM_RADIUS_M
        ),
        safety_margin_m=safety.get("safety_margin_m", _non_negative, "a number >= 0 [m]", 0.05),
    )
    safety.finish()
    config_fields["method_options"] = _read_method_options(root)
    root.finish()
    return ExperimentConfig(path=where, **config_fields)


def load_config(path: str | Path) -> ExperimentConfig:
    """Read and validate an experiment config (TOML).

    Args:
        path: The ``.toml`` file.

    Returns:
        The validated config.

    Raises:
        ConfigError: a missing or unreadable file, malformed TOML, an unknown key, a value of
            the wrong type or out of range, an unknown method or a bad method option; the
            message is one line naming the file, the key and the value.
    """
    file = Path(path)
    where = str(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{where}: config file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: cannot read the config file: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: malformed TOML: {exc}") from None
    return parse_config(data, where, file.stem)


# ---------------------------------------------------------------------- writing
def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def config_to_dict(config: ExperimentConfig) -> dict[str, Any]:
    """The resolved config as plain JSON-ready data (the ``config`` of ``manifest.json``)."""
    data = _plain(config)
    data.pop("path", None)
    return data
