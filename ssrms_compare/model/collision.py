"""Sphere obstacles and exact clearances, through coal and ``pinocchio.computeDistances``.

:class:`ClearanceQuery` is *the* clearance measurement of the toolkit: the runner measures every
method's configurations with it, so every method is judged by the same function.

:func:`segment_point_distance` and :func:`capsule_sphere_distance` are the closed forms the
tests compare coal with (and that IK-HAN's ``exact`` obstacle model uses in its hot loop).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.model.robot import Robot

__all__ = [
    "Clearance",
    "ClearanceQuery",
    "PairDistance",
    "SphereObstacle",
    "capsule_sphere_distance",
    "segment_point_distance",
]


@dataclass(frozen=True)
class SphereObstacle:
    """A sphere obstacle fixed in the world.

    Attributes:
        center_m: Centre in the world [m].
        radius_m: Radius [m] (0 is a point obstacle).
        name: Name used in results (``obstacle1``...).
    """

    center_m: tuple[float, float, float]
    radius_m: float
    name: str = "obstacle"

    def __post_init__(self) -> None:
        center = np.asarray(self.center_m, dtype=float).reshape(-1)
        if center.shape != (3,) or not np.all(np.isfinite(center)):
            raise InvalidInputError(
                f"obstacle {self.name!r}: center must be 3 finite numbers [m], "
                f"got {self.center_m!r}"
            )
        if not math.isfinite(self.radius_m) or self.radius_m < 0.0:
            raise InvalidInputError(
                f"obstacle {self.name!r}: radius must be finite and >= 0 [m], got {self.radius_m!r}"
            )
        object.__setattr__(self, "center_m", tuple(float(v) for v in center))
        object.__setattr__(self, "radius_m", float(self.radius_m))

    @property
    def center(self) -> np.ndarray:
        """Centre as an array [m]."""
        return np.array(self.center_m)


@dataclass(frozen=True)
class PairDistance:
    """Distance between one link geometry and one obstacle.

    Attributes:
        link: Name of the link geometry (``link3_boom``...).
        obstacle: Name of the obstacle.
        distance_m: Signed distance [m] (negative: penetration depth).
        point_on_link_m: Witness point on the link surface, world frame [m].
        point_on_obstacle_m: Witness point on the obstacle surface, world frame [m].
        normal: Unit normal from the link to the obstacle, world frame.
        joint_id: Pinocchio joint that carries the link geometry.
    """

    link: str
    obstacle: str
    distance_m: float
    point_on_link_m: np.ndarray
    point_on_obstacle_m: np.ndarray
    normal: np.ndarray
    joint_id: int


@dataclass(frozen=True)
class Clearance:
    """Result of a clearance query.

    Attributes:
        min_distance_m: Smallest distance over every pair [m] (``inf`` without obstacles).
        pairs: Every link-obstacle pair.
    """

    min_distance_m: float
    pairs: tuple[PairDistance, ...]

    @property
    def closest(self) -> PairDistance | None:
        """The pair at the minimum distance, ``None`` without obstacles."""
        return min(self.pairs, key=lambda p: p.distance_m) if self.pairs else None


class ClearanceQuery:
    """Exact link-obstacle distances of a robot among sphere obstacles.

    A copy of the robot's collision model gets one ``coal.Sphere`` per obstacle, fixed to the
    world, and a collision pair between every link geometry and every obstacle. Each query
    runs ``pinocchio.computeDistances``.

    Args:
        robot: The robot (its collision model is copied, not changed).
        obstacles: The sphere obstacles.
    """

    def __init__(self, robot: Robot, obstacles: Iterable[SphereObstacle]) -> None:
        self.robot = robot
        self.obstacles: tuple[SphereObstacle, ...] = tuple(obstacles)
        names = [ob.name for ob in self.obstacles]
        if len(set(names)) != len(names):
            raise InvalidInputError(f"obstacle names must be unique, got {names}")
        self.geometry_model = robot.collision_model.copy()
        # Only link-obstacle pairs: a loaded model may carry self-collision pairs (the Panda of
        # example-robot-data has 44), which are not clearances to obstacles.
        self.geometry_model.removeAllCollisionPairs()
        self.link_geometry_ids = list(range(self.geometry_model.ngeoms))
        self.obstacle_geometry_ids: list[int] = []
        for ob in self.obstacles:
            geom = pin.GeometryObject(
                f"obstacle:{ob.name}", 0, 0, pin.SE3(np.eye(3), ob.center), coal.Sphere(ob.radius_m)
            )
            self.obstacle_geometry_ids.append(self.geometry_model.addGeometryObject(geom))
        for link_id in self.link_geometry_ids:
            for ob_id in self.obstacle_geometry_ids:
                self.geometry_model.addCollisionPair(pin.CollisionPair(link_id, ob_id))
        self.geometry_data = pin.GeometryData(self.geometry_model)
        self._data = robot.new_data()

    def __call__(self, q: np.ndarray) -> Clearance:
        """Distances of every link-obstacle pair at configuration ``q`` [rad]."""
        q = self.robot.check_q(q)
        if not self.obstacles:
            return Clearance(math.inf, ())
        pin.computeDistances(
            self.robot.model, self._data, self.geometry_model, self.geometry_data, q
        )
        pairs = []
        objects = self.geometry_model.geometryObjects
        for k, pair in enumerate(self.geometry_model.collisionPairs):
            result = self.geometry_data.distanceResults[k]
            link = objects[pair.first]
            obstacle = objects[pair.second]
            pairs.append(
                PairDistance(
                    link=link.name,
                    obstacle=obstacle.name.removeprefix("obstacle:"),
                    distance_m=float(result.min_distance),
                    point_on_link_m=np.array(result.getNearestPoint1()),
                    point_on_obstacle_m=np.array(result.getNearestPoint2()),
                    normal=np.array(result.normal),
                    joint_id=int(link.parentJoint),
                )
            )
        return Clearance(min(p.distance_m for p in pairs), tuple(pairs))

    def min_distance(self, q: np.ndarray) -> float:
        """Only the minimum distance [m] (``inf`` without obstacles).

        The same ``pinocchio.computeDistances`` call as :meth:`__call__`, without building the
        per-pair results (about 10 times faster; the runner calls it once per step).
        """
        q = self.robot.check_q(q)
        if not self.obstacles:
            return math.inf
        pin.computeDistances(
            self.robot.model, self._data, self.geometry_model, self.geometry_data, q
        )
        return float(min(result.min_distance for result in self.geometry_data.distanceResults))


def segment_point_distance(
    start: Sequence[float], end: Sequence[float], point: Sequence[float]
) -> float:
    """Euclidean distance from a point to the segment [start, end] [m]."""
    a = np.asarray(start, dtype=float)
    b = np.asarray(end, dtype=float)
    p = np.asarray(point, dtype=float)
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / denom))
    return float(np.linalg.norm(p - (a + t * ab)))


def capsule_sphere_distance(
    start: Sequence[float],
    end: Sequence[float],
    capsule_radius_m: float,
    center: Sequence[float],
    sphere_radius_m: float,
) -> float:
    """Signed distance between a capsule (segment + radius) and a sphere [m]."""
    return segment_point_distance(start, end, center) - capsule_radius_m - sphere_radius_m
