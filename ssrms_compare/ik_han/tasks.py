"""The additional tasks X1-X4 of IK-HAN (Sections III-B and IV), compiled.

X1 (eq. 40) the turn of the elbow orientation, X2 (eqs. 43-47) obstacle avoidance with the
``exact`` (link capsules) or ``paper`` (arm-plane box) distance, X3 (eq. 49, ``printed`` or
``abs``) and X4 (eq. 50), all in D-H frame 0. The fitness (41) that weighs them is
:mod:`ssrms_compare.ik_han.fitness`; every reading of the paper is in docs/ik_han.md, section 2.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.errors import ModelError
from ssrms_compare.ik_han._jit import jit
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.dh import SSRMS_DH, ssrms_capsules
from ssrms_compare.model.robot import Robot

__all__ = [
    "OBSTACLE_MODELS",
    "PAPER_WEIGHTS",
    "TASK_NAMES",
    "X3_FORMS",
    "capsule_array",
    "capsule_segments",
    "exact_distances",
    "obstacle_array",
    "obstacle_penalty",
    "paper_distances",
    "segment_point_distance_squared",
    "x1_smoothness",
    "x2_obstacles",
    "x3_singularity",
    "x4_manipulability",
]

#: Task names in weight order.
TASK_NAMES: tuple[str, ...] = ("X1", "X2", "X3", "X4")
#: lambda1..lambda4 of Section V.
PAPER_WEIGHTS: tuple[float, float, float, float] = (0.09, 0.89, 0.01, 0.009)
#: X2 distance models.
OBSTACLE_MODELS: tuple[str, ...] = ("paper", "exact")
#: The forms of X3: ``"printed"`` (eq. 49 as printed, the default), ``"abs"`` (both signs).
X3_FORMS: tuple[str, ...] = ("printed", "abs")


@jit
def x1_smoothness(delta_rad):
    """X1 = delta^2, delta the azimuth change from the previous solution in [-pi, pi) [rad^2]."""
    return delta_rad * delta_rad


@jit
def x3_singularity(e_o, e_e, both_signs=False):
    """X3 of eq. (49), e_b = (0, 1, 0) (frame 0); inf when parallel.

    Args:
        e_o: Unit elbow orientation.
        e_e: Unit tool axis.
        both_signs: ``False``: as printed, ``1/|e_b - e_o| + 1/|e_e - e_o|``; ``True``: the
            variant ``1/min|e_b -+ e_o| + 1/min|e_e -+ e_o|`` (option ``x3 = "abs"``).
    """
    near_b = math.sqrt(e_o[0] ** 2 + (1.0 - e_o[1]) ** 2 + e_o[2] ** 2)
    near_e = math.sqrt((e_e[0] - e_o[0]) ** 2 + (e_e[1] - e_o[1]) ** 2 + (e_e[2] - e_o[2]) ** 2)
    if both_signs:
        plus_b = math.sqrt(e_o[0] ** 2 + (1.0 + e_o[1]) ** 2 + e_o[2] ** 2)
        plus_e = math.sqrt((e_e[0] + e_o[0]) ** 2 + (e_e[1] + e_o[1]) ** 2 + (e_e[2] + e_o[2]) ** 2)
        near_b = min(near_b, plus_b)
        near_e = min(near_e, plus_e)
    if near_b <= 0.0 or near_e <= 0.0:
        return math.inf
    return 1.0 / near_b + 1.0 / near_e


@jit
def x4_manipulability(e_o, e_e):
    """X4 = ((e_b + e_e) . e_o)^2 (eq. 50), e_b = (0, 1, 0) (frame 0)."""
    k = e_e[0] * e_o[0] + (1.0 + e_e[1]) * e_o[1] + e_e[2] * e_o[2]
    return k * k


@jit
def obstacle_penalty(distance_m, collision_distance_m, safety_margin_m):
    """One obstacle's X2 (eqs. 45-47 with the continuous constant 1/xi^2)."""
    if distance_m >= collision_distance_m + safety_margin_m:
        return 0.0
    if distance_m <= collision_distance_m:
        return math.inf
    gap = distance_m - collision_distance_m
    return 1.0 / (gap * gap) - 1.0 / (safety_margin_m * safety_margin_m)


@jit
def x2_obstacles(distances, collision_distance_m, safety_margin_m):
    """X2 = sum of :func:`obstacle_penalty` over the obstacles' distances."""
    total = 0.0
    for i in range(distances.shape[0]):
        total += obstacle_penalty(distances[i], collision_distance_m, safety_margin_m)
    return total


@jit
def segment_point_distance_squared(segments, k, inverse_length_squared, p):
    """Squared distance from point p to segment k (``segments[k]`` = start, end - start) [m^2].

    ``inverse_length_squared`` is 1 / |end - start|^2 (0 for a degenerate segment).
    """
    vx = p[0] - segments[k, 0]
    vy = p[1] - segments[k, 1]
    vz = p[2] - segments[k, 2]
    ux = segments[k, 3]
    uy = segments[k, 4]
    uz = segments[k, 5]
    t = (vx * ux + vy * uy + vz * uz) * inverse_length_squared
    t = min(1.0, max(0.0, t))
    dx = vx - t * ux
    dy = vy - t * uy
    dz = vz - t * uz
    return dx * dx + dy * dy + dz * dz


