"""Compiled linear algebra of the differential methods (the same formulas as their numpy code).

IK-HAN runs as one compiled kernel; these kernels give ``jpi``, ``dls``, ``ik-clo`` and ``qp``
the same implementation effort for their own arithmetic, while Pinocchio still computes the
kinematics (FK, Jacobians, ``log6``) outside. Each function does what the numpy code of its
method does, in plain loops and LAPACK calls through numba (no ``fastmath``), so the results
agree with the numpy reference to rounding (tests/test_linalg_kernel.py); the numpy code is
kept in the methods as that reference.

* :func:`qp_assemble`: the values of the QP of ``qp`` (upper triangle of ``J'WJ + lambda I``,
  the linear term, the joint bounds);
* :func:`jpi_velocity`: eq. (56) from the SVD of J (LAPACK ``gesdd``, as the numpy code);
* :func:`dls_velocity`: the damped least-squares step (LAPACK ``gesv``);
* :func:`clo_control`: the closed-form DARE control of ``ik-clo`` (LAPACK ``syevd``).

The matrix products are numpy's expressions compiled by numba, which calls the same BLAS
routines (``gemm``/``gemv``/``dot``) and LAPACK drivers as numpy, so the results are the numpy
reference's, in practice bit for bit. The kernels want finite inputs (numba's LAPACK wrappers
raise on a NaN where LAPACK itself returns garbage): the methods send a non-finite Jacobian or
error down their numpy path, so the failure reads as before.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

__all__ = [
    "clo_control",
    "dls_velocity",
    "jpi_velocity",
    "limit_gradient",
    "qp_assemble",
    "within_bounds",
]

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


@_compiled
def all_finite(values: np.ndarray) -> bool:
    """Whether every entry of the (any-dimensional) array is finite."""
    for value in values.flat:  # noqa: SIM110 - numba compiles the loop, not all()
        if not np.isfinite(value):
            return False
    return True


@_compiled
def within_bounds(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """``all(q >= lower) and all(q <= upper)`` (:meth:`Robot.within_limits` at tolerance 0)."""
    for i in range(q.shape[0]):  # noqa: SIM110 - numba compiles the loop, not all()
        if not (q[i] >= lower[i] and q[i] <= upper[i]):
            return False
    return True


@_compiled_nrt
def limit_gradient(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, order: float) -> np.ndarray:
    """:func:`ssrms_compare.methods.jpi.joint_limit_gradient`, compiled [1/rad]."""
    span = upper - lower
    normalized = (q - 0.5 * (upper + lower)) / span
    if order == 2.0:
        norm = np.sqrt(normalized @ normalized)
        if norm == 0.0:
            return np.zeros_like(q)
        return normalized / (norm * span)
    magnitude = np.abs(normalized)
    norm = np.sum(magnitude**order) ** (1.0 / order)
    if norm == 0.0:
        return np.zeros_like(q)
    return np.sign(normalized) * (magnitude / norm) ** (order - 1.0) / span


@_compiled_nrt
def jpi_velocity(
    jacobian: np.ndarray,
    task_twist: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rcond: float,
    gain: float,
    order: float,
) -> np.ndarray:
    """Eq. (56): ``J^+ task_twist + (I - J^+ J) dtheta_0``, ``dtheta_0 = -gain grad`` [rad/s].

    The pseudo-inverse drops singular values below ``rcond * sigma_max``.
    """
    u, singular, vt = np.linalg.svd(jacobian, full_matrices=False)
    rank = 0
    for value in singular:
        if value > rcond * singular[0]:
            rank += 1
    n = jacobian.shape[1]
    dtheta_0 = -gain * limit_gradient(q, lower, upper, order) if gain > 0.0 else np.zeros(n)
    if rank == singular.shape[0]:  # full rank: LAPACK's own layouts, as in the numpy code
        velocity = vt.T @ ((task_twist @ u) / singular)
        if gain > 0.0:
            velocity += dtheta_0 - (vt @ dtheta_0) @ vt
        return velocity
    if rank == 0:
        return dtheta_0 if gain > 0.0 else np.zeros(n)
    u_kept = np.asfortranarray(u[:, :rank])
    vt_kept = np.asfortranarray(vt[:rank])
    velocity = vt_kept.T @ ((task_twist @ u_kept) / singular[:rank])
    if gain > 0.0:
        velocity += dtheta_0 - (vt_kept @ dtheta_0) @ vt_kept
    return velocity


@_compiled_nrt
def dls_velocity(
    jlog: np.ndarray, jacobian: np.ndarray, error: np.ndarray, damping: float, eye: np.ndarray
) -> np.ndarray:
    """``-J_err' (J_err J_err' + damping I)^-1 err`` with ``J_err = -Jlog J``."""
    j_err = -jlog @ jacobian
    return -j_err.T @ np.linalg.solve(j_err @ j_err.T + damping * eye, error)


@_compiled_nrt
def clo_control(
    jacobian: np.ndarray,
    error: np.ndarray,
    scale_rows: np.ndarray,
    sqrt_q: np.ndarray,
    singular_floor: float,
    r: float,
) -> np.ndarray:
    """``U = J' L V diag(p - 1) V' L' X / r`` of the closed-form DARE (see ``clo.py``) [rad].

    Args:
        jacobian: J, 6 x n.
        error: X, the 6-D pose error.
        scale_rows: (6, 1) ``sqrt(Q_ii) / sqrt(r)``.
        sqrt_q: (6, 1) ``sqrt(Q_ii)``.
        singular_floor: Relative eigenvalue floor.
        r: The input weight.
    """
    scaled = scale_rows * jacobian
    eigenvalues, eigenvectors = np.linalg.eigh(scaled @ scaled.T)
    floor = max(singular_floor * eigenvalues[-1], np.finfo(np.float64).tiny)
    eigenvalues = np.maximum(eigenvalues, floor)
    p_minus_one = 1.0 / (np.sqrt(0.25 * eigenvalues**2 + eigenvalues) + 0.5 * eigenvalues)
    basis = sqrt_q * eigenvectors
    return (jacobian.T @ (basis @ (p_minus_one * (error @ basis)))) / r
