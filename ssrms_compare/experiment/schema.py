"""The schema of an experiment config: frozen dataclasses, one per TOML table.

:func:`ssrms_compare.experiment.parsing.load_config` reads a TOML file into these; the tables
and keys are documented in ``docs/experiments.md``. Poses are the paper's
``[x, y, z, eta0, etax, etay, etaz]`` (scalar-first quaternion), stored normalised.
:func:`config_to_dict` gives the resolved config as the ``config`` of ``manifest.json``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ssrms_compare.experiment.robot_table import RobotTable
from ssrms_compare.experiment.trajectories import (
    CircleSegment,
    HoldSegment,
    LineSegment,
    Segment,
    normal_orientation,
)
from ssrms_compare.methods.base import build_options, get_method_class
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.dh import BOOM_RADIUS_M
from ssrms_compare.model.poses import pose_from_paper
from ssrms_compare.model.robot import ROBOTS as KNOWN_ROBOTS

__all__ = [
    "ROBOTS",
    "SHARED_OPTIONS",
    "CircleConfig",
    "ExperimentConfig",
    "HoldConfig",
    "LineConfig",
    "OptionsTable",
    "PosesConfig",
    "SafetyConfig",
    "SegmentConfig",
    "StartConfig",
    "TrajectoryConfig",
    "config_to_dict",
]

#: Options filled from ``[safety]`` and the run seed when a method has them and its
#: ``[options.<method>]`` does not set them: every method then avoids the same obstacles with
#: the same margins and draws from the run's seed.
SHARED_OPTIONS = ("collision_distance_m", "safety_margin_m", "seed")

#: Robots a config can name, with their number of joints (:data:`ssrms_compare.model.robot.ROBOTS`).
ROBOTS: dict[str, int] = {name: robot.joints for name, robot in KNOWN_ROBOTS.items()}


# ---------------------------------------------------------------------- the dataclasses
@dataclass(frozen=True)
class StartConfig:
    """Where a tracking experiment starts (``[start]``).

    Attributes:
        pose: The start pose ``[x, y, z, eta0, etax, etay, etaz]`` (quaternion normalised);
            ``None`` when the start is ``q0`` alone (the pose is then FK(q0)).
        q_ref: Reference configuration [rad]: without ``q0`` the start is the exact solution
            of ``pose`` nearest to it (``ik_han.queries.nearest_configuration``).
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
class OptionsTable:
    """``[options.<method>]``: the method's options, built (and checked) once, and what was given.

    Attributes:
        options: The method's ``Options`` dataclass (defaults where the table is silent).
        given: The keys the table sets.
    """

    options: Any
    given: tuple[str, ...]

    @classmethod
    def build(cls, method: str, table: dict[str, Any]) -> OptionsTable:
        """Build the options of ``method`` from a table (the one check of every value).

        Raises:
            UnknownMethodError: ``method`` is not registered.
            UnknownOptionError, InvalidInputError: as
                :func:`ssrms_compare.methods.base.build_options`.
        """
        options = build_options(get_method_class(method).Options, table, method)
        return cls(options, tuple(table))

    def values(self) -> dict[str, Any]:
        """The given keys with their (checked) values."""
        return {key: getattr(self.options, key) for key in self.given}


@dataclass(frozen=True)
class ExperimentConfig:
    """One experiment, validated.

    Attributes:
        name: Experiment name (the file stem unless ``experiment.name`` is given).
        description: One line saying what it reproduces.
        robot: ``ssrms``, ``ssrms-table1``, ``panda`` or the name of a ``[robot]`` table.
        mode: ``track`` (one ``step`` per waypoint) or ``solve`` (one ``solve`` per pose).
        methods: ``"all"`` (every registered method that applies) or the names to run.
        seed: Seed of the random poses and of every method with a ``seed`` option.
        check_reachability: Check every waypoint before the run (on by default):
            :func:`ssrms_compare.ik_han.reach.unreachable_waypoint` - the SSRMS closed
            form (:func:`ssrms_compare.ik_han.queries.unreachable_reason`), the reach bound
            (sum of the link lengths) on any other robot.
        start: ``[start]`` (track mode).
        trajectory: ``[trajectory]`` (track mode).
        poses: ``[poses]`` (solve mode).
        obstacles: ``[[obstacles]]``.
        safety: ``[safety]``.
        method_options: ``[options.<method>]`` tables (a plain dict of a table is built into
            an :class:`OptionsTable` on construction).
        path: The file it was read from (``None`` when built in code).
        robot_table: The ``[robot]`` table (an SSRMS-type arm of the config's own), if any.
    """

    name: str
    description: str = ""
    robot: str = "ssrms"
    mode: Literal["track", "solve"] = "track"
    methods: Literal["all"] | tuple[str, ...] = "all"
    seed: int = 0
    check_reachability: bool = True
    start: StartConfig | None = None
    trajectory: TrajectoryConfig | None = None
    poses: PosesConfig | None = None
    obstacles: tuple[SphereObstacle, ...] = ()
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    method_options: dict[str, OptionsTable] = field(default_factory=dict)
    path: str | None = None
    robot_table: RobotTable | None = None

    def __post_init__(self) -> None:
        tables = {
            name: table if isinstance(table, OptionsTable) else OptionsTable.build(name, table)
            for name, table in self.method_options.items()
        }
        object.__setattr__(self, "method_options", tables)

    def options_for(self, method: str) -> Any:
        """The options ``method`` runs with (its ``Options`` dataclass).

        Those of its table; the :data:`SHARED_OPTIONS` it has and the table does not set are
        filled from ``[safety]`` and ``seed``.

        Raises:
            UnknownMethodError: ``method`` is not registered.
            InvalidInputError: a shared value breaks a rule of the method's options.
        """
        table = self.method_options.get(method)
        if table is None:
            table = OptionsTable.build(method, {})
        options, given = table.options, table.given
        shared = {
            "collision_distance_m": self.safety.collision_distance_m,
            "safety_margin_m": self.safety.safety_margin_m,
            "seed": self.seed,
        }
        names = {f.name for f in dataclasses.fields(options)}
        fill = {k: shared[k] for k in SHARED_OPTIONS if k in names and k not in given}
        if not fill:
            return options
        return build_options(type(options), {**_fields(options), **fill}, method)

    @property
    def where(self) -> str:
        """How error messages name the config (its path, or ``<name>``)."""
        return self.path if self.path is not None else f"<config {self.name}>"

    def replace(self, **changes: Any) -> ExperimentConfig:
        """A copy with some fields changed (``seed=``, ``methods=``...)."""
        return dataclasses.replace(self, **changes)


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


def _fields(options: Any) -> dict[str, Any]:
    return {f.name: getattr(options, f.name) for f in dataclasses.fields(options)}


def config_to_dict(config: ExperimentConfig) -> dict[str, Any]:
    """The resolved config as plain JSON-ready data (the ``config`` of ``manifest.json``).

    ``method_options`` holds what the tables give (checked); the options each method ran with
    are the manifest's own ``method_options``.
    """
    data = _plain(config)
    data.pop("path", None)
    data["method_options"] = {
        name: _plain(table.values()) for name, table in config.method_options.items()
    }
    if data.get("robot_table") is None:  # built-in arms: the same data (and hash) as before
        data.pop("robot_table", None)
    return data
