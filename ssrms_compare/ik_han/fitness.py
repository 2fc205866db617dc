"""The weighted fitness (41) of one candidate azimuth on one branch, compiled.

``fitness = lambda1 X1 + lambda2 X2 + lambda3 X3 + lambda4 X4`` over the tasks switched on
(the tasks themselves are :mod:`ssrms_compare.ik_han.tasks`). A candidate is one azimuth
``delta`` (measured from the previous solution's e_o projected on the new circle, in the
window [-pi, pi), so X1 = delta^2) on one of the 8 branches of the closed form.

Infeasible candidates (singular e_o, open or folded elbow triangle, a joint without an allowed
value, a collision when X2 is on) score ``+inf`` with a status that says why. The same scorer
also gives the joint distance to a reference configuration (``KIND_NEAREST``), which the
nearest-configuration search minimises.

Array layouts: :mod:`ssrms_compare.ik_han.layout`.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.ik_han._jit import jit
from ssrms_compare.ik_han.closed_form import (
    branch_frames,
    branch_points,
    branch_reach,
    joint_angle,
    joint_angles,
    orientation_on_circle,
)
from ssrms_compare.ik_han.layout import (
    F_ANY_AT_RISK,
    F_AT_RISK,
    F_CHECK_LIMITS,
    F_CONTINUOUS,
    K_C,
    K_EXACT,
    K_TASK_ON,
    K_WEIGHT,
    K_X3_BOTH_SIGNS,
    K_XI,
    K_XI0,
    KIND_NEAREST,
    STATUS_COLLISION,
    STATUS_JOINT_LIMITS,
)
from ssrms_compare.ik_han.limits import nearest_representation, representation
from ssrms_compare.ik_han.pso import wrap_to_window
from ssrms_compare.ik_han.tasks import (
    exact_distances,
    paper_distances,
    x2_obstacles,
    x3_singularity,
    x4_manipulability,
)

__all__ = ["candidate", "evaluate", "workspace"]

_TWO_PI = 2.0 * math.pi


@jit(allocates=True)
def workspace(n_obstacles, n_capsules, n_grid):
    """The scratch arrays of one search (``work``)."""
    return (
        np.empty(3),  # e_o
        np.empty((8, 3, 3)),  # frames
        np.empty((8, 3)),  # origins
        np.empty(17),  # plane (+ the arm scratch of branch_reach)
        np.empty(7),  # q_raw: angles in (-pi, pi]
        np.empty(7),  # q_out: their representation within limits nearest q_prev
        np.empty(n_obstacles),  # distances d_i
        np.empty((n_capsules, 6)),  # capsule segments in the world
        np.empty(4),  # X1..X4
        np.empty(n_grid),  # the grid's scores
    )


@jit(inline=True)
def candidate(kind, delta, branch, report, target, problem, work):
    """Score of one candidate (delta, branch); ``+inf`` when infeasible.

    ``kind`` 0: the fitness. With ``report`` every X1..X4, the joint angles (``q_out``) and
    the obstacle distances are computed and written to ``work``, whatever the tasks; otherwise
    only what the fitness needs: the first half of the closed form
    (:func:`~ssrms_compare.ik_han.closed_form.branch_reach`) when neither a joint limit nor an
    obstacle needs the frames, and only the angles of the joints that can reach a limit.
    ``kind`` 1: the Euclidean joint distance to ``q_prev``.

    Returns:
        (score, status).
    """
    H, circle, basis, q_prev, flags = target
    constants, fixed, _, lower, upper, capsules, obstacles = problem
    e_o, frames, origins, plane, q_raw, q_out, distances, segments, tasks_out, _ = work
    c = constants[K_C : K_C + 9]
    delta = wrap_to_window(delta, -math.pi, _TWO_PI)
    orientation_on_circle(circle, basis, delta, e_o)
    x2_on = constants[K_TASK_ON + 1] != 0.0
    continuous = flags[F_CONTINUOUS] != 0.0
    angles = report or kind == KIND_NEAREST
    some_at_risk = flags[F_ANY_AT_RISK] != 0.0 and flags[F_CHECK_LIMITS] != 0.0
    if angles or some_at_risk:
        status = branch_frames(e_o, branch, H, c, frames, origins, plane)
    elif x2_on and obstacles.shape[0] > 0:  # the points are enough for the distances
        status = branch_points(e_o, branch, H, c, frames, origins, plane)
    else:  # only feasibility is needed: the first half of the closed form
        status = branch_reach(e_o, branch, H, c, origins[6], plane[8:17])
    if status != 0:
        return math.inf, status
    if angles:
        joint_angles(frames, fixed, q_raw)
        if not nearest_representation(q_raw, q_prev, lower, upper, continuous, q_out):
            return math.inf, STATUS_JOINT_LIMITS
    elif some_at_risk:
        for i in range(7):
            if flags[F_AT_RISK + i] != 0.0:
                angle = joint_angle(frames, fixed, i)
                value = representation(angle, q_prev[i], lower[i], upper[i], continuous)
                if value != value:  # nan: no allowed value
                    return math.inf, STATUS_JOINT_LIMITS
    if kind == KIND_NEAREST:
        total = 0.0
        for k in range(7):
            total += (q_out[k] - q_prev[k]) ** 2
        return math.sqrt(total), status
    e_e = H[:3, 2]
    x1 = delta * delta
    fitness = constants[K_WEIGHT] * x1
    x3 = 0.0
    if report or constants[K_TASK_ON + 2] != 0.0:
        x3 = x3_singularity(e_o, e_e, constants[K_X3_BOTH_SIGNS] != 0.0)
        fitness += constants[K_WEIGHT + 2] * x3
    x4 = 0.0
    if report or constants[K_TASK_ON + 3] != 0.0:
        x4 = x4_manipulability(e_o, e_e)
        fitness += constants[K_WEIGHT + 3] * x4
    x2 = 0.0
    if obstacles.shape[0] > 0 and (report or x2_on):
        if constants[K_EXACT] != 0.0:
            exact_distances(frames, origins, capsules, obstacles, segments, distances)
        else:
            paper_distances(origins[3], e_o, plane, c[4], obstacles, distances)
        x2 = x2_obstacles(distances, constants[K_XI0], constants[K_XI])
        if x2_on:
            if x2 == math.inf:
                status = STATUS_COLLISION
                fitness = math.inf
            else:
                fitness += constants[K_WEIGHT + 1] * x2
    if report:
        tasks_out[0] = x1
        tasks_out[1] = x2
        tasks_out[2] = x3
        tasks_out[3] = x4
    return fitness, status


@jit
def evaluate(kind, delta, branch, report, target, problem, work):
    """:func:`candidate` as a call.

    The candidate is inlined only into the hot loops of the PSO and the grid
    (:mod:`ssrms_compare.ik_han.search`), which keeps the compile time down.
    """
    return candidate(kind, delta, branch, report, target, problem, work)
