"""Reading experiment configs: TOML files read with tomllib, validated into the schema.

:func:`load_config` reads one file and checks everything that can be checked without running:
TOML syntax, every key (an unknown key is an error, so a typo never passes silently), every
type and range (the checks of :mod:`ssrms_compare.model.values`), method names against
the registry and method options built into each method's ``Options`` (the one check of an
option, :mod:`ssrms_compare.model.options`). Every error is one
:class:`~ssrms_compare.errors.ConfigError` line naming the file, the key and the value::

    experiments/x.toml: key 'trajectory.dt_s' must be a number > 0 [s], got -0.1

What needs the robot (the start configuration, reachability of the waypoints) is checked by
:func:`ssrms_compare.experiment.plan.plan_experiment` before anything is written.

Because the paper prints its quaternions to 4 digits, a quaternion within 1e-3 of unit norm is
accepted and normalised (:data:`ssrms_compare.model.poses.ROUNDED_QUATERNION_TOLERANCE`), and
the resolved (normalised) value is what the run manifest records. The same holds for a
circle's normal.
"""

from __future__ import annotations

import difflib
import os
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ssrms_compare.errors import ConfigError, InvalidInputError, SsrmsCompareError
from ssrms_compare.experiment.robot_table import parse_robot_table
from ssrms_compare.experiment.schema import (
    ROBOTS,
    CircleConfig,
    ExperimentConfig,
    HoldConfig,
    LineConfig,
    OptionsTable,
    PosesConfig,
    SafetyConfig,
    SegmentConfig,
    StartConfig,
    TrajectoryConfig,
)
from ssrms_compare.experiment.sizes import (
    MAX_ANGLE_RAD,
    MAX_LENGTH_M,
    MAX_RATE_RAD_S,
    MAX_TIME_S,
    check_count,
)
from ssrms_compare.experiment.trajectories import waypoint_count
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.dh import BOOM_RADIUS_M
from ssrms_compare.model.poses import ROUNDED_QUATERNION_TOLERANCE, pose_from_paper
from ssrms_compare.model.values import (
    at_most,
    boolean,
    choice,
    integer,
    non_negative,
    number,
    positive,
    shown,
    string,
    vector,
)

__all__ = ["load_config", "parse_config", "read_toml"]


# ---------------------------------------------------------------------- reading
_MISSING = object()


class _Table:
    """One TOML table being read: typed getters that name file and key, unknown-key check."""

    def __init__(self, where: str, data: Any, key: str) -> None:
        self.where = where
        self.key = key
        if not isinstance(data, dict):
            raise self.error(f"must be a table, got {shown(data)}", key)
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
                f"must be {what}, got {shown(value)}{detail}", self.path(name)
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


def _pose(value: Any) -> tuple[float, ...]:
    numbers = vector(7)(value)
    if any(abs(v) > MAX_LENGTH_M for v in numbers[:3]):
        raise ValueError(f"position magnitude above {MAX_LENGTH_M:g} m")
    return tuple(float(v) for v in pose_to_paper_normalised(numbers))


def pose_to_paper_normalised(pose: tuple[float, ...]) -> np.ndarray:
    """A printed pose with its quaternion normalised (sign kept as given)."""
    pose_from_paper(pose, normalize=True)  # raises on a norm off 1 by more than 1e-3
    arr = np.array(pose, dtype=float)
    arr[3:] /= np.linalg.norm(arr[3:])
    return arr


def _unit_vector(value: Any) -> tuple[float, ...]:
    numbers = np.array(vector(3)(value))
    norm = float(np.linalg.norm(numbers))
    if abs(norm - 1.0) > ROUNDED_QUATERNION_TOLERANCE:
        raise ValueError(f"norm {norm:.9g}, tolerance {ROUNDED_QUATERNION_TOLERANCE:g}")
    return tuple(float(v) for v in numbers / norm)


def _quaternion(value: Any) -> tuple[float, ...]:
    numbers = vector(4)(value)
    pose = pose_to_paper_normalised((0.0, 0.0, 0.0, *numbers))
    return tuple(float(v) for v in pose[3:])


