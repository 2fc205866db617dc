"""Numbers the report derives from run data: the convergence index (52), signed extremes.

Convergence index (52) per step: ``c_g = (F_g - F_last) / (F_0 - F_last)`` with F_g the
swarm's best fitness after generation g; the paper's Gamma^opt, "the global optimal fitness",
is estimated by the last generation's best. A step whose best fitness did not change
(``F_0 == F_last``) has no defined c; it is left out of the statistics and counted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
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


# ---------------------------------------------------------------------- the paper's claims by phase
#: The windows of a tracking run the paper's claims are checked over: the whole run, the
#: approach (t <= t_s: the target moves from x_ini), the phase after t_s (the hold of the
#: free-motion and static cases, the circle of the dynamic case) and the step-to-step changes.
PHASES: tuple[str, ...] = ("whole", "approach", "after t_s", "changes")


def phase_masks(t: np.ndarray, t_s: float) -> dict[str, np.ndarray]:
    """Boolean masks of the windows of :data:`PHASES` (``changes``: every step but the first).

    Args:
        t: Step times [s].
        t_s: End of the approach [s]; a step within 1e-9 s of it belongs to the approach.
    """
    t = np.asarray(t, dtype=float)
    changes = np.ones(t.shape, dtype=bool)
    changes[:1] = False
    return {
        "whole": np.ones(t.shape, dtype=bool),
        "approach": t <= t_s + 1e-9,
        "after t_s": t > t_s + 1e-9,
        "changes": changes,
    }


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0.0 or np.std(b[ok]) == 0.0:
        return math.nan
    return float(np.corrcoef(a[ok], b[ok])[0, 1])


def phase_correlations(
    t: np.ndarray, manipulability: np.ndarray, x3: np.ndarray, x4: np.ndarray, t_s: float
) -> dict[str, tuple[float, float]]:
    """Pearson r of manipulability with X3 and with X4 per window of :data:`PHASES`.

    ``changes`` correlates the step-to-step differences (of the whole run).

    Returns:
        ``{phase: (r with X3, r with X4)}``.
    """
    m = np.asarray(manipulability, dtype=float)
    a3 = np.asarray(x3, dtype=float)
    a4 = np.asarray(x4, dtype=float)
    out: dict[str, tuple[float, float]] = {}
    for phase, mask in phase_masks(t, t_s).items():
        if phase == "changes":
            dm, d3, d4 = np.diff(m), np.diff(a3), np.diff(a4)
            out[phase] = (_pearson(dm, d3), _pearson(dm, d4))
        else:
            out[phase] = (_pearson(m[mask], a3[mask]), _pearson(m[mask], a4[mask]))
    return out


def sign_verdict(values: Sequence[float], expected_sign: float) -> str:
    """How many of ``values`` (one per seed) have the paper's sign: "all", "k of n" or "none"."""
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return "undefined"
    agree = sum(1 for v in finite if v * expected_sign > 0.0)
    if agree == len(finite):
        return f"all {len(finite)}"
    if agree == 0:
        return "none"
    return f"{agree} of {len(finite)}"


def fig21_sentence(case: str, per_phase: Mapping[str, Sequence[tuple[float, float]]]) -> str:
    """The verdict on Fig. 21's claim (r > 0 with X3, r < 0 with X4) for one case, per window.

    A window is "the paper's" when both signs are the paper's on every seed, "opposite" when
    both are the other sign on every seed, else "mixed" with the counts.

    Args:
        case: The case's label.
        per_phase: ``{phase: [(r3, r4) per seed]}``.
    """
    paper, opposite, mixed = [], [], []
    n = 0
    for phase in PHASES:
        pairs = list(per_phase.get(phase) or [])
        if not pairs:
            continue
        n = max(n, len(pairs))
        v3 = sign_verdict([p[0] for p in pairs], 1.0)
        v4 = sign_verdict([p[1] for p in pairs], -1.0)
        everyone = f"all {len(pairs)}"
        if v3 == v4 == everyone:
            paper.append(phase)
        elif v3 == v4 == "none":
            opposite.append(phase)
        else:
            mixed.append(f"{phase} (X3 {v3}, X4 {v4} seeds with the paper's sign)")
    parts = []
    if paper:
        parts.append(f"the paper's signs on every seed over {', '.join(paper)}")
    if opposite:
        parts.append(f"the opposite signs on every seed over {', '.join(opposite)}")
    if mixed:
        parts.append(f"mixed over {'; '.join(mixed)}")
    return f"{case} ({n} seeds): " + "; ".join(parts) + "."


def joint_step_stats(
    t: np.ndarray, q: np.ndarray, t_s: float, threshold_rad: float = 0.05
) -> dict[str, dict[str, float]]:
    """Per phase (approach, after t_s): the largest joint step, steps above a threshold, travel.

    Args:
        t: Step times [s].
        q: (steps, joints) configurations [rad]; the step of row k is ``q[k] - q[k-1]``.
        t_s: End of the approach [s].
        threshold_rad: A step moves "a joint by more than" this [rad].

    Returns:
        ``{phase: {"max_rad", "above", "travel_rad", "moving"}}``; travel = sum of |dq| over
        joints and steps, moving = steps with any |dq| > 1e-9 rad.
    """
    dq = np.abs(np.diff(np.asarray(q, dtype=float), axis=0))
    largest = dq.max(axis=1)
    masks = phase_masks(np.asarray(t)[1:], t_s)
    out: dict[str, dict[str, float]] = {}
    for phase in ("approach", "after t_s"):
        mask = masks[phase]
        sel = largest[mask]
        out[phase] = {
            "max_rad": float(sel.max()) if sel.size else math.nan,
            "above": float(np.sum(sel > threshold_rad)),
            "travel_rad": float(dq[mask].sum()),
            "moving": float(np.sum(sel > 1e-9)),
        }
    return out


def error_stats(
    t: np.ndarray, errors_xyz_m: np.ndarray, rot_rad: np.ndarray, t_s: float
) -> dict[str, dict[str, float]]:
    """The position and orientation errors per phase (whole, approach, after t_s).

    Returns:
        ``{phase: {"max_mm", "x_mm", "y_mm", "z_mm", "mean_mm", "rot_deg"}}``: the largest
        |e_p| and |component| [mm], the mean |e_p| [mm], the largest rotation error [deg].
    """
    e = np.asarray(errors_xyz_m, dtype=float) * 1e3
    norm = np.linalg.norm(e, axis=1)
    rot = np.degrees(np.asarray(rot_rad, dtype=float))
    out: dict[str, dict[str, float]] = {}
    for phase in ("whole", "approach", "after t_s"):
        mask = phase_masks(t, t_s)[phase]
        if not mask.any():
            continue
        out[phase] = {
            "max_mm": float(np.nanmax(norm[mask])),
            "x_mm": float(np.nanmax(np.abs(e[mask, 0]))),
            "y_mm": float(np.nanmax(np.abs(e[mask, 1]))),
            "z_mm": float(np.nanmax(np.abs(e[mask, 2]))),
            "mean_mm": float(np.nanmean(norm[mask])),
            "rot_deg": float(np.nanmax(rot[mask])),
        }
    return out
