"""The contract every method's result is held to, enforced by :class:`~.base.IKMethod`.

Whatever a method's own code says, :func:`guarded` makes sure that

* a target absurdly far away (:func:`ssrms_compare.ik_han.reach.far_pose_reason`) is an
  :class:`~ssrms_compare.errors.InvalidInputError` before the method runs;
* an exception of a third-party solver (``osqp.OSQPException``, ``numpy.linalg.LinAlgError``,
  an overflow...) becomes a :class:`~ssrms_compare.errors.SolverError` with its message;
* non-finite joints are never returned: the previous configuration (the seed for ``solve``)
  is returned instead, not found;
* ``found`` means the configuration is within the joint limits (to :data:`LIMIT_TOLERANCE_RAD`)
  and its tool pose within :data:`FOUND_POSITION_TOLERANCE_M` and
  :data:`FOUND_ROTATION_TOLERANCE_RAD` of the target. These are gross-miss bounds, not
  precision criteria (a differential method tracking a moving target lags by millimetres; an
  avoiding one leaves the path by up to 0.3 m around a sphere on it, tests/test_qp.py), and
  the precision is what the error columns of a run measure. A step that misses by more - the
  metres of a target out of reach - is not found, with a ``reason``;
* a result that is not found has a ``reason`` in its extras (the method's own, else how far
  it ended from the target).

The checks run outside the method's clock. :class:`Guard` runs them once per call on a
compiled fast path (:mod:`ssrms_compare.methods._guard_kernel`, which for a chain of revolute
joints also computes the tool pose) that only ever answers "certainly fine"; every other case
goes to :func:`check_target` and :func:`checked_result`, which decide
and word the message, so both paths give the same results.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TypeVar

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, SolverError, SsrmsCompareError
from ssrms_compare.methods import _guard_kernel as kernel
from ssrms_compare.model.poses import check_pose, orientation_error
from ssrms_compare.model.robot import Robot

__all__ = [
    "FOUND_POSITION_TOLERANCE_M",
    "FOUND_ROTATION_TOLERANCE_RAD",
    "LIMIT_TOLERANCE_RAD",
    "Guard",
    "check_target",
    "checked_result",
    "revolute_chain",
    "run_solver",
    "solver_error",
]

#: A result farther than this from the target is not found [m].
FOUND_POSITION_TOLERANCE_M = 0.5
#: A result whose orientation is farther than this from the target's is not found [rad].
FOUND_ROTATION_TOLERANCE_RAD = 0.5
#: Joints farther than this outside their limits make a result not found [rad].
LIMIT_TOLERANCE_RAD = 1e-9

T = TypeVar("T")

#: Exceptions of programming errors: never wrapped, so a bug keeps its traceback.
_BUGS = (TypeError, AttributeError, NameError, KeyError, IndexError, AssertionError)


def check_target(method: str, robot: Robot, target: pin.SE3) -> None:
    """Refuse a target that is not a finite pose or lies absurdly far away.

    Raises:
        InvalidInputError: naming the method and the target.
    """
    from ssrms_compare.ik_han.reach import far_pose_reason

    if isinstance(target, pin.SE3):
        entries = np.abs(target.rotation)
        if np.all(np.isfinite(entries)) and float(entries.max()) > 1.0 + 1e-6:
            raise InvalidInputError(
                f"{method}: target rotation is not orthonormal (entry {float(entries.max()):.3g})"
            )
        reason = far_pose_reason(robot, target)
        if reason is not None:
            raise InvalidInputError(f"{method}: {reason}")
    check_pose(target)


def run_solver(method: str, call: Callable[[], T]) -> T:
    """Call the method's own code; third-party failures become :class:`SolverError`."""
    try:
        return call()
    except Exception as exc:
        error = solver_error(method, exc)
        if error is exc:
            raise
        raise error from exc


