"""The compiled IK-HAN solver: one call per step runs the whole search.

One call of :func:`solve_pose` (or :func:`solve_poses` for many independent poses) does the
complete step of IK-HAN for one target: the elbow-orientation circle, the azimuth search on the
current branch (PSO of eq. 39 or a dense grid with local refinement), the closed form and the
fitness at every candidate, the branch fallback and the final joint angles. Everything runs in
numba-compiled code, so a step costs tens of microseconds and the Python overhead is a few
function calls (see ``benchmarks/bench_ik_han.py`` and ``docs/ik_han.md``).

The search variable is ``delta``, the azimuth measured from the previous solution's e_o
projected on the new circle (the continuous azimuth reference), in the window [-pi, pi)
centred on it: X1 = delta^2.

Search rules, the same for both optimisers:

1. The current branch is the branch of the previous configuration. It is searched first and
   kept whenever it has a feasible azimuth (branch continuity).
2. Joint limits are a hard rule. Tracking (``continuous``) also asks every joint to continue
   within pi of its previous value: a joint that would have to wrap by 2 pi at a limit makes
   the candidate infeasible. Position-level solves take any representation within the
   limits, nearest the seed. The limits are first checked only at the search's result; if it
   violates them the search runs again with every candidate checked.
3. PSO only: if no particle is feasible, the grid searches the current branch (the feasible
   arc may be too short for 15 random particles).
4. If the current branch has nothing feasible, the step *reconfigures*: every branch is
   searched on the grid with any representation within the limits, and the best fitness
   wins (a branch switch or a joint wrap, reported in ``info``).
5. If nothing is feasible the step fails with per-status counts of the grid samples.

Infeasible candidates (singular e_o, open or folded elbow triangle, a joint without an allowed
value, a collision when X2 is on) have fitness ``+inf``.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.ik_han._jit import jit
from ssrms_compare.ik_han.closed_form import (
    BRANCH_COUNT,
    azimuth_on_circle,
    branch_frames,
    branch_of_frames,
    branch_points,
    branch_reach,
    circle_basis,
    forward_frames,
    joint_angle,
    joint_angles,
    nearest_representation,
    orientation_on_circle,
    paper_basis,
    prepare_frames,
    representation,
    target_circle,
)
from ssrms_compare.ik_han.pso import swarm_velocity, wrap_to_window
from ssrms_compare.ik_han.tasks import (
    exact_distances,
    paper_distances,
    x2_obstacles,
    x3_singularity,
    x4_manipulability,
)

__all__ = [
    "CONSTANT_COUNT",
    "INFO_COUNT",
    "MODE_GRID",
    "MODE_PSO",
    "RESULT_FOUND",
    "RESULT_NO_CIRCLE",
    "RESULT_NO_FEASIBLE",
    "STATUS_COLLISION",
    "STATUS_JOINT_LIMITS",
    "configuration_azimuth",
    "feasibility_scan",
    "nearest_solution",
    "solve_pose",
    "solve_poses",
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
CONSTANT_COUNT = 27

# ---------------------------------------------------------------- layout of ``info``
I_RESULT = 0
I_DELTA = 1
I_BRANCH = 2
I_BRANCH_PREV = 3
I_GRID_FALLBACK = 4
I_X = 5  # X1..X4 at 5..8
I_FITNESS = 9
I_X2_ACTIVE = 10  # 1.0: X2 is a task and acted (see _solve_one)
I_EVALUATIONS = 11
I_WRIST_DISTANCE = 12
I_MIN_DISTANCE = 13  # smallest obstacle distance d_i of the X2 model [m] (inf: no obstacle)
I_COUNTS = 14  # 8 status counts of the grid samples of the step
I_PREV_AZIMUTH = 22  # paper azimuth of the previous e_o on its own circle [rad]
I_RECONFIGURED = 23  # 1.0: nothing was feasible on the current branch with continuity
INFO_COUNT = 24

# ---------------------------------------------------------------- layout of ``flags`` (target)
F_CONTINUOUS = 0  # 1.0: tracking, every joint must continue within pi of q_prev
F_ANY_AT_RISK = 1  # 1.0 when some joint can reach a limit (its angle must be checked)
F_AT_RISK = 2  # 7 flags: joint i can reach a limit
F_CHECK_LIMITS = 9  # 1.0: check the joints at risk in the search (else only at the result)
FLAG_COUNT = 10

MODE_PSO = 0
MODE_GRID = 1

RESULT_FOUND = 0
RESULT_NO_CIRCLE = 1
RESULT_NO_FEASIBLE = 2

#: Candidate statuses beyond the geometric ones of :mod:`ssrms_compare.ik_han.closed_form`.
STATUS_JOINT_LIMITS = 5
STATUS_COLLISION = 6

# What a candidate is scored by.
_KIND_FITNESS = 0  # the fitness (41)
_KIND_NEAREST = 1  # the joint distance to the reference configuration

_GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)
_TWO_PI = 2.0 * math.pi
#: Most evaluations one golden-section refinement may use.
_REFINE_BUDGET = 200

# The compiled functions pass three tuples of arrays:
#   problem = (constants, fixed, offsets, lower, upper, capsules, obstacles)   per robot/scene
#   target  = (H, circle, basis, q_prev)                                       per step
#   work    = (e_o, frames, origins, plane, q_raw, q_out, distances, segments, tasks_out,
#              grid scores)


@jit(allocates=True)
def _workspace(n_obstacles, n_capsules, n_grid):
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
def _candidate(kind, delta, branch, report, target, problem, work):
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
    angles = report or kind == _KIND_NEAREST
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
    if kind == _KIND_NEAREST:
        total = 0.0
        for k in range(7):
            total += (q_out[k] - q_prev[k]) ** 2
        return math.sqrt(total), status
    e_e = H[:3, 2]
    x1 = delta * delta
    fitness = constants[K_WEIGHT] * x1
    x3 = 0.0
    if report or constants[K_TASK_ON + 2] != 0.0:
        x3 = x3_singularity(e_o, e_e)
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
def _evaluate(kind, delta, branch, report, target, problem, work):
    """:func:`_candidate` as a call (it is inlined only into the hot loops of the PSO and the
    grid, which keeps the compile time down)."""
    return _candidate(kind, delta, branch, report, target, problem, work)


@jit
def _pso(branch, target, problem, work, rand, history, swarm):
    """PSO (eq. 39) over delta in [-pi, pi) on one branch.

    Args:
        rand: The uniform numbers (layout in :mod:`ssrms_compare.ik_han.pso`).
        history: Output: the swarm best after every generation (0: the initial swarm).
        swarm: (4, particles) scratch: positions, velocities, own bests, their fitness.

    Returns:
        (best delta, best fitness).
    """
    constants = problem[0]
    n = int(constants[K_PARTICLES])
    generations = int(constants[K_ITERATIONS])
    low = -math.pi
    width = _TWO_PI
    x = swarm[0]
    v = swarm[1]
    own = swarm[2]
    own_f = swarm[3]
    best = 0.0
    best_f = math.inf
    for p in range(n):
        v[p] = 0.0
        x[p] = low + width * rand[p]
        f, _ = _candidate(_KIND_FITNESS, x[p], branch, False, target, problem, work)
        own[p] = x[p]
        own_f[p] = f
        if f < best_f:
            best_f = f
            best = x[p]
    history[0] = best_f
    k = n
    inertia = constants[K_INERTIA]
    cognitive = constants[K_COGNITIVE]
    social = constants[K_SOCIAL]
    for g in range(generations):
        swarm_best = best  # synchronous: the swarm best after the previous generation
        for p in range(n):
            v[p] = swarm_velocity(
                v[p], x[p], own[p], swarm_best, rand[k], rand[k + 1], inertia, cognitive, social,
                width,
            )  # fmt: skip
            k += 2
            x[p] = wrap_to_window(x[p] + v[p], low, width)
            f, _ = _candidate(_KIND_FITNESS, x[p], branch, False, target, problem, work)
            if f < own_f[p]:
                own_f[p] = f
                own[p] = x[p]
            if f < best_f:
                best_f = f
                best = x[p]
        history[g + 1] = best_f
    return best, best_f


@jit
def _golden(kind, branch, a, b, target, problem, work):
    """Golden-section search of the score on [a, b] down to ``constants[K_REFINE_TOL]``.

    Infeasible points score ``+inf``, so a bracket that contains a feasibility boundary
    converges to the boundary when the score decreases toward it.

    Returns:
        (best point, its score, evaluations).
    """
    tolerance = problem[0][K_REFINE_TOL]
    c1 = b - _GOLDEN * (b - a)
    c2 = a + _GOLDEN * (b - a)
    f1, _ = _evaluate(kind, c1, branch, False, target, problem, work)
    f2, _ = _evaluate(kind, c2, branch, False, target, problem, work)
    evaluations = 2
    while b - a > tolerance and evaluations < _REFINE_BUDGET:
        if f1 <= f2:
            b = c2
            c2 = c1
            f2 = f1
            c1 = b - _GOLDEN * (b - a)
            f1, _ = _evaluate(kind, c1, branch, False, target, problem, work)
        else:
            a = c1
            c1 = c2
            f1 = f2
            c2 = a + _GOLDEN * (b - a)
            f2, _ = _evaluate(kind, c2, branch, False, target, problem, work)
        evaluations += 1
    if f1 <= f2:
        return c1, f1, evaluations
    return c2, f2, evaluations


@jit
def _scan(kind, branch, target, problem, work, counts):
    """Dense grid over [-pi, pi) on one branch, then golden section around its local minima.

    The grid has ``constants[K_GRID]`` points. Every sample that is not above its two
    neighbours (an infeasible neighbour counts as +inf, the grid is periodic) is refined by
    golden section between its neighbours; this finds the interior minima and the minima on
    a feasibility boundary (the arm stretched, say), which the samples alone approach only to
    one grid step. The best of all samples and refinements is returned; a basin or a
    feasible arc narrower than one grid step can be missed. ``counts[status]`` is
    incremented per sample.

    Returns:
        (best delta, best score, best grid score, evaluations).
    """
    constants = problem[0]
    values = work[9]
    points = int(constants[K_GRID])
    step = _TWO_PI / points
    best = 0.0
    best_f = math.inf
    for j in range(points):
        delta = -math.pi + j * step
        f, status = _candidate(kind, delta, branch, False, target, problem, work)
        values[j] = f
        counts[status] += 1
        if f < best_f:
            best_f = f
            best = delta
    grid_f = best_f
    evaluations = points
    if best_f == math.inf:
        return best, best_f, grid_f, evaluations
    for j in range(points):
        f = values[j]
        if f == math.inf or f > values[j - 1] or f > values[(j + 1) % points]:
            continue
        delta = -math.pi + j * step
        x, fx, used = _golden(kind, branch, delta - step, delta + step, target, problem, work)
        evaluations += used
        if fx < best_f:
            best_f = fx
            best = x
    return wrap_to_window(best, -math.pi, _TWO_PI), best_f, grid_f, evaluations


@jit(allocates=True)
def _frames_azimuth(frames, origins, constants):
    """The paper-reference azimuth of a configuration's e_o on its own circle, in [0, 2 pi)."""
    H = np.eye(4)
    for r in range(3):
        for k in range(3):
            H[r, k] = frames[7, r, k]
        H[r, 3] = origins[7, r]
    circle = np.empty(6)
    basis = np.empty(6)
    if not target_circle(H, constants[K_C : K_C + 9], circle):
        return math.nan
    paper_basis(circle, basis)
    return wrap_to_window(azimuth_on_circle(basis, frames[4, :, 2]), 0.0, _TWO_PI)


