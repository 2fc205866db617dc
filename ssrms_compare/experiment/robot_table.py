"""An SSRMS-type arm from a parameter table in a config: the ``[robot]`` table.

Either the paper's parameters (every key optional, the paper frame's value by default)::

    [robot]
    name = "my-arm"                 # the robot's name in runs and reports (default "custom")
    c1 = 0.30                       # c0..c8 [m]: link parameters of Table 1's layout
    offset_scale = 1.0              # multiplies the offsets c1, c2, c4, c6, c7 (design studies)
    home = "paper"                  # "paper", "table1" or 7 home angles [deg]
    base_rotation = "paper"         # "paper", "identity" or a 3x3 matrix (world <- frame 0)
    joint_limit_deg = 270.0
    velocity_limit_rad_s = 0.35
    capsule_radius_m = 0.11325      # collision capsules around every link segment

or a modified D-H table (``dh = [[a_m, alpha_deg, d_m, theta_home_deg], ...]``, 7 rows laid out
as Table 1: twists -90, 90, -90, 0, 0, -90, 90 deg, a non-zero only in rows 4 and 5) instead of
``c0..c8`` and ``home``. The arm's URDF is generated (:func:`ssrms_compare.model.dh.ssrms_urdf`)
and loaded through :func:`ssrms_compare.model.robot.load_urdf`, so the structural check and the
geometry are those of the URDF route; the run directory keeps the file (``robot.urdf``).
"""

from __future__ import annotations

import hashlib
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ssrms_compare.errors import ConfigError
from ssrms_compare.model.dh import (
    BASE_ROTATION,
    JOINT_LIMIT_RAD,
    SSRMS_PARAMS_M,
    VELOCITY_LIMIT_RAD_S,
    DHRow,
    dh_table,
    ssrms_urdf,
)
from ssrms_compare.model.ssrms_type import TABLE1_TWISTS_RAD

if TYPE_CHECKING:
    from ssrms_compare.model.robot import Robot

__all__ = [
    "OFFSET_KEYS",
    "ROBOT_KEYS",
    "RUN_URDF",
    "URDF_PREFIX",
    "RobotTable",
    "parse_robot_table",
    "robot_key",
    "robot_urdf_path",
]

#: Keys of ``[robot]``.
ROBOT_KEYS: tuple[str, ...] = (
    "name",
    *(f"c{i}" for i in range(9)),
    "offset_scale",
    "home",
    "dh",
    "base_rotation",
    "joint_limit_deg",
    "velocity_limit_rad_s",
    "capsule_radius_m",
)
#: The shoulder, elbow and wrist offsets ``offset_scale`` multiplies.
OFFSET_KEYS: tuple[str, ...] = ("c1", "c2", "c4", "c6", "c7")
#: A robot name of the form ``urdf:<path>`` is loaded from that file (tool frame ``tool``).
URDF_PREFIX = "urdf:"
#: The file of the arm in a run directory.
RUN_URDF = "robot.urdf"
_BUILTIN = ("ssrms", "ssrms-table1", "panda")


@dataclass(frozen=True)
class RobotTable:
    """A validated ``[robot]`` table.

    Attributes:
        name: The robot's name.
        table: The modified D-H table, rows 1..7.
        base_rotation: World <- D-H frame 0 (3x3, nested tuples).
        joint_limit_rad: Symmetric joint limit [rad].
        velocity_limit_rad_s: Joint velocity limit [rad/s].
        capsule_radius_m: Radius of the link capsules [m].
    """

    name: str
    table: tuple[DHRow, ...]
    base_rotation: tuple[tuple[float, ...], ...]
    joint_limit_rad: float
    velocity_limit_rad_s: float
    capsule_radius_m: float

    def urdf(self) -> str:
        """The arm's URDF (deterministic)."""
        return ssrms_urdf(
            self.table,
            radius_m=self.capsule_radius_m,
            joint_limit_rad=self.joint_limit_rad,
            velocity_limit_rad_s=self.velocity_limit_rad_s,
            base_rotation=np.array(self.base_rotation, dtype=float),
            name=self.name,
        )


