"""Floating-point work of one tracking step, counted on the code path that runs.

Each ``counted_*`` function is a reference implementation of a method's linear algebra built
only from the operations it counts, call by call with the operand sizes (tests check that it
gives the compiled kernel's result, so the list is the code path). The counts are the
textbook ones: a product of a ``p x q`` and a ``q x r`` matrix is ``2 p q r``, an elementwise
operation on ``k`` entries is ``k``; LAPACK drivers are counted with Golub and Van Loan's
estimates (thin SVD of ``m x n``, ``m <= n``: ``4 m^2 n + 22 m^3``; symmetric eigen-decomposition
with vectors: ``9 m^3``; LU solve: ``2/3 m^3 + 2 m^2``). Pinocchio's kinematics (linear in n)
are not counted: the paper's formulas count the IK's own algebra too.

:func:`step_flops` gives one step's count per method and DOF:

* ``jpi``: SVD of J, ``J^+`` applied, the null-space gradient and projection (eq. (61) counts
  the same step with an explicit ``n x n`` projector, hence its ``n^3``);
* ``ik-clo``: ``M M'`` (6 x 6), its eigen-decomposition and the control ``J' (...)``;
* ``dls``: per iteration ``Jlog J``, ``J J' + lambda I``, a 6 x 6 solve and ``J' x``;
* ``qp``: the values of the QP (the ``n x n`` Hessian) and OSQP's factorisation of its KKT
  matrix (``n^3 / 3`` with a dense Hessian); the ADMM iterations come on top.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Counter",
    "counted_clo_control",
    "counted_dls_velocity",
    "counted_jpi_velocity",
    "step_flops",
]


@dataclass
class Counter:
    """Flops per operation label."""

    flops: dict[str, float] = field(default_factory=dict)

    def add(self, label: str, flops: float) -> None:
        """Count ``flops`` under ``label``."""
        self.flops[label] = self.flops.get(label, 0.0) + float(flops)

    @property
    def total(self) -> float:
        """All flops counted."""
        return float(sum(self.flops.values()))


def _matmul(counter: Counter, a: np.ndarray, b: np.ndarray, label: str) -> np.ndarray:
    p = a.shape[0] if a.ndim == 2 else 1
    q = a.shape[-1]
    r = b.shape[1] if b.ndim == 2 else 1
    counter.add(label, 2.0 * p * q * r)
    return a @ b


def counted_jpi_velocity(
    jacobian: np.ndarray,
    task_twist: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rcond: float,
    gain: float,
    counter: Counter,
) -> np.ndarray:
    """:func:`~ssrms_compare.methods._linalg_kernel.jpi_velocity` (p = 2), counted."""
    m, n = jacobian.shape
    u, singular, vt = np.linalg.svd(jacobian, full_matrices=False)
    counter.add("SVD of J (thin)", 4.0 * m * m * n + 22.0 * m**3)
    rank = int(np.count_nonzero(singular > rcond * singular[0]))
    u, singular, vt = u[:, :rank], singular[:rank], vt[:rank]
    coefficients = _matmul(counter, task_twist, u, "U' V") / singular
    counter.add("divide by sigma", rank)
    velocity = _matmul(counter, vt.T, coefficients, "V (.)")
    if gain > 0.0:
        span = upper - lower
        normalized = (q - 0.5 * (upper + lower)) / span
        norm = np.sqrt(normalized @ normalized)
        gradient = normalized / (norm * span)
        counter.add("limit gradient", 9 * n + 1)
        dtheta_0 = -gain * gradient
        counter.add("limit gradient", n)
        projection = _matmul(counter, _matmul(counter, vt, dtheta_0, "V' d0"), vt, "(.) V'")
        velocity = velocity + (dtheta_0 - projection)
        counter.add("null-space sum", 2 * n)
    return velocity


def counted_dls_velocity(
    jlog: np.ndarray, jacobian: np.ndarray, error: np.ndarray, damping: float, counter: Counter
) -> np.ndarray:
    """:func:`~ssrms_compare.methods._linalg_kernel.dls_velocity`, counted (one iteration)."""
    m = jacobian.shape[0]
    j_err = _matmul(counter, -jlog, jacobian, "Jlog J")
    counter.add("Jlog J", m * m)  # the negation
    gram = _matmul(counter, j_err, j_err.T, "J J'") + damping * np.eye(m)
    counter.add("J J' + lambda I", 2 * m)
    x = np.linalg.solve(gram, error)
    counter.add("6 x 6 solve", 2.0 / 3.0 * m**3 + 2.0 * m * m)
    velocity = -_matmul(counter, j_err.T, x, "J' x")
    counter.add("J' x", jacobian.shape[1])
    return velocity


def counted_clo_control(
    jacobian: np.ndarray,
    error: np.ndarray,
    scale_rows: np.ndarray,
    sqrt_q: np.ndarray,
    singular_floor: float,
    r: float,
    counter: Counter,
) -> np.ndarray:
    """:func:`~ssrms_compare.methods._linalg_kernel.clo_control`, counted."""
    m, n = jacobian.shape
    scaled = scale_rows * jacobian
    counter.add("scale J", m * n)
    eigenvalues, eigenvectors = np.linalg.eigh(_matmul(counter, scaled, scaled.T, "M M'"))
    counter.add("eigh (6 x 6)", 9.0 * m**3)
    floor = max(singular_floor * float(eigenvalues[-1]), np.finfo(float).tiny)
    eigenvalues = np.maximum(eigenvalues, floor)
    p_minus_one = 1.0 / (np.sqrt(0.25 * eigenvalues**2 + eigenvalues) + 0.5 * eigenvalues)
    counter.add("scalar DAREs", 8 * m)
    basis = sqrt_q * eigenvectors
    counter.add("L V", m * m)
    inner = p_minus_one * _matmul(counter, error, basis, "X' L V")
    counter.add("diag(p - 1)", m)
    control = _matmul(counter, jacobian.T, _matmul(counter, basis, inner, "L V (.)"), "J' (.)")
    counter.add("/ r", n)
    return control / r


def step_flops(method: str, n: int, m: int = 6, dls_iterations: float = 1.0) -> float:
    """Flops of one tracking step of ``method`` on an ``n``-joint arm, full-rank J (6 x n).

    The counts of the ``counted_*`` references for ``jpi``, ``ik-clo`` and ``dls`` (times
    ``dls_iterations``), the QP's assembly and KKT factorisation for ``qp``.
    """
    if method == "jpi":
        return 4.0 * m * m * n + 22.0 * m**3 + 2 * m * m + m + 2 * m * n + 12 * n + 1 + 4 * m * n
    if method == "ik-clo":
        return m * n + 2.0 * m * m * n + 9.0 * m**3 + 8 * m + 5 * m * m + m + 2 * m * n + n
    if method == "dls":
        per_iteration = 2.0 * m * m * n + m * m + 2.0 * m * m * n + 2 * m
        per_iteration += 2.0 / 3.0 * m**3 + 2.0 * m * m + 2.0 * m * n + n
        return dls_iterations * per_iteration
    if method == "qp":
        assembly = 3.0 * m * n * (n + 1) / 2 + n + 3.0 * m * n + 4 * n
        return assembly + n**3 / 3.0
    raise ValueError(f"no operation count for {method!r}")