@jit(allocates=True)
def configuration_azimuth(q, constants, fixed, offsets):
    """The paper-reference azimuth [rad] of configuration q's e_o, in [0, 2 pi) (nan: none)."""
    frames = np.empty((8, 3, 3))
    origins = np.empty((8, 3))
    forward_frames(q, fixed, offsets, frames, origins)
    return _frames_azimuth(frames, origins, constants)


@jit
def _set_continuity(flags, continuous, q_prev, lower, upper):
    """Fill ``flags``: the continuity rule and which joints can reach a limit.

    Continuous (tracking): a joint's value stays within pi of q_prev, so it can reach a limit
    only if ``q_prev - pi < lower`` or ``q_prev + pi > upper``. Otherwise: any representation
    may be taken, and a joint whose limits contain [-pi, pi] never binds.
    """
    flags[F_CONTINUOUS] = 1.0 if continuous else 0.0
    any_at_risk = False
    for i in range(7):
        if continuous:
            at_risk = q_prev[i] - math.pi < lower[i] or q_prev[i] + math.pi > upper[i]
        else:
            at_risk = lower[i] > -math.pi or upper[i] < math.pi
        flags[F_AT_RISK + i] = 1.0 if at_risk else 0.0
        any_at_risk = any_at_risk or at_risk
    flags[F_ANY_AT_RISK] = 1.0 if any_at_risk else 0.0
    flags[F_CHECK_LIMITS] = 0.0


