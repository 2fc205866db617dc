"""QP back ends through ``qpsolvers``, shared by ``qp`` and ``pink``.

Every QP of the toolkit is solved with :func:`qpsolvers.solve_problem`, except the tracking QP
of ``qp`` on OSQP, which keeps one OSQP instance and updates its values (OSQP's own ``update``,
see :mod:`ssrms_compare.methods.qp`): qpsolvers sets a problem up from scratch on every call.
This module checks that a back end is installed (naming the pip extra that brings
it), gives each back end the settings the toolkit uses, turns a failed solve into a readable
status string, and removes one per-call overhead of the OSQP Python wrapper.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any, Literal

import qpsolvers

from ssrms_compare.errors import SolverNotInstalledError

__all__ = [
    "QP_SOLVERS",
    "QpSolverName",
    "info_status",
    "require_qp_solver",
    "solution_status",
    "solve_problem",
    "solver_settings",
]

#: The QP back ends the toolkit selects by name.
QpSolverName = Literal["osqp", "daqp", "proxqp"]
QP_SOLVERS: tuple[str, ...] = ("osqp", "daqp", "proxqp")

#: Python module of each back end and the pip extra of ``ssrms_compare`` that installs it
#: (``None``: a core dependency).
_BACKENDS: dict[str, tuple[str, str | None]] = {
    "osqp": ("osqp", None),
    "daqp": ("daqp", "daqp"),
    "proxqp": ("proxsuite", "proxqp"),
}

#: Settings passed to each back end: tolerances tight enough for the 1e-6 m / 1e-6 rad solve
#: criterion (OSQP's defaults of 1e-3 are not).
_SETTINGS: dict[str, dict[str, Any]] = {
    "osqp": {"eps_abs": 1e-8, "eps_rel": 0.0, "polish": False, "max_iter": 20000, "verbose": False},
    "daqp": {},
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0},
}

_DAQP_EXIT_FLAGS = {
    -1: "primal infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "nonconvex",
    -6: "initial working set overdetermined",
}


def require_qp_solver(solver: str, method: str) -> None:
    """Check that the back end ``solver`` can be imported and is known to qpsolvers.

    Args:
        solver: ``osqp``, ``daqp`` or ``proxqp``.
        method: Name of the calling method, for the message.

    Raises:
        SolverNotInstalledError: the back end is missing; the message names the pip extra.
    """
    module, extra = _BACKENDS[solver]
    hint = (
        f"pip install 'ssrms_compare[{extra}]'"
        if extra is not None
        else "pip install osqp (a core dependency of ssrms_compare)"
    )
    try:
        importlib.import_module(module)
    except ImportError as exc:
        raise SolverNotInstalledError(
            f"{method}: QP solver {solver!r} is not installed (cannot import {module!r}); "
            f"install it with: {hint}"
        ) from exc
    if solver not in qpsolvers.available_solvers:
        raise SolverNotInstalledError(
            f"{method}: qpsolvers does not list {solver!r} among its available solvers "
            f"{qpsolvers.available_solvers}; install it with: {hint}"
        )
    if solver == "osqp":
        _pin_osqp_algebra()


def _pin_osqp_algebra() -> None:
    """Resolve OSQP's default linear-algebra back end once instead of on every solve.

    ``osqp`` 1.x looks for its optional back ends (``osqp_cuda``, ``osqp_mkl``) with a fresh
    ``importlib.import_module`` in every ``OSQP()`` constructor; when they are absent each failed
    import scans ``sys.path`` and costs about 0.17 ms per QP on the benchmark machine. We ask the
    wrapper for the algebra it would choose and store it where the wrapper reads the
    ``OSQP_ALGEBRA_BACKEND`` environment variable, so the choice is the same and is made once. An
    ``OSQP_ALGEBRA_BACKEND`` set by the user is left alone.
    """
    try:
        interface = importlib.import_module("osqp.interface")
    except ImportError:  # an OSQP without the 1.x wrapper: nothing to do
        return
    if getattr(interface, "OSQP_ALGEBRA_BACKEND", "") is None and hasattr(
        interface, "default_algebra"
    ):
        setattr(interface, "OSQP_ALGEBRA_BACKEND", interface.default_algebra())  # noqa: B010


def solver_settings(solver: str) -> dict[str, Any]:
    """The settings the toolkit passes to back end ``solver`` (a copy)."""
    return dict(_SETTINGS[solver])


def solve_problem(problem: qpsolvers.Problem, solver: str) -> qpsolvers.Solution:
    """Solve ``problem`` with ``solver`` through qpsolvers, without the solvers' warnings.

    A failed solve is reported through ``Solution.found`` and :func:`solution_status`, so the
    warning OSQP prints on failure is silenced.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return qpsolvers.solve_problem(problem, solver=solver, **_SETTINGS[solver])


def info_status(info: Any) -> str | None:
    """The readable status of a back end's ``info`` (OSQP, ProxQP), or ``None`` if it has none."""
    status = getattr(info, "status", None)
    if status is None:
        return None
    text = str(status).removeprefix("QPSolverOutput.").lower().replace("_", " ")
    return text.removeprefix("proxqp ")


def solution_status(solution: qpsolvers.Solution, solver: str) -> str:
    """A readable status of a qpsolvers solution (``solved``, ``primal infeasible``...)."""
    info = solution.extras.get("info") if solution.extras else None
    if info is not None:
        status = info_status(info)
        if status is not None:
            return status
    exit_flag = solution.extras.get("exitflag") if solution.extras else None
    if exit_flag is not None:
        return _DAQP_EXIT_FLAGS.get(int(exit_flag), f"exit flag {exit_flag}")
    if solution.found:
        return "solved"
    return f"no solution ({solver} reports no status through qpsolvers)"
