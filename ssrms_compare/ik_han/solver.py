"""The compiled IK-HAN solver: one call per step runs the whole search.

One call of :func:`solve_pose` (or :func:`solve_poses` for many independent poses) does the
complete step of IK-HAN for one target: the elbow-orientation circle, the azimuth search on the
current branch (PSO of eq. 39 or a dense grid with local refinement), the closed form and the
fitness at every candidate, the branch fallback and the final joint angles. Everything runs in
numba-compiled code, so a step costs tens of microseconds and the Python overhead is a few
function calls (see ``benchmarks/bench_ik_han.py`` and ``docs/ik_han.md``).

This module holds the drivers: the step (:func:`solve_pose`, :func:`solve_poses`), the nearest
configuration (:func:`nearest_solution`) and the reachability scan (:func:`feasibility_scan`).
A candidate is scored by :mod:`ssrms_compare.ik_han.fitness` (eq. 41), one branch is searched
by :mod:`ssrms_compare.ik_han.search` (PSO or grid); the array layouts are
:mod:`ssrms_compare.ik_han.layout`.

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
5. If still nothing is feasible, the reachability scan of :func:`feasibility_scan` runs (the
   same absolute azimuths, then golden section between the samples on how far the elbow
   triangle is from closing): near the workspace boundary the feasible arc is narrower than
   the grid step, and this makes the step find a solution whenever the scan (and so
   :func:`ssrms_compare.ik_han.queries.unreachable_reason`) says there is one. The normal
   path never gets here, so its numbers are those of the grid and the PSO.
6. If nothing is feasible the step fails with per-status counts of the grid samples.
7. The hold rule (``constants[K_HOLD_STILL]``, option ``hold_still``): in tracking, when the
   target is the pose the arm is already at (FK(q_prev) within 1e-9 m and 1e-9 in every
   rotation entry), staying put (delta = 0 on the current branch, which is q_prev) is scored
   too and the step moves only if the search found a strictly lower fitness. The target of a
   moving trajectory is never the pose the arm is at, so the rule binds only while it holds.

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
    circle_basis,
    orientation_on_circle,
    paper_basis,
    prepare_frames,
    target_circle,
)
from ssrms_compare.ik_han.fitness import evaluate, workspace
from ssrms_compare.ik_han.forward import branch_of_frames, forward_frames
from ssrms_compare.ik_han.layout import (
    F_ANY_AT_RISK,
    F_AT_RISK,
    F_CHECK_LIMITS,
    F_CONTINUOUS,
    FLAG_COUNT,
    I_BRANCH,
    I_BRANCH_PREV,
    I_COUNTS,
    I_DELTA,
    I_EVALUATIONS,
    I_FITNESS,
    I_GRID_FALLBACK,
    I_HELD,
    I_MIN_DISTANCE,
    I_PREV_AZIMUTH,
    I_RECONFIGURED,
    I_RESULT,
    I_WRIST_DISTANCE,
    I_X,
    I_X2_ACTIVE,
    INFO_COUNT,
    K_C,
    K_GRID,
    K_HOLD_STILL,
    K_TASK_ON,
    K_WEIGHT,
    K_XI,
    K_XI0,
    KIND_FITNESS,
    KIND_NEAREST,
    RESULT_FOUND,
    RESULT_NO_CIRCLE,
    RESULT_NO_FEASIBLE,
    STATUS_COLLISION,
    STATUS_JOINT_LIMITS,
)
from ssrms_compare.ik_han.pso import wrap_to_window
from ssrms_compare.ik_han.search import (
    FALLBACK_GRID_POINTS,
    branch_search,
    close_triangle,
    grid_search,
    polish,
    triangle_gap,
)

__all__ = [
    "configuration_azimuth",
    "feasibility_scan",
    "nearest_solution",
    "solve_pose",
    "solve_poses",
]

_TWO_PI = 2.0 * math.pi


@jit(inline=True)
def _copy_into(destination, start, source):
    """``destination[start : start + len(source)] = source``, element by element.

    A slice assignment of an array compiles numba's shape-mismatch error (string formatting of
    the shapes, about 3 s of compilation in every process that compiles it); a loop has no
    shape to check and copies the same values.
    """
    for k in range(source.shape[0]):
        destination[start + k] = source[k]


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


@jit
def _at_pose(H, q_prev, fixed, offsets, frames, origins):
    """Whether FK(q_prev) is the pose H (1e-9 m, 1e-9 per rotation entry)."""
    forward_frames(q_prev, fixed, offsets, frames, origins)
    for r in range(3):
        if abs(origins[7, r] - H[r, 3]) > 1e-9:
            return False
        for k in range(3):
            if abs(frames[7, r, k] - H[r, k]) > 1e-9:
                return False
    return True


@jit(allocates=True)
def _solve_one(H, q_prev, mode, continuous, problem, rand, out_q, info, history):
    """One IK-HAN step (see the module docstring for the rules)."""
    constants, lower, upper = problem[0], problem[3], problem[4]
    capsules, obstacles = problem[5], problem[6]
    info[:] = math.nan
    history[:] = math.nan
    _copy_into(out_q, 0, q_prev)
    work = workspace(obstacles.shape[0], capsules.shape[0], int(constants[K_GRID]))
    counts = np.zeros(8)
    hold = (
        constants[K_HOLD_STILL] != 0.0
        and continuous
        and _at_pose(H, q_prev, problem[1], problem[2], work[1], work[2])
    )
    info[I_HELD] = 0.0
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
    best, best_f, grid_fallback, used = branch_search(
        mode, branch, target, problem, work, rand, history, counts
    )
    evaluations += used
    if best_f < math.inf and flags[F_ANY_AT_RISK] != 0.0:
        _, status = evaluate(KIND_FITNESS, best, branch, True, target, problem, work)
        if status == STATUS_JOINT_LIMITS:
            flags[F_CHECK_LIMITS] = 1.0
            best, best_f, grid_fallback, used = branch_search(
                mode, branch, target, problem, work, rand, history, counts
            )
            evaluations += used
    # 1b. The hold rule (rule 7): at the pose the arm is at, stay unless the search found better.
    if hold and best_f < math.inf:
        stay_f, stay_status = evaluate(KIND_FITNESS, 0.0, branch, False, target, problem, work)
        evaluations += 1
        if stay_status == 0 and stay_f <= best_f:
            best = 0.0
            best_f = stay_f
            info[I_HELD] = 1.0
    # 2. Nothing feasible: reconfigure. Every branch on the grid, and any representation of
    #    the angles within the limits (tracking gives up continuity here, and says so).
    if best_f == math.inf:
        reconfigured = 1.0
        _set_continuity(flags, False, q_prev, lower, upper)
        flags[F_CHECK_LIMITS] = 1.0
        for other in range(BRANCH_COUNT):
            if other == branch_prev and not continuous:
                continue  # already searched with this rule
            d_other, f_other, _, used = grid_search(
                KIND_FITNESS, other, target, problem, work, counts
            )
            evaluations += used
            if f_other < best_f:
                best_f = f_other
                best = d_other
                branch = other
    # 3. Still nothing: the reachability scan (absolute azimuths, then between the samples),
    #    so that the step finds a solution whenever feasibility_scan says there is one.
    chosen = target
    scan_delta = math.nan
    if best_f == math.inf:
        scan = _scan_target(target, problem, work)
        found, scan_branch, delta0 = _scan(KIND_FITNESS, scan, problem, work, np.zeros(8))
        if found:
            chosen = scan
            best = delta0
            branch = scan_branch
            best_f = 0.0
            orientation_on_circle(target[1], scan[2], delta0, work[0])
            scan_delta = azimuth_on_circle(target[2], work[0])
    info[I_GRID_FALLBACK] = grid_fallback
    info[I_RECONFIGURED] = reconfigured
    info[I_EVALUATIONS] = evaluations
    _copy_into(info, I_COUNTS, counts)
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
        _, status = evaluate(KIND_FITNESS, 0.0, branch_prev, False, target, problem, work)
        if status == 0 or status == STATUS_COLLISION:
            for k in range(distances.shape[0]):
                kept_inside = kept_inside or distances[k] < safety_distance
    fitness, status = evaluate(KIND_FITNESS, best, branch, True, chosen, problem, work)
    if status != 0:  # cannot happen: the same candidate was feasible in the search
        info[I_RESULT] = RESULT_NO_FEASIBLE
        return
    tasks_out = work[8]
    if scan_delta == scan_delta:  # X1 and delta in the step's own azimuth reference
        fitness += constants[K_WEIGHT] * (scan_delta * scan_delta - tasks_out[0])
        tasks_out[0] = scan_delta * scan_delta
        best = scan_delta
    _copy_into(out_q, 0, work[5])
    info[I_RESULT] = RESULT_FOUND
    info[I_DELTA] = wrap_to_window(best, -math.pi, _TWO_PI)
    info[I_BRANCH] = branch
    _copy_into(info, I_X, tasks_out)
    info[I_FITNESS] = fitness
    min_distance = math.inf
    for k in range(distances.shape[0]):
        min_distance = min(min_distance, distances[k])
    info[I_MIN_DISTANCE] = min_distance
    active = x2_on and (kept_inside or min_distance < safety_distance)
    info[I_X2_ACTIVE] = 1.0 if active else 0.0


def solve_pose(
    H, q_prev, mode, continuous, constants, fixed, offsets, lower, upper, capsules, obstacles,
    rand, out_q, info, history,
):  # fmt: skip
    """One IK-HAN step for target ``H`` (4x4) from ``q_prev`` [rad].

    A Python function around the compiled step (``_solve_one``, which takes the problem's
    arrays as one tuple): a compiled wrapper compiled for as long as its callee again (LLVM
    re-optimises what it inlines), on the first run's longest chain of compilations.

    Args:
        H: Target pose, 4x4 homogeneous.
        q_prev: Previous configuration [rad] (gives the branch, the azimuth reference and the
            representation of every angle).
        mode: ``MODE_PSO`` or ``MODE_GRID`` (:mod:`ssrms_compare.ik_han.layout`).
        continuous: Tracking: every joint continues within pi of q_prev (a 2 pi jump at a
            limit is infeasible) until nothing is feasible; otherwise (position level) any
            representation within the limits, nearest q_prev.
        constants: :data:`~ssrms_compare.ik_han.layout.CONSTANT_COUNT` floats (the ``K_*``
            layout of :mod:`ssrms_compare.ik_han.layout`).
        fixed: (7, 3, 3) fixed joint rotations (these four arrays are the fields of
            :func:`~ssrms_compare.ik_han.geometry.kinematic_constants`).
        offsets: (7, 3) origin of frame i in frame i-1 [m].
        lower: Lower joint limits [rad].
        upper: Upper joint limits [rad].
        capsules: (n, 7) link capsules (:func:`~ssrms_compare.ik_han.tasks.capsule_array`).
        obstacles: (m, 4) spheres: centre, radius [m].
        rand: :func:`~ssrms_compare.ik_han.pso.random_count` uniform numbers (unused by the grid).
        out_q: Output configuration [rad] (``q_prev`` when nothing is found).
        info: Output, ``INFO_COUNT`` floats (the ``I_*`` layout).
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


