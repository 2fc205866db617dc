"""The X2-free counterfactual of a step: would the arm be inside d_s without the obstacle task?

A step is *X2-binding* when the optimum of the same search without X2 (same target, previous
configuration and random numbers) is inside d_s = xi_0 + xi of an obstacle: X2 changed the
solution. Option ``x2_counterfactual`` of ``ik-han``; why ``x2_active`` alone undercounts:
docs/ik_han.md.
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
        self,
        static: tuple[
            np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray
        ],
        safety_distance_m: float,
        history_length: int,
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
