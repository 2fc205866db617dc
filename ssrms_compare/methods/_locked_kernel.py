"""The compiled part of ``ik-locked``: the fitness of one locked angle from EAIK's solutions.

:func:`score_solutions` takes EAIK's 6R solutions at one locked angle, gives every joint
IK-HAN's representation rule, computes the D-H frames, IK-HAN's branch and the tasks X1-X4
(:mod:`ssrms_compare.ik_han.tasks`, in D-H frame 0), and returns the admissible solution kept:
on the previous branch the one nearest ``q_prev``, else (``branch == -1``) the fittest. See
docs/ik_locked.md.
"""

from __future__ import annotations

import math

from ssrms_compare.ik_han._jit import jit
from ssrms_compare.ik_han.forward import branch_of_frames, forward_frames
from ssrms_compare.ik_han.limits import representation
from ssrms_compare.ik_han.tasks import (
    exact_distances,
    obstacle_penalty,
    x3_singularity,
    x4_manipulability,
)

__all__ = [
    "STATUS_BRANCH",
    "STATUS_COLLISION",
    "STATUS_FEASIBLE",
    "STATUS_LIMITS",
    "STATUS_NO_SOLUTION",
    "STATUS_SINGULAR",
    "STATUS_TEXT",
    "score_solutions",
]

STATUS_FEASIBLE = 0
#: EAIK found no exact solution of the 6R sub-arm at this locked angle.
STATUS_NO_SOLUTION = 1
#: Every exact solution has a joint outside its limits (or would jump by 2 pi in tracking).
STATUS_LIMITS = 2
#: No admissible solution on the kept branch.
STATUS_BRANCH = 3
#: Every admissible solution collides (X2: d <= xi_0).
STATUS_COLLISION = 4
#: Every admissible solution has e_o parallel to e_b or e_e (X3 infinite).
STATUS_SINGULAR = 5

STATUS_TEXT: dict[int, str] = {
    STATUS_NO_SOLUTION: "no exact 6R solution",
    STATUS_LIMITS: "a joint outside its limits",
    STATUS_BRANCH: "not on the kept branch",
    STATUS_COLLISION: "collision (X2: d <= xi_0)",
    STATUS_SINGULAR: "e_o parallel to e_b or e_e",
}

# Slots of ``settings`` (one float array per method).
S_WEIGHT = 0  # lambda1..4, zero for a task switched off
S_X2_ON = 4  # 1.0 when X2 is a task
S_XI0 = 5  # collision distance xi_0 [m]
S_XI = 6  # safety margin xi [m]
S_X3_ABS = 7  # 1.0: X3 in the form "abs" (both signs of e_o), 0.0: as printed
SETTINGS_COUNT = 8

# Slots of ``out`` (the result of one locked angle).
O_FITNESS = 0
O_STATUS = 1
O_BRANCH = 2
O_X = 3  # X1..X4 at 3..6
O_MIN_DISTANCE = 7  # smallest obstacle distance d_i [m] (inf: no obstacle)
OUT_COUNT = 8