@jit(allocates=True)
def _target(H, q_prev, continuous, problem, work, info):
    """The ``target`` tuple of a step: circle, basis from the previous e_o, continuity flags.

    Returns:
        (target, branch of q_prev, whether the target has a circle).
    """
    constants, fixed, offsets, lower, upper = problem[:5]
    frames, origins = work[1], work[2]
    c = constants[K_C : K_C + 9]
    circle = np.empty(6)
    basis = np.empty(6)
    flags = np.empty(FLAG_COUNT)
    has_circle = target_circle(H, c, circle)
    info[I_WRIST_DISTANCE] = circle[5]
    forward_frames(q_prev, fixed, offsets, frames, origins)
    info[I_PREV_AZIMUTH] = _frames_azimuth(frames, origins, constants)
    branch_prev = branch_of_frames(frames, origins, c)
    if has_circle and not circle_basis(circle, frames[4, :, 2], basis):
        paper_basis(circle, basis)
    prepare_frames(H, c, frames, origins)
    _set_continuity(flags, continuous, q_prev, lower, upper)
    return (H, circle, basis, q_prev, flags), branch_prev, has_circle


@jit(allocates=True)
def _search(mode, branch, target, problem, work, rand, history, counts):
    """The method's optimiser on one branch: PSO (then the grid if no particle is feasible)
    or the grid.

    Returns:
        (best delta, best fitness, 1.0 if the PSO fell back to the grid, evaluations).
    """
    constants = problem[0]
    best = 0.0
    best_f = math.inf
    evaluations = 0
    grid_fallback = 0.0
    if mode == MODE_PSO:
        swarm = np.empty((4, int(constants[K_PARTICLES])))
        best, best_f = _pso(branch, target, problem, work, rand, history, swarm)
        evaluations += int(constants[K_PARTICLES]) * (1 + int(constants[K_ITERATIONS]))
    if best_f == math.inf:
        grid_fallback = 1.0 if mode == MODE_PSO else 0.0
        best, best_f, grid_f, used = _scan(_KIND_FITNESS, branch, target, problem, work, counts)
        evaluations += used
        if mode == MODE_GRID:
            history[0] = grid_f
            history[1] = best_f
    return best, best_f, grid_fallback, evaluations