def _number(where: str, key: str, value: Any, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{where}: key 'robot.{key}' must be a finite number, got {value!r}")
    if positive and not value > 0.0:
        raise ConfigError(f"{where}: key 'robot.{key}' must be > 0, got {value!r}")
    return float(value)


def _home(where: str, value: Any) -> tuple[float, ...]:
    if value == "paper":
        return tuple(row.theta_home_rad for row in dh_table(SSRMS_PARAMS_M))
    if value == "table1":
        return tuple(row.theta_home_rad for row in dh_table(SSRMS_PARAMS_M, paper_frame=False))
    if isinstance(value, list) and len(value) == 7:
        return tuple(math.radians(_number(where, "home", v)) for v in value)
    raise ConfigError(
        f'{where}: key \'robot.home\' must be "paper", "table1" or 7 angles [deg], got {value!r}'
    )


def _rotation(where: str, value: Any) -> tuple[tuple[float, ...], ...]:
    if value == "paper":
        matrix = np.array(BASE_ROTATION)
    elif value == "identity":
        matrix = np.eye(3)
    else:
        try:
            matrix = np.array(value, dtype=float)
        except (TypeError, ValueError):
            matrix = np.zeros((0,))
        ok = matrix.shape == (3, 3) and np.all(np.isfinite(matrix))
        if not ok or not np.allclose(matrix @ matrix.T, np.eye(3), atol=1e-9):
            raise ConfigError(
                f'{where}: key \'robot.base_rotation\' must be "paper", "identity" or a 3x3 '
                f"rotation matrix, got {value!r}"
            )
        if np.linalg.det(matrix) < 0.0:
            raise ConfigError(f"{where}: key 'robot.base_rotation' has det -1 (a reflection)")
    return tuple(tuple(float(v) for v in row) for row in matrix)


def _dh(where: str, value: Any) -> tuple[DHRow, ...]:
    if not (isinstance(value, list) and len(value) == 7):
        raise ConfigError(
            f"{where}: key 'robot.dh' must be 7 rows [a_m, alpha_deg, d_m, theta_deg]"
        )
    rows = []
    for i, row in enumerate(value, start=1):
        if not (isinstance(row, list) and len(row) == 4):
            raise ConfigError(f"{where}: key 'robot.dh' row {i} must be 4 numbers, got {row!r}")
        a, alpha, d, theta = (_number(where, f"dh[{i - 1}]", v) for v in row)
        twist = TABLE1_TWISTS_RAD[i - 1]
        if abs(math.radians(alpha) - twist) > 1e-9:
            raise ConfigError(
                f"{where}: key 'robot.dh' row {i}: twist {alpha:g} deg, Table 1's layout needs "
                f"{math.degrees(twist):g} deg (the arm would not be SSRMS-type as the closed "
                "form reads it; docs/own_arm.md)"
            )
        if i in (4, 5) and not a > 0.0:
            raise ConfigError(f"{where}: key 'robot.dh' row {i}: the boom a must be > 0, got {a!r}")
        if i not in (4, 5) and a != 0.0:
            raise ConfigError(
                f"{where}: key 'robot.dh' row {i}: a must be 0 (axes {i - 1} and {i} intersect "
                f"in Table 1's layout), got {a!r}"
            )
        rows.append(DHRow(a, twist, d, math.radians(theta)))
    return tuple(rows)


def parse_robot_table(data: Any, where: str) -> RobotTable:
    """Validate a ``[robot]`` table.

    Raises:
        ConfigError: one line naming the file, the key and the value.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: key 'robot' must be a table, got {data!r}")
    for key in data:
        if key not in ROBOT_KEYS:
            raise ConfigError(
                f"{where}: unknown key 'robot.{key}' (valid keys in [robot]: "
                f"{', '.join(ROBOT_KEYS)})"
            )
    name = data.get("name", "custom")
    if not isinstance(name, str) or not name or name in _BUILTIN or name.startswith(URDF_PREFIX):
        raise ConfigError(
            f"{where}: key 'robot.name' must be a new name (not {', '.join(_BUILTIN)}), "
            f"got {name!r}"
        )
    if "dh" in data:
        clash = [
            k for k in data if k in ("home", "offset_scale") or (k[0] == "c" and k[1:].isdigit())
        ]
        if clash:
            raise ConfigError(f"{where}: key 'robot.{clash[0]}' cannot be given with 'robot.dh'")
        table = _dh(where, data["dh"])
    else:
        c = {
            f"c{i}": _number(where, f"c{i}", data.get(f"c{i}", SSRMS_PARAMS_M[f"c{i}"]))
            for i in range(9)
        }
        scale = _number(where, "offset_scale", data.get("offset_scale", 1.0))
        if scale < 0.0:
            raise ConfigError(f"{where}: key 'robot.offset_scale' must be >= 0, got {scale!r}")
        for key in OFFSET_KEYS:
            c[key] *= scale
        for boom in ("c3", "c5"):
            if not c[boom] > 0.0:
                raise ConfigError(
                    f"{where}: key 'robot.{boom}' (a boom) must be > 0, got {c[boom]}"
                )
        home = _home(where, data.get("home", "paper"))
        table = tuple(
            DHRow(row.a_m, row.alpha_rad, row.d_m, home[i]) for i, row in enumerate(dh_table(c))
        )
    limit = math.radians(
        _number(where, "joint_limit_deg", data.get("joint_limit_deg", 270.0), positive=True)
    )
    velocity = _number(
        where, "velocity_limit_rad_s", data.get("velocity_limit_rad_s", VELOCITY_LIMIT_RAD_S), True
    )
    radius = _number(
        where, "capsule_radius_m", data.get("capsule_radius_m", SSRMS_PARAMS_M["c4"] / 2.0), True
    )
    return RobotTable(
        name=name,
        table=table,
        base_rotation=_rotation(where, data.get("base_rotation", "paper")),
        joint_limit_rad=limit if "joint_limit_deg" in data else JOINT_LIMIT_RAD,
        velocity_limit_rad_s=velocity,
        capsule_radius_m=radius,
    )


def robot_urdf_path(spec: RobotTable) -> Path:
    """The arm's URDF in a cache folder named by its content (written once; workers read it)."""
    text = spec.urdf()
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "ssrms_compare_robots"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{digest}.urdf"
    if not path.is_file():
        tmp = path.with_suffix(f".{digest}.tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    return path


def robot_key(robot: str, spec: RobotTable | None) -> str:
    """The name :func:`ssrms_compare.experiment.plan.load_robot` loads.

    ``urdf:<path>`` for a ``[robot]`` table, else the built-in name.
    """
    return robot if spec is None else URDF_PREFIX + str(robot_urdf_path(spec))


def load_urdf_robot(key: str):
    """The robot of a ``urdf:<path>`` name (tool frame ``tool``), named as its URDF."""
    from ssrms_compare.model.robot import load_urdf

    robot = load_urdf(key[len(URDF_PREFIX) :], tool_frame="tool")
    robot.name = robot.model.name or robot.name
    return robot


def run_robot(run_dir: str | Path):
    """The arm a run directory keeps (``robot.urdf``), or ``None`` when it has none."""
    path = Path(run_dir) / RUN_URDF
    return load_urdf_robot(URDF_PREFIX + str(path)) if path.is_file() else None


def robot_of_run(run_dir: Path | str | None, name: str, default: str | None = None) -> Robot | None:
    """The robot of a run: the arm it keeps (``robot.urdf``), else the built-in one by name.

    Args:
        run_dir: The run directory (``None``: by name only).
        name: The manifest's robot name.
        default: The built-in arm to fall back on for an unknown name (``None``: no robot).
    """
    from ssrms_compare.model.robot import ROBOTS

    kept = run_robot(run_dir) if run_dir is not None else None
    if kept is not None:
        return kept
    known = ROBOTS.get(name) or (ROBOTS.get(default) if default is not None else None)
    return known.load() if known is not None else None