@jit(allocates=True)
def score_solutions(
    solutions, exact, locked_joint, locked_angle, delta, q_prev, continuous, branch, fixed,
    offsets, c, lower, upper, capsules, obstacles, settings, frames, origins, segments,
    distances, candidate, out_q, out,
):  # fmt: skip
    """Score EAIK's solutions at one locked angle; the chosen one goes to ``out_q``.

    Args:
        solutions: (n, 7) EAIK's solutions (locked joint at 0) [rad].
        exact: (n,) True for an exact solution (EAIK's ``is_LS`` is False).
        locked_joint: Index of the locked joint (0 or 6).
        locked_angle: Its value [rad] (already the continuous representation).
        delta: Its change from the reference, in [-pi, pi) [rad] (X1 = delta^2).
        q_prev: Previous configuration (tracking) or seed [rad].
        continuous: The continuity rule of tracking.
        branch: The kept branch 0..7, or -1: any branch, the smallest fitness.
        fixed: (7, 3, 3) fixed rotations of the closed form's D-H chain.
        offsets: (7, 3) frame origins of the D-H chain [m].
        c: c0..c8 of Table 1 [m].
        lower: Lower joint limits [rad].
        upper: Upper joint limits [rad].
        capsules: (n, 7) link capsules (:func:`~ssrms_compare.ik_han.tasks.capsule_array`).
        obstacles: (m, 4) sphere obstacles: centre and radius, in D-H frame 0 [m].
        settings: Weights and X2 constants (slots ``S_*``).
        frames: Scratch (8, 3, 3).
        origins: Scratch (8, 3).
        segments: Scratch (n, 6).
        distances: Scratch (>= m).
        candidate: Scratch (7).
        out_q: Output configuration [rad].
        out: Output (slots ``O_*``).

    Returns:
        The fitness (inf when nothing is admissible; ``out[O_STATUS]`` says why).
    """
    out[O_FITNESS] = math.inf
    out[O_STATUS] = STATUS_NO_SOLUTION
    out[O_BRANCH] = -1.0
    best_key = math.inf
    status = STATUS_NO_SOLUTION
    xi0 = settings[S_XI0]
    xi = settings[S_XI]
    for s in range(solutions.shape[0]):
        if not exact[s]:
            continue
        if status == STATUS_NO_SOLUTION:
            status = STATUS_LIMITS
        ok = True
        for i in range(7):
            raw = locked_angle if i == locked_joint else solutions[s, i]
            value = representation(raw, q_prev[i], lower[i], upper[i], continuous)
            if value != value:
                ok = False
                break
            candidate[i] = value
        if not ok:
            continue
        forward_frames(candidate, fixed, offsets, frames, origins)
        b = branch_of_frames(frames, origins, c)
        if branch >= 0 and b != branch:
            if status == STATUS_LIMITS:
                status = STATUS_BRANCH
            continue
        e_o = frames[4, :, 2]
        e_e = frames[7, :, 2]
        x3 = x3_singularity(e_o, e_e, settings[S_X3_ABS] != 0.0)
        if x3 == math.inf:
            if status == STATUS_LIMITS or status == STATUS_BRANCH:  # noqa: SIM109 - numba
                status = STATUS_SINGULAR
            continue
        x2 = 0.0
        min_distance = math.inf
        if obstacles.shape[0] > 0:
            exact_distances(frames, origins, capsules, obstacles, segments, distances)
            for k in range(obstacles.shape[0]):
                min_distance = min(min_distance, distances[k])
                x2 += obstacle_penalty(distances[k], xi0, xi)
        if settings[S_X2_ON] != 0.0 and x2 == math.inf:
            if status != STATUS_FEASIBLE:
                status = STATUS_COLLISION
            continue
        x1 = delta * delta
        x4 = x4_manipulability(e_o, e_e)
        fitness = (
            settings[S_WEIGHT] * x1
            + settings[S_WEIGHT + 1] * (x2 if settings[S_X2_ON] != 0.0 else 0.0)
            + settings[S_WEIGHT + 2] * x3
            + settings[S_WEIGHT + 3] * x4
        )
        status = STATUS_FEASIBLE
        if branch >= 0:
            key = 0.0
            for i in range(7):
                key = max(key, abs(candidate[i] - q_prev[i]))
        else:
            key = fitness
        if key < best_key:
            best_key = key
            for i in range(7):
                out_q[i] = candidate[i]
            out[O_FITNESS] = fitness
            out[O_BRANCH] = b
            out[O_X] = x1
            out[O_X + 1] = x2
            out[O_X + 2] = x3
            out[O_X + 3] = x4
            out[O_MIN_DISTANCE] = min_distance
    out[O_STATUS] = status
    return out[O_FITNESS]