@jit(allocates=True)
def _solve_one(H, q_prev, mode, continuous, problem, rand, out_q, info, history):
    """One IK-HAN step (see the module docstring for the rules)."""
    constants, lower, upper = problem[0], problem[3], problem[4]
    capsules, obstacles = problem[5], problem[6]
    info[:] = math.nan
    history[:] = math.nan
    out_q[:] = q_prev
    work = _workspace(obstacles.shape[0], capsules.shape[0], int(constants[K_GRID]))
    counts = np.zeros(8)
    target, branch_prev, has_circle = _target(H, q_prev, continuous, problem, work, info)
    if not has_circle:
        info[I_RESULT] = RESULT_NO_CIRCLE
        return
    info[I_BRANCH_PREV] = branch_prev
    grid_fallback = 0.0
    reconfigured = 0.0
    evaluations = 0
    branch = branch_prev
    flags = target[4]
    # 1. The current branch, by the method's optimiser (the PSO falls back to the grid). The
    #    joint limits are first checked only at the result: when the optimum found without
    #    them is within the limits it is the optimum with them; otherwise search again with
    #    every candidate checked.
    best, best_f, grid_fallback, used = _search(
        mode, branch, target, problem, work, rand, history, counts
    )
    evaluations += used
    if best_f < math.inf and flags[F_ANY_AT_RISK] != 0.0:
        _, status = _evaluate(_KIND_FITNESS, best, branch, True, target, problem, work)
        if status == STATUS_JOINT_LIMITS:
            flags[F_CHECK_LIMITS] = 1.0
            best, best_f, grid_fallback, used = _search(
                mode, branch, target, problem, work, rand, history, counts
            )
            evaluations += used
    # 2. Nothing feasible: reconfigure. Every branch on the grid, and any representation of
    #    the angles within the limits (tracking gives up continuity here, and says so).
    if best_f == math.inf:
        reconfigured = 1.0
        _set_continuity(flags, False, q_prev, lower, upper)
        flags[F_CHECK_LIMITS] = 1.0
        for other in range(BRANCH_COUNT):
            if other == branch_prev and not continuous:
                continue  # already searched with this rule
            d_other, f_other, _, used = _scan(_KIND_FITNESS, other, target, problem, work, counts)
            evaluations += used
            if f_other < best_f:
                best_f = f_other
                best = d_other
                branch = other
    info[I_GRID_FALLBACK] = grid_fallback
    info[I_RECONFIGURED] = reconfigured
    info[I_EVALUATIONS] = evaluations
    info[I_COUNTS : I_COUNTS + 8] = counts
    if best_f == math.inf:
        info[I_RESULT] = RESULT_NO_FEASIBLE
        return
    # X2 is active when the arm, keeping its elbow orientation (delta = 0 on its branch), would
    # be inside the safety distance of an obstacle: the step where the task acts, whether or
    # not the chosen solution ends up beyond d_s (the optimum usually sits right on it).
    safety_distance = constants[K_XI0] + constants[K_XI]
    distances = work[6]
    x2_on = constants[K_TASK_ON + 1] != 0.0 and obstacles.shape[0] > 0
    kept_inside = False
    if x2_on:
        _, status = _evaluate(_KIND_FITNESS, 0.0, branch_prev, False, target, problem, work)
        if status == 0 or status == STATUS_COLLISION:
            for k in range(distances.shape[0]):
                kept_inside = kept_inside or distances[k] < safety_distance
    fitness, status = _evaluate(_KIND_FITNESS, best, branch, True, target, problem, work)
    if status != 0:  # cannot happen: the same candidate was feasible in the search
        info[I_RESULT] = RESULT_NO_FEASIBLE
        return
    tasks_out = work[8]
    out_q[:] = work[5]
    info[I_RESULT] = RESULT_FOUND
    info[I_DELTA] = wrap_to_window(best, -math.pi, _TWO_PI)
    info[I_BRANCH] = branch
    info[I_X : I_X + 4] = tasks_out
    info[I_FITNESS] = fitness
    min_distance = math.inf
    for k in range(distances.shape[0]):
        min_distance = min(min_distance, distances[k])
    info[I_MIN_DISTANCE] = min_distance
    active = x2_on and (kept_inside or min_distance < safety_distance)
    info[I_X2_ACTIVE] = 1.0 if active else 0.0


