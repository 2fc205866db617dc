"""Robotics Toolbox for Python (``roboticstoolbox-python``) as an outside peer: its C++ IK.

* ``rtb-lm``: ``ETS.ik_LM``, Levenberg-Marquardt (Chan's damping ``W_n = k E I`` by default);
* ``rtb-gn``: ``ETS.ik_GN``, Gauss-Newton;
* ``rtb-nr``: ``ETS.ik_NR``, Newton-Raphson.

The library is used as its users use it: ``Robot.URDF(path)`` on the URDF of the run
(``Robot.urdf_xml``, written without meshes to an absolute temporary path: a relative path is
looked up in ``rtbdata``), ``robot.ets(end=<tool link>)``, and one call per target. Its FK is
checked against the run's at construction (:func:`~._peer_common.check_same_kinematics`).

Settings, as the library documents them (``ETS.ik_LM`` / ``ik_GN`` / ``ik_NR`` docstrings,
roboticstoolbox-python 1.5; https://petercorke.github.io/robotics-toolbox-python/IK/ik.html and
.../IK/stubs/roboticstoolbox.ets.ETS.ETS.ik_LM.html: "by having slimit > 1, a global search is
performed"):

* ``ilimit`` = 30 "maximum iterations allowed per search" and ``slimit`` = 100 "maximum search
  attempts before failure" (the library's defaults);
* ``joint_limits`` = True: "reject solutions with joint limit violations";
* ``tol``: the library stops when its residual ``E = 1/2 e^T W_e e`` (``e`` the 6-D angle-axis
  error, ``W_e`` = I) is below ``tol``. Its default 1e-6 allows errors of 1.4e-3 m; the default
  here is ``1/2 min(position_tolerance_m, orientation_tolerance_rad)^2`` = 5e-13, below which
  both errors are below the toolkit's 1e-6 m / 1e-6 rad;
* ``ik_LM``: ``method`` = ``"chan"``, ``k`` = 1.0 ("use the following as a rough guide chan, k =
  1.0 - 0.01, wampler, k = 0.01 - 0.0001, and sugihara, k = 0.1 - 0.0001");
* ``ik_GN`` / ``ik_NR``: ``pinv`` = True ("when using this method with redundant robots (>6
  DoF), pinv must be set to True"), ``pinv_damping`` = 0.

Searches: the library's own restarts draw random configurations from C++ ``rand()``, which
the toolkit cannot seed. The peer therefore calls the library with ``slimit = 1`` and makes the
restarts itself, as the library does them (a configuration uniform within the joint limits),
from a NumPy generator seeded with the method's ``seed``: at most ``slimit`` searches, the first
from the seed (``solve``) or the previous configuration (tracking). The generator is re-seeded
by every ``reset`` and every ``solve``, so a run is reproducible bit for bit.

Found means found: every answer is judged by the toolkit's FK and found-rule
(:class:`~._peer_common.Judge`: finite, within the limits, errors below the tolerances),
whatever the library reports; a search the library calls a success and the judge rejects is
counted (``extras["lib_success_rejected"]``) and the search goes on. When no search is found,
the step returns the first search's answer when it is finite and within the limits, else the
configuration it started from.

The time of a step or solve (``solve_time_s``) is that of the library's calls and the restart
draws; the toolkit's judgement between the searches is outside the clock, as the guard's check
of every method's result is.
The public ``step`` and ``solve`` are :class:`~._peer_common.PeerMethod`'s: the guard's checks made
once around the search.

The peers know nothing of obstacles (no collision term): the scene's obstacles are ignored.

The Robotics Toolbox is optional: without it, building the method raises
:class:`~ssrms_compare.errors.SolverNotInstalledError` naming the extra ``ssrms_compare[rtb]``.
"""

from __future__ import annotations

import importlib
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import ModelError, SolverNotInstalledError
from ssrms_compare.methods._peer_common import (
    Judge,
    PeerMethod,
    PeerOptions,
    check_same_kinematics,
    found_result,
    kinematic_urdf,
    peer_extras,
)
from ssrms_compare.methods.base import StepResult, register
from ssrms_compare.model.options import above, at_least, option

__all__ = [
    "RtbGnOptions",
    "RtbLmOptions",
    "RtbNrOptions",
    "RtbOptions",
    "RtbPeer",
    "import_rtb",
]

#: The clock of the library's calls.
_clock = time.perf_counter
#: The pip command of the extra.
RTB_PIP = "pip install 'ssrms_compare[rtb]'"


