"""The layouts of the float arrays the compiled IK-HAN code passes, and the statuses it returns.

The compiled functions take few arguments: three tuples of arrays, each array a fixed layout of
floats indexed by the names below (numba freezes these module-level integers into the compiled
code, so this module is part of the cache key of :mod:`ssrms_compare.ik_han._jit`)::

    problem = (constants, fixed, offsets, lower, upper, capsules, obstacles)   per robot/scene
    target  = (H, circle, basis, q_prev, flags)                                per step
    work    = (e_o, frames, origins, plane, q_raw, q_out, distances, segments, tasks_out,
               grid scores)                                                    per search

``constants`` (``K_*``, :func:`solver_constants` fills it), ``info`` (``I_*``, the output of a
step) and ``flags`` (``F_*``, the joint-limit rule of a target).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "CONSTANT_COUNT",
    "FLAG_COUNT",
    "INFO_COUNT",
    "KIND_FITNESS",
    "KIND_NEAREST",
    "MODE_GRID",
    "MODE_PSO",
    "RESULT_FOUND",
    "RESULT_NO_CIRCLE",
    "RESULT_NO_FEASIBLE",
    "STATUS_COLLISION",
    "STATUS_JOINT_LIMITS",
    "solver_constants",
]

# ---------------------------------------------------------------- layout of ``constants``
K_C = 0  # c0..c8 [m]
K_WEIGHT = 9  # lambda1..4, zero for a task switched off
K_TASK_ON = 13  # 1.0 when X1..X4 is a task
K_EXACT = 17  # 1.0: X2 "exact", 0.0: X2 "paper"
K_XI0 = 18  # collision distance xi_0 [m]
K_XI = 19  # safety margin xi [m]
K_INERTIA = 20
K_COGNITIVE = 21
K_SOCIAL = 22
K_PARTICLES = 23
K_ITERATIONS = 24
K_GRID = 25  # grid points over the window
K_REFINE_TOL = 26  # golden-section bracket width to stop at [rad]
K_X3_BOTH_SIGNS = 27  # 1.0: X3 "abs" (both signs of e_o), 0.0: X3 as printed (eq. 49)
K_HOLD_STILL = 28  # 1.0: at a target the arm is already at, move only if the fitness improves
CONSTANT_COUNT = 29

# ---------------------------------------------------------------- layout of ``info``
I_RESULT = 0
I_DELTA = 1
I_BRANCH = 2
I_BRANCH_PREV = 3
I_GRID_FALLBACK = 4
I_X = 5  # X1..X4 at 5..8
I_FITNESS = 9
I_X2_ACTIVE = 10  # 1.0: X2 is a task and acted (see solver._solve_one)
I_EVALUATIONS = 11
I_WRIST_DISTANCE = 12
I_MIN_DISTANCE = 13  # smallest obstacle distance d_i of the X2 model [m] (inf: no obstacle)
I_COUNTS = 14  # 8 status counts of the grid samples of the step
I_PREV_AZIMUTH = 22  # paper azimuth of the previous e_o on its own circle [rad]
I_RECONFIGURED = 23  # 1.0: nothing was feasible on the current branch with continuity
I_HELD = 24  # 1.0: the hold rule kept q_prev (the search found nothing better than staying)
INFO_COUNT = 25

# ---------------------------------------------------------------- layout of ``flags`` (target)
F_CONTINUOUS = 0  # 1.0: tracking, every joint must continue within pi of q_prev
F_ANY_AT_RISK = 1  # 1.0 when some joint can reach a limit (its angle must be checked)
F_AT_RISK = 2  # 7 flags: joint i can reach a limit
F_CHECK_LIMITS = 9  # 1.0: check the joints at risk in the search (else only at the result)
FLAG_COUNT = 10

# ---------------------------------------------------------------- codes
#: The optimiser of a step: the PSO of eq. (39) or the dense grid.
MODE_PSO = 0
MODE_GRID = 1

#: The result of a step (``info[I_RESULT]``).
RESULT_FOUND = 0
RESULT_NO_CIRCLE = 1
RESULT_NO_FEASIBLE = 2

#: Candidate statuses beyond the geometric ones of :mod:`ssrms_compare.ik_han.closed_form`.
STATUS_JOINT_LIMITS = 5
STATUS_COLLISION = 6

#: What a candidate is scored by: the fitness (41), or the joint distance to the reference.
KIND_FITNESS = 0
KIND_NEAREST = 1


def solver_constants(
    c: np.ndarray,
    *,
    weights: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0),
    tasks_on: tuple[bool, ...] = (False, False, False, False),
    exact: bool = True,
    collision_distance_m: float = 0.0,
    safety_margin_m: float = 0.0,
    inertia: float = 0.0,
    cognitive: float = 0.0,
    social: float = 0.0,
    particles: int = 0,
    iterations: int = 0,
    grid_points: int = 0,
    refine_tolerance_rad: float = 0.0,
    x3_both_signs: bool = False,
    hold_still: bool = False,
) -> np.ndarray:
    """The ``constants`` array (:data:`CONSTANT_COUNT` floats) of the compiled search.

    Args:
        c: Link parameters c0..c8 [m].
        weights: lambda1..lambda4 of eq. (41); a task switched off gets weight 0.
        tasks_on: Whether X1..X4 is a task.
        exact: X2's distance model: ``True`` the link capsules, ``False`` the paper's box.
        collision_distance_m: xi_0 [m].
        safety_margin_m: xi [m].
        inertia: w of eq. (39).
        cognitive: h1 of eq. (39).
        social: h2 of eq. (39).
        particles: Swarm size.
        iterations: Generations after the initial swarm.
        grid_points: Azimuth samples per branch of the grid.
        refine_tolerance_rad: Golden-section bracket width to stop at [rad].
        x3_both_signs: X3 with both signs of e_o (option ``x3 = "abs"``); ``False``: eq. (49).
        hold_still: The hold rule (option ``hold_still``): in tracking, when the target is the
            pose the arm is already at, the step keeps q_prev unless the search found a
            strictly lower fitness than staying put (delta = 0).
    """
    constants = np.zeros(CONSTANT_COUNT)
    constants[K_C : K_C + 9] = c
    for k in range(4):
        constants[K_TASK_ON + k] = 1.0 if tasks_on[k] else 0.0
        constants[K_WEIGHT + k] = weights[k] if tasks_on[k] else 0.0
    constants[K_EXACT] = 1.0 if exact else 0.0
    constants[K_XI0] = collision_distance_m
    constants[K_XI] = safety_margin_m
    constants[K_INERTIA] = inertia
    constants[K_COGNITIVE] = cognitive
    constants[K_SOCIAL] = social
    constants[K_PARTICLES] = particles
    constants[K_ITERATIONS] = iterations
    constants[K_GRID] = grid_points
    constants[K_REFINE_TOL] = refine_tolerance_rad
    constants[K_X3_BOTH_SIGNS] = 1.0 if x3_both_signs else 0.0
    constants[K_HOLD_STILL] = 1.0 if hold_still else 0.0
    return constants
