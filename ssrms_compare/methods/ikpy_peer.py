"""ikpy as an outside peer: the most installed pure-Python IK (scipy's least squares).

The library is used as its documentation shows (https://github.com/Phylliade/ikpy/wiki/Chain:
"if you have a URDF file of your robot ... the 2nd option is recommended"; the docstrings of
``Chain.inverse_kinematics`` and ``inverse_kinematic_optimization``, ikpy 4.2):
``Chain.from_urdf_file`` on the URDF of the run
(``Robot.urdf_xml`` without meshes, at an absolute temporary path), ``base_elements`` the
links and joints from the URDF's root to the tool link, ``active_links_mask`` True on the
revolute and prismatic joints only (ikpy's origin link and the fixed joints are inactive), and
one ``Chain.inverse_kinematics(target_position, target_orientation, orientation_mode="all",
initial_position=...)`` per target ("all": "target the entire frame"). Its FK is checked against
the run's at construction.

Settings (``ikpy.inverse_kinematics.inverse_kinematic_optimization``, ikpy 4.2): the optimizer
``"least_squares"`` (scipy's ``least_squares`` with the chain's joint limits as bounds, ikpy's
default), ``tol`` (scipy's ``ftol`` and ``xtol``; ``None``: scipy's 1e-8), ``optimizer_budget``
(scipy's ``max_nfev``; ``None``: scipy's default), no ``regularization_parameter``. ikpy moves
a seed on a bound 1e-3 rad inside (its ``strictly_inside_bounds``).

ikpy has no restarts and reports no success flag (it returns joint angles only), so
``extras`` has no ``lib_success`` and ``lib_success_rejected`` is 0. ``restarts`` (default 0)
adds the toolkit's own: seeds uniform within the limits from a generator seeded by ``seed``,
re-seeded by every ``reset`` and ``solve``.

Found means found, as for every peer: :class:`~._peer_common.Judge` (the toolkit's FK, limits
and tolerances). Not found: the first answer when finite and within the limits, else the start.
The peer knows nothing of obstacles (no collision term). ``iterations`` counts the searches
(ikpy does not return scipy's evaluation count). The time (``solve_time_s``) is that of ikpy's
calls and the restart draws; the toolkit's judgement is outside the clock. The public ``step``
and ``solve`` are :class:`~._peer_common.PeerMethod`'s (the guard's checks made once).

ikpy is optional: without it, building the method raises
:class:`~ssrms_compare.errors.SolverNotInstalledError` naming the extra ``ssrms_compare[ikpy]``.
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
    NO_SEARCH,
    Judge,
    PeerMethod,
    PeerOptions,
    Verdict,
    check_same_kinematics,
    found_result,
    kinematic_urdf,
    peer_extras,
    urdf_path_to,
)
from ssrms_compare.methods.base import StepResult, register
from ssrms_compare.model.options import above, at_least, option

__all__ = ["IkpyOptions", "IkpyPeer", "import_ikpy"]

#: The pip command of the extra.
IKPY_PIP = "pip install 'ssrms_compare[ikpy]'"


def import_ikpy() -> Any:
    """Import ``ikpy.chain``, or raise :class:`SolverNotInstalledError` naming the extra."""
    try:
        return importlib.import_module("ikpy.chain")
    except ImportError as exc:
        raise SolverNotInstalledError(
            f"ikpy: ikpy is not installed (cannot import 'ikpy'); install it with: {IKPY_PIP}"
        ) from exc


@dataclass(frozen=True)
class IkpyOptions(PeerOptions):
    """Options of ``ikpy``.

    Attributes:
        tolerances and seed: those of ``PeerOptions``.
        optimizer: ikpy's optimizer, ``"least_squares"`` (its default) or ``"scalar"``.
        tol: ikpy's ``tol`` (scipy's ftol/xtol) [-]; ``None``: scipy's default.
        optimizer_budget: ikpy's ``optimizer_budget`` (scipy's max_nfev); ``None``: scipy's.
        restarts: Random restarts after a first answer that is not found (ikpy has none).
    """

    optimizer: Literal["least_squares", "scalar"] = "least_squares"
    tol: float | None = option(None, above(0))
    optimizer_budget: int | None = option(None, at_least(1))
    restarts: int = option(0, at_least(0))


@register
class IkpyPeer(PeerMethod):
    """ikpy's ``Chain.inverse_kinematics`` with ``orientation_mode="all"`` as a peer."""

    name = "ikpy"
    description = (
        "ikpy (pure Python, scipy least squares) inverse_kinematics with orientation_mode='all' "
        "as an outside peer; no collision term"
    )
    Options = IkpyOptions
    #: Obstacles are not seen (no collision term).
    IGNORES_OBSTACLES: ClassVar[bool] = True

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        chain_module = import_ikpy()
        elements = urdf_path_to(robot, self.name, robot.tool_frame)
        with kinematic_urdf(robot, self.name) as path, warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ikpy warns about the mask it is given
            try:
                probe = chain_module.Chain.from_urdf_file(
                    str(path), base_elements=elements, last_link_vector=None
                )
                mask = [link.joint_type != "fixed" for link in probe.links]
                self._chain = chain_module.Chain.from_urdf_file(
                    str(path), base_elements=elements, last_link_vector=None, active_links_mask=mask
                )
            except Exception as exc:
                raise ModelError(
                    f"ikpy: ikpy cannot load robot {robot.name!r} ({type(exc).__name__}: "
                    f"{str(exc).splitlines()[0] if str(exc) else ''})"
                ) from exc
        self._active = np.array(mask, dtype=bool)
        active = np.flatnonzero(self._active)
        #: The active joints as a slice of ikpy's vector when they are contiguous (else None).
        self._take = (
            slice(int(active[0]), int(active[-1]) + 1)
            if active.size and active[-1] - active[0] + 1 == active.size
            else None
        )
        if int(self._active.sum()) != robot.nq:
            raise ModelError(
                f"ikpy: ikpy's chain to {robot.tool_frame!r} has {int(self._active.sum())} "
                f"active joints, robot {robot.name!r} has {robot.nq}"
            )
        check_same_kinematics(
            self.name, robot, lambda q: self._chain.forward_kinematics(self._full(q))
        )
        self._judge = Judge(
            robot, self.options.position_tolerance_m, self.options.orientation_tolerance_rad
        )
        self._lower = robot.lower_rad
        self._upper = robot.upper_rad
        self._rng = np.random.default_rng(self.options.seed)
        opts = self.options
        self._kwargs: dict[str, Any] = {"optimizer": opts.optimizer}
        if opts.tol is not None:
            self._kwargs["tol"] = opts.tol
        if opts.optimizer_budget is not None:
            self._kwargs["optimizer_budget"] = opts.optimizer_budget

    def _full(self, q: np.ndarray) -> np.ndarray:
        full = np.zeros(self._active.shape[0])
        full[self._active] = q
        return full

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
        opts = self.options
        judge, clock_now = self._judge, time.perf_counter
        first: tuple[np.ndarray, Verdict] | None = None
        verdict = NO_SEARCH
        q0 = start
        searches = 0
        clock = 0.0
        for search in range(opts.restarts + 1):
            if search > 0:
                if rng is None:
                    rng = self._seeded_rng()
                started = clock_now()
                q0 = rng.uniform(self._lower, self._upper)
            else:
                started = clock_now()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # a seed on a bound: ikpy says it moves it
                answer = self._chain.inverse_kinematics(
                    target.translation,
                    target.rotation,
                    orientation_mode="all",
                    initial_position=self._full(q0),
                    **self._kwargs,
                )
            clock += clock_now() - started
            searches += 1
            take = self._take
            if take is not None and type(answer) is np.ndarray:
                active = answer[take]  # the active joints, a slice (a mask costs 2x)
            else:
                active = np.asarray(answer, dtype=float)[self._active]
            q, found, position_error, rotation_error = judge.answer(target, active, homogeneous)
            if found:
                # peer_extras of the found verdict, written out (the hot path of a call)
                extras: dict[str, Any] = {
                    "position_error_m": position_error,
                    "orientation_error_rad": rotation_error,
                    "lib_success_rejected": 0,
                    "searches": searches,
                    "restarts": searches - 1,
                }
                return found_result(q, clock, searches, extras)
            if first is None:  # the verdict's reason is read of the first search only
                first = (q, judge(target, q, homogeneous))
        assert first is not None
        q, verdict = first
        if not (math.isfinite(verdict.position_error_m) and self.robot.within_limits(q)):
            q = start.copy()
        extras = peer_extras(verdict, None, 0, searches)
        extras["reason"] = f"no search of {searches} found: {verdict.reason}"
        return StepResult(q=q, found=False, solve_time_s=clock, iterations=searches, extras=extras)