@jit(allocates=True)
def nearest_solution(H, q_ref, constants, fixed, offsets, lower, upper, out_q, counts):
    """The exact solution within limits nearest ``q_ref`` over all azimuths and branches.

    On each of the 8 branches a grid of ``constants[K_GRID]`` azimuths, golden section on its
    local minima and Newton steps on the best (:func:`polish`); the best branch wins. The
    result is reproducible to about 1e-10 rad. When no grid sample is feasible (a target at
    the workspace boundary), the solution at the azimuth found by the scan of
    :func:`feasibility_scan`.

    Args:
        H: Target pose, 4x4 homogeneous.
        q_ref: Reference configuration [rad].
        constants: The ``K_*`` constants; ``K_GRID`` and ``K_REFINE_TOL`` set the search.
        fixed: As in :func:`solve_pose`.
        offsets: As in :func:`solve_pose`.
        lower: As in :func:`solve_pose`.
        upper: As in :func:`solve_pose`.
        out_q: Output, the configuration [rad] (unchanged when none is found).
        counts: Output, 8 status counts of the grid samples.

    Returns:
        The Euclidean joint distance [rad] (``inf``: no solution; ``-1``: no circle).
    """
    problem = (constants, fixed, offsets, lower, upper, np.empty((0, 7)), np.empty((0, 4)))
    work = workspace(0, 0, int(constants[K_GRID]))
    counts[:] = 0.0
    info = np.empty(INFO_COUNT)
    target, _, has_circle = _target(H, q_ref, False, problem, work, info)
    if not has_circle:
        return -1.0
    best_cost = math.inf
    for branch in range(BRANCH_COUNT):
        delta, cost, _, _ = grid_search(KIND_NEAREST, branch, target, problem, work, counts)
        if cost < math.inf:
            delta, cost = polish(KIND_NEAREST, branch, delta, target, problem, work)
        if cost < best_cost:
            evaluate(KIND_NEAREST, delta, branch, True, target, problem, work)
            best_cost = cost
            _copy_into(out_q, 0, work[5])
    if best_cost == math.inf:  # the feasible arcs are narrower than the grid step
        scan = _scan_target(target, problem, work)
        found, branch, delta = _scan(KIND_NEAREST, scan, problem, work, np.zeros(8))
        if found:
            best_cost, _ = evaluate(KIND_NEAREST, delta, branch, True, scan, problem, work)
            _copy_into(out_q, 0, work[5])
    return best_cost


