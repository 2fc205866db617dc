"""Synthetic serial chains of n revolute joints: the arms of the complexity study's DOF sweep."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.model.robot import Robot

__all__ = ["SHARED_DATA_JOINTS", "synthetic_chain"]

#: Chains with more joints than this share one ``pinocchio.Data`` among their users.
SHARED_DATA_JOINTS = 64


def synthetic_chain(n_joints: int, reach_m: float = 3.5) -> Robot:
    """A serial chain of ``n_joints`` revolute joints, as a :class:`Robot`.

        The axes cycle z, y, x (no two neighbours parallel), each link is ``reach_m / n_joints``
        long along the local z axis with a small lateral offset, limits are +-270 deg and 1 rad/s,
        and a ``tool`` frame sits one link beyond the last joint. The collision model is empty.
    Above :data:`SHARED_DATA_JOINTS` joints the methods built on the chain share its one
    ``pinocchio.Data`` (use one method at a time).

    Raises:
            InvalidInputError: ``n_joints < 2``.
    """
    if n_joints < 2:
        raise InvalidInputError(f"a synthetic chain needs >= 2 joints, got {n_joints}")
    model = pin.Model()
    model.name = f"chain{n_joints}"
    link_m = reach_m / n_joints
    axes = (pin.JointModelRZ, pin.JointModelRY, pin.JointModelRX)
    limit = math.radians(270.0)
    parent, previous_frame = 0, 0
    for i in range(n_joints):
        offset = np.array([0.1 * link_m * (i % 2), 0.0, link_m if i else 0.1])
        joint_id = model.addJoint(
            parent,
            axes[i % 3](),
            pin.SE3(np.eye(3), offset),
            f"joint{i + 1}",
            np.array([100.0]),
            np.array([1.0]),
            np.array([-limit]),
            np.array([limit]),
        )
        model.appendBodyToJoint(
            joint_id, pin.Inertia.FromCylinder(1.0, 0.05, link_m), pin.SE3.Identity()
        )
        previous_frame = model.addBodyFrame(
            f"link{i + 1}", joint_id, pin.SE3.Identity(), previous_frame
        )
        parent = joint_id
    model.addFrame(
        pin.Frame(
            "tool",
            parent,
            previous_frame,
            pin.SE3(np.eye(3), np.array([0.0, 0.0, link_m])),
            pin.FrameType.OP_FRAME,
        )
    )
    robot = Robot(model, pin.GeometryModel(), "tool", model.name)
    # Pinocchio's Data holds n^3 tensors (1.7 GB at n = 300): the methods of a long chain
    # share the robot's one Data (see Robot.share_data).
    robot.share_data = n_joints > SHARED_DATA_JOINTS
    return robot
