"""The tracking QP of ``qp`` on OSQP, set up once and updated in place.

The QP of every step has the same structure (the n x n Hessian, the n joint bounds and the
``m`` collision rows; only ``m`` changes, with the pairs inside the influence distance), so one
``osqp.OSQP`` instance per ``m`` is set up on first use and every later step only writes the new
values into it (OSQP's own ``update``: the vectors, and the matrices' values on the fixed
pattern) and solves warm-started from the previous solution. In OSQP's form
``l <= A v <= u`` the problem is::

    P = upper triangle of (J' W J + lambda I)     (dense pattern, column-major)
    A = [I; C]   l = [lower; -inf]   u = [upper; h]

the same problem qpsolvers builds from ``G = [I; -I; C]`` (the solutions agree to the solver
tolerance, tests/test_qp.py). The settings are those of
:func:`~ssrms_compare.methods._qp_backends.solver_settings`.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np
import scipy.sparse as sparse

from ssrms_compare.methods._qp_backends import info_status, solver_settings

__all__ = ["OsqpSolution", "WarmOsqp"]

_clock = time.perf_counter


class OsqpSolution:
    """One solve: the velocity (``None`` unless solved), status and its times [s]."""

    __slots__ = ("solve_time_s", "status", "update_time_s", "x")

    def __init__(
        self, x: np.ndarray | None, status: str, update_time_s: float, solve_time_s: float
    ) -> None:
        self.x = x
        self.status = status
        self.update_time_s = update_time_s
        self.solve_time_s = solve_time_s


class _Instance:
    """One OSQP problem with ``m`` collision rows: the solver and its value arrays."""

    def __init__(self, n: int, m: int) -> None:
        import osqp

        self.solver = osqp.OSQP()
        self.ready = False
        self.n, self.m = n, m
        per_column = 1 + m
        indices = np.empty((n, per_column), dtype=np.int32)
        indices[:, 0] = np.arange(n)
        indices[:, 1:] = np.arange(n, n + m)
        self.a_values = np.zeros((n, per_column))
        self.a_values[:, 0] = 1.0
        self.a_indices = indices.ravel()
        self.a_indptr = np.arange(0, n * per_column + 1, per_column, dtype=np.int32)
        self.a_flat = self.a_values.reshape(-1)  # a view: OSQP's A values, column-major
        self.lower = np.full(n + m, -np.inf)
        self.upper = np.empty(n + m)
        self.joint_lower = self.lower[:n]  # views: the joint bounds the caller writes
        self.joint_upper = self.upper[:n]
        self.p_values = np.empty(n * (n + 1) // 2)
        self.linear = np.empty(n)
        self._native: Any = None

    def setup(self, hessian: Any, matrix: Any, settings: dict) -> None:
        """OSQP's ``setup`` (factorises); the infinite bounds become OSQP's infinity."""
        self.solver.setup(hessian, self.linear, matrix, self.lower, self.upper, **settings)
        self.ready = True
        infinity = float(self.solver.constant("OSQP_INFTY"))
        self.lower[self.n :] = -infinity
        # The wrapper's update() and solve() look constants up and copy the solver's info
        # into a namespace on every call (about 0.1 ms together); the extension object under
        # it takes the same calls directly. An OSQP without it goes through the wrapper.
        native = getattr(self.solver, "_solver", None)
        if all(hasattr(native, name) for name in ("update_data_vec", "update_data_mat", "solve")):
            self._native = native
        from osqp import SolverStatus

        self._solved = SolverStatus.OSQP_SOLVED

    def update(self) -> None:
        """OSQP's ``update`` of the vectors and of the matrices' values (refactorises).

        ``A = [I; C]`` is the identity alone without collision rows: its values are then
        never written again.
        """
        a_values = self.a_flat if self.m else None
        native = self._native
        if native is None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.solver.update(
                    q=self.linear, l=self.lower, u=self.upper, Px=self.p_values, Ax=a_values
                )
            return
        native.update_data_vec(q=self.linear, l=self.lower, u=self.upper)
        native.update_data_mat(P_x=self.p_values, P_i=None, A_x=a_values, A_i=None)

    def solve(self) -> tuple[np.ndarray | None, str]:
        """Solve (warm-started): the solution (a copy; ``None`` unless solved) and status."""
        native = self._native
        if native is None:
            with warnings.catch_warnings():  # the wrapper's solve warns; the status says it
                warnings.simplefilter("ignore")
                result = self.solver.solve(raise_error=False)
            status = info_status(result.info) or "unknown"
            return (np.array(result.x) if status == "solved" else None), status
        native.solve()
        info = native.info
        if info.status_val == self._solved:
            return np.array(native.solution.x), "solved"  # the solver reuses its memory
        return None, info_status(info) or "unknown"


class WarmOsqp:
    """OSQP instances of one QP size ``n``, one per number of collision rows.

    Args:
        n: Number of joints.
        triu_rows: Row of each upper-triangle entry of P, column-major.
        triu_indptr: Column pointers of that pattern.
    """

    def __init__(self, n: int, triu_rows: np.ndarray, triu_indptr: np.ndarray) -> None:
        self._n = n
        self._triu_rows = triu_rows
        self._triu_indptr = triu_indptr
        self._settings: dict[str, Any] = solver_settings("osqp")
        self._instances: dict[int, _Instance] = {}

    def reset(self) -> None:
        """Forget every instance (and so every warm start): the next solve sets up anew."""
        self._instances.clear()

    def instance(self, m: int) -> _Instance:
        """The problem with ``m`` collision rows: fill its value arrays, then :meth:`solve`.

        ``p_values`` (P's upper triangle), ``linear``, ``joint_lower`` and ``joint_upper``
        (the joint bounds, views of ``lower[:n]`` and ``upper[:n]``) are the caller's to
        write; :meth:`solve` adds the collision rows.
        """
        instance = self._instances.get(m)
        if instance is None:
            instance = self._instances[m] = _Instance(self._n, m)
        return instance

    def solve(self, instance: _Instance, rows: np.ndarray, bounds: np.ndarray) -> OsqpSolution:
        """Solve ``instance`` with its values and the collision rows ``rows v <= bounds``."""
        start = _clock()
        n, m = self._n, instance.m
        if m:
            instance.a_values[:, 1:] = rows.T
            instance.upper[n:] = bounds
        if not instance.ready:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                hessian = sparse.csc_matrix(
                    (instance.p_values, self._triu_rows, self._triu_indptr), shape=(n, n)
                )
                matrix = sparse.csc_matrix(
                    (instance.a_flat, instance.a_indices, instance.a_indptr), shape=(n + m, n)
                )
                instance.setup(hessian, matrix, self._settings)
        else:
            instance.update()
        updated = _clock()
        x, status = instance.solve()
        solved = _clock()
        return OsqpSolution(x, status, updated - start, solved - updated)