@jit(allocates=True)
def solve_pose(
    H, q_prev, mode, continuous, constants, fixed, offsets, lower, upper, capsules, obstacles,
    rand, out_q, info, history,
):  # fmt: skip
    """One IK-HAN step for target ``H`` (4x4) from ``q_prev`` [rad].

    Args:
        H: Target pose, 4x4 homogeneous.
        q_prev: Previous configuration [rad] (gives the branch, the azimuth reference and the
            representation of every angle).
        mode: :data:`MODE_PSO` or :data:`MODE_GRID`.
        continuous: Tracking: every joint continues within pi of q_prev (a 2 pi jump at a
            limit is infeasible) until nothing is feasible; otherwise (position level) any
            representation within the limits, nearest q_prev.
        constants: :data:`CONSTANT_COUNT` floats (see the ``K_*`` layout).
        fixed, offsets, lower, upper: From :func:`~ssrms_compare.ik_han.closed_form.kinematic_constants`.
        capsules: (n, 7) link capsules; obstacles: (m, 4) spheres.
        rand: :func:`~ssrms_compare.ik_han.pso.random_count` uniform numbers (unused by the grid).
        out_q: Output configuration [rad] (``q_prev`` when nothing is found).
        info: Output, :data:`INFO_COUNT` floats (see the ``I_*`` layout).
        history: Output, at least iterations + 1 floats: the swarm best after every generation
            (the grid: its best sample, then the refined best).
    """
    problem = (constants, fixed, offsets, lower, upper, capsules, obstacles)
    _solve_one(H, q_prev, mode, continuous, problem, rand, out_q, info, history)


