"""What the URDF-reading outside peers (``rtb-*``, ``ikpy``) share.

* :func:`kinematic_urdf`: the run's URDF (``Robot.urdf_xml``) written to a temporary file
  without its visual and collision elements (the libraries need only the kinematics, and a
  ``package://`` mesh they cannot resolve would stop them), at an absolute path;
* :func:`urdf_path_to`: the alternating link/joint names from the URDF's root to the tool link;
* :func:`check_same_kinematics`: the library's FK against :meth:`Robot.fk` on random
  configurations, so that a peer never runs on a model that differs from the run's;
* :func:`judge`: the toolkit's own found-rule of a peer's answer (finite, within the limits,
  pose error strictly below the tolerances by :meth:`Robot.fk`), whatever the library says;
* :class:`Judge`: the same rule in one compiled call (:func:`~._guard_kernel.chain_judge`:
  the tool pose of the guard's chain, the errors, the limits), what the peers call between
  their searches; it falls back to :func:`judge` for an arm that is not a chain of revolute
  joints;
* :class:`PeerMethod`: the peers' public ``step`` and ``solve``, the guard's checks made once
  around the search: the target's before it, and the result's only when the found-rule did not
  find it (a found answer has passed a stricter check than the guard's);
* :class:`PeerStats`: what a peer returns in ``StepResult.extras`` (``lib_success``,
  ``lib_success_rejected``, ``searches``, ``restarts``).
"""

from __future__ import annotations

import math
import tempfile
import xml.etree.ElementTree as ET
from abc import abstractmethod
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import ModelError
from ssrms_compare.methods import _guard_kernel as kernel
from ssrms_compare.methods._guard import (
    FOUND_POSITION_TOLERANCE_M,
    FOUND_ROTATION_TOLERANCE_RAD,
    revolute_chain,
    solver_error,
)
from ssrms_compare.methods._linalg_kernel import all_finite, within_bounds
from ssrms_compare.methods.base import IKMethod, StepResult
from ssrms_compare.model.options import MethodOptions, above, at_least, option
from ssrms_compare.model.poses import orientation_error
from ssrms_compare.model.robot import Robot

__all__ = [
    "FK_AGREEMENT_TOLERANCE",
    "Judge",
    "PeerMethod",
    "PeerOptions",
    "Verdict",
    "check_same_kinematics",
    "judge",
    "kinematic_urdf",
    "urdf_path_to",
]

#: The library's FK may differ from the run's by at most this [m, and entries of R].
FK_AGREEMENT_TOLERANCE = 1e-9
#: numpy's float64 (the dtype of the arrays numpy makes; :meth:`Judge.measure` sends another
#: to :meth:`Judge.__call__`).
_FLOAT = np.dtype(np.float64)
_chain_judge = kernel.chain_judge
_JUDGE_OK = kernel.JUDGE_OK


def _root(robot: Robot, method: str) -> ET.Element:
    if not robot.urdf_xml:
        raise ModelError(
            f"{method}: robot {robot.name!r} was not built from a URDF (Robot.urdf_xml is "
            "None); the library reads a URDF"
        )
    try:
        return ET.fromstring(robot.urdf_xml)
    except ET.ParseError as exc:
        raise ModelError(f"{method}: cannot parse the URDF of robot {robot.name!r}: {exc}") from exc


@contextmanager
def kinematic_urdf(robot: Robot, method: str) -> Iterator[Path]:
    """The run's URDF without visual/collision elements, as an absolute temporary file path.

    The file exists inside the ``with`` block only (the libraries read it at load time).
    """
    root = _root(robot, method)
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    with tempfile.TemporaryDirectory(prefix="ssrms_peer_") as directory:
        path = Path(directory).resolve() / f"{robot.name}.urdf"
        ET.ElementTree(root).write(path, encoding="unicode")
        yield path


