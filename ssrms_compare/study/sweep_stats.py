"""Sweep statistics: the fitness columns of a run, and median and [5 %, 95 %] over seeds.

* :func:`fitness_columns` reads the per-step fitness (``extra_fitness`` of
  ``steps/<method>.csv``, IK-HAN's eq. (41)) of a run directory: its mean over the steps, and
  the **fitness gap** to ``ik-han-grid`` of the same run, the mean over the steps where both
  found a solution of ``F_method(k) - F_grid(k)``. Both methods track the same waypoints from
  the same start but each from its own previous configuration, so after the first step the
  gap compares two tracking runs by the paper's own objective, not one problem solved twice
  (for that, ``docs/ik_han.md``'s PSO-against-grid study). A negative gap is possible.
* :func:`seed_statistics` groups the rows of ``sweep.csv`` by point and method and gives,
  over the seeds, the median and the 5th and 95th percentiles (numpy's linear interpolation
  between order statistics) of every metric of :data:`STAT_METRICS`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.rundir.read import read_csv

__all__ = [
    "GRID_REFERENCE",
    "STAT_METRICS",
    "fitness_columns",
    "key_columns",
    "seed_statistics",
    "spread",
]

#: The deterministic optimiser the fitness gap is measured against.
GRID_REFERENCE = "ik-han-grid"
#: Metrics of :func:`seed_statistics` (columns of ``sweep.csv``).
STAT_METRICS: tuple[str, ...] = (
    "pos_err_max_mm",
    "rot_err_max_deg",
    "step_time_median_us",
    "min_clearance_m",
    "fitness_gap",
)


def _fitness(run_dir: Path, method: str) -> np.ndarray | None:
    path = run_dir / "steps" / f"{method}.csv"
    if not path.is_file():
        return None
    rows = read_csv(path)
    if not rows or "extra_fitness" not in rows[0]:
        return None
    return np.array([float(r["extra_fitness"]) if r["extra_fitness"] else math.nan for r in rows])


def fitness_columns(run_dir: Path, methods: Sequence[str]) -> dict[str, dict[str, float | None]]:
    """``{method: {"fitness_mean": ..., "fitness_gap": ...}}`` of one run directory.

    ``None`` where a method has no fitness (not IK-HAN), or the run has no
    :data:`GRID_REFERENCE` (the gap).
    """
    reference = _fitness(Path(run_dir), GRID_REFERENCE)
    result: dict[str, dict[str, float | None]] = {}
    for method in methods:
        fitness = _fitness(Path(run_dir), method)
        mean = gap = None
        if fitness is not None and np.any(np.isfinite(fitness)):
            mean = float(np.nanmean(fitness))
            if reference is not None and len(reference) == len(fitness):
                both = np.isfinite(fitness) & np.isfinite(reference)
                if np.any(both):
                    gap = float(np.mean(fitness[both] - reference[both]))
        result[method] = {"fitness_mean": mean, "fitness_gap": gap}
    return result


def spread(values: Iterable[float]) -> tuple[float, float, float] | None:
    """``(median, 5th percentile, 95th percentile)`` of the finite values; ``None`` if none."""
    array = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if array.size == 0:
        return None
    p5, median, p95 = np.percentile(array, [5.0, 50.0, 95.0])
    return float(median), float(p5), float(p95)


def key_columns(columns: Sequence[str]) -> list[str]:
    """The columns of ``sweep.csv`` that identify a point: every column before ``seed``."""
    return list(columns[: list(columns).index("seed")])


def _number(text: Any) -> float | None:
    if text is None or text == "":
        return None
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def seed_statistics(
    rows: Sequence[dict[str, Any]],
    metrics: Sequence[str] = STAT_METRICS,
) -> list[dict[str, Any]]:
    """Median and [5 %, 95 %] over seeds of every metric, per point x method.

    Args:
        rows: Rows of ``sweep.csv`` (:func:`ssrms_compare.rundir.read.read_csv`); rows of
            failed runs (``status`` other than ``done``) are left out.
        metrics: Columns to summarise.

    Returns:
        One row per point x method, in first-appearance order: the point's key columns,
        ``method``, ``n_seeds``, then ``<metric>_median``, ``<metric>_p5``, ``<metric>_p95``
        (``None`` when no seed has a value).
    """
    if not rows:
        return []
    keys = key_columns(list(rows[0]))
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for row in rows:
        if row.get("status", "done") != "done":
            continue
        groups.setdefault((row["point"], row["method"]), []).append(row)
    table = []
    for (_, method), members in groups.items():
        out: dict[str, Any] = {key: members[0][key] for key in keys}
        out["method"] = method
        out["n_seeds"] = len({m["seed"] for m in members})
        for metric in metrics:
            stats = spread(v for v in (_number(m.get(metric)) for m in members) if v is not None)
            median, p5, p95 = stats if stats is not None else (None, None, None)
            out[f"{metric}_median"] = median
            out[f"{metric}_p5"] = p5
            out[f"{metric}_p95"] = p95
        table.append(out)
    return table