def import_rtb(method: str = "rtb") -> Any:
    """Import ``roboticstoolbox``, or raise :class:`SolverNotInstalledError` naming the extra."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # its dependencies warn about deprecated numpy/scipy
            return importlib.import_module("roboticstoolbox")
    except ImportError as exc:
        raise SolverNotInstalledError(
            f"{method}: the Robotics Toolbox is not installed (cannot import 'roboticstoolbox'); "
            f"install it with: {RTB_PIP}"
        ) from exc


@dataclass(frozen=True)
class RtbOptions(PeerOptions):
    """Options shared by ``rtb-lm``, ``rtb-gn`` and ``rtb-nr``.

    Attributes:
        tolerances and seed: those of ``PeerOptions``.
        tol: The library's residual tolerance on ``E = 1/2 |e|^2`` [m^2, rad^2]; ``None``:
            ``1/2 min(position_tolerance_m, orientation_tolerance_rad)^2``.
        ilimit: Iterations per search (the library's default 30).
        slimit: Searches per call, the first from the seed, the others random restarts (the
            library's default 100).
        joint_limits: The library rejects answers outside the joint limits (its default).
    """

    tol: float | None = option(None, above(0))
    ilimit: int = option(30, at_least(1))
    slimit: int = option(100, at_least(1))
    joint_limits: bool = True

    @property
    def residual_tolerance(self) -> float:
        """The ``tol`` given to the library."""
        if self.tol is not None:
            return self.tol
        return 0.5 * min(self.position_tolerance_m, self.orientation_tolerance_rad) ** 2


@dataclass(frozen=True)
class RtbLmOptions(RtbOptions):
    """Options of ``rtb-lm``: the shared ones plus the damping.

    Attributes:
        k: Gain of the damping matrix W_n (the library's default 1.0; "chan, k = 1.0 - 0.01").
        method: The damping rule, ``"chan"`` (default), ``"wampler"`` or ``"sugihara"``.
    """

    k: float = option(1.0, above(0))
    method: Literal["chan", "wampler", "sugihara"] = "chan"


@dataclass(frozen=True)
class RtbNrOptions(RtbOptions):
    """Options of ``rtb-nr`` and ``rtb-gn``: the shared ones plus the inverse.

    Attributes:
        pinv: Use the pseudo-inverse (the library: must be True for > 6 joints).
        pinv_damping: Damping added before the pseudo-inverse [-] (library default 0).
    """

    pinv: bool = True
    pinv_damping: float = option(0.0, at_least(0))


@dataclass(frozen=True)
class RtbGnOptions(RtbNrOptions):
    """Options of ``rtb-gn`` (those of ``rtb-nr``)."""


class RtbPeer(PeerMethod):
    """One of the Robotics Toolbox's C++ IK solvers as a peer (see the module docstring)."""

    #: The ``ETS`` method called.
    solver_name: ClassVar[str] = ""
    #: Obstacles are not seen (no collision term).
    IGNORES_OBSTACLES: ClassVar[bool] = True

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        rtb = import_rtb(self.name)
        with kinematic_urdf(robot, self.name) as path, warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Robot.URDF is deprecated in 1.5, still documented
            try:
                library_robot = rtb.Robot.URDF(str(path))
                self._ets = library_robot.ets(end=robot.tool_frame)
            except Exception as exc:
                raise ModelError(
                    f"{self.name}: the Robotics Toolbox cannot load robot {robot.name!r} "
                    f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})"
                ) from exc
        if self._ets.n != robot.nq:
            raise ModelError(
                f"{self.name}: the Robotics Toolbox's chain to {robot.tool_frame!r} has "
                f"{self._ets.n} joints, robot {robot.name!r} has {robot.nq}"
            )
        check_same_kinematics(self.name, robot, lambda q: self._ets.fkine(q).A)
        self._solver = getattr(self._ets, self.solver_name)
        self._kwargs = self._library_kwargs()
        self._judge = Judge(
            robot, self.options.position_tolerance_m, self.options.orientation_tolerance_rad
        )
        self._lower = robot.lower_rad
        self._upper = robot.upper_rad
        self._rng = np.random.default_rng(self.options.seed)

    def _library_kwargs(self) -> dict[str, Any]:
        opts = self.options
        kwargs: dict[str, Any] = {
            "ilimit": opts.ilimit,
            "slimit": 1,
            "tol": opts.residual_tolerance,
            "joint_limits": opts.joint_limits,
        }
        if isinstance(opts, RtbLmOptions):
            kwargs.update(k=opts.k, method=opts.method)
        elif isinstance(opts, RtbNrOptions):
            kwargs.update(pinv=opts.pinv, pinv_damping=opts.pinv_damping)
        return kwargs

    def _reset(self, q0: np.ndarray) -> None:
        del q0  # Unused: the restart stream starts again.
        self._rng = np.random.default_rng(self.options.seed)

    def _search(
        self,
        target: pin.SE3,
        homogeneous: np.ndarray,
        start: np.ndarray,
        rng: np.random.Generator | None,
    ) -> StepResult:
        # The first search, from ``start``: the whole call when it is found (the hot path).
        started = _clock()
        solution = self._solver(homogeneous, q0=start, **self._kwargs)
        clock = _clock() - started
        q, found, position_error, rotation_error = self._judge.answer(
            target, solution.q, homogeneous
        )
        if not found:
            return self._restarts(target, homogeneous, start, rng, solution, q, clock)
        # peer_extras of the found verdict, written out
        extras: dict[str, Any] = {
            "position_error_m": position_error,
            "orientation_error_rad": rotation_error,
            "lib_success_rejected": 0,
            "searches": 1,
            "restarts": 0,
            "lib_success": bool(solution.success),
            "residual": float(solution.residual),
        }
        return found_result(q, clock, int(solution.iterations), extras)

    def _restarts(
        self,
        target: pin.SE3,
        homogeneous: np.ndarray,
        start: np.ndarray,
        rng: np.random.Generator | None,
        solution: Any,
        q: np.ndarray,
        clock: float,
    ) -> StepResult:
        """The searches after a first one not found (its ``solution``, answer ``q``, time)."""
        opts, judge = self.options, self._judge
        iterations = int(solution.iterations)
        lib_success = bool(solution.success)
        residual = float(solution.residual)
        rejected = int(lib_success)
        # The verdict's reason is read of the first search and the last only.
        verdict = judge(target, q, homogeneous)
        first = (q, lib_success, verdict)
        searches = 1
        for search in range(1, opts.slimit):
            if rng is None:
                rng = self._seeded_rng()
            started = _clock()
            q0 = rng.uniform(self._lower, self._upper)
            solution = self._solver(homogeneous, q0=q0, **self._kwargs)
            clock += _clock() - started
            searches += 1
            iterations += int(solution.iterations)
            q, found, position_error, rotation_error = judge.answer(target, solution.q, homogeneous)
            lib_success = bool(solution.success)
            residual = float(solution.residual)
            if found:
                extras: dict[str, Any] = {
                    "position_error_m": position_error,
                    "orientation_error_rad": rotation_error,
                    "lib_success_rejected": rejected,
                    "searches": searches,
                    "restarts": searches - 1,
                    "lib_success": lib_success,
                    "residual": residual,
                }
                return found_result(q, clock, iterations, extras)
            if lib_success:
                rejected += 1
            if search == opts.slimit - 1:
                verdict = judge(target, q, homogeneous)
        q, lib_first, verdict_first = first
        if math.isfinite(verdict_first.position_error_m) and self.robot.within_limits(q):
            verdict, lib_success = verdict_first, lib_first
        else:
            q = start.copy()
        extras = peer_extras(verdict, lib_success, rejected, searches, {"residual": residual})
        extras["reason"] = f"no search of {searches} found: {verdict.reason or 'first kept'}"
        return StepResult(
            q=q, found=False, solve_time_s=clock, iterations=iterations, extras=extras
        )


@register
class RtbLm(RtbPeer):
    """``rtb-lm``: the Robotics Toolbox's C++ Levenberg-Marquardt (``ETS.ik_LM``)."""

    name = "rtb-lm"
    description = (
        "Robotics Toolbox (roboticstoolbox-python) C++ ik_LM, Levenberg-Marquardt with random "
        "restarts, as an outside peer; no collision term"
    )
    Options = RtbLmOptions
    solver_name = "ik_LM"


@register
class RtbGn(RtbPeer):
    """``rtb-gn``: the Robotics Toolbox's C++ Gauss-Newton (``ETS.ik_GN``)."""

    name = "rtb-gn"
    description = (
        "Robotics Toolbox (roboticstoolbox-python) C++ ik_GN, Gauss-Newton with random "
        "restarts, as an outside peer; no collision term"
    )
    Options = RtbGnOptions
    solver_name = "ik_GN"


@register
class RtbNr(RtbPeer):
    """``rtb-nr``: the Robotics Toolbox's C++ Newton-Raphson (``ETS.ik_NR``)."""

    name = "rtb-nr"
    description = (
        "Robotics Toolbox (roboticstoolbox-python) C++ ik_NR, Newton-Raphson with random "
        "restarts, as an outside peer; no collision term"
    )
    Options = RtbNrOptions
    solver_name = "ik_NR"
