"""Where a tracking step's time goes: kinematics, collision, linear algebra, search, the rest.

:func:`measure_split` tracks the paper's free-motion line on the SSRMS arm (with the two
obstacles of the static-obstacle case) and times, inside every step, the calls of each kind by
wrapping them for the measurement only:

* ``kinematics``: Pinocchio's FK, Jacobians, ``log6`` and friends (the ``pin`` functions the
  method modules call);
* ``collision``: the coal distance queries (``pinocchio.computeDistances``);
* ``linalg``: the method's own linear algebra or QP (jpi's and dls's velocity, ik-clo's
  control, the QP assembly and solve);
* ``search``: IK-HAN's compiled call (closed form, fitness evaluations, PSO);
* ``rest``: the step's ``solve_time_s`` minus the above (Python glue, small numpy).

Each wrapper adds a fraction of a microsecond to the category it wraps. Per category the mean
over the timed steps without their slowest tenth (bursts of load) is kept, so the parts add up
to the step (``step_time_mean_s``); ``step_time_median_s`` is the plain median.
``variant`` says which implementation ran: ``numpy`` (the reference paths the methods keep,
qpsolvers for the QP) or ``compiled`` (the kernels, the kept OSQP instance).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
import pinocchio as pin

__all__ = ["SPLIT_CATEGORIES", "SPLIT_COLUMNS", "SPLIT_METHODS", "measure_split"]

SPLIT_CATEGORIES: tuple[str, ...] = ("kinematics", "collision", "linalg", "search", "rest")
SPLIT_COLUMNS: tuple[str, ...] = (
    "method",
    "variant",
    "n_steps",
    "step_time_median_s",
    "step_time_mean_s",
    *(f"{c}_mean_s" for c in SPLIT_CATEGORIES),
)
#: The methods of the split (ik-han has one implementation: the compiled kernel).
SPLIT_METHODS: tuple[str, ...] = ("ik-han", "jpi", "dls", "ik-clo", "qp")

_X_TARGET = (0.625, 0.255, -3.422, 0.0, 0.5299, -0.848, 0.0)
_OBSTACLES = (((-1.2297, 0.1267, -1.205), 0.1, "b1"), ((-1.5297, 0.1067, -1.505), 0.1, "b2"))


class _Clock:
    """Seconds spent per category since the last :meth:`take`."""

    def __init__(self) -> None:
        self.spent = dict.fromkeys(SPLIT_CATEGORIES, 0.0)

    def wrap(self, function: Callable[..., Any], category: str) -> Callable[..., Any]:
        spent = self.spent

        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                spent[category] += time.perf_counter() - start

        return timed

    def take(self) -> dict[str, float]:
        taken = dict(self.spent)
        for key in self.spent:
            self.spent[key] = 0.0
        return taken


class _TimedModule:
    """A module with its functions timed (classes and enums passed through)."""

    def __init__(self, module: Any, clock: _Clock, category: Callable[[str], str]) -> None:
        self._module = module
        self._clock = clock
        self._category = category
        self._cache: dict[str, Any] = {}

    def __getattr__(self, name: str) -> Any:
        if name not in self._cache:
            value = getattr(self._module, name)
            if callable(value) and not isinstance(value, type):
                value = self._clock.wrap(value, self._category(name))
            self._cache[name] = value
        return self._cache[name]


#: Method attributes that are the method's own linear algebra or QP.
_LINALG = ("_velocity", "_control", "_solve_qp")


@contextmanager
def _patched(clock: _Clock, method: Any) -> Iterator[None]:
    """Time the calls of ``method`` (its modules' ``pin``, its linear algebra, its search)."""
    from ssrms_compare.methods import _differential, clo, dls, han, jpi, qp

    saved: list[tuple[Any, str, Any]] = []

    def swap(owner: Any, name: str, value: Any) -> None:
        saved.append((owner, name, getattr(owner, name)))
        setattr(owner, name, value)

    timed_pin = _TimedModule(
        pin, clock, lambda name: "collision" if name == "computeDistances" else "kinematics"
    )
    for module in (_differential, dls, jpi, clo, qp):
        swap(module, "pin", timed_pin)
    swap(han, "solver", _TimedModule(han.solver, clock, lambda name: "search"))
    for attribute in _LINALG:
        if hasattr(method, attribute):
            method.__dict__[attribute] = clock.wrap(getattr(method, attribute), "linalg")
    try:
        yield
    finally:
        for owner, name, value in reversed(saved):
            setattr(owner, name, value)
        for attribute in _LINALG:
            method.__dict__.pop(attribute, None)


def _scenario():
    from ssrms_compare.methods import make_method
    from ssrms_compare.model.collision import SphereObstacle
    from ssrms_compare.model.paper import THETA_INI, X_INI
    from ssrms_compare.model.poses import pose_from_paper
    from ssrms_compare.model.robot import load_ssrms

    robot = load_ssrms()
    x_ini = pose_from_paper(list(X_INI), normalize=True)
    x_t = pose_from_paper(list(_X_TARGET), normalize=True)
    start = make_method("dls", robot).solve(x_ini, np.array(THETA_INI))
    q0 = np.mod(start.q + np.pi, 2 * np.pi) - np.pi
    waypoints = []
    for k in range(1, 351):
        f = k / 350
        rotation = x_ini.rotation @ pin.exp3(f * pin.log3(x_ini.rotation.T @ x_t.rotation))
        waypoints.append(pin.SE3(rotation, (1 - f) * x_ini.translation + f * x_t.translation))
    obstacles = tuple(SphereObstacle(c, r, n) for c, r, n in _OBSTACLES)
    return robot, q0, waypoints, obstacles


def measure_split(
    methods: Sequence[str] = SPLIT_METHODS, steps: int = 150, warmup: int = 10
) -> list[dict[str, Any]]:
    """One row per method and variant (``numpy``, ``compiled``; ik-han: ``compiled``).

    Args:
        methods: Method names (of :data:`SPLIT_METHODS`).
        steps: Timed steps per row (of the 350 of the line).
        warmup: Untimed steps first.
    """
    from ssrms_compare.methods import make_method

    robot, q0, waypoints, obstacles = _scenario()
    rows = []
    for name in methods:
        for variant in ("compiled",) if name == "ik-han" else ("numpy", "compiled"):
            method = make_method(name, robot, obstacles=obstacles)
            compiled = variant == "compiled"
            if hasattr(method, "_compiled"):
                method._compiled = compiled
            if hasattr(method, "_osqp_warm"):
                method._osqp_warm = compiled
            clock = _Clock()
            totals, parts = [], []
            with _patched(clock, method):
                method.reset(q0)
                for k, target in enumerate(waypoints[: warmup + steps]):
                    clock.take()
                    result = method.step(target, 0.1)
                    spent = clock.take()
                    if k >= warmup:
                        totals.append(result.solve_time_s)
                        parts.append(spent)
            row: dict[str, Any] = {
                "method": name,
                "variant": variant,
                "n_steps": len(totals),
                "step_time_median_s": float(np.median(totals)),
            }
            # Trimmed means (the slowest tenth of the steps dropped: bursts of load), which
            # add up: the parts and the rest make the step.
            kept = np.argsort(totals)[: max(1, int(np.ceil(0.9 * len(totals))))]
            row["step_time_mean_s"] = float(np.mean([totals[i] for i in kept]))
            for category in SPLIT_CATEGORIES[:-1]:
                row[f"{category}_mean_s"] = float(np.mean([parts[i][category] for i in kept]))
            row["rest_mean_s"] = row["step_time_mean_s"] - sum(
                row[f"{c}_mean_s"] for c in SPLIT_CATEGORIES[:-1]
            )
            rows.append(row)
    return rows
