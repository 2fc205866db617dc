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

__all__ = ["WORKSPACE_DIM", "LoglogFit", "fit_loglog", "flops_eq59", "flops_eq60", "flops_eq61"]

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
    """

    slope: float
    intercept: float
    slope_upper: float
    n_points: int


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
    slope_upper = (
        float(np.polyfit(np.log(xs[upper]), np.log(ys[upper]), 1)[0])
        if len(np.unique(xs[upper])) >= 2
        else float(slope)
    )
    return LoglogFit(float(slope), float(intercept), slope_upper, len(xs))