_POSE = "a pose [x, y, z, eta0, etax, etay, etaz] with a quaternion of norm 1 (to 1e-3)"
_LENGTHS3 = at_most(vector(3), MAX_LENGTH_M)
_LENGTH = at_most(non_negative, MAX_LENGTH_M)


def _angles(n_joints: int):
    return at_most(vector(n_joints), MAX_ANGLE_RAD)


def _read_start(table: _Table, n_joints: int) -> StartConfig:
    joints = f"a list of {n_joints} numbers [rad]"
    start = StartConfig(
        pose=table.get("pose", _pose, _POSE, None),
        q_ref=table.get("q_ref", _angles(n_joints), joints, None),
        q0=table.get("q0", _angles(n_joints), joints, None),
        wrap_to_pi=table.get("wrap_to_pi", boolean, "true or false", True),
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
    kind = table.get("kind", choice("line", "hold", "circle"), "one of line, hold, circle")
    end_s = table.get("end_s", at_most(positive, MAX_TIME_S), "a number > 0 [s]")
    segment: SegmentConfig
    if kind == "line":
        segment = LineConfig(end_s=end_s, to=table.get("to", _pose, _POSE, None))
    elif kind == "hold":
        segment = HoldConfig(end_s=end_s)
    else:
        xyz = "a list of 3 numbers [m]"
        segment = CircleConfig(
            end_s=end_s,
            center_m=table.get("center_m", _LENGTHS3, xyz),
            cos_axis_m=table.get("cos_axis_m", _LENGTHS3, xyz),
            sin_axis_m=table.get("sin_axis_m", _LENGTHS3, xyz),
            angular_rate_rad_s=table.get(
                "angular_rate_rad_s",
                at_most(number, MAX_RATE_RAD_S),
                "a number [rad/s]",
            ),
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
    dt_s = table.get("dt_s", positive, "a number > 0 [s]")
    raw = table.raw("segments")
    if not isinstance(raw, list) or not raw:
        raise table.error(
            f"must be a non-empty array of tables ([[trajectory.segments]]), got {shown(raw)}",
            table.path("segments"),
        )
    segments = []
    previous_end = 0.0
    for index, item in enumerate(raw):
        segment = _read_segment(_Table(table.where, item, f"{table.path('segments')}[{index}]"))
        if segment.end_s <= previous_end:
            raise ConfigError(
                f"{table.where}: key '{table.path('segments')}[{index}].end_s' must be later "
                f"than the previous segment's end ({previous_end} s), got {shown(segment.end_s)}"
            )
        previous_end = segment.end_s
        segments.append(segment)
    table.finish()
    trajectory = TrajectoryConfig(dt_s=dt_s, segments=tuple(segments))
    count = trajectory.duration_s / dt_s
    check_count(count, table.where, table.path("dt_s"), f"waypoints (end {previous_end:g} s / dt)")
    try:
        waypoint_count(trajectory.duration_s, dt_s)
    except InvalidInputError:
        raise ConfigError(
            f"{table.where}: key '{table.path('segments')}[{len(segments) - 1}].end_s' must be "
            f"a multiple of dt_s = {dt_s} s, got {shown(trajectory.duration_s)}"
        ) from None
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
        count=check_count(
            table.get("count", integer(1), "an integer >= 1"),
            table.where,
            table.path("count"),
            "poses",
        ),
        q_seed=table.get("q_seed", _angles(n_joints), f"a list of {n_joints} numbers [rad]"),
        position_tolerance_m=table.get("position_tolerance_m", positive, "a number > 0 [m]", 1e-6),
        rotation_tolerance_rad=table.get(
            "rotation_tolerance_rad", positive, "a number > 0 [rad]", 1e-6
        ),
        margin_rad=table.get("margin_rad", non_negative, "a number >= 0 [rad]", 0.0),
    )
    table.finish()
    return poses


def _read_obstacles(root: _Table) -> tuple[SphereObstacle, ...]:
    raw = root.raw("obstacles", [])
    if not isinstance(raw, list):
        raise root.error(
            f"must be an array of tables ([[obstacles]]), got {shown(raw)}", "obstacles"
        )
    obstacles = []
    for index, item in enumerate(raw):
        table = _Table(root.where, item, f"obstacles[{index}]")
        name = table.get("name", string, "a string", f"obstacle{index + 1}")
        center = table.get("center_m", _LENGTHS3, "a list of 3 numbers [m]")
        radius = table.get("radius_m", _LENGTH, "a number >= 0 [m]")
        table.finish()
        obstacles.append(SphereObstacle(center, radius, name))
    names = [ob.name for ob in obstacles]
    for index, name in enumerate(names):
        if name in names[:index]:
            raise ConfigError(
                f"{root.where}: key 'obstacles[{index}].name' must be unique, got {shown(name)}"
            )
    return tuple(obstacles)


def _read_methods(table: _Table) -> Literal["all"] | tuple[str, ...]:
    from ssrms_compare.methods import get_method_class

    value = table.raw("methods", "all")
    if value == "all":
        return "all"
    if not isinstance(value, list) or not value or not all(isinstance(name, str) for name in value):
        raise table.error(
            f'must be "all" or a non-empty list of method names, got {shown(value)}',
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


def _read_method_options(root: _Table) -> dict[str, OptionsTable]:
    """``[options.<method>]`` built into each method's ``Options`` (their one check)."""
    table = root.table("options", {})
    result: dict[str, OptionsTable] = {}
    for name in table.data:
        options = table.raw(name)
        key = table.path(name)
        if not isinstance(options, dict):
            raise table.error(f"must be a table of options, got {shown(options)}", key)
        try:
            result[name] = OptionsTable.build(name, options)
        except SsrmsCompareError as exc:
            option, problem = getattr(exc, "option", None), getattr(exc, "problem", None)
            if option is not None and problem is not None:
                raise ConfigError(f"{table.where}: key '{key}.{option}' {problem}") from None
            raise ConfigError(f"{table.where}: key '{key}': {exc}") from None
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
    robot_table = parse_robot_table(root.raw("robot"), where) if root.has("robot") else None
    if robot_table is None:
        robot = experiment.get("robot", choice(*ROBOTS), f"one of {', '.join(ROBOTS)}", "ssrms")
    else:  # the arm of the [robot] table (docs/own_arm.md)
        robot = experiment.get(
            "robot", choice(robot_table.name), "the [robot] table's name", robot_table.name
        )
    n_joints = ROBOTS.get(robot, 7)
    mode = experiment.get("mode", choice("track", "solve"), "one of track, solve", "track")
    config_fields: dict[str, Any] = {
        "name": experiment.get("name", string, "a string", stem),
        "description": experiment.get("description", string, "a string", ""),
        "robot": robot,
        "mode": mode,
        "methods": _read_methods(experiment),
        "seed": experiment.get("seed", integer(0), "an integer >= 0", 0),
        "check_reachability": experiment.get("check_reachability", boolean, "true or false", True),
    }
    experiment.finish()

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
            "collision_distance_m", _LENGTH, "a number >= 0 [m]", BOOM_RADIUS_M
        ),
        safety_margin_m=safety.get("safety_margin_m", _LENGTH, "a number >= 0 [m]", 0.05),
    )
    safety.finish()
    config_fields["method_options"] = _read_method_options(root)
    root.finish()
    return ExperimentConfig(path=where, robot_table=robot_table, **config_fields)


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
    if not isinstance(path, str | os.PathLike):
        raise InvalidInputError(f"load_config: path must be a file path, got {path!r}")
    return parse_config(read_toml(path, "config file"), str(path), Path(path).stem)


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The dict of a TOML file, or one line naming the file (configs and sweep specs).

    Args:
        path: The file.
        what: What the file is, for the messages (``"config file"``, ``"sweep spec"``).

    Raises:
        ConfigError: the file is missing, unreadable or malformed TOML.
    """
    where = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{where}: {what} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: cannot read the {what}: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: malformed TOML: {exc}") from None
