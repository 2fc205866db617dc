"""The robot model: a small object that owns a Pinocchio model, its data and collision model.

:func:`load_ssrms` builds the SSRMS-type arm of the paper from the D-H table
(:mod:`ssrms_compare.model.dh`); :func:`load_urdf` and :func:`load_example_robot` give the same
object for any other serial arm (the experiments use the Franka Panda with its fingers locked).

A :class:`Robot` is not thread-safe: it owns one ``pinocchio.Data``. Methods that need their
own scratch space call :meth:`Robot.new_data`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, ModelError
from ssrms_compare.model.dh import (
    BASE_ROTATION,
    SSRMS_PARAMS_M,
    SSRMS_PARAMS_TABLE1_M,
    dh_table,
    ssrms_capsules,
    ssrms_urdf,
    table1_urdf,
)
from ssrms_compare.model.ssrms_type import (
    DEFAULT_TOLERANCES,
    NotSsrmsTypeError,
    SsrmsGeometry,
    SsrmsTolerances,
    ssrms_geometry,
)

__all__ = [
    "ROBOTS",
    "KnownRobot",
    "Robot",
    "SsrmsGeometry",
    "SsrmsTolerances",
    "load_example_robot",
    "load_panda",
    "load_robot_named",
    "load_ssrms",
    "load_ssrms_table1",
    "load_urdf",
]

_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


class Robot:
    """A serial arm: Pinocchio model, data and collision model, and the queries IK needs.

    Args:
        model: The kinematic model (only the arm's joints; lock the others before).
        collision_model: Its collision geometry (capsules for the SSRMS arm).
        tool_frame: Name of the end-effector frame.
        name: A short name (``ssrms``, ``panda``).
        ssrms: The SSRMS-type geometry when the structural check passed, else ``None``;
            IK-HAN, ik-locked and the RBF network only apply when it is set.
        urdf_xml: The text of the URDF the model was built from (``None`` when built
            otherwise); outside libraries that read a URDF (``rtb-*``, ``ikpy``) load this one.
        not_ssrms_reason: Why the arm is not SSRMS-type (the structural check's one line),
            when ``ssrms`` is ``None``.
    """

    def __init__(
        self,
        model: pin.Model,
        collision_model: pin.GeometryModel,
        tool_frame: str,
        name: str,
        ssrms: SsrmsGeometry | None = None,
        urdf_xml: str | None = None,
        not_ssrms_reason: str | None = None,
    ) -> None:
        if not model.existFrame(tool_frame):
            raise ModelError(f"robot {name!r} has no frame named {tool_frame!r}")
        if model.nq != model.nv:
            raise ModelError(
                f"robot {name!r}: only revolute/prismatic arms are supported (nq != nv)"
            )
        self.model = model
        self.data = model.createData()
        self.collision_model = collision_model
        self.name = name
        self.tool_frame = tool_frame
        self.tool_frame_id = model.getFrameId(tool_frame)
        self.ssrms = ssrms
        self.urdf_xml = urdf_xml
        self.not_ssrms_reason = None if ssrms is not None else not_ssrms_reason
        # Frames of the joints (the child body frame of every joint), in joint order.
        # One pass over the frames (model.frames copies the list on every access).
        first_body: dict[int, int] = {}
        for fid, frame in enumerate(model.frames):
            if frame.type == pin.FrameType.BODY:
                first_body.setdefault(int(frame.parentJoint), fid)
        self.joint_frame_ids: list[int] = [
            first_body[joint_id]
            if joint_id in first_body
            else model.getFrameId(model.names[joint_id])
            for joint_id in range(1, model.njoints)
        ]

    # ------------------------------------------------------------------ properties
    @property
    def nq(self) -> int:
        """Number of joints."""
        return self.model.nq

    @property
    def lower_rad(self) -> np.ndarray:
        """Lower joint limits [rad]."""
        return self.model.lowerPositionLimit.copy()

    @property
    def upper_rad(self) -> np.ndarray:
        """Upper joint limits [rad]."""
        return self.model.upperPositionLimit.copy()

    @property
    def velocity_limit_rad_s(self) -> np.ndarray:
        """Joint velocity limits [rad/s]."""
        return self.model.velocityLimit.copy()

    @property
    def is_ssrms(self) -> bool:
        """Whether this is an SSRMS-type arm (IK-HAN applies)."""
        return self.ssrms is not None

    #: Whether :meth:`new_data` hands out :attr:`data` itself instead of a fresh one (set on
    #: long synthetic chains: a ``pinocchio.Data`` holds n x n x n tensors, 4 GB and seconds
    #: to build at n = 400; one method at a time, as the complexity study runs them, may
    #: share it, since every method recomputes the kinematics it reads).
    share_data: bool = False

    def new_data(self) -> pin.Data:
        """A fresh ``pinocchio.Data`` for a caller that needs its own scratch space.

        The robot's own :attr:`data` when :attr:`share_data` is set.
        """
        if self.share_data:
            return self.data
        return self.model.createData()

    # ------------------------------------------------------------------ checks
    def check_q(self, q: np.ndarray | list[float], name: str = "q") -> np.ndarray:
        """Return ``q`` as a float array after checking its length and finiteness.

        Raises:
            InvalidInputError: wrong length or a non-finite entry.
        """
        try:
            arr = np.asarray(q, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"{name} must be {self.nq} joint angles [rad] for robot {self.name!r}, got {q!r}"
            ) from None
        if arr.shape[0] != self.nq:
            raise InvalidInputError(
                f"{name} must have {self.nq} entries for robot {self.name!r}, got {arr.shape[0]}"
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"{name} has a non-finite entry: {arr.tolist()}")
        return arr

    def within_limits(self, q: np.ndarray, tol_rad: float = 0.0) -> bool:
        """Whether every joint is within its limits (widened by ``tol_rad``)."""
        return bool(np.all(q >= self.model.lowerPositionLimit - tol_rad)) and bool(
            np.all(q <= self.model.upperPositionLimit + tol_rad)
        )

    def limit_margin_rad(self, q: np.ndarray) -> float:
        """Smallest distance of a joint to one of its limits [rad] (negative when outside)."""
        return float(
            np.min(np.minimum(q - self.model.lowerPositionLimit, self.model.upperPositionLimit - q))
        )

    # ------------------------------------------------------------------ kinematics
    def fk(self, q: np.ndarray, frame: str | None = None) -> pin.SE3:
        """Pose of a frame in the world (default: the tool frame).

        Args:
            q: Joint angles [rad].
            frame: Frame name; ``None`` for the tool frame.

        Returns:
            ``transform_frame_to_world`` as a ``pinocchio.SE3`` (a copy).
        """
        q = self.check_q(q)
        fid = self.tool_frame_id if frame is None else self._frame_id(frame)
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[fid])

    def joint_frames(self, q: np.ndarray) -> list[pin.SE3]:
        """Poses of frames 1..n (the frame of every joint) and last the tool frame, in the world.

        For the SSRMS arm these are the D-H frames 1..7 of the paper, then ``tool`` (= frame 7).
        """
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        ids = [*self.joint_frame_ids, self.tool_frame_id]
        return [pin.SE3(self.data.oMf[fid]) for fid in ids]

    def jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """The 6xn frame Jacobian in ``LOCAL_WORLD_ALIGNED`` (linear rows first).

        Args:
            q: Joint angles [rad].
            frame: Frame name; ``None`` for the tool frame.

        Returns:
            J such that [v; w] = J qdot, v the velocity of the frame origin and w the angular
            velocity, both in world axes.
        """
        q = self.check_q(q)
        fid = self.tool_frame_id if frame is None else self._frame_id(frame)
        return pin.computeFrameJacobian(
            self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).copy()

    def manipulability(self, q: np.ndarray) -> float:
        """Yoshikawa manipulability sqrt(det(J J^T)) of the tool Jacobian."""
        J = self.jacobian(q)
        return float(math.sqrt(max(np.linalg.det(J @ J.T), 0.0)))

    def elbow_orientation(self, q: np.ndarray) -> np.ndarray:
        """e_o: the axis of joint 4 in the world (common direction of joints 3-5), unit.

        Raises:
            ModelError: when the robot is not the SSRMS arm.
        """
        if not self.is_ssrms:
            raise ModelError(f"robot {self.name!r} has no elbow orientation (not SSRMS-type)")
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        assert self.ssrms is not None
        rotation = self.data.oMf[self.joint_frame_ids[3]].rotation
        return np.asarray(rotation @ self.ssrms.elbow_axis_local, dtype=float)

    def random_q(self, rng: np.random.Generator, margin_rad: float = 0.0) -> np.ndarray:
        """A uniform random configuration within the limits (shrunk by ``margin_rad``)."""
        lo = self.model.lowerPositionLimit + margin_rad
        hi = self.model.upperPositionLimit - margin_rad
        return rng.uniform(lo, hi)

    def _frame_id(self, frame: str) -> int:
        if not self.model.existFrame(frame):
            raise InvalidInputError(f"robot {self.name!r} has no frame named {frame!r}")
        return self.model.getFrameId(frame)

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, nq={self.nq}, tool_frame={self.tool_frame!r})"


def _build_from_xml(xml: str, name: str) -> tuple[pin.Model, pin.GeometryModel]:
    model = pin.buildModelFromXML(xml)
    collision = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.COLLISION)
    return model, collision


def load_ssrms(urdf_path: str | Path | None = None, c8_m: float | None = None) -> Robot:
    """The paper's SSRMS-type arm in the paper frame (docs/model.md).

    Args:
        urdf_path: A URDF file to read; ``None`` (the default) builds it from the D-H table
            with :func:`ssrms_compare.model.dh.ssrms_urdf`, byte-identical to ``robots/ssrms.urdf``.
        c8_m: Tool length c8 [m]; ``None``: 0.40 (the paper frame's value); 0.6245 is the
            value Section V prints. Only with ``urdf_path=None``.

    Returns:
        The robot, tool frame ``tool`` (= frame 7 of the paper), world = the paper's world.

    Raises:
        ModelError: the URDF file does not exist or cannot be parsed.
        InvalidInputError: ``c8_m`` not finite and > 0, or given with ``urdf_path``.
    """
    params = SSRMS_PARAMS_M
    if c8_m is not None:
        if urdf_path is not None:
            raise InvalidInputError("load_ssrms: give c8_m or urdf_path, not both")
        if not (math.isfinite(c8_m) and c8_m > 0.0):
            raise InvalidInputError(f"load_ssrms: c8_m must be finite and > 0, got {c8_m!r}")
        params = {**SSRMS_PARAMS_M, "c8": float(c8_m)}
    table = dh_table(params)
    geometry = SsrmsGeometry(table=table, params_m=params, base_rotation=BASE_ROTATION)
    xml = ssrms_urdf(table) if urdf_path is None else None
    return _load_ssrms_xml(xml, urdf_path, "ssrms", geometry)


def load_ssrms_table1(urdf_path: str | Path | None = None) -> Robot:
    """The literal reading of Table 1 (world = frame 0, c8 = 0.6245 m), robot ``ssrms-table1``.

    Args:
        urdf_path: A URDF file; ``None`` builds it (byte-identical to ``robots/ssrms_table1.urdf``).
    """
    geometry = SsrmsGeometry(
        table=dh_table(SSRMS_PARAMS_TABLE1_M, paper_frame=False),
        params_m=SSRMS_PARAMS_TABLE1_M,
        base_rotation=_IDENTITY,
    )
    xml = table1_urdf() if urdf_path is None else None
    return _load_ssrms_xml(xml, urdf_path, "ssrms-table1", geometry)


def _load_ssrms_xml(
    xml: str | None, urdf_path: str | Path | None, name: str, geometry: SsrmsGeometry
) -> Robot:
    if xml is None:
        assert urdf_path is not None
        path = Path(urdf_path)
        if not path.is_file():
            raise ModelError(f"URDF file not found: {str(path)!r}")
        xml = path.read_text(encoding="utf-8")
    try:
        model, collision = _build_from_xml(xml, name)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"cannot parse the SSRMS URDF {str(urdf_path)!r}: {exc}") from exc
    _name_capsules(collision)
    return Robot(model, collision, "tool", name, ssrms=geometry, urdf_xml=xml)


def _name_capsules(collision: pin.GeometryModel) -> None:
    """Give the geometry objects the capsule names of the generator (``link3_boom``...).

    Pinocchio names collision objects ``<link>_<k>`` in document order; the generator writes
    the capsules of a link in the order of :func:`ssrms_compare.model.dh.ssrms_capsules`.
    """
    by_link: dict[str, list[str]] = {}
    for cap in ssrms_capsules():
        by_link.setdefault(cap.link, []).append(cap.name)
    for geom in collision.geometryObjects:
        link, _, index = geom.name.rpartition("_")
        names = by_link.get(link)
        if names is not None and index.isdigit() and int(index) < len(names):
            geom.name = names[int(index)]


def _lock(
    model: pin.Model, collision: pin.GeometryModel, locked: list[str], q_ref: np.ndarray
) -> tuple[pin.Model, pin.GeometryModel]:
    if not locked:
        return model, collision
    ids = []
    for joint in locked:
        if not model.existJointName(joint):
            raise ModelError(f"cannot lock joint {joint!r}: the model has no such joint")
        ids.append(model.getJointId(joint))
    reduced, geoms = pin.buildReducedModel(model, [collision], ids, q_ref)
    return reduced, geoms[0]


def load_urdf(
    urdf_path: str | Path,
    tool_frame: str,
    locked_joints: list[str] | None = None,
    package_dirs: list[str] | None = None,
    name: str | None = None,
    tolerances: SsrmsTolerances = DEFAULT_TOLERANCES,
) -> Robot:
    """Any serial arm from a URDF file; an SSRMS-type arm is recognised (IK-HAN applies).

    The structural check (:func:`ssrms_compare.model.ssrms_type.ssrms_geometry`) reads the joint
    axes in the world at q = 0, whatever link frames and axis conventions the file uses. When
    it fails, ``robot.ssrms`` is ``None`` and ``robot.not_ssrms_reason`` names the condition.

    Args:
        urdf_path: Path of the URDF.
        tool_frame: End-effector frame name.
        locked_joints: Joints to lock at their neutral position (grippers...).
        package_dirs: Where ``package://`` meshes are looked up.
        name: Short name; the file stem by default.
        tolerances: Parallel/perpendicular [deg] and intersection [m] tolerances of the check.

    Raises:
        ModelError: missing file, unknown frame or joint.
    """
    path = Path(urdf_path)
    if not path.is_file():
        raise ModelError(f"URDF file not found: {str(path)!r}")
    try:
        model = pin.buildModelFromUrdf(str(path))
        collision = pin.buildGeomFromUrdf(
            model, str(path), pin.GeometryType.COLLISION, package_dirs=package_dirs or []
        )
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"cannot parse URDF {str(path)!r}: {exc}") from exc
    model, collision = _lock(model, collision, locked_joints or [], pin.neutral(model))
    xml = path.read_text(encoding="utf-8")
    return _checked_robot(model, collision, tool_frame, name or path.stem, tolerances, xml)


def _checked_robot(
    model: pin.Model,
    collision: pin.GeometryModel,
    tool_frame: str,
    name: str,
    tolerances: SsrmsTolerances = DEFAULT_TOLERANCES,
    urdf_xml: str | None = None,
) -> Robot:
    """A :class:`Robot` with the SSRMS-type geometry when the structural check passes."""
    if not model.existFrame(tool_frame):
        raise ModelError(f"robot {name!r} has no frame named {tool_frame!r}")
    try:
        geometry: SsrmsGeometry | None = ssrms_geometry(model, tool_frame, tolerances)
        reason = None
    except NotSsrmsTypeError as exc:
        geometry, reason = None, str(exc)
    return Robot(
        model,
        collision,
        tool_frame,
        name,
        ssrms=geometry,
        urdf_xml=urdf_xml,
        not_ssrms_reason=reason,
    )


#: example-robot-data names the experiments know, with their tool frame and locked joints.
_EXAMPLE_ROBOTS: dict[str, tuple[str, list[str]]] = {
    "panda": ("panda_hand_tcp", ["panda_finger_joint1", "panda_finger_joint2"]),
}


def load_example_robot(name: str, tool_frame: str | None = None) -> Robot:
    """A robot of ``example-robot-data`` with its non-arm joints locked.

    Args:
        name: Robot name in example-robot-data (``panda``...).
        tool_frame: End-effector frame; a known default for the robots of the experiments.

    Raises:
        ModelError: unknown robot or frame.
    """
    import example_robot_data

    try:
        wrapper = example_robot_data.load(name)
    except (ValueError, ImportError, RuntimeError, KeyError) as exc:
        raise ModelError(f"example-robot-data has no robot {name!r}: {exc}") from exc
    default_tool, locked = _EXAMPLE_ROBOTS.get(name, (None, []))
    tool = tool_frame or default_tool
    if tool is None:
        raise ModelError(f"robot {name!r}: give tool_frame, no default is known")
    if not wrapper.model.existFrame(tool) and name == "panda":
        tool = "panda_hand"
    q_ref = wrapper.q0 if wrapper.q0 is not None else pin.neutral(wrapper.model)
    model, collision = _lock(wrapper.model, wrapper.collision_model, locked, q_ref)
    urdf = getattr(wrapper, "urdf", None)
    xml = Path(urdf).read_text(encoding="utf-8") if urdf and Path(urdf).is_file() else None
    return _checked_robot(model, collision, tool, name, urdf_xml=xml)


def load_panda() -> Robot:
    """The Franka Panda of example-robot-data, fingers locked (7 arm joints)."""
    return load_example_robot("panda")


class KnownRobot(NamedTuple):
    """A robot a config, a run directory or the command line can name.

    Attributes:
        load: Builds it.
        joints: Its number of joints (known without building it).
    """

    load: Callable[[], Robot]
    joints: int


#: The one table of robot names (configs, run directories, the command line, the report).
ROBOTS: dict[str, KnownRobot] = {
    "ssrms": KnownRobot(load_ssrms, 7),
    "ssrms-table1": KnownRobot(load_ssrms_table1, 7),
    "panda": KnownRobot(load_panda, 7),
}


def load_robot_named(name: str) -> Robot:
    """A new robot from :data:`ROBOTS`.

    Raises:
        InvalidInputError: an unknown name (the message lists the known ones).
    """
    if name not in ROBOTS:
        raise InvalidInputError(f"unknown robot {name!r}; known robots: {', '.join(ROBOTS)}")
    return ROBOTS[name].load()