@jit
def capsule_segments(frames, origins, capsules, segments):
    """World coordinates of every capsule's axis segment.

    Args:
        frames: (8, 3, 3) D-H frames (see :mod:`ssrms_compare.ik_han.closed_form`).
        origins: (8, 3) D-H origins O0..O7 [m].
        capsules: (n, 7) from :func:`capsule_array`: per end, the origin index o, the frame
            index f and the coefficient a of ``O_o + a x_f``; then 1 / length^2.
        segments: Output (n, 6): start (3) and end - start (3) in the world [m].
    """
    for k in range(capsules.shape[0]):
        o = int(capsules[k, 0])
        f = int(capsules[k, 1])
        a = capsules[k, 2]
        o_end = int(capsules[k, 3])
        f_end = int(capsules[k, 4])
        a_end = capsules[k, 5]
        for r in range(3):
            start = origins[o, r] + a * frames[f, r, 0]
            segments[k, r] = start
            segments[k, 3 + r] = origins[o_end, r] + a_end * frames[f_end, r, 0] - start


@jit
def exact_distances(frames, origins, capsules, obstacles, segments, out):
    """``exact`` model: per obstacle, distance from its surface to the nearest link axis [m].

    Args:
        frames: (8, 3, 3) D-H frames (see :mod:`ssrms_compare.ik_han.closed_form`).
        origins: (8, 3) D-H origins O0..O7 [m].
        capsules: (n, 7) from :func:`capsule_array`.
        obstacles: (m, 4): centre (3) and radius [m].
        segments: Scratch (n, 6).
        out: Output, m distances.
    """
    capsule_segments(frames, origins, capsules, segments)
    for i in range(obstacles.shape[0]):
        p = obstacles[i, :3]
        best = math.inf
        for k in range(capsules.shape[0]):
            best = min(best, segment_point_distance_squared(segments, k, capsules[k, 6], p))
        out[i] = math.sqrt(best) - obstacles[i, 3]


@jit
def paper_distances(o3, e_o, plane, thickness_m, obstacles, out):
    """``paper`` model: per obstacle, distance from its surface to the arm-plane box [m].

    Args:
        o3: Point O3 [m].
        e_o: Elbow orientation.
        plane: w_hat (3), m_hat (3), |w|, h from
            :func:`~ssrms_compare.ik_han.closed_form.branch_frames`.
        thickness_m: Box thickness along e_o, a4 = c4 [m] (negative: the box is on the -e_o
            side of O3, an arm whose elbow offset points that way).
        obstacles: (m, 4): centre (3) and radius [m].
        out: Output, m distances.
    """
    for i in range(obstacles.shape[0]):
        vx = obstacles[i, 0] - o3[0]
        vy = obstacles[i, 1] - o3[1]
        vz = obstacles[i, 2] - o3[2]
        u = vx * plane[0] + vy * plane[1] + vz * plane[2]
        v = vx * plane[3] + vy * plane[4] + vz * plane[5]
        t = vx * e_o[0] + vy * e_o[1] + vz * e_o[2]
        du = max(0.0, -u, u - plane[6])
        dv = max(0.0, -v, v - plane[7])
        dt = max(0.0, min(0.0, thickness_m) - t, t - max(0.0, thickness_m))
        out[i] = math.sqrt(du * du + dv * dv + dt * dt) - obstacles[i, 3]


# ----------------------------------------------------------------------------- Python helpers
def capsule_array(robot: Robot) -> np.ndarray:
    """The link capsules of an SSRMS-type robot as the (n, 7) array of :func:`exact_distances`.

    The one source is :func:`ssrms_compare.model.dh.ssrms_capsules` on the robot's D-H table. Each
    capsule joins D-H points of its link frame f (row f+1 of the table: a_f along x_f, then
    d_{f+1} along z_{f+1}): its ends are one of O_f (local 0), the corner O_f + a_f x_f (local
    (a_f, 0, 0)) or O_{f+1} (the origin of the next frame). Every end is written as
    ``O_o + a x_f``, so the compiled loop needs no rotation; an end that is none of these is
    an error (the geometry would not be the URDF's). The last column is 1 / length^2.

    Raises:
        ModelError: a capsule end that is not one of those points.
    """
    table = robot.ssrms.table if robot.ssrms is not None else SSRMS_DH
    rows = []
    for cap in ssrms_capsules(table):
        f = cap.frame_index
        row = table[f]
        next_origin = (
            row.a_m,
            -row.d_m * math.sin(row.alpha_rad),
            row.d_m * math.cos(row.alpha_rad),
        )
        ends = []
        for point in (cap.start_m, cap.end_m):
            if np.allclose(point, 0.0, atol=1e-15):
                ends += [f, f, 0.0]
            elif abs(point[1]) < 1e-15 and abs(point[2]) < 1e-15:
                ends += [f, f, point[0]]
            elif np.allclose(point, next_origin, atol=1e-15):
                ends += [f + 1, f + 1, 0.0]
            else:
                raise ModelError(
                    f"capsule {cap.name!r}: end {point} is not a D-H point of frame {f}"
                )
        length = cap.length_m
        rows.append([*ends, 1.0 / length**2 if length > 0.0 else 0.0])
    return np.array(rows, dtype=float).reshape(-1, 7)


def obstacle_array(
    obstacles: tuple[SphereObstacle, ...],
    base_rotation: np.ndarray | None = None,
    base_origin: np.ndarray | None = None,
) -> np.ndarray:
    """Sphere obstacles as an (m, 4) array: centre (3) and radius [m], in D-H frame 0.

    Args:
        obstacles: The obstacles, centres in the world.
        base_rotation: World <- frame 0 (3x3) of the robot; ``None``: the world is frame 0.
        base_origin: Origin of frame 0 in the world [m]; ``None``: the world's.
    """
    array = np.array([[*ob.center_m, ob.radius_m] for ob in obstacles], dtype=float).reshape(-1, 4)
    if base_origin is not None:
        array[:, :3] -= np.asarray(base_origin, dtype=float)
    if base_rotation is not None:
        array[:, :3] = array[:, :3] @ np.asarray(base_rotation, dtype=float)
    return array
