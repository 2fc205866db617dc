"""The one PSO and golden section of ``ik_han/search.py``, as ``ik-locked`` uses them from Python.

``swarm_move`` / ``swarm_keep`` move every particle of a generation before any is scored; the
paper's PSO (eq. 39) moves and scores one particle after the other. With the synchronous swarm
best the two are the same arithmetic: checked bit for bit against the interleaved loop written
out here, on a score with many local minima and infeasible (+inf) stretches, over seeds and
swarm sizes, compiled and as ``py_func``. ``golden_narrow`` (compiled, and as the ``py_func``
ik-locked calls) is checked against the textbook loop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssrms_compare.ik_han.pso import random_count, swarm_velocity, wrap_to_window
from ssrms_compare.ik_han.search import (
    GOLDEN,
    REFINE_BUDGET,
    golden_narrow,
    swarm_keep,
    swarm_move,
)


def _score(x: float) -> float:
    if 0.3 < x < 0.9:
        return math.inf  # an infeasible arc
    return math.cos(3.0 * x) + 0.3 * math.sin(7.0 * x) + 0.05 * x * x


def _interleaved(rand, n, generations, w, h1, h2):
    """The paper's loop: move, score and keep one particle after the other."""
    x, v, own, own_f = np.empty(n), np.zeros(n), np.empty(n), np.empty(n)
    best, best_f = 0.0, math.inf
    for p in range(n):
        x[p] = -math.pi + 2.0 * math.pi * rand[p]
        f = _score(x[p])
        own[p], own_f[p] = x[p], f
        if f < best_f:
            best, best_f = x[p], f
    history = [best_f]
    k = n
    for _ in range(generations):
        swarm_best = best
        for p in range(n):
            v[p] = swarm_velocity(
                v[p], x[p], own[p], swarm_best, rand[k], rand[k + 1], w, h1, h2, 2.0 * math.pi
            )
            k += 2
            x[p] = wrap_to_window(x[p] + v[p], -math.pi, 2.0 * math.pi)
            f = _score(x[p])
            if f < own_f[p]:
                own[p], own_f[p] = x[p], f
            if f < best_f:
                best, best_f = x[p], f
        history.append(best_f)
    return best, best_f, history


def _generational(rand, n, generations, w, h1, h2, compiled):
    move = swarm_move if compiled else swarm_move.py_func
    keep = swarm_keep if compiled else swarm_keep.py_func
    swarm = np.empty((5, n))
    best, best_f = 0.0, math.inf
    history = []
    for g in range(generations + 1):
        move(swarm, g, rand, best, w, h1, h2)
        swarm[4] = [_score(x) for x in swarm[0]]
        best, best_f = keep(swarm, g, best, best_f)
        history.append(best_f)
    return best, best_f, history


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize(("n", "generations"), [(1, 0), (5, 9), (15, 15), (30, 4)])
def test_generation_at_a_time_is_the_interleaved_pso_bit_for_bit(n, generations, compiled):
    for seed in range(5):
        rand = np.random.default_rng(seed).random(random_count(n, generations))
        expected = _interleaved(rand, n, generations, 0.79, 1.532, 1.49)
        got = _generational(rand, n, generations, 0.79, 1.532, 1.49, compiled)
        assert got == expected
    if n * (generations + 1) >= 100:  # a real search: near the global minimum of the grid
        grid = min(_score(x) for x in np.linspace(-math.pi, math.pi, 20001))
        assert grid - 1e-6 <= expected[1] < grid + 0.05


def test_golden_narrow_is_the_textbook_golden_section():
    def textbook(a, b, tolerance):
        c1, c2 = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
        f1, f2 = _score(c1), _score(c2)
        used = 2
        while b - a > tolerance and used < REFINE_BUDGET:
            if f1 <= f2:
                b, c2, f2 = c2, c1, f1
                c1 = b - GOLDEN * (b - a)
                f1 = _score(c1)
            else:
                a, c1, f1 = c1, c2, f2
                c2 = a + GOLDEN * (b - a)
                f2 = _score(c2)
            used += 1
        return (c1, f1) if f1 <= f2 else (c2, f2)

    def narrowed(a, b, tolerance, narrow=golden_narrow):
        c1, c2 = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
        f1, f2 = _score(c1), _score(c2)
        used = 2
        while b - a > tolerance and used < REFINE_BUDGET:
            a, b, c1, c2, f1, f2, left = narrow(a, b, c1, c2, f1, f2)
            if left:
                f1 = _score(c1)
            else:
                f2 = _score(c2)
            used += 1
        return (c1, f1) if f1 <= f2 else (c2, f2)

    for a, b in ((-3.0, -2.0), (-1.2, 0.2), (0.1, 1.5), (1.0, 3.0)):
        assert narrowed(a, b, 1e-9) == textbook(a, b, 1e-9)
        assert narrowed(a, b, 1e-9, golden_narrow.py_func) == textbook(a, b, 1e-9)  # ik-locked's
    x, f = narrowed(-1.2, 0.2, 1e-12)
    # The minimum of the score on [-1.2, 0.2]: its derivative vanishes there (finite
    # differences), an independent check that the search converged, not only agreed.
    h = 1e-6
    assert abs((_score(x + h) - _score(x - h)) / (2 * h)) < 1e-4 and f < 0.0
