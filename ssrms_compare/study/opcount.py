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

IK-HAN is counted operation by operation instead (:func:`counted_han_step`): its compiled
kernel's own Python sources run on floats that count each ``+ - * /``, square root and
``sin``/``cos``/``atan2``, so the count is that of the code path the compiled step takes (the
counted step returns the compiled step's joints); :func:`han_step_count` gives the fitness
evaluations of a step, the closed form's and the fitness's operations per evaluation, and the
step's total.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

__all__ = [
    "HAN_OPERATIONS",
    "Counter",
    "HanCount",
    "counted_clo_control",
    "counted_dls_velocity",
    "counted_han_step",
    "counted_jpi_velocity",
    "han_step_count",
    "han_swarm_ops",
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


# ----------------------------------------------------------------------------- IK-HAN
#: The operation kinds the IK-HAN count keeps apart.
HAN_OPERATIONS: tuple[str, ...] = ("add", "mul", "div", "sqrt", "trig", "floor")
#: Functions of :mod:`ssrms_compare.ik_han` whose operations count as the closed form (the
#: others inside an evaluation are the fitness: tasks X1..X4, limits, the azimuth wrap).
_CLOSED_FORM = (
    "orientation_on_circle",
    "branch_frames",
    "branch_points",
    "branch_reach",
    "joint_angles",
    "joint_angle",
)
#: The compiled modules of :mod:`ssrms_compare.ik_han` a step runs through.
_HAN_MODULES = ("closed_form", "fitness", "forward", "limits", "tasks", "pso", "search", "solver")


class _Tally:
    """Operations per (part, kind) while a counted IK-HAN step runs, and per evaluation."""

    def __init__(self) -> None:
        self.part = "search"
        self.depth = 0  # evaluations in progress (evaluate calls candidate: one evaluation)
        self.counts: dict[tuple[str, str], int] = {}
        self.evaluations: list[dict[str, int]] = []

    def add(self, kind: str) -> None:
        key = (self.part, kind)
        self.counts[key] = self.counts.get(key, 0) + 1


_TALLY: _Tally | None = None


def _count(kind: str) -> None:
    if _TALLY is not None:
        _TALLY.add(kind)


class _Counted(float):
    """A float whose arithmetic counts itself (the result is counted too).

    Each operation works on plain floats (``float(other)``), so an operation between two
    counted floats is counted once, not again by the other's reflected method.
    """

    __slots__ = ()

    def __add__(self, other):
        _count("add")
        return _Counted(float(self) + float(other))

    def __radd__(self, other):
        _count("add")
        return _Counted(float(other) + float(self))

    def __sub__(self, other):
        _count("add")
        return _Counted(float(self) - float(other))

    def __rsub__(self, other):
        _count("add")
        return _Counted(float(other) - float(self))

    def __mul__(self, other):
        _count("mul")
        return _Counted(float(self) * float(other))

    def __rmul__(self, other):
        _count("mul")
        return _Counted(float(other) * float(self))

    def __truediv__(self, other):
        _count("div")
        return _Counted(float(self) / float(other))

    def __rtruediv__(self, other):
        _count("div")
        return _Counted(float(other) / float(self))

    def __pow__(self, other):
        if other != 2:
            raise NotImplementedError("only squares are counted")
        _count("mul")
        return _Counted(float(self) * float(self))

    def __neg__(self):  # a sign flip: not counted
        return _Counted(-float(self))

    def __abs__(self):
        return _Counted(abs(float(self)))


class _CountedMath:
    """The ``math`` of the counted modules: the functions count, the constants stay."""

    def __getattr__(self, name: str):
        return getattr(math, name)

    @staticmethod
    def sqrt(x):
        _count("sqrt")
        return _Counted(math.sqrt(x))

    @staticmethod
    def sin(x):
        _count("trig")
        return _Counted(math.sin(x))

    @staticmethod
    def cos(x):
        _count("trig")
        return _Counted(math.cos(x))

    @staticmethod
    def atan2(y, x):
        _count("trig")
        return _Counted(math.atan2(y, x))

    @staticmethod
    def floor(x):
        _count("floor")
        return math.floor(x)


def _counted_array(values) -> np.ndarray:
    """``values`` as an object array of :class:`_Counted`."""
    array = np.asarray(values, dtype=float)
    out = np.empty(array.shape, dtype=object)
    for index in np.ndindex(array.shape):
        out[index] = _Counted(array[index])
    return out


class _CountedNumpy:
    """The ``numpy`` of the counted modules: new arrays hold :class:`_Counted` zeros."""

    def __getattr__(self, name: str):
        return getattr(np, name)

    @staticmethod
    def empty(shape, dtype=float):
        return _counted_array(np.zeros(shape)) if dtype is float else np.empty(shape, dtype)

    @staticmethod
    def zeros(shape, dtype=float):
        return _counted_array(np.zeros(shape)) if dtype is float else np.zeros(shape, dtype)

    @staticmethod
    def eye(n):
        return _counted_array(np.eye(n))


def _in_part(function, part: str, evaluation: bool = False):
    """``function`` with its operations counted under ``part`` (an evaluation: also apart)."""

    def counted(*args):
        tally = _TALLY
        assert tally is not None
        outer = tally.part
        record = evaluation and tally.depth == 0
        before = dict(tally.counts) if record else {}
        tally.part = part
        tally.depth += evaluation
        try:
            return function(*args)
        finally:
            tally.part = outer
            tally.depth -= evaluation
            if record:
                tally.evaluations.append(
                    {
                        f"{p}:{k}": n - before.get((p, k), 0)
                        for (p, k), n in tally.counts.items()
                        if n != before.get((p, k), 0)
                    }
                )

    return counted


@dataclass(frozen=True)
class HanCount:
    """The operations of one counted IK-HAN step.

    Attributes:
        q: The joints the counted step returns [rad] (the compiled kernel's, to rounding).
        info: The kernel's ``info`` array (``I_*`` layout), as floats.
        step: Operations of the whole step per ``"part:kind"`` (parts ``closed_form``,
            ``fitness``, ``search``: the PSO, the circle and everything outside an
            evaluation).
        evaluations: Per evaluation of the fitness, its operations per ``"part:kind"``.
    """

    q: np.ndarray
    info: np.ndarray
    step: dict[str, int]
    evaluations: list[dict[str, int]]

    def per_evaluation(self, part: str | None = None) -> float:
        """Mean operations of one evaluation (of one ``part`` when given)."""
        if not self.evaluations:
            return 0.0
        totals = [
            sum(n for key, n in e.items() if part is None or key.startswith(f"{part}:"))
            for e in self.evaluations
        ]
        return float(np.mean(totals))

    @property
    def total(self) -> int:
        """Operations of the whole step."""
        return int(sum(self.step.values()))


def counted_han_step(arguments: tuple, rand: np.ndarray) -> HanCount:
    """One IK-HAN step (``solver.solve_pose``) run as Python on counting floats.

    Every compiled function of :mod:`ssrms_compare.ik_han` runs as its Python source
    (``py_func``: the same IEEE operations, no ``fastmath``), on arrays of floats that count
    each addition, multiplication, division, square root and ``sin``/``cos``/``atan2``
    (a negation or ``abs`` is not counted, nor a comparison). The modules' compiled functions
    are swapped for their sources only during the call: no other thread may run IK-HAN from
    Python meanwhile (compiled callers are not affected).

    Args:
        arguments: ``solve_pose``'s arguments before ``rand``: ``(H, q_prev, mode,
            continuous, constants, fixed, offsets, lower, upper, capsules, obstacles)``.
        rand: The step's uniform random numbers.
    """
    import importlib

    global _TALLY
    modules = [importlib.import_module(f"ssrms_compare.ik_han.{m}") for m in _HAN_MODULES]
    saved: list[tuple[object, str, object]] = []

    def swap(module: object, name: str, value: object) -> None:
        saved.append((module, name, getattr(module, name)))
        setattr(module, name, value)

    tally = _Tally()
    _TALLY = tally
    try:
        for module in modules:
            for name, shim in (("math", _CountedMath()), ("np", _CountedNumpy())):
                if hasattr(module, name):
                    swap(module, name, shim)
            for name, value in list(vars(module).items()):
                source = getattr(value, "py_func", None)
                if source is None:
                    continue
                if name in _CLOSED_FORM:
                    source = _in_part(source, "closed_form")
                elif name in ("candidate", "evaluate"):
                    source = _in_part(source, "fitness", evaluation=True)
                swap(module, name, source)
        H, q_prev, mode, continuous, *problem = arguments
        counted = [_counted_array(a) if isinstance(a, np.ndarray) else a for a in problem]
        out_q = _counted_array(np.zeros(7))
        info = _counted_array(np.zeros(_info_count()))
        history = _counted_array(np.zeros(max(len(rand), 2)))
        kernel: Any = modules[_HAN_MODULES.index("solver")]
        kernel.solve_pose(
            _counted_array(H), _counted_array(q_prev), mode, continuous, *counted,
            _counted_array(rand), out_q, info, history,
        )  # fmt: skip
    finally:
        _TALLY = None
        for owner, name, value in reversed(saved):
            setattr(owner, name, value)
    return HanCount(
        q=np.array(out_q, dtype=float),
        info=np.array(info, dtype=float),
        step={f"{p}:{k}": n for (p, k), n in sorted(tally.counts.items())},
        evaluations=tally.evaluations,
    )


def _info_count() -> int:
    from ssrms_compare.ik_han.layout import INFO_COUNT

    return int(INFO_COUNT)


def han_step_count(
    particles: int = 15, iterations: int = 15, obstacles: bool = False, step: int = 5
) -> dict[str, float]:
    """IK-HAN's operations on the paper's free-motion line, counted beside the kernel's run.

    Tracks the line x_ini -> x_t of :mod:`ssrms_compare.study.split` with ``ik-han`` (tasks
    X1, X3, X4; with ``obstacles`` also X2 on the two spheres of the static case) for ``step``
    steps, then runs step ``step + 1`` both compiled and counted (:func:`counted_han_step`)
    on the same target, joints and random numbers.

    Returns:
        ``particles``, ``iterations``; ``evaluations`` (the kernel's own count) and
        ``evaluations_counted`` (fitness calls seen, with the result's report evaluations);
        ``ops_per_evaluation`` and its ``closed_form_per_evaluation`` and
        ``fitness_per_evaluation`` parts (means over the step's evaluations);
        ``trig_per_evaluation`` (sin, cos, atan2 among them); ``step_ops`` (the whole step),
        ``search_ops`` (the PSO and everything outside an evaluation);
        ``max_joint_difference_rad`` between the counted and the compiled step.
    """
    from ssrms_compare.ik_han import layout, solver
    from ssrms_compare.methods import make_method

    robot, q0, waypoints, spheres = _han_line()
    tasks = ("X1", "X2", "X3", "X4") if obstacles else ("X1", "X3", "X4")
    method: Any = make_method(
        "ik-han",
        robot,
        obstacles=spheres if obstacles else (),
        tasks=tasks,
        particles=particles,
        iterations=iterations,
    )
    method.reset(q0)
    for target in waypoints[:step]:
        method.step(target, 0.1)
    q_prev = method.q
    target = waypoints[step]
    method._time_s += 0.1  # the step's phase, as _step would set it (X2 from x2_start_s)
    static = (
        method._without_x2
        if method._time_s < method.options.x2_start_s - 1e-9
        else (method._with_x2)
    )
    H = method._problem.kinematics.to_frame0(target.homogeneous)
    rand = method._stream.next().copy()
    arguments = (H, q_prev, method.mode, True, *static)
    out_q = np.empty(7)
    info = np.empty(layout.INFO_COUNT)
    history = np.empty(max(iterations + 1, 2))
    solver.solve_pose(*(*arguments, rand, out_q, info, history))  # one star: any length
    counted = counted_han_step(arguments, rand)
    trig = float(
        np.mean([sum(n for k, n in e.items() if k.endswith(":trig")) for e in counted.evaluations])
    )
    return {
        "particles": float(particles),
        "iterations": float(iterations),
        "evaluations": float(info[layout.I_EVALUATIONS]),
        "evaluations_counted": float(len(counted.evaluations)),
        "ops_per_evaluation": counted.per_evaluation(),
        "closed_form_per_evaluation": counted.per_evaluation("closed_form"),
        "fitness_per_evaluation": counted.per_evaluation("fitness"),
        "trig_per_evaluation": trig,
        "step_ops": float(counted.total),
        "search_ops": float(sum(n for k, n in counted.step.items() if k.startswith("search:"))),
        "max_joint_difference_rad": float(np.max(np.abs(counted.q - out_q))),
    }


@cache
def _han_line():
    """The free-motion line of :mod:`ssrms_compare.study.split`, built once per process."""
    from ssrms_compare.study.split import _scenario

    return _scenario()


@cache
def han_swarm_ops(particles: int, iterations: int) -> dict[str, float]:
    """:func:`han_step_count` for one swarm size, counted once per process."""
    return han_step_count(particles, iterations)
