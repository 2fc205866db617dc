"""The compiled searches of the azimuth on one branch: the PSO of eq. (39) and the dense grid.

Every search minimises a score of :mod:`ssrms_compare.ik_han.fitness` over the azimuth window
[-pi, pi) of one branch (the fitness (41), or the joint distance to a reference):

* :func:`swarm_move`, :func:`swarm_keep`: the PSO of eq. (39) (the update of
  :mod:`ssrms_compare.ik_han.pso`) on any score, one generation at a time; :func:`golden_narrow`:
  one step of golden section. ``ik-locked`` runs them on its locked angle;
* :func:`swarm_search`: the PSO on the azimuth of one branch;
* :func:`grid_search`: a dense grid, then :func:`golden_section` around its local minima;
* :func:`polish`: Newton steps on a golden-section minimum (the nearest configuration);
* :func:`branch_search`: the method's optimiser on one branch, the PSO falling back to the grid
  when no particle is feasible;
* :func:`triangle_gap`: how far the elbow triangle of a candidate is from closing;
* :func:`close_triangle`: a feasible azimuth on an arc narrower than the grid step (near the
  workspace boundary), by golden section on that gap.

The step and solve drivers that combine them over the branches are
:mod:`ssrms_compare.ik_han.solver`. Array layouts: :mod:`ssrms_compare.ik_han.layout`.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.ik_han._jit import jit
from ssrms_compare.ik_han.closed_form import STATUS_FOLDED, STATUS_OUT_OF_REACH
from ssrms_compare.ik_han.fitness import candidate, evaluate
from ssrms_compare.ik_han.layout import (
    K_C,
    K_COGNITIVE,
    K_GRID,
    K_INERTIA,
    K_ITERATIONS,
    K_PARTICLES,
    K_REFINE_TOL,
    K_SOCIAL,
    KIND_FITNESS,
    MODE_GRID,
    MODE_PSO,
)
from ssrms_compare.ik_han.pso import swarm_velocity, wrap_to_window

__all__ = [
    "FALLBACK_GRID_POINTS",
    "GOLDEN",
    "REFINE_BUDGET",
    "branch_search",
    "close_triangle",
    "golden_narrow",
    "golden_section",
    "grid_search",
    "polish",
    "swarm_keep",
    "swarm_move",
    "swarm_search",
    "triangle_gap",
]

#: Grid size per branch of the PSO's fallback search and of the feasibility scan.
FALLBACK_GRID_POINTS: int = 720

#: The golden ratio's inverse, the step of golden-section search.
GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)
_TWO_PI = 2.0 * math.pi
#: Most evaluations one golden-section refinement may use.
REFINE_BUDGET = 200


@jit
def swarm_move(swarm, generation, rand, swarm_best, inertia, cognitive, social):
    """The positions of one generation of the PSO (eq. 39) over x in [-pi, pi), in ``swarm[0]``.

    The PSO of every search, ``ik-han``'s (:func:`swarm_search`, compiled) and ``ik-locked``'s
    (its score calls EAIK): the caller scores the positions into ``swarm[4]`` and keeps them
    with :func:`swarm_keep`. The update is synchronous (the swarm best after the previous
    generation), so moving every particle before scoring any is the paper's PSO exactly.

    Args:
        swarm: (5, particles): positions, velocities, own bests, their scores, the scores of
            the positions.
        generation: 0 (the initial swarm: uniform, velocities zero) to r_max.
        rand: The uniform numbers (layout in :mod:`ssrms_compare.ik_han.pso`).
        swarm_best: The swarm best after the previous generation.
        inertia: w.
        cognitive: h1.
        social: h2.
    """
    x = swarm[0]
    v = swarm[1]
    own = swarm[2]
    n = swarm.shape[1]
    if generation == 0:
        for p in range(n):
            v[p] = 0.0
            x[p] = -math.pi + _TWO_PI * rand[p]
        return
    k = n + 2 * n * (generation - 1)
    for p in range(n):
        v[p] = swarm_velocity(
            v[p], x[p], own[p], swarm_best, rand[k], rand[k + 1], inertia, cognitive, social,
            _TWO_PI,
        )  # fmt: skip
        k += 2
        x[p] = wrap_to_window(x[p] + v[p], -math.pi, _TWO_PI)


@jit
def swarm_keep(swarm, generation, best, best_f):
    """Keep the scores ``swarm[4]`` of the positions: the own bests, and the swarm best.

    Returns:
        (best x, best score) after this generation (``best``, ``best_f``: before it).
    """
    x = swarm[0]
    own = swarm[2]
    own_f = swarm[3]
    f = swarm[4]
    for p in range(swarm.shape[1]):
        if generation == 0 or f[p] < own_f[p]:
            own_f[p] = f[p]
            own[p] = x[p]
        if f[p] < best_f:
            best_f = f[p]
            best = x[p]
    return best, best_f


@jit
def swarm_search(branch, target, problem, work, rand, history, swarm):
    """PSO (eq. 39) over delta in [-pi, pi) on one branch (:func:`swarm_move`).

    Args:
        branch: The branch 0..7.
        target: The step's ``target`` tuple.
        problem: The ``problem`` tuple.
        work: The ``work`` tuple.
        rand: The uniform numbers (layout in :mod:`ssrms_compare.ik_han.pso`).
        history: Output: the swarm best after every generation (0: the initial swarm).
        swarm: (5, particles) scratch of :func:`swarm_move`.

    Returns:
        (best delta, best fitness).
    """
    constants = problem[0]
    inertia = constants[K_INERTIA]
    cognitive = constants[K_COGNITIVE]
    social = constants[K_SOCIAL]
    x = swarm[0]
    scores = swarm[4]
    best = 0.0
    best_f = math.inf
    for g in range(int(constants[K_ITERATIONS]) + 1):
        swarm_move(swarm, g, rand, best, inertia, cognitive, social)
        for p in range(x.shape[0]):
            f, _ = candidate(KIND_FITNESS, x[p], branch, False, target, problem, work)
            scores[p] = f
        best, best_f = swarm_keep(swarm, g, best, best_f)
        history[g] = best_f
    return best, best_f


@jit
def golden_narrow(a, b, c1, c2, f1, f2):
    """One step of golden-section search on [a, b] with inner points c1 < c2 scored f1, f2.

    The one golden section of every search (``ik-han``'s :func:`golden_section` and
    :func:`close_triangle`, ``ik-locked``'s). Start with ``c1 = b - GOLDEN (b - a)``,
    ``c2 = a + GOLDEN (b - a)``.

    Returns:
        (a, b, c1, c2, f1, f2, left): the narrowed bracket; the new inner point (to score) is
        c1 when ``left``, else c2.
    """
    if f1 <= f2:
        b = c2
        c2 = c1
        f2 = f1
        c1 = b - GOLDEN * (b - a)
        return a, b, c1, c2, f1, f2, True
    a = c1
    c1 = c2
    f1 = f2
    c2 = a + GOLDEN * (b - a)
    return a, b, c1, c2, f1, f2, False


@jit
def golden_section(kind, branch, a, b, target, problem, work):
    """Golden-section search of the score on [a, b] down to ``constants[K_REFINE_TOL]``.

    Infeasible points score ``+inf``, so a bracket that contains a feasibility boundary
    converges to the boundary when the score decreases toward it.

    Returns:
        (best point, its score, evaluations).
    """
    tolerance = problem[0][K_REFINE_TOL]
    c1 = b - GOLDEN * (b - a)
    c2 = a + GOLDEN * (b - a)
    f1, _ = evaluate(kind, c1, branch, False, target, problem, work)
    f2, _ = evaluate(kind, c2, branch, False, target, problem, work)
    evaluations = 2
    while b - a > tolerance and evaluations < REFINE_BUDGET:
        a, b, c1, c2, f1, f2, left = golden_narrow(a, b, c1, c2, f1, f2)
        if left:
            f1, _ = evaluate(kind, c1, branch, False, target, problem, work)
        else:
            f2, _ = evaluate(kind, c2, branch, False, target, problem, work)
        evaluations += 1
    if f1 <= f2:
        return c1, f1, evaluations
    return c2, f2, evaluations


@jit
def grid_search(kind, branch, target, problem, work, counts):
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
        f, status = candidate(kind, delta, branch, False, target, problem, work)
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
        x, fx, used = golden_section(
            kind, branch, delta - step, delta + step, target, problem, work
        )
        evaluations += used
        if fx < best_f:
            best_f = fx
            best = x
    return wrap_to_window(best, -math.pi, _TWO_PI), best_f, grid_f, evaluations


@jit(allocates=True)
def branch_search(mode, branch, target, problem, work, rand, history, counts):
    """The method's optimiser on one branch: PSO, or the grid.

    The PSO falls back to the grid when no particle is feasible.

    Returns:
        (best delta, best fitness, 1.0 if the PSO fell back to the grid, evaluations).
    """
    constants = problem[0]
    best = 0.0
    best_f = math.inf
    evaluations = 0
    grid_fallback = 0.0
    if mode == MODE_PSO:
        swarm = np.empty((5, int(constants[K_PARTICLES])))
        best, best_f = swarm_search(branch, target, problem, work, rand, history, swarm)
        evaluations += int(constants[K_PARTICLES]) * (1 + int(constants[K_ITERATIONS]))
    if best_f == math.inf:
        grid_fallback = 1.0 if mode == MODE_PSO else 0.0
        best, best_f, grid_f, used = grid_search(
            KIND_FITNESS, branch, target, problem, work, counts
        )
        evaluations += used
        if mode == MODE_GRID:
            history[0] = grid_f
            history[1] = best_f
    return best, best_f, grid_fallback, evaluations


@jit
def polish(kind, branch, x, target, problem, work):
    """Newton steps on the score's central differences from a golden-section minimum.

    Golden section locates a smooth minimum only to about sqrt(machine epsilon) in the
    variable (the score is flat there); the root of the derivative is sharp. Steps that leave
    the feasible set, meet a non-convex score or move more than ``1e-4`` rad are refused (a
    minimum on a feasibility boundary stays where golden section put it).

    Returns:
        (point, its score).
    """
    h = 1e-5
    f0, _ = evaluate(kind, x, branch, False, target, problem, work)
    for _ in range(4):
        f_minus, _ = evaluate(kind, x - h, branch, False, target, problem, work)
        f_plus, _ = evaluate(kind, x + h, branch, False, target, problem, work)
        curvature = (f_plus - 2.0 * f0 + f_minus) / (h * h)
        if not (f_minus < math.inf and f_plus < math.inf and curvature > 0.0):
            break
        step = -(f_plus - f_minus) / (2.0 * h) / curvature
        if not abs(step) < 1e-4:
            break
        f_new, _ = evaluate(kind, x + step, branch, False, target, problem, work)
        if not f_new < math.inf:
            break
        x += step
        f0 = f_new
        if abs(step) < 1e-14:
            break
    return x, f0


#: The smallest |w| the closed form accepts [m] (``closed_form._FOLDED_TOLERANCE_M``).
_FOLDED_W_M = 1e-12


@jit
def triangle_gap(kind, delta, branch, target, problem, work):
    """How far the elbow triangle at (delta, branch) is from closing [m], and the status.

    ``|w| - (c3 + c5)`` when open, ``max(|c3 - c5|, 1e-12) - |w|`` when folded (both > 0 and
    continuous in delta), ``0`` when the triangle closes but something else (a joint limit, a
    collision) makes the candidate infeasible, ``-1`` when it is feasible, ``+inf`` at a
    singular e_o.
    """
    _, status = evaluate(kind, delta, branch, False, target, problem, work)
    if status == 0:
        return -1.0, status
    c = problem[0][K_C : K_C + 9]
    w_norm = work[3][16]  # |w| of closed_form.branch_reach (the arm scratch of ``plane``)
    if status == STATUS_OUT_OF_REACH:
        return w_norm - (c[3] + c[5]), status
    if status == STATUS_FOLDED:
        return max(abs(c[3] - c[5]), _FOLDED_W_M) - w_norm, status
    if status == 1 or status == 2:  # singular e_o: no |w|
        return math.inf, status
    return 0.0, status


@jit
def close_triangle(kind, branch, points, target, problem, work, gaps):
    """A feasible azimuth on one branch whose grid had no feasible sample, or nan.

    Near the workspace boundary the feasible arc of a branch shrinks to a point (the elbow
    triangle closes only around the azimuth where ``|w|`` is smallest) and falls between the
    samples of any grid. The gap of the triangle (:func:`triangle_gap`) is continuous in the
    azimuth: every sample of a grid of ``points`` azimuths that is a local minimum of the
    gap is refined by golden section on the gap between its neighbours, and the first
    feasible point met is returned. The grid is in the azimuths of ``target``'s basis, so two
    callers with the same target basis get the same answer bit for bit.

    Args:
        kind: The score (``KIND_*``) whose feasibility counts.
        branch: The branch 0..7.
        points: Grid size; sample j is ``delta = -pi + j 2 pi / points``.
        target: The ``target`` tuple.
        problem: The ``problem`` tuple.
        work: The ``work`` tuple.
        gaps: The gap of every grid sample (:func:`triangle_gap`; none feasible) [m].

    Returns:
        delta [rad] in [-pi, pi), or nan when nothing feasible was found.
    """
    step = _TWO_PI / points
    for j in range(points):
        g = gaps[j]
        if not (0.0 < g < math.inf) or g > gaps[j - 1] or g > gaps[(j + 1) % points]:
            continue
        a = -math.pi + (j - 1) * step
        b = -math.pi + (j + 1) * step
        c1 = b - GOLDEN * (b - a)
        c2 = a + GOLDEN * (b - a)
        f1, _ = triangle_gap(kind, c1, branch, target, problem, work)
        f2, _ = triangle_gap(kind, c2, branch, target, problem, work)
        for _ in range(REFINE_BUDGET):
            if f1 < 0.0:
                return wrap_to_window(c1, -math.pi, _TWO_PI)
            if f2 < 0.0:
                return wrap_to_window(c2, -math.pi, _TWO_PI)
            if b - a < 1e-15:
                break
            a, b, c1, c2, f1, f2, left = golden_narrow(a, b, c1, c2, f1, f2)
            if left:
                f1, _ = triangle_gap(kind, c1, branch, target, problem, work)
            else:
                f2, _ = triangle_gap(kind, c2, branch, target, problem, work)
    return math.nan
