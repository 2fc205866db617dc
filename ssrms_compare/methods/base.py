"""The one interface every IK method implements, its result type and the registry.

An IK method is built on a :class:`~ssrms_compare.model.robot.Robot` with
:func:`make_method(name, robot, **options) <make_method>`. It has two modes:

* tracking: :meth:`IKMethod.reset` to a start configuration, then one :meth:`IKMethod.step`
  per trajectory waypoint (the paper's "efficiency": the time between adjacent waypoints);
* position level: :meth:`IKMethod.solve` iterates from a seed to tolerance.

Options of a method are a frozen dataclass (``Options``, a
:class:`~ssrms_compare.model.options.MethodOptions`) declared on its class; building it checks
every value once, and an error names the option. Methods register
themselves with :func:`register`; every module of :mod:`ssrms_compare.methods` is imported on
the first registry lookup, so a new method only needs a new module.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import pkgutil
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import (
    InvalidInputError,
    MethodNotApplicableError,
    SsrmsCompareError,
    UnknownMethodError,
    UnknownOptionError,
)
from ssrms_compare.methods import _guard
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.options import MethodOptions, check_fields
from ssrms_compare.model.robot import Robot
from ssrms_compare.model.values import ValueCheckError, positive

#: The clock of a method's own work.
_clock = time.perf_counter

__all__ = [
    "IKMethod",
    "NoOptions",
    "StepResult",
    "build_options",
    "get_method_class",
    "make_method",
    "method_descriptions",
    "method_names",
    "register",
]


@dataclass(frozen=True)
class StepResult:
    """What one ``step`` or ``solve`` returns.

    Attributes:
        q: Joint angles after the step [rad] (the previous ones when ``found`` is False and the
            method keeps its configuration).
        found: Whether the method produced a configuration it stands by.
        solve_time_s: Time of the method's own work [s] (validation, logging and the
            measurements of the runner are outside the clock). A method returns ``nan`` (the
            default) to be timed by the base class, which then sets it on the result: a
            method makes a new result for every call.
        iterations: Iterations the method used (PSO generations, Newton steps...).
        extras: Method-specific traces (``reason`` when not found, fitness history...).
    """

    q: np.ndarray
    found: bool
    solve_time_s: float = float("nan")
    iterations: int = 0
    extras: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class NoOptions(MethodOptions):
    """Options of a method that has none."""


def build_options(options_cls: type, options: dict[str, Any], method: str) -> Any:
    """Build the options dataclass ``options_cls`` from ``options``, checked once.

    The checks are those of :func:`ssrms_compare.model.options.check_fields` (type, finite,
    range) and the class's own; a plain dataclass (not a ``MethodOptions``) gets the field
    checks too.

    Raises:
        UnknownOptionError: an unknown name (the message lists the valid ones) or a value of
            the wrong type; a bad value is :class:`InvalidInputError`. Both name the method and
            the option, and carry it as ``option`` (``None`` for a rule between options).
    """
    valid = {f.name for f in dataclasses.fields(options_cls)}
    unknown = sorted(set(options) - valid)
    if unknown:
        raise UnknownOptionError(
            f"{method}: unknown option(s) {unknown}; valid options: {sorted(valid) or 'none'}"
        )
    try:
        built = options_cls(**options)
        if not isinstance(built, MethodOptions):
            check_fields(built)
    except (ValueError, TypeError) as exc:
        kind = type(exc) if isinstance(exc, SsrmsCompareError) else InvalidInputError
        error: Exception = kind(f"{method}: {exc}")
        error.option = getattr(exc, "option", None)  # type: ignore[attr-defined]
        error.problem = getattr(exc, "problem", None)  # type: ignore[attr-defined]
        raise error from None
    return built


class IKMethod(ABC):
    """Base class of every IK method.

    Subclasses set ``name``, ``description``, ``Options`` (and ``TRACE_EXTRAS`` when they
    return per-step arrays worth keeping), and implement :meth:`_step` and
    :meth:`_solve`. The base class validates inputs, keeps the current configuration and times
    the subclass's own work.

    Args:
        robot: The robot to solve for.
        obstacles: Sphere obstacles of the scene; methods without a collision term ignore them.
        options: An ``Options`` built already (the plan's); ``fields`` then change some.
        **fields: Fields of ``Options``.

    Raises:
        MethodNotApplicableError: the method cannot run on this robot.
        UnknownOptionError: an unknown option name or a value of the wrong type.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Options: ClassVar[type] = NoOptions
    #: Keys of ``StepResult.extras`` that hold a per-step 1-D array (a convergence history):
    #: the runner writes them to ``traces/<method>.csv`` in long format, one row per element.
    #: Undeclared non-scalar extras are not written.
    TRACE_EXTRAS: ClassVar[tuple[str, ...]] = ()
    #: Whether :meth:`solve` needs :meth:`prepare` on an experiment's waypoints first (a
    #: learned method): the ``ik`` command then says it cannot solve a lone pose.
    NEEDS_PREPARE: ClassVar[bool] = False

    def __init__(
        self,
        robot: Robot,
        obstacles: Iterable[SphereObstacle] = (),
        options: Any = None,
        **fields: Any,
    ) -> None:
        reason = self.not_applicable_reason(robot)
        if reason is not None:
            raise MethodNotApplicableError(
                f"method {self.name!r} does not apply to robot {robot.name!r}: {reason}"
            )
        self.robot = robot
        self._guard = _guard.Guard(robot)
        self.obstacles: tuple[SphereObstacle, ...] = tuple(obstacles)
        for ob in self.obstacles:
            if not isinstance(ob, SphereObstacle):
                raise InvalidInputError(
                    f"{self.name}: obstacles must be SphereObstacle, got {ob!r}"
                )
        self.options = self._options(options, fields)
        self._q: np.ndarray | None = None

    @classmethod
    def _options(cls, options: Any, fields: dict[str, Any]) -> Any:
        """``options`` (an ``Options`` built already), with ``fields`` changed, or built anew."""
        if options is None:
            return build_options(cls.Options, fields, cls.name)
        if type(options) is not cls.Options:
            raise InvalidInputError(
                f"{cls.name}: options must be {cls.Options.__name__}, got {type(options).__name__}"
            )
        if not fields:
            return options
        given = {f.name: getattr(options, f.name) for f in dataclasses.fields(cls.Options)}
        return build_options(cls.Options, {**given, **fields}, cls.name)

    @classmethod
    def not_applicable_reason(cls, robot: Robot) -> str | None:
        """Why the method cannot run on ``robot``, or ``None`` when it can."""
        del robot  # Unused: most methods apply to any arm.
        return None

    @property
    def q(self) -> np.ndarray:
        """The current configuration [rad] (read-only copy)."""
        if self._q is None:
            raise InvalidInputError(f"{self.name}: call reset(q0) before step()")
        return self._q.copy()

    def prepare(self, waypoints: Sequence[pin.SE3], q0: np.ndarray) -> dict[str, Any]:
        """Offline preparation on the waypoints of an experiment, before :meth:`reset`.

        The runner calls it once per method and run, outside every clock, and records what it
        returns (training size and time of a learned method...) in the run manifest. Most
        methods need nothing and return ``{}``.

        Args:
            waypoints: The desired tool poses the method will be given, in order.
            q0: The start configuration [rad].
        """
        del waypoints, q0  # Unused: only learned methods prepare.
        return {}

    def reset(self, q0: np.ndarray) -> None:
        """Start tracking from configuration ``q0`` [rad]."""
        self._q = self.robot.check_q(q0, "q0").copy()
        self._reset(self._q.copy())

    def step(self, target: pin.SE3, dt: float) -> StepResult:
        """One tracking step toward waypoint ``target`` [SE3], ``dt`` [s] after the last.

        Returns:
            The result; the method's configuration becomes ``result.q``. The result is held
            to the contract of :mod:`ssrms_compare.methods._guard` (finite joints; found only
            within the limits and near the target).

        Raises:
            InvalidInputError: a non-finite or absurdly far target, a bad ``dt``.
            SolverError: a third-party solver failed (its message is kept).
        """
        homogeneous = self._guard.target(self.name, target)
        if not (type(dt) is float and 0.0 < dt < math.inf):
            try:
                dt = positive(dt)
            except ValueCheckError:
                raise InvalidInputError(
                    f"{self.name}: dt must be finite and > 0 [s], got {dt!r}"
                ) from None
        q = self._q
        if q is None:
            raise InvalidInputError(f"{self.name}: call reset(q0) before step()")
        q_prev = q.copy()
        start = _clock()
        try:
            result = self._step(target, dt, q_prev)
        except Exception as exc:
            error = _guard.solver_error(self.name, exc)
            if error is exc:
                raise
            raise error from exc
        elapsed = _clock() - start
        if result.solve_time_s != result.solve_time_s:  # nan: the base class's clock (_timed)
            object.__setattr__(result, "solve_time_s", elapsed)
        result = self._guard.result(target, homogeneous, result, q_prev)
        self._q = result.q.copy()
        return result

    def solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        """Iterate from ``q_seed`` [rad] until ``target`` is reached or the budget is spent.

        Does not change the tracking state.
        """
        homogeneous, seed = self._guard.target_and_seed(self.name, target, q_seed)
        start = _clock()
        try:
            result = self._solve(target, seed.copy())
        except Exception as exc:
            error = _guard.solver_error(self.name, exc)
            if error is exc:
                raise
            raise error from exc
        elapsed = _clock() - start
        return self._guard.result(target, homogeneous, self._timed(result, elapsed), seed)

    @staticmethod
    def _timed(result: StepResult, elapsed_s: float) -> StepResult:
        if result.solve_time_s != result.solve_time_s:  # nan: the base class's clock
            # The result is the one the method just made for this call (see StepResult): it
            # gets its time in place, a fifth of the cost of a copy through replace().
            object.__setattr__(result, "solve_time_s", elapsed_s)
        return result

    def _reset(self, q0: np.ndarray) -> None:  # noqa: B027 - optional hook
        """Hook for subclasses that keep state along a trajectory."""

    @abstractmethod
    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        """The method's own tracking step (timed by the base class)."""

    @abstractmethod
    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        """The method's own position-level solve (timed by the base class)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(robot={self.robot.name!r}, options={self.options!r})"


# ---------------------------------------------------------------------- registry
_REGISTRY: dict[str, type[IKMethod]] = {}
_DISCOVERED = False
_DISCOVERY_LOCK = threading.RLock()


def register(cls: type[IKMethod]) -> type[IKMethod]:
    """Class decorator: add an :class:`IKMethod` subclass to the registry under ``cls.name``."""
    if not cls.name:
        raise ValueError(f"{cls.__name__} has no name")
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise ValueError(f"method name {cls.name!r} is registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def _discover() -> None:
    """Import every module of ``ssrms_compare.methods`` once (each registers its methods).

    Thread-safe: a second thread waits until the first has imported every module (the flag is
    set only then), instead of reading a registry that is still being filled.
    """
    global _DISCOVERED
    if _DISCOVERED:
        return
    with _DISCOVERY_LOCK:
        if _DISCOVERED:
            return
        package = importlib.import_module("ssrms_compare.methods")
        for info in pkgutil.iter_modules(package.__path__):
            if info.name != "method" and not info.name.startswith("_"):
                importlib.import_module(f"ssrms_compare.methods.{info.name}")
        _DISCOVERED = True


def method_names() -> list[str]:
    """Names of every registered method, sorted."""
    _discover()
    return sorted(_REGISTRY)


def method_descriptions() -> dict[str, str]:
    """One-line description of every registered method."""
    _discover()
    return {name: _REGISTRY[name].description for name in sorted(_REGISTRY)}


def get_method_class(name: str) -> type[IKMethod]:
    """The class registered under ``name``.

    Raises:
        UnknownMethodError: with the list of known names.
    """
    _discover()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownMethodError(
            f"unknown method {name!r}; known methods: {', '.join(sorted(_REGISTRY))}"
        ) from None


def make_method(name: str, robot: Robot, **options: Any) -> IKMethod:
    """Build the method ``name`` for ``robot``.

    Args:
        name: A registered name (see :func:`method_names`).
        robot: The robot.
        **options: ``obstacles=`` (sphere obstacles), ``options=`` (the method's ``Options``
            built already) and the fields of the method's ``Options``.

    Raises:
        InvalidInputError: ``robot`` is not a :class:`~ssrms_compare.model.robot.Robot`.
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError(
            f"make_method: robot must be a Robot (load_ssrms(), load_panda()), got {robot!r}"
        )
    return get_method_class(name)(robot, **options)