def urdf_path_to(robot: Robot, method: str, link: str) -> list[str]:
    """``[root_link, joint, link, ..., joint, link]`` from the URDF's root to ``link``.

    Raises:
        ModelError: ``link`` is not a link of the URDF.
    """
    root = _root(robot, method)
    parent_of: dict[str, tuple[str, str]] = {}
    for joint in root.iter("joint"):
        parent_element, child_element = joint.find("parent"), joint.find("child")
        if parent_element is not None and child_element is not None:
            parent_of[child_element.get("link", "")] = (
                joint.get("name", ""),
                parent_element.get("link", ""),
            )
    links = {element.get("name", "") for element in root.iter("link")}
    if link not in links:
        raise ModelError(f"{method}: the URDF of robot {robot.name!r} has no link {link!r}")
    path = [link]
    while path[-1] in parent_of:
        joint_name, parent = parent_of[path[-1]]
        path += [joint_name, parent]
        if len(path) > 4 * len(links):
            raise ModelError(f"{method}: the URDF of robot {robot.name!r} has a kinematic loop")
    return path[::-1]


def check_same_kinematics(
    method: str, robot: Robot, library_fk: Callable[[np.ndarray], np.ndarray], samples: int = 5
) -> None:
    """Raise unless ``library_fk(q)`` (4x4) equals ``robot.fk(q)`` on random configurations.

    Raises:
        ModelError: naming the largest difference.
    """
    rng = np.random.default_rng(12345)
    worst = 0.0
    for _ in range(samples):
        q = robot.random_q(rng)
        difference = np.abs(np.asarray(library_fk(q), dtype=float) - robot.fk(q).homogeneous)
        worst = max(worst, float(difference.max()))
    if not worst <= FK_AGREEMENT_TOLERANCE:
        raise ModelError(
            f"{method}: the library's model of robot {robot.name!r} differs from the run's "
            f"(FK differs by {worst:.3g}; tolerance {FK_AGREEMENT_TOLERANCE:g})"
        )


@dataclass(frozen=True)
class PeerOptions(MethodOptions):
    """Options every URDF-reading peer shares: the found rule's tolerances and the seed.

    Attributes:
        position_tolerance_m: Found when the position error is below this [m] ...
        orientation_tolerance_rad: ... and the rotation angle below this [rad].
        seed: Seed of the random restarts (the runner fills it from ``[experiment] seed``).
    """

    position_tolerance_m: float = option(1e-6, above(0), unit="m")
    orientation_tolerance_rad: float = option(1e-6, above(0), unit="rad")
    seed: int = option(0, at_least(0))


@dataclass(frozen=True)
class Verdict:
    """The toolkit's judgement of one answer.

    Attributes:
        found: Finite, within the limits and within both tolerances.
        position_error_m: Position error by :meth:`Robot.fk` [m] (inf when not finite).
        orientation_error_rad: Rotation angle of the error [rad] (inf when not finite).
        reason: Why not found ("" when found).
    """

    found: bool
    position_error_m: float
    orientation_error_rad: float
    reason: str = ""


def judge(
    robot: Robot,
    data: pin.Data,
    target: pin.SE3,
    q: np.ndarray,
    position_tolerance_m: float,
    orientation_tolerance_rad: float,
) -> Verdict:
    """The found-rule of the toolkit for an answer ``q`` [rad] (see the module docstring).

    The FK is Pinocchio's on the run's model (``data`` is the peer's own scratch).
    """
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape[0] != robot.nq or not all_finite(q):
        return Verdict(False, math.inf, math.inf, "the library returned non-finite joints")
    model = robot.model
    pin.forwardKinematics(model, data, q)
    reached = pin.updateFramePlacement(model, data, robot.tool_frame_id)
    offset = target.translation - reached.translation
    position_error = math.sqrt(float(offset.dot(offset)))  # numpy's norm of a vector, exactly
    rotation_error = orientation_error(target, reached)
    inside = within_bounds(q, model.lowerPositionLimit, model.upperPositionLimit)
    return _decided(
        robot,
        q,
        inside,
        position_error,
        rotation_error,
        position_tolerance_m,
        orientation_tolerance_rad,
    )


