"""The X2-free counterfactual of a step: would the arm be inside d_s without the obstacle task?

The toolkit's ``x2_active`` (:mod:`ssrms_compare.ik_han.solver`) counts a step when X2 is a task
and the arm keeping its elbow orientation, or the chosen solution, is inside the safety
distance d_s = xi_0 + xi. With X2 on, the arm rides the boundary d = d_s and the previous
azimuth re-solved on the next target stays outside, so the count stays near 0 even when X2
shapes the whole motion (the paper's dynamic case: 0 of 2,000 steps, the paper reports 182).

The clearer definition measured here (issue 9): a step is *X2-binding* when the optimum of the
same search **without X2** (the same target, the same previous configuration, the same random
numbers) is inside d_s of an obstacle, i.e. when X2 changed the solution. Distances are the
``exact`` model (link axes, :func:`~ssrms_compare.ik_han.tasks.exact_distances`) in D-H frame 0.
It costs a second search per step (about the time of the step again), so it is an option of
``ik-han`` (``x2_counterfactual = true``), off by default and on in the paper's dynamic case;
the step's reported time leaves the re-solve out.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.ik_han import layout, solver
from ssrms_compare.ik_han.forward import forward_frames
from ssrms_compare.ik_han.tasks import exact_distances

__all__ = ["X2Counterfactual"]


class X2Counterfactual:
    """Solves each step again without X2 and measures its distance to the obstacles.

    Args:
        static: The compiled call's per-problem tuple ``(constants, fixed, offsets, lower,
            upper, capsules, obstacles)`` of the run **with X2 switched off**.
        safety_distance_m: d_s = xi_0 + xi [m].
        history_length: Length of the fitness history buffer.
    """

    def __init__(
        self, static: tuple[np.ndarray, ...], safety_distance_m: float, history_length: int
    ):
        self._static = static
        self._safety = safety_distance_m
        self._q = np.empty(7)
        self._info = np.empty(layout.INFO_COUNT)
        self._history = np.empty(history_length)
        self._frames = np.empty((8, 3, 3))
        self._origins = np.empty((8, 3))
        capsules, obstacles = static[5], static[6]
        self._segments = np.empty((capsules.shape[0], 6))
        self._distances = np.empty(obstacles.shape[0])

    def measure(
        self, H: np.ndarray, q_prev: np.ndarray, mode: int, rand: np.ndarray
    ) -> tuple[bool, float]:
        """``(inside d_s, smallest distance d_i [m])`` of the X2-free solution (nan: none)."""
        solver.solve_pose(
            H, q_prev, mode, True, *self._static, rand, self._q, self._info, self._history
        )
        if self._info[layout.I_RESULT] != layout.RESULT_FOUND:
            return False, math.nan
        constants, fixed, offsets, capsules, obstacles = (
            self._static[0], self._static[1], self._static[2], self._static[5], self._static[6]
        )  # fmt: skip
        del constants
        forward_frames(self._q, fixed, offsets, self._frames, self._origins)
        exact_distances(
            self._frames, self._origins, capsules, obstacles, self._segments, self._distances
        )
        smallest = float(self._distances.min()) if self._distances.size else math.inf
        return smallest < self._safety, smallest