@jit(allocates=True)
def _scan_target(target, problem, work):
    """``target`` with the azimuth basis of q = 0 (the absolute azimuths of the scan)."""
    info = np.empty(INFO_COUNT)
    zero, _, _ = _target(target[0], np.zeros(7), False, problem, work, info)
    return (target[0], target[1], zero[2], target[3], target[4])


@jit(allocates=True)
def _scan(kind, target, problem, work, counts):
    """The reachability scan: a feasible (branch, delta) on the 8 branches, if there is one.

    :data:`~ssrms_compare.ik_han.search.FALLBACK_GRID_POINTS` azimuths
    ``delta = -pi + j 2 pi / FALLBACK_GRID_POINTS`` of ``target``'s basis per branch, whatever
    the caller's grid, until one is feasible (``counts[status]`` incremented per sample); when
    none is, :func:`~ssrms_compare.ik_han.search.close_triangle` looks between the samples of
    each branch (the feasible arc near the workspace boundary is narrower than the grid step).

    Returns:
        (found, branch, delta [rad]).
    """
    points = FALLBACK_GRID_POINTS
    step = _TWO_PI / points
    gaps = np.empty((BRANCH_COUNT, points))
    for branch in range(BRANCH_COUNT):
        for j in range(points):
            delta = -math.pi + j * step
            gap, status = triangle_gap(kind, delta, branch, target, problem, work)
            counts[status] += 1
            if gap < 0.0:
                return True, branch, delta
            gaps[branch, j] = gap
    for branch in range(BRANCH_COUNT):
        delta = close_triangle(kind, branch, points, target, problem, work, gaps[branch])
        if delta == delta:
            return True, branch, delta
    return False, 0, 0.0