def _decided(
    robot: Robot,
    q: np.ndarray,
    inside: bool,
    position_error: float,
    rotation_error: float,
    position_tolerance_m: float,
    orientation_tolerance_rad: float,
) -> Verdict:
    """The found-rule's decision and reason on a finite answer's measures (both judges')."""
    if not inside:
        worst = -robot.limit_margin_rad(q)
        return Verdict(
            False, position_error, rotation_error, f"joints outside their limits by {worst:.3g} rad"
        )
    if not (position_error < position_tolerance_m and rotation_error < orientation_tolerance_rad):
        return Verdict(
            False,
            position_error,
            rotation_error,
            f"{position_error:.3g} m and {rotation_error:.3g} rad from the target (tolerances "
            f"{position_tolerance_m:g} m, {orientation_tolerance_rad:g} rad)",
        )
    return Verdict(True, position_error, rotation_error)


class Judge:
    """:func:`judge` of one robot in one compiled call, for the peers' searches.

    The tool pose is that of the guard's compiled chain and the errors those of
    :func:`~._guard_kernel.pose_errors`: equal to :func:`judge`'s (Pinocchio's FK, numpy's
    norm) to rounding, a few 1e-16 [m, rad] (tests/test_peers_rtb_ikpy.py), not bit for bit.
    The decision and the reasons are :func:`judge`'s. An arm that is not a serial chain of
    single-axis revolute joints is judged by :func:`judge` itself.

    Args:
        robot: The robot.
        position_tolerance_m: Found below this position error [m] ...
        orientation_tolerance_rad: ... and below this rotation angle [rad].
    """

    def __init__(
        self, robot: Robot, position_tolerance_m: float, orientation_tolerance_rad: float
    ) -> None:
        self.robot = robot
        self._position_tolerance_m = float(position_tolerance_m)
        self._orientation_tolerance_rad = float(orientation_tolerance_rad)
        self._data = robot.new_data()
        self._limits = np.array(
            [robot.model.lowerPositionLimit, robot.model.upperPositionLimit], dtype=float
        )
        self._chain = revolute_chain(robot.model, robot.tool_frame_id) if robot.nq >= 2 else None
        self._scratch = np.zeros((5, 4))  # the pose, then the two errors (chain_judge)
        self._errors = self._scratch[4, :2]  # a view: the two errors, read without indexing
        if self._chain is not None:
            self._placements, self._axes = self._chain

    def answer(
        self, target: pin.SE3, answer: Any, homogeneous: np.ndarray
    ) -> tuple[np.ndarray, bool, float, float]:
        """The library's ``answer`` as a float array, and its measures, in one call.

        ``(q, found, position error [m], rotation angle [rad])``: ``q`` is ``answer`` itself
        when it is a 1-D float64 array (the libraries make a new one per call, which nothing
        else holds: tests/test_peers_rtb_ikpy.py checks that no two answers share memory),
        else ``numpy.array(answer, dtype=float)``; the rest is :meth:`measure` of it.
        """
        if (
            type(answer) is np.ndarray
            and answer.dtype is _FLOAT
            and answer.ndim == 1
            and self._chain is not None
        ):
            return (answer, *self._chain_measure(answer, homogeneous))
        q = np.array(answer, dtype=float)
        return (q, *self.measure(target, q, homogeneous))

    def measure(
        self, target: pin.SE3, q: np.ndarray, homogeneous: np.ndarray
    ) -> tuple[bool, float, float]:
        """``(found, position error [m], rotation angle [rad])`` of the verdict on ``q``.

        The verdict's found and errors (those of :meth:`__call__`) without building it, for
        the search's hot path; the errors are ``inf`` when not found. ``homogeneous`` is
        ``target`` as a 4x4 matrix.
        """
        chain = self._chain
        if chain is None or not (type(q) is np.ndarray and q.dtype is _FLOAT and q.ndim == 1):
            verdict = self(target, q, homogeneous)
            if not verdict.found:
                return False, math.inf, math.inf
            return True, verdict.position_error_m, verdict.orientation_error_rad
        return self._chain_measure(q, homogeneous)

    def _chain_measure(self, q: np.ndarray, homogeneous: np.ndarray) -> tuple[bool, float, float]:
        """:meth:`measure` of a 1-D float64 ``q`` on the revolute chain (one compiled call)."""
        code = _chain_judge(
            q, self._limits, self._placements, self._axes, homogeneous, self._scratch
        )
        if code == _JUDGE_OK:
            position_error, rotation_error = self._errors.tolist()
            if (
                position_error < self._position_tolerance_m
                and rotation_error < self._orientation_tolerance_rad
            ):
                return True, position_error, rotation_error
        return False, math.inf, math.inf

    def __call__(
        self, target: pin.SE3, q: np.ndarray, homogeneous: np.ndarray | None = None
    ) -> Verdict:
        """The verdict on the answer ``q`` [rad] for ``target`` (see :func:`judge`).

        ``homogeneous``: ``target`` as a 4x4 matrix when the caller has it already.
        """
        if self._chain is None or not (type(q) is np.ndarray and q.dtype == np.float64):
            return judge(
                self.robot,
                self._data,
                target,
                q,
                self._position_tolerance_m,
                self._orientation_tolerance_rad,
            )
        q = q.reshape(-1)
        placements, axes = self._chain
        scratch = self._scratch
        if homogeneous is None:
            homogeneous = target.homogeneous
        code = kernel.chain_judge(q, self._limits, placements, axes, homogeneous, scratch)
        if code == kernel.JUDGE_NONFINITE:
            return Verdict(False, math.inf, math.inf, "the library returned non-finite joints")
        return _decided(
            self.robot,
            q,
            code != kernel.JUDGE_LIMITS,
            float(scratch[4, 0]),
            float(scratch[4, 1]),
            self._position_tolerance_m,
            self._orientation_tolerance_rad,
        )


