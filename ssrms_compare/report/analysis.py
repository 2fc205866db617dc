"""Numbers the report derives from run data: the convergence index (52), signed extremes.

Convergence index (52) per step: ``c_g = (F_g - F_last) / (F_0 - F_last)`` with F_g the
swarm's best fitness after generation g; the paper's Gamma^opt, "the global optimal fitness",
is estimated by the last generation's best. A step whose best fitness did not change
(``F_0 == F_last``) has no defined c; it is left out of the statistics and counted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ConvergenceIndex:
    """The convergence index (52) of every step of one method.

    Attributes:
        steps: Step numbers, one per row of ``index``.
        index: (steps, generations) matrix of c_g; NaN rows where c is undefined.
        undefined: Number of steps with ``F_0 == F_last``.
    """

    steps: np.ndarray
    index: np.ndarray
    undefined: int


def convergence_index(trace: Mapping[str, np.ndarray]) -> ConvergenceIndex:
    """Eq. (52) per step from a trace: ``c_g = (F_g - F_last) / (F_0 - F_last)``.

    Args:
        trace: Columns ``step``, ``generation``, ``best_fitness`` of ``traces/<method>.csv``.

    Returns:
        The matrix (rows in step order, columns in generation order; a step with fewer
        generations is padded with NaN and left out of the statistics).
    """
    step = np.asarray(trace["step"], dtype=int)
    generation = np.asarray(trace["generation"], dtype=int)
    fitness = np.asarray(trace["best_fitness"], dtype=float)
    steps, step_rows = np.unique(step, return_inverse=True)
    generations, generation_cols = np.unique(generation, return_inverse=True)
    best = np.full((len(steps), len(generations)), np.nan)
    best[step_rows, generation_cols] = fitness
    first, last = best[:, :1], best[:, -1:]
    span = first - last
    tolerance = 1e-12 * np.maximum(1.0, np.abs(first))
    defined = (np.abs(span) > tolerance)[:, 0] & np.all(np.isfinite(best), axis=1)
    index = np.full_like(best, np.nan)
    index[defined] = (best[defined] - last[defined]) / span[defined]
    return ConvergenceIndex(steps, index, int(np.sum(~defined)))


def signed_extreme(values: np.ndarray) -> float:
    """The finite value of largest magnitude, with its sign (NaN when there is none)."""
    values = values[np.isfinite(values)]
    return float(values[np.argmax(np.abs(values))]) if values.size else math.nan