@jit(allocates=True)
def feasibility_scan(H, constants, fixed, offsets, lower, upper, counts):
    """Sample azimuths on the 8 branches (joint limits included) until one is feasible.

    :data:`~ssrms_compare.ik_han.search.FALLBACK_GRID_POINTS` azimuths per branch, measured
    from the reference of q = 0, then golden section between them (:func:`_scan`). The steps
    of :func:`solve_pose` and :func:`nearest_solution` run the same scan when their own grids
    find nothing, so they find a solution whenever this scan does.

    Args:
        H: Target pose, 4x4 homogeneous.
        constants: The ``K_*`` constants.
        fixed: As in :func:`solve_pose`.
        offsets: As in :func:`solve_pose`.
        lower: As in :func:`solve_pose`.
        upper: As in :func:`solve_pose`.
        counts: Output, 8 status counts of the samples taken (all of them when none is
            feasible; ``counts[0] == 1`` when one is).

    Returns:
        False when the target has no circle.
    """
    problem = (constants, fixed, offsets, lower, upper, np.empty((0, 7)), np.empty((0, 4)))
    work = workspace(0, 0, 0)
    counts[:] = 0.0
    info = np.empty(INFO_COUNT)
    q_ref = np.zeros(7)
    target, _, has_circle = _target(H, q_ref, False, problem, work, info)
    if not has_circle:
        return False
    found, _, _ = _scan(KIND_NEAREST, target, problem, work, counts)
    if found and counts[0] == 0.0:  # found between the grid samples
        counts[0] = 1.0
    return True
