"""Poses in the paper's notation and the paper's error measures (53)-(54).

The paper writes a pose as ``[x, y, z, eta0, etax, etay, etaz]``: position [m] and a unit
quaternion, scalar first. Inside the toolkit poses are ``pinocchio.SE3``
(``transform_tool_to_world``).

Interpretation of eq. (54): the paper defines the orientation error as ``arccos(dEta_0)`` with
``dEta = eta_d (x) eta_e*``. For a unit quaternion ``eta0 = cos(angle / 2)``, so the printed
formula is *half* the angle of the relative rotation, and it is wrong in sign for ``eta0 < 0``
(the same rotation). :func:`orientation_error` returns the full angle of the relative rotation,
``2 atan2(|dEta_v|, |dEta_0|)`` in [0, pi], which equals ``|log3(R_d R_e^T)|``;
:func:`orientation_error_paper` gives the printed half-angle for comparison with the paper's
figures. Every table of the toolkit uses the full angle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError

__all__ = [
    "QUATERNION_NORM_TOLERANCE",
    "ROUNDED_QUATERNION_TOLERANCE",
    "check_pose",
    "orientation_error",
    "orientation_error_paper",
    "pose_from_paper",
    "pose_to_paper",
    "position_error",
    "quaternion_from_rotation",
]

#: How far the norm of a given quaternion may be from 1 before it is rejected.
QUATERNION_NORM_TOLERANCE: float = 1e-6
#: How far the norm of a quaternion rounded in print may be from 1 with ``normalize=True``.
ROUNDED_QUATERNION_TOLERANCE: float = 1e-3


def pose_from_paper(pose: Sequence[float], name: str = "pose", normalize: bool = False) -> pin.SE3:
    """``[x, y, z, eta0, etax, etay, etaz]`` (scalar-first quaternion) to ``pinocchio.SE3``.

    The paper prints its quaternions to 4 digits, so they are not unit to 1e-6
    (``[0, 0.53, -0.848, 0]`` has norm 1.000002, ``[0, 0.5299, -0.848, 0]`` 0.999949).
    ``normalize=True`` accepts such rounded values (norm within
    :data:`ROUNDED_QUATERNION_TOLERANCE` of 1) and normalises them; the default is strict.

    Args:
        pose: Position [m] then unit quaternion, scalar first.
        name: What to call the value in error messages.
        normalize: Accept and normalise a quaternion rounded in print.

    Raises:
        InvalidInputError: not 7 finite numbers, or a quaternion norm off 1 by more than
            :data:`QUATERNION_NORM_TOLERANCE` (``ROUNDED_QUATERNION_TOLERANCE`` with
            ``normalize``).
    """
    arr = np.asarray(pose, dtype=float).reshape(-1)
    if arr.shape != (7,):
        raise InvalidInputError(
            f"{name} must be [x, y, z, eta0, etax, etay, etaz] (7 numbers), got {list(pose)!r}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} has a non-finite entry: {arr.tolist()}")
    norm = float(np.linalg.norm(arr[3:]))
    tolerance = ROUNDED_QUATERNION_TOLERANCE if normalize else QUATERNION_NORM_TOLERANCE
    if abs(norm - 1.0) > tolerance:
        raise InvalidInputError(
            f"{name}: quaternion {arr[3:].tolist()} has norm {norm:.9g}, not 1 "
            f"(tolerance {tolerance:g})"
        )
    w, x, y, z = arr[3:] / norm
    return pin.SE3(pin.Quaternion(w, x, y, z).toRotationMatrix(), arr[:3].copy())


def quaternion_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """Scalar-first unit quaternion ``[eta0, etax, etay, etaz]`` of a rotation, ``eta0 >= 0``."""
    quat = pin.Quaternion(np.asarray(rotation, dtype=float))
    out = np.array([quat.w, quat.x, quat.y, quat.z])
    out /= np.linalg.norm(out)
    return -out if out[0] < 0.0 else out


def pose_to_paper(pose: pin.SE3) -> np.ndarray:
    """``pinocchio.SE3`` to ``[x, y, z, eta0, etax, etay, etaz]`` with ``eta0 >= 0``."""
    return np.concatenate([pose.translation, quaternion_from_rotation(pose.rotation)])


def check_pose(pose: pin.SE3, name: str = "target") -> pin.SE3:
    """Check that a pose is finite and its rotation orthonormal; return it.

    Runs before every IK step, so it works on plain floats (about 2 us, against 15 us with
    numpy's ``det`` and a 4x4 copy).

    Raises:
        InvalidInputError: a non-finite entry, or a rotation that is not orthonormal to 1e-6.
    """
    if not isinstance(pose, pin.SE3):
        raise InvalidInputError(f"{name} must be a pinocchio.SE3, got {type(pose).__name__}")
    r = pose.rotation.ravel().tolist()
    p = pose.translation.tolist()
    if not math.isfinite(math.fsum(r) + math.fsum(p)):
        raise InvalidInputError(f"{name} has a non-finite entry: {pose.homogeneous[:3].tolist()}")
    c0, c1, c2 = (r[0], r[3], r[6]), (r[1], r[4], r[7]), (r[2], r[5], r[8])

    def dot(a: tuple[float, ...], b: tuple[float, ...]) -> float:
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    gram_error = max(
        abs(dot(c0, c0) - 1.0),
        abs(dot(c1, c1) - 1.0),
        abs(dot(c2, c2) - 1.0),
        abs(dot(c0, c1)),
        abs(dot(c0, c2)),
        abs(dot(c1, c2)),
    )
    cross = (
        c0[1] * c1[2] - c0[2] * c1[1],
        c0[2] * c1[0] - c0[0] * c1[2],
        c0[0] * c1[1] - c0[1] * c1[0],
    )
    if gram_error > 1e-6 or dot(cross, c2) < 0.0:
        raise InvalidInputError(f"{name}: rotation is not orthonormal: {pose.rotation.tolist()}")
    return pose


def position_error(desired: pin.SE3, actual: pin.SE3) -> np.ndarray:
    """Eq. (53): ``p_d - p_e`` in world axes [m]."""
    return desired.translation - actual.translation


def orientation_error(desired: pin.SE3, actual: pin.SE3) -> float:
    """Angle of the rotation between desired and actual orientation [rad], in [0, pi].

    This is eq. (54) read as the angle of ``dEta = eta_d (x) eta_e*`` (see the module note).
    """
    relative = desired.rotation @ actual.rotation.T
    quat = pin.Quaternion(relative)
    vector_norm = math.sqrt(quat.x**2 + quat.y**2 + quat.z**2)
    return 2.0 * math.atan2(vector_norm, abs(quat.w))


def orientation_error_paper(desired: pin.SE3, actual: pin.SE3) -> float:
    """Eq. (54) as printed, ``arccos(dEta_0)`` with ``dEta_0 >= 0``: half the angle [rad]."""
    return 0.5 * orientation_error(desired, actual)
