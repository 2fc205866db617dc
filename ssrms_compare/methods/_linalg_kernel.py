"""Compiled linear algebra of the differential methods (the same formulas as their numpy code).

IK-HAN runs as one compiled kernel; these kernels give ``jpi``, ``dls``, ``ik-clo`` and ``qp``
the same implementation effort for their own arithmetic, while Pinocchio still computes the
kinematics (FK, Jacobians, ``log6``) outside. Each function does what the numpy code of its
method does, in plain loops and LAPACK calls through numba (no ``fastmath``), so the results
agree with the numpy reference to rounding (tests/test_linalg_kernel.py); the numpy code is
kept in the methods as that reference.

* :func:`qp_assemble`: the values of the QP of ``qp`` (upper triangle of ``J'WJ + lambda I``,
  the linear term, the joint bounds);
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

__all__ = ["qp_assemble"]

_njit: Any = numba.njit  # ``_nrt`` is a private keyword its type stubs do not list
#: Compiled, cached on disk; the functions write into arrays they are given (no runtime).
_compiled = _njit(cache=True, _nrt=False)
#: The same, for functions that allocate (LAPACK calls through numpy need numba's runtime).
_compiled_nrt = _njit(cache=True)


@_compiled
def qp_assemble(
    jacobian: np.ndarray,
    weights: np.ndarray,
    twist: np.ndarray,
    q: np.ndarray,
    dt: float,
    limits: np.ndarray,
    regularization: float,
    hessian_upper: np.ndarray,
    linear: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:
    """The values of the QP of ``qp`` (see :mod:`ssrms_compare.methods.qp`), in place.

    Args:
        jacobian: J, 6 x n.
        weights: W, the 6 task weights.
        twist: V, the desired twist.
        q: Joints [rad].
        dt: Time step [s].
        limits: (3, n): lower and upper joint limits [rad], velocity limits [rad/s].
        regularization: lambda.
        hessian_upper: Out: ``J'WJ + lambda I``'s upper triangle, column-major.
        linear: Out: ``-J'W V``.
        lower: Out: ``max(-v_max, (q_min - q) / dt)``.
        upper: Out: ``min(v_max, (q_max - q) / dt)``.
    """
    rows, n = jacobian.shape
    k = 0
    for j in range(n):
        for i in range(j + 1):
            total = 0.0
            for r in range(rows):
                total += jacobian[r, i] * weights[r] * jacobian[r, j]
            if i == j:
                total += regularization
            hessian_upper[k] = total
            k += 1
    for i in range(n):
        total = 0.0
        for r in range(rows):
            total += jacobian[r, i] * weights[r] * twist[r]
        linear[i] = -total
        lower[i] = max(-limits[2, i], (limits[0, i] - q[i]) / dt)
        upper[i] = min(limits[2, i], (limits[1, i] - q[i]) / dt)