class PeerMethod(IKMethod):
    """An outside peer: its public call makes the guard's checks once, around one search.

    A subclass implements :meth:`_search`. ``step`` and ``solve`` check the target with the
    guard (``solve`` with the seed in the same compiled call; the same errors as
    :class:`~.base.IKMethod`, which words every other bad input),
    run the search with the target's 4x4 matrix, and hold the result to the guard's contract
    only when it is not found: a found result has passed the found-rule
    (:class:`Judge`: finite, of the arm's size, within the limits without tolerance, errors
    below the peer's tolerances), which implies every check of the guard's (within the limits
    to 1e-9 rad, within 0.5 m and 0.5 rad) while the tolerances are at most half the guard's,
    so the guard would return it as it is (tests/test_peers_rtb_ikpy.py); with wider
    tolerances every result goes to the guard. ``_step`` and ``_solve``, the base class's
    path, run the same search. A search never writes into its ``start`` (the caller's seed,
    or the state), and returns a copy of it when it keeps it.
    """

    _rng: np.random.Generator

    def __init__(self, robot: Robot, obstacles: Any = (), **options: Any) -> None:
        super().__init__(robot, obstacles, **options)
        opts = self.options
        # Found by the found-rule implies kept by the guard when the tolerances are well
        # inside the guard's (always, unless an option widens them past a quarter metre).
        self._found_is_kept = (
            opts.position_tolerance_m <= FOUND_POSITION_TOLERANCE_M / 2
            and opts.orientation_tolerance_rad <= FOUND_ROTATION_TOLERANCE_RAD / 2
        )

    #: The generator of the restarts of a ``solve`` and the state it starts in.
    _solve_rng: np.random.Generator | None = None
    _seed_state: Mapping[str, Any] | None = None

    def _seeded_rng(self) -> np.random.Generator:
        """A generator in the state of ``numpy.random.default_rng(seed)``, for a solve.

        The peer's own, put back into that state (3 us; making a new one costs 20 us).
        """
        rng, state = self._solve_rng, self._seed_state
        if rng is None or state is None:
            rng = self._solve_rng = np.random.default_rng(self.options.seed)
            self._seed_state = rng.bit_generator.state
        else:
            rng.bit_generator.state = state
        return rng

    @abstractmethod
    def _search(
        self,
        target: pin.SE3,
        homogeneous: np.ndarray,
        start: np.ndarray,
        rng: np.random.Generator | None,
    ) -> StepResult:
        """Search from ``start``, then from restarts drawn from ``rng``, timed by the peer.

        ``homogeneous``: ``target`` as 4x4. ``rng``: ``None`` for a generator seeded with the
        peer's ``seed`` (:meth:`_seeded_rng`), set at the first restart.
        """

    def step(self, target: pin.SE3, dt: float) -> StepResult:
        """:meth:`IKMethod.step <.base.IKMethod.step>`, its checks made once."""
        q = self._q
        if q is None or not (type(dt) is float and 0.0 < dt < math.inf):
            return super().step(target, dt)  # words the error, or takes a dt given otherwise
        homogeneous = self._guard.target(self.name, target)
        q_prev = q  # not copied: the state is replaced below, never written into
        result = self._checked_search(target, homogeneous, q_prev, self._rng)
        self._q = result.q.copy()
        return result

    def solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        """:meth:`IKMethod.solve <.base.IKMethod.solve>`, its checks made once."""
        homogeneous, seed = self._guard.target_and_seed(self.name, target, q_seed)
        # The restarts of every solve draw from a generator in the seed's state, set only when
        # a restart needs it (most solves need none).
        return self._checked_search(target, homogeneous, seed, None)

    def _checked_search(
        self,
        target: pin.SE3,
        homogeneous: np.ndarray,
        start: np.ndarray,
        rng: np.random.Generator | None,
    ) -> StepResult:
        """:meth:`_search` with its errors worded by the guard.

        Its result is held to the guard's contract unless found (see the class docstring).
        """
        try:
            result = self._search(target, homogeneous, start, rng)
        except Exception as exc:
            error = solver_error(self.name, exc)
            if error is exc:
                raise
            raise error from exc
        if not (result.found and self._found_is_kept):
            result = self._guard.result(target, homogeneous, result, start)
        return result

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        del dt  # Unused: every step is a position-level solve from the previous configuration.
        return self._search(target, target.homogeneous, q_prev, self._rng)

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        return self._search(target, target.homogeneous, q_seed, None)