def solver_error(method: str, exc: Exception) -> Exception:
    """What to raise for ``exc`` from a method's own code.

    The toolkit's own errors and programming errors (``TypeError``...) are raised as they are
    (the caller then re-raises it with a bare ``raise``); any other
    (``osqp.OSQPException``, ``LinAlgError``, ``OverflowError``, ``RuntimeError``...) becomes a
    :class:`SolverError` with its type and the first line of its message.
    """
    if isinstance(exc, (SsrmsCompareError, *_BUGS)):
        return exc
    kind = type(exc)
    name = kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__name__}"
    message = str(exc).strip().splitlines()[0] if str(exc).strip() else "(no message)"
    return SolverError(f"{method}: the solver failed ({name}: {message})")


def _not_found(result, q: np.ndarray, reason: str):
    extras = dict(result.extras)
    extras["reason"] = reason
    return dataclasses.replace(result, q=q, found=False, extras=extras)


def _miss(robot: Robot, target: pin.SE3, q: np.ndarray) -> tuple[float, float]:
    reached = robot.fk(q)
    return (
        float(np.linalg.norm(target.translation - reached.translation)),
        orientation_error(target, reached),
    )


def checked_result(robot: Robot, target: pin.SE3, result, q_before: np.ndarray):
    """``result`` held to the contract (see the module docstring)."""
    q = np.asarray(result.q, dtype=float).reshape(-1)
    if q.shape[0] != robot.nq:
        reason = f"the method returned {q.shape[0]} joints for an arm of {robot.nq}"
        return _not_found(result, q_before.copy(), reason)
    if not np.all(np.isfinite(q)):
        return _not_found(result, q_before.copy(), "the method returned non-finite joints")
    if q is not result.q:
        result = dataclasses.replace(result, q=q)
    if not result.found:
        if result.extras.get("reason"):
            return result
        miss_m, miss_rad = _miss(robot, target, q)
        return _not_found(
            result,
            q,
            f"not converged in {result.iterations} iterations: {miss_m:.3g} m and "
            f"{miss_rad:.3g} rad from the target",
        )
    if not robot.within_limits(q, LIMIT_TOLERANCE_RAD):
        worst = float(-robot.limit_margin_rad(q))
        return _not_found(result, q, f"joints outside their limits by {worst:.3g} rad")
    miss_m, miss_rad = _miss(robot, target, q)
    if miss_m > FOUND_POSITION_TOLERANCE_M or miss_rad > FOUND_ROTATION_TOLERANCE_RAD:
        return _not_found(
            result,
            q,
            f"misses the target by {miss_m:.3g} m and {miss_rad:.3g} rad (found means within "
            f"{FOUND_POSITION_TOLERANCE_M:g} m and {FOUND_ROTATION_TOLERANCE_RAD:g} rad)",
        )
    return result