@jit(allocates=True)
def solve_poses(
    Hs, q_prevs, mode, continuous, constants, fixed, offsets, lower, upper, capsules, obstacles,
    rands, out_q, info, history,
):  # fmt: skip
    """:func:`solve_pose` for N independent poses (the first axis of every per-pose array)."""
    problem = (constants, fixed, offsets, lower, upper, capsules, obstacles)
    for i in range(Hs.shape[0]):
        _solve_one(
            Hs[i], q_prevs[i], mode, continuous, problem, rands[i], out_q[i], info[i], history[i]
        )


@jit
def _polish(kind, branch, x, target, problem, work):
    """Newton steps on the score's central differences from a golden-section minimum.

    Golden section locates a smooth minimum only to about sqrt(machine epsilon) in the
    variable (the score is flat there); the root of the derivative is sharp. Steps that leave
    the feasible set, meet a non-convex score or move more than ``1e-4`` rad are refused (a
    minimum on a feasibility boundary stays where golden section put it).

    Returns:
        (point, its score).
    """
    h = 1e-5
    f0, _ = _evaluate(kind, x, branch, False, target, problem, work)
    for _ in range(4):
        f_minus, _ = _evaluate(kind, x - h, branch, False, target, problem, work)
        f_plus, _ = _evaluate(kind, x + h, branch, False, target, problem, work)
        curvature = (f_plus - 2.0 * f0 + f_minus) / (h * h)
        if not (f_minus < math.inf and f_plus < math.inf and curvature > 0.0):
            break
        step = -(f_plus - f_minus) / (2.0 * h) / curvature
        if not abs(step) < 1e-4:
            break
        f_new, _ = _evaluate(kind, x + step, branch, False, target, problem, work)
        if not f_new < math.inf:
            break
        x += step
        f0 = f_new
        if abs(step) < 1e-14:
            break
    return x, f0


@jit(allocates=True)
def nearest_solution(H, q_ref, constants, fixed, offsets, lower, upper, out_q, counts):
    """The exact solution within limits nearest ``q_ref`` over all azimuths and branches.

    On each of the 8 branches a grid of ``constants[K_GRID]`` azimuths, golden section on its
    local minima and Newton steps on the best (:func:`_polish`); the best branch wins. The
    result is reproducible to about 1e-10 rad.

    Args:
        counts: Output, 8 status counts of the grid samples.

    Returns:
        The Euclidean joint distance [rad] (``inf``: no solution; ``-1``: no circle).
    """
    problem = (constants, fixed, offsets, lower, upper, np.empty((0, 7)), np.empty((0, 4)))
    work = _workspace(0, 0, int(constants[K_GRID]))
    counts[:] = 0.0
    info = np.empty(INFO_COUNT)
    target, _, has_circle = _target(H, q_ref, False, problem, work, info)
    if not has_circle:
        return -1.0
    best_cost = math.inf
    for branch in range(BRANCH_COUNT):
        delta, cost, _, _ = _scan(_KIND_NEAREST, branch, target, problem, work, counts)
        if cost < math.inf:
            delta, cost = _polish(_KIND_NEAREST, branch, delta, target, problem, work)
        if cost < best_cost:
            _evaluate(_KIND_NEAREST, delta, branch, True, target, problem, work)
            best_cost = cost
            out_q[:] = work[5]
    return best_cost


@jit(allocates=True)
def feasibility_scan(H, constants, fixed, offsets, lower, upper, counts):
    """Sample ``constants[K_GRID]`` azimuths x 8 branches (joint limits included) until one
    is feasible.

    Args:
        counts: Output, 8 status counts of the samples taken (all of them when none is
            feasible; ``counts[0] == 1`` when one is).

    Returns:
        False when the target has no circle.
    """
    problem = (constants, fixed, offsets, lower, upper, np.empty((0, 7)), np.empty((0, 4)))
    work = _workspace(0, 0, 0)
    counts[:] = 0.0
    info = np.empty(INFO_COUNT)
    q_ref = np.zeros(7)
    target, _, has_circle = _target(H, q_ref, False, problem, work, info)
    if not has_circle:
        return False
    points = int(constants[K_GRID])
    step = _TWO_PI / points
    for branch in range(BRANCH_COUNT):
        for j in range(points):
            delta = -math.pi + j * step
            _, status = _evaluate(_KIND_NEAREST, delta, branch, False, target, problem, work)
            counts[status] += 1
            if status == 0:
                return True
    return True