_new = object.__new__


def found_result(
    q: np.ndarray, solve_time_s: float, iterations: int, extras: dict[str, Any]
) -> StepResult:
    """``StepResult(q, True, solve_time_s, iterations, extras)``, made at a third of the cost.

    The frozen dataclass's ``__init__`` sets each field through ``object.__setattr__`` (2.7
    us a result on the benchmark's machine); this writes the same fields into the instance's
    ``__dict__`` (0.9 us): an equal result (tests/test_peers_rtb_ikpy.py checks it, and that
    ``StepResult`` has no ``__post_init__`` this would skip).
    """
    result = _new(StepResult)
    fields = result.__dict__
    fields["q"] = q
    fields["found"] = True
    fields["solve_time_s"] = solve_time_s
    fields["iterations"] = iterations
    fields["extras"] = extras
    return result


#: The verdict before any search (what a call that made none reports).
NO_SEARCH = Verdict(False, math.inf, math.inf, "no search")


def peer_extras(
    verdict: Verdict,
    lib_success: bool | None,
    rejected: int,
    searches: int,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The ``StepResult.extras`` every peer returns.

    Args:
        verdict: The toolkit's judgement of the returned answer.
        lib_success: What the library reported for the returned answer (``None``: the library
            reports no success flag, as ikpy).
        rejected: How many of this call's searches the library called a success and
            :func:`judge` rejected.
        searches: Searches made (the first from the seed, the others random restarts).
        extra: Further scalar extras.
    """
    extras: dict[str, Any] = {
        "position_error_m": verdict.position_error_m,
        "orientation_error_rad": verdict.orientation_error_rad,
        "lib_success_rejected": int(rejected),
        "searches": int(searches),
        "restarts": max(int(searches) - 1, 0),
    }
    if lib_success is not None:
        extras["lib_success"] = bool(lib_success)
    if not verdict.found:
        extras["reason"] = verdict.reason
    extras.update(extra or {})
    return extras