class Guard:
    """The contract of one robot's results, checked once per call on the data at hand.

    Computes the tool pose at the result in compiled code for a serial chain of single-axis
    revolute joints (every arm the toolkit loads), else in the robot's own ``pinocchio.Data``
    (that of :meth:`Robot.fk`), and holds the limits and the far-pose bound. :meth:`target` and
    :meth:`result` give the same answers as :func:`check_target` and :func:`checked_result`
    (to which they hand every case that is not clearly fine).

    Args:
        robot: The robot.
    """

    def __init__(self, robot: Robot) -> None:
        from ssrms_compare.ik_han.reach import FAR_POSE_FACTOR, base_origin_m, reach_bound_m

        self.robot = robot
        self._model = robot.model
        self._data = robot.data  # the data robot.fk uses, as checked_result does
        self._frame = robot.tool_frame_id
        self._nq = robot.nq
        # The same widened limits as Robot.within_limits(q, LIMIT_TOLERANCE_RAD) compares to.
        self._bounds = np.zeros((3, max(self._nq, 2)))
        self._bounds[0, : self._nq] = robot.model.lowerPositionLimit - LIMIT_TOLERANCE_RAD
        self._bounds[1, : self._nq] = robot.model.upperPositionLimit + LIMIT_TOLERANCE_RAD
        self._bounds[2, :2] = (FOUND_POSITION_TOLERANCE_M, FOUND_ROTATION_TOLERANCE_RAD)
        self._base = np.array(base_origin_m(robot), dtype=float)
        self._far_m = FAR_POSE_FACTOR * reach_bound_m(robot)
        self._chain = revolute_chain(robot.model, self._frame) if self._nq >= 2 else None
        self._pose = np.zeros((4, 4))  # the tool pose of the compiled chain, written per call
        self._float = np.dtype(np.float64)

    def target(self, method: str, target: pin.SE3) -> np.ndarray:
        """:func:`check_target`; returns the target as a 4x4 homogeneous matrix.

        Raises:
            InvalidInputError: as :func:`check_target`.
        """
        if isinstance(target, pin.SE3):
            homogeneous = target.homogeneous
            if kernel.target_ok(homogeneous, self._base, self._far_m):
                return homogeneous
        check_target(method, self.robot, target)
        return target.homogeneous

    def target_and_seed(
        self, method: str, target: pin.SE3, q_seed: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`target` and :meth:`finite_q` of a solve's target and seed, in one compiled call.

        Returns ``(the target as 4x4, the seed)``; the seed is ``q_seed`` itself when it is a
        1-D float64 array of the robot's size (else :meth:`finite_q`'s). One compiled call
        instead of two: after a long library call each call into compiled code runs cold (7
        us on the benchmark's machine, 0.7 us warm; docs/peers.md).

        Raises:
            InvalidInputError: as :meth:`target` and :meth:`finite_q` (the target first).
        """
        if (
            type(target) is pin.SE3
            and type(q_seed) is np.ndarray
            and q_seed.dtype is self._float
            and q_seed.ndim == 1
            and q_seed.shape[0] == self._nq
            and kernel.target_and_q_ok(
                homogeneous := target.homogeneous, self._base, self._far_m, q_seed
            )
        ):
            return homogeneous, q_seed
        return self.target(method, target), self.finite_q(q_seed, "q_seed")

    def finite_q(self, q: np.ndarray, name: str) -> np.ndarray:
        """:meth:`Robot.check_q <ssrms_compare.model.robot.Robot.check_q>` (the same errors)."""
        if (
            type(q) is np.ndarray
            and q.dtype == np.float64
            and q.ndim == 1
            and q.shape[0] == self._nq
            and kernel.all_finite(q)
        ):
            return q
        return self.robot.check_q(q, name)

    def result(self, target: pin.SE3, homogeneous: np.ndarray, result, q_before: np.ndarray):
        """:func:`checked_result` of ``result``; ``homogeneous`` is ``target`` as 4x4.

        The result it returns has its joints as a 1-D float array of the robot's size.
        """
        q = result.q
        if type(q) is np.ndarray and q.dtype is self._float and q.ndim == 1:
            if not result.found:
                if result.extras.get("reason") and q.shape[0] == self._nq and kernel.all_finite(q):
                    return result
            elif self._chain is not None:
                placements, axes = self._chain
                code = kernel.chain_result_code(
                    q, self._bounds, placements, axes, self._pose, homogeneous
                )
                if code == kernel.RESULT_OK:
                    return result
            elif q.shape[0] == self._nq and kernel.all_finite(q):
                pin.forwardKinematics(self._model, self._data, q)
                reached = pin.updateFramePlacement(self._model, self._data, self._frame)
                code = kernel.result_code(q, self._bounds, reached.homogeneous, homogeneous)
                if code == kernel.RESULT_OK:
                    return result
        return checked_result(self.robot, target, result, q_before)


#: Pinocchio's single-axis revolute joints and the index of their axis.
_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


def revolute_chain(model: pin.Model, frame: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The placements and axes of :func:`~._guard_kernel.chain_pose` for the tool ``frame``.

    ``None`` unless the joints up to the frame's are a serial chain of single-axis revolute
    joints, joint ``i`` on ``q[i - 1]`` (then the guard asks Pinocchio for the pose).
    """
    last = int(model.frames[frame].parentJoint)
    axes = []
    for joint in range(1, last + 1):
        axis = _AXES.get(model.joints[joint].shortname())
        if axis is None or model.parents[joint] != joint - 1 or model.idx_qs[joint] != joint - 1:
            return None
        axes.append(axis)
    placements = [model.jointPlacements[joint].homogeneous for joint in range(1, last + 1)]
    placements.append(model.frames[frame].placement.homogeneous)
    return np.ascontiguousarray(placements, dtype=float), np.array(axes, dtype=np.int64)
