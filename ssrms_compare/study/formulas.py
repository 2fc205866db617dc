"""The paper's flop counts of Section V-C-2 (eqs. 59-61) and log-log slope fits.

Interpretations of the paper (also in ``docs/report.md``):

* Eq. (59) leaves N_H1 (firing rules) and N_H2 (trigonometric evaluations) open and does not
  say which logarithm; we evaluate it with N_H1 = N_H2 = 1 and the natural log. Only its growth
  with N_Hd N_Hg matters, and with n_H = 3 fixed the other two terms are constants.
* Eqs. (60)-(61) are evaluated with N_c = N_J = 1 (one optimisation / correction per step) and
  m = 6. Over n = 7..50 the local log-log slope of eq. (61) is below its asymptotic 3, because
  the 3 m n^2 term dominates n^3 until n > 18; agreement is judged against the formula's slope
  over the same range of n, not against the asymptotic exponent alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ssrms_compare.errors import InvalidInputError

__all__ = [
    "WORKSPACE_DIM",
    "LoglogFit",
    "OverheadFit",
    "fit_loglog",
    "fit_overhead",
    "flops_eq59",
    "flops_eq60",
    "flops_eq61",
]

#: Workspace dimension m of eq. (61).
WORKSPACE_DIM = 6


def flops_eq59(
    particles, iterations, n_h: int = 3, n_aa: int = 1, n_h1: float = 1.0, n_h2: float = 1.0
):
    """Eq. (59): ``N_H1 n_H + N_H2 n_H log(n_H) + N_Hd N_Hg n_AA`` [flop].

    ``N_Hd`` is the iteration count and ``N_Hg`` the swarm size; N_H1 = N_H2 = 1 and the
    natural log by default (the paper gives neither).
    """
    particles = np.asarray(particles, dtype=float)
    iterations = np.asarray(iterations, dtype=float)
    return n_h1 * n_h + n_h2 * n_h * math.log(n_h) + iterations * particles * n_aa


def flops_eq60(n, n_c: float = 1.0):
    """Eq. (60), IK-CLO: ``N_c (n + 2 n^2)`` [flop]."""
    n = np.asarray(n, dtype=float)
    return n_c * (n + 2.0 * n**2)


def flops_eq61(n, m: int = WORKSPACE_DIM, n_j: float = 1.0):
    """Eq. (61), IK-JPI: ``N_J (3 m n^2 + n^3 + 1.5 m^2 n - 0.5 m n)`` [flop]."""
    n = np.asarray(n, dtype=float)
    return n_j * (3.0 * m * n**2 + n**3 + 1.5 * m**2 * n - 0.5 * m * n)


@dataclass(frozen=True)
class LoglogFit:
    """A least-squares line through (log x, log y).

    Attributes:
        slope: The exponent k of ``y ~ x^k`` [-].
        intercept: ``log y`` at ``x = 1``.
        slope_upper: The slope over the points with ``x >= median(x)`` (the asymptotic end).
        n_points: Number of points of the fit.
        slope_upper_se: The least-squares standard error of ``slope_upper`` [-] (the scatter
            of the upper points about their line; ``nan`` with fewer than 3 of them).
    """

    slope: float
    intercept: float
    slope_upper: float
    n_points: int
    slope_upper_se: float = math.nan


def fit_loglog(x: ArrayLike, y: ArrayLike) -> LoglogFit:
    """Fit ``log y = slope log x + intercept``, over all points and over the upper half.

    Raises:
        InvalidInputError: fewer than two distinct positive x values.
    """
    xs = np.asarray(x, dtype=float)
    ys = np.asarray(y, dtype=float)
    ok = np.isfinite(xs) & np.isfinite(ys) & (xs > 0) & (ys > 0)
    xs, ys = xs[ok], ys[ok]
    if len(np.unique(xs)) < 2:
        raise InvalidInputError(f"a log-log fit needs two distinct x > 0, got {xs.tolist()}")
    slope, intercept = np.polyfit(np.log(xs), np.log(ys), 1)
    upper = xs >= np.median(xs)
    slope_upper, slope_upper_se = float(slope), math.nan
    if len(np.unique(xs[upper])) >= 2:
        lx, ly = np.log(xs[upper]), np.log(ys[upper])
        k, c = np.polyfit(lx, ly, 1)
        slope_upper = float(k)
        if lx.size >= 3:  # OLS: se(k)^2 = (sum of squared residuals / (m - 2)) / Sxx
            residuals = ly - (k * lx + c)
            sxx = float(np.sum((lx - lx.mean()) ** 2))
            slope_upper_se = math.sqrt(float(np.sum(residuals**2)) / (lx.size - 2) / sxx)
    return LoglogFit(float(slope), float(intercept), slope_upper, len(xs), slope_upper_se)


@dataclass(frozen=True)
class OverheadFit:
    """``t = a + b x^k``: a constant per-call overhead plus a power law.

    Attributes:
        a: The overhead [unit of y].
        b: The coefficient of the power law.
        k: Its exponent [-].
        crossover: The x where ``b x^k = a``, the end of the overhead regime (inf when
            ``b = 0``, 0 when ``a = 0``).
    """

    a: float
    b: float
    k: float
    crossover: float


def fit_overhead(x: ArrayLike, y: ArrayLike) -> OverheadFit:
    """Least-squares fit of ``y = a + b x^k`` with ``a, b >= 0``, in relative error.

    For every exponent k on a grid of 0.05 from 0.1 to 4 the best non-negative ``a, b``
    solve a linear least-squares problem in ``(y_i - a - b x_i^k) / y_i``; the k with the
    smallest residual is kept.

    Raises:
        InvalidInputError: fewer than three distinct positive x values.
    """
    xs = np.asarray(x, dtype=float)
    ys = np.asarray(y, dtype=float)
    ok = np.isfinite(xs) & np.isfinite(ys) & (xs > 0) & (ys > 0)
    xs, ys = xs[ok], ys[ok]
    if len(np.unique(xs)) < 3:
        raise InvalidInputError(f"an overhead fit needs three distinct x > 0, got {xs.tolist()}")
    best: tuple[float, float, float, float] | None = None
    for k in np.arange(0.1, 4.0001, 0.05):
        power = xs**k
        design = np.column_stack([1.0 / ys, power / ys])
        candidates = []
        coefficients, *_ = np.linalg.lstsq(design, np.ones_like(ys), rcond=None)
        candidates.append((max(coefficients[0], 0.0), max(coefficients[1], 0.0)))
        candidates.append((0.0, float(np.sum(power / ys) / np.sum((power / ys) ** 2))))
        candidates.append((float(len(ys) / np.sum(1.0 / ys)), 0.0))
        for a, b in candidates:
            residual = float(np.sum(((ys - a - b * power) / ys) ** 2))
            if best is None or residual < best[0]:
                best = (residual, float(a), float(b), float(k))
    assert best is not None
    _, a, b, k = best
    crossover = math.inf if b == 0.0 else (0.0 if a == 0.0 else (a / b) ** (1.0 / k))
    return OverheadFit(a, b, k, crossover)
