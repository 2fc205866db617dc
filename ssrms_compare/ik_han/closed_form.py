"""The exact, complete closed form of Section II: joint angles from the elbow orientation.

Notation (world frame = D-H frame 0; the paper's link lengths a_0..a_8 are c0..c8)::

    e_b = z1 = (0, 1, 0)            O1 = c0 e_b
    z2 = s_s [e_o x e_b]            O2 = O1 + c1 z2          (shoulder sign s_s = +-1)
    z3 = z4 = z5 = e_o              O3 = O2 + c2 e_o
                                    O4 = O3 + c3 x3 + c4 e_o
                                    O5 = O4 + c5 x4 + c6 e_o
    z6 = s_w [e_o x e_e]            O6 = O5 + c7 z6          (wrist sign s_w = +-1)
    z7 = e_e                        O7 = O6 + c8 e_e

``[v]`` is v / |v|. The target gives O7 and e_e, hence O6 = O7 - c8 e_e and, for every sign
s_w, O5 = O6 - c7 z6. Because z2, x3, x4 and z6 are all perpendicular to e_o,
``(O6 - O1) . e_o = c2 + c4 + c6 = D`` (eq. 31): e_o lies on a circle of the unit sphere,
``e_o(phi) = d p + rho (cos(phi) r + sin(phi) s)`` with ``p = [O6 - O1]``,
``d = D / |O6 - O1|``, ``rho = sqrt(1 - d^2)`` and ``(r, s)`` an orthonormal basis of the plane
perpendicular to p (eqs. 33-38; the choice of r, the azimuth reference, is the caller's).

For one e_o the planar vector ``w = O5 - O3 - (c4 + c6) e_o = c3 x3 + c5 x4`` is perpendicular
to e_o and closes the triangle (c3, c5, |w|) (the paper's triangle O3-O4'-O5', eqs. 10-12):
``x3 = (a w_hat + s_e h n) / c3`` and ``x4 = ((|w| - a) w_hat - s_e h n) / c5`` with
``n = e_o x w_hat``, a the projection of c3 on w and h the height of the triangle (elbow sign
s_e = +-1). All frames follow:

    frame 1: z = e_b, y = -z2          frame 5: z = e_o, y = z6
    frame 2: z = z2,  y = e_o          frame 6: z = z6,  y = -e_e
    frame 3: z = e_o, x = x3           frame 7: the target
    frame 4: z = e_o, x = x4

and every joint angle is ``atan2(x_i . v_i, x_i . u_i)``, where (u_i, v_i) are the x and y axes
of frame i-1 turned by the fixed part ``RotX(alpha_{i-1}) RotZ(theta_i^home)`` of joint i. So the
three signs give the 8 branches (``branch = b_s + 2 b_e + 4 b_w`` with bit 1 for the sign -1),
each an exact solution. This replaces the paper's arccos-and-sign rules (eqs. 15-28), which
keep one sign per joint (losing solutions) and are ill-conditioned near 0 and pi.

Singularities are infeasible, never NaN: e_o parallel to e_b (z2 undefined) or to e_e (z6
undefined), |w| >= c3 + c5 (the elbow cannot reach) and |w| <= |c3 - c5| (folded). z2 is built
from ``e_o x e_b = (-e_oz, 0, e_ox)`` and z6 in the target frame (where e_e = (0, 0, 1)), so both
are perpendicular to their two axes to rounding even close to the singularity; the solution
stays exact to rounding for every feasible e_o.

The functions decorated with :func:`~ssrms_compare.ik_han._jit.jit` are compiled (numba) and work on
preallocated arrays; the plain-Python functions at the end wrap them for a :class:`Robot`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, ModelError
from ssrms_compare.ik_han._jit import jit
from ssrms_compare.model.dh import SSRMS_DH
from ssrms_compare.model.poses import check_pose
from ssrms_compare.model.robot import Robot

__all__ = [
    "BRANCH_COUNT",
    "SINGULAR_TOLERANCE",
    "STATUS_FEASIBLE",
    "STATUS_FOLDED",
    "STATUS_OUT_OF_REACH",
    "STATUS_SHOULDER_SINGULAR",
    "STATUS_TEXT",
    "STATUS_WRIST_SINGULAR",
    "ElbowCircle",
    "KinematicConstants",
    "branch_of",
    "branch_signs",
    "elbow_circle",
    "kinematic_constants",
    "prepare_frames",
    "solve_all_branches",
    "solve_branch",
]

#: Number of closed-form branches per elbow orientation (shoulder x elbow x wrist sign).
BRANCH_COUNT: int = 8
#: |e_o x e_b| or |e_o x e_e| below this is a singular (infeasible) elbow orientation.
SINGULAR_TOLERANCE: float = 1e-9
#: Smallest |w| that defines a direction [m] (below: folded, infeasible).
_FOLDED_TOLERANCE_M: float = 1e-12

STATUS_FEASIBLE: int = 0
STATUS_SHOULDER_SINGULAR: int = 1
STATUS_WRIST_SINGULAR: int = 2
STATUS_OUT_OF_REACH: int = 3
STATUS_FOLDED: int = 4

#: What each status of :func:`branch_frames` means (used in error messages).
STATUS_TEXT: dict[int, str] = {
    STATUS_FEASIBLE: "feasible",
    STATUS_SHOULDER_SINGULAR: "e_o parallel to e_b (shoulder singular)",
    STATUS_WRIST_SINGULAR: "e_o parallel to e_e (wrist singular)",
    STATUS_OUT_OF_REACH: "elbow triangle open: |w| >= c3 + c5",
    STATUS_FOLDED: "elbow triangle folded: |w| <= |c3 - c5|",
}

# Layout of the 6-float ``circle`` array.
_AXIS, _D, _RHO, _LENGTH = 0, 3, 4, 5
# Layout of the 8-float ``plane`` array (the triangle O3-O4'-O5' in the arm plane).
_W_HAT, _M_HAT, _W_NORM, _HEIGHT = 0, 3, 6, 7


# ----------------------------------------------------------------------------- compiled
@jit
def cross_into(a, b, out):
    """out = a x b (3-vectors)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@jit
def dot3(a, b):
    """a . b (3-vectors)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def target_circle(H, c, circle):
    """The circle of elbow orientations of a target (eqs. 29-34).

    Args:
        H: Target pose, 4x4 homogeneous ``transform_tool_to_world``.
        c: Link parameters c0..c8 [m].
        circle: Output, 6 floats: unit axis p (3), d, rho, |O6 - O1| [m].

    Returns:
        False when there is no circle (|O6 - O1| <= D = c2 + c4 + c6) or the pose is not finite.
    """
    px = H[0, 3] - c[8] * H[0, 2]
    py = H[1, 3] - c[8] * H[1, 2] - c[0]
    pz = H[2, 3] - c[8] * H[2, 2]
    length = math.sqrt(px * px + py * py + pz * pz)
    circle[_LENGTH] = length
    offset_sum = c[2] + c[4] + c[6]
    if not (length > offset_sum):  # also False for NaN
        return False
    circle[0] = px / length
    circle[1] = py / length
    circle[2] = pz / length
    d = offset_sum / length
    circle[_D] = d
    circle[_RHO] = math.sqrt((1.0 - d) * (1.0 + d))
    return True


@jit
def circle_basis(circle, reference, basis):
    """Orthonormal basis (r, s) of the circle plane, r along ``reference`` projected on it.

    Args:
        circle: From :func:`target_circle`.
        reference: A 3-vector; its component perpendicular to the axis gives r.
        basis: Output, 6 floats: r then s = axis x r.

    Returns:
        False when ``reference`` is (nearly) parallel to the axis (r undefined).
    """
    k = reference[0] * circle[0] + reference[1] * circle[1] + reference[2] * circle[2]
    rx = reference[0] - k * circle[0]
    ry = reference[1] - k * circle[1]
    rz = reference[2] - k * circle[2]
    norm = math.sqrt(rx * rx + ry * ry + rz * rz)
    if not (norm > 1e-12):
        return False
    basis[0] = rx / norm
    basis[1] = ry / norm
    basis[2] = rz / norm
    basis[3] = circle[1] * basis[2] - circle[2] * basis[1]
    basis[4] = circle[2] * basis[0] - circle[0] * basis[2]
    basis[5] = circle[0] * basis[1] - circle[1] * basis[0]
    return True


@jit(allocates=True)
def paper_basis(circle, basis):
    """The paper's azimuth reference e_r0 = [p_y, -p_x, 0] (eq. 35 read with p = [O6 - O1]).

    Printed as ``[e_oy, -e_ox, 0]``; only a vector perpendicular to the circle axis can be
    rotated about it onto the circle, so it is read with the axis p. It is undefined (and
    jumps) when p is along z; then x = (1, 0, 0) is used.
    """
    ref = np.empty(3)
    ref[0] = circle[1]
    ref[1] = -circle[0]
    ref[2] = 0.0
    if not circle_basis(circle, ref, basis):
        ref[0] = 1.0
        ref[1] = 0.0
        circle_basis(circle, ref, basis)


@jit
def orientation_on_circle(circle, basis, phi, e_o):
    """e_o(phi) = d p + rho (cos(phi) r + sin(phi) s) (eq. 38)."""
    cp = circle[_RHO] * math.cos(phi)
    sp = circle[_RHO] * math.sin(phi)
    d = circle[_D]
    for k in range(3):
        e_o[k] = d * circle[k] + cp * basis[k] + sp * basis[3 + k]


@jit
def azimuth_on_circle(basis, e_o):
    """Azimuth of e_o in the basis (r, s), in (-pi, pi] [rad]."""
    return math.atan2(
        e_o[0] * basis[3] + e_o[1] * basis[4] + e_o[2] * basis[5],
        e_o[0] * basis[0] + e_o[1] * basis[1] + e_o[2] * basis[2],
    )


@jit
def prepare_frames(H, c, frames, origins):
    """The parts of the frames that do not depend on e_o: frames 0 and 7, O0, O1, O6, O7.

    Call it once per target before :func:`branch_frames` (which only fills the rest).
    """
    for r in range(3):
        origins[0, r] = 0.0
        origins[1, r] = 0.0
        origins[6, r] = H[r, 3] - c[8] * H[r, 2]
        origins[7, r] = H[r, 3]
        for k in range(3):
            frames[0, r, k] = 1.0 if r == k else 0.0
            frames[7, r, k] = H[r, k]
    origins[1, 1] = c[0]


@jit
def branch_reach(e_o, branch, H, c, o6, arm):
    """The first half of the closed form: z2, z6 and the planar vector w, and feasibility.

    Enough to tell whether a branch is feasible at e_o (:func:`branch_frames` goes on to the
    elbow and the frames).

    Args:
        e_o: Unit elbow orientation on the target's circle.
        branch: 0..7, ``b_s + 2 b_e + 4 b_w`` (bit set: sign -1).
        H: Target pose (4x4).
        c: Link parameters c0..c8 [m].
        o6: The wrist point O6 = O7 - c8 e_e [m].
        arm: Output, 9 floats: z2_x, z2_z (z2_y = 0), z6 (3), w (3) [m], |w| [m].

    Returns:
        A status: 0 feasible, else one of the ``STATUS_*`` codes.
    """
    s_shoulder = -1.0 if (branch & 1) else 1.0
    s_wrist = -1.0 if (branch & 4) else 1.0
    # Shoulder: z2 = s [e_o x e_b], e_o x e_b = (-e_oz, 0, e_ox) exactly.
    n_shoulder = math.sqrt(e_o[0] * e_o[0] + e_o[2] * e_o[2])
    if not (n_shoulder > SINGULAR_TOLERANCE):
        return STATUS_SHOULDER_SINGULAR
    # Wrist, in the target frame (e_e = (0, 0, 1) there): z6_local = s (e_y, -e_x, 0).
    lx = H[0, 0] * e_o[0] + H[1, 0] * e_o[1] + H[2, 0] * e_o[2]
    ly = H[0, 1] * e_o[0] + H[1, 1] * e_o[1] + H[2, 1] * e_o[2]
    n_wrist = math.sqrt(lx * lx + ly * ly)
    if not (n_wrist > SINGULAR_TOLERANCE):
        return STATUS_WRIST_SINGULAR
    zl0 = s_wrist * ly / n_wrist
    zl1 = -s_wrist * lx / n_wrist
    z2x = -s_shoulder * e_o[2] / n_shoulder
    z2z = s_shoulder * e_o[0] / n_shoulder
    arm[0] = z2x
    arm[1] = z2z
    # w = O5 - O3 - (c4 + c6) e_o with O3 = c0 e_b + c1 z2 + c2 e_o and O5 = O6 - c7 z6.
    offset = c[2] + c[4] + c[6]
    for k in range(3):
        arm[2 + k] = H[k, 0] * zl0 + H[k, 1] * zl1
        arm[5 + k] = o6[k] - c[7] * arm[2 + k] - offset * e_o[k]
    arm[5] -= c[1] * z2x
    arm[6] -= c[0]
    arm[7] -= c[1] * z2z
    residual = arm[5] * e_o[0] + arm[6] * e_o[1] + arm[7] * e_o[2]  # 0 on the circle
    for k in range(3):
        arm[5 + k] -= residual * e_o[k]
    w_norm = math.sqrt(arm[5] * arm[5] + arm[6] * arm[6] + arm[7] * arm[7])
    arm[8] = w_norm
    if not (w_norm < c[3] + c[5]):
        return STATUS_OUT_OF_REACH
    if not (w_norm > abs(c[3] - c[5]) and w_norm > _FOLDED_TOLERANCE_M):
        return STATUS_FOLDED
    return STATUS_FEASIBLE


@jit
def branch_points(e_o, branch, H, c, frames, origins, plane):
    """The closed form up to the points: O2..O5, x3, x4, z6 and the arm-plane triangle.

    Enough for the obstacle distances (every capsule end is an origin or a corner
    ``O_f + a_f x_f``); :func:`branch_frames` completes the frames for the joint angles.
    :func:`prepare_frames` must have been called for the same target and arrays.

    Args:
        e_o: Unit elbow orientation on the target's circle.
        branch: 0..7, ``b_s + 2 b_e + 4 b_w`` (bit set: sign -1).
        H: Target pose (4x4).
        c: Link parameters c0..c8 [m].
        frames: Output (8, 3, 3): here only the x axes of frames 3, 4 and the z axis of 6.
        origins: Output (8, 3): O2..O5 [m] (O0, O1, O6, O7 set by :func:`prepare_frames`).
        plane: Output, 17 floats: w_hat (3), m_hat (3, from line O3-O5' toward O4'), |w|, h
            [m], then the scratch of :func:`branch_reach`.

    Returns:
        A status: 0 feasible, else one of the ``STATUS_*`` codes (outputs then undefined).
    """
    arm = plane[8:17]
    status = branch_reach(e_o, branch, H, c, origins[6], arm)
    if status != STATUS_FEASIBLE:
        return status
    s_elbow = -1.0 if (branch & 2) else 1.0
    # Points O2, O3, O5 and the z axis of frame 6.
    origins[2, 0] = c[1] * arm[0]
    origins[2, 1] = c[0]
    origins[2, 2] = c[1] * arm[1]
    for k in range(3):
        frames[6, k, 2] = arm[2 + k]
        origins[3, k] = origins[2, k] + c[2] * e_o[k]
        origins[5, k] = origins[6, k] - c[7] * arm[2 + k]
    w_norm = arm[8]
    reach = c[3] + c[5]
    # Height (Heron, stable near the open triangle) and projection of c3 on w.
    product = (reach + w_norm) * (reach - w_norm) * (w_norm + c[3] - c[5]) * (w_norm - c[3] + c[5])
    height = math.sqrt(product) / (2.0 * w_norm)
    along = (c[3] * c[3] - c[5] * c[5] + w_norm * w_norm) / (2.0 * w_norm)
    plane[0] = arm[5] / w_norm
    plane[1] = arm[6] / w_norm
    plane[2] = arm[7] / w_norm
    # m = s_e (e_o x w_hat): from the line O3-O5' toward the elbow point O4'.
    plane[3] = s_elbow * (e_o[1] * plane[2] - e_o[2] * plane[1])
    plane[4] = s_elbow * (e_o[2] * plane[0] - e_o[0] * plane[2])
    plane[5] = s_elbow * (e_o[0] * plane[1] - e_o[1] * plane[0])
    plane[_W_NORM] = w_norm
    plane[_HEIGHT] = height
    for k in range(3):
        x3 = (along * plane[k] + height * plane[3 + k]) / c[3]
        frames[3, k, 0] = x3
        frames[4, k, 0] = ((w_norm - along) * plane[k] - height * plane[3 + k]) / c[5]
        origins[4, k] = origins[3, k] + c[3] * x3 + c[4] * e_o[k]
    return STATUS_FEASIBLE


@jit
def branch_frames(e_o, branch, H, c, frames, origins, plane):
    """All D-H frames of one branch for one elbow orientation (the closed form).

    :func:`prepare_frames` must have been called for the same target and arrays.

    Args:
        e_o: Unit elbow orientation on the target's circle.
        branch: 0..7, ``b_s + 2 b_e + 4 b_w`` (bit set: sign -1).
        H: Target pose (4x4).
        c: Link parameters c0..c8 [m].
        frames: Output (8, 3, 3): ``frames[i][:, k]`` is axis k of D-H frame i in the world
            (frames 0 and 7 are set by :func:`prepare_frames`).
        origins: Output (8, 3): O0..O7 [m] (O0, O1, O6, O7 set by :func:`prepare_frames`).
        plane: Output, 17 floats: w_hat (3), m_hat (3, from line O3-O5' toward O4'), |w|, h
            [m], then scratch.

    Returns:
        A status: 0 feasible, else one of the ``STATUS_*`` codes (outputs then undefined).
    """
    status = branch_points(e_o, branch, H, c, frames, origins, plane)
    if status != STATUS_FEASIBLE:
        return status
    z2x = plane[8]
    z2z = plane[9]
    # frame 1: z1 = e_b = (0, 1, 0), y1 = -z2, x1 = y1 x z1 = (z2_z, 0, -z2_x)
    frames[1, 0, 0] = z2z
    frames[1, 1, 0] = 0.0
    frames[1, 2, 0] = -z2x
    frames[1, 0, 1] = -z2x
    frames[1, 1, 1] = 0.0
    frames[1, 2, 1] = -z2z
    frames[1, 0, 2] = 0.0
    frames[1, 1, 2] = 1.0
    frames[1, 2, 2] = 0.0
    # frame 2: z2, y2 = e_o, x2 = e_o x z2
    frames[2, 0, 2] = z2x
    frames[2, 1, 2] = 0.0
    frames[2, 2, 2] = z2z
    for k in range(3):
        frames[2, k, 1] = e_o[k]
    frames[2, 0, 0] = e_o[1] * z2z
    frames[2, 1, 0] = e_o[2] * z2x - e_o[0] * z2z
    frames[2, 2, 0] = -e_o[1] * z2x
    # frames 3, 4: z = e_o, y = z x x; frame 5: z = e_o, y = z6; frame 6: y = -e_e
    for k in range(3):
        frames[3, k, 2] = e_o[k]
        frames[4, k, 2] = e_o[k]
        frames[5, k, 2] = e_o[k]
        frames[5, k, 1] = frames[6, k, 2]
        frames[6, k, 1] = -H[k, 2]
    for i in (3, 4):  # y = z x x
        frames[i, 0, 1] = e_o[1] * frames[i, 2, 0] - e_o[2] * frames[i, 1, 0]
        frames[i, 1, 1] = e_o[2] * frames[i, 0, 0] - e_o[0] * frames[i, 2, 0]
        frames[i, 2, 1] = e_o[0] * frames[i, 1, 0] - e_o[1] * frames[i, 0, 0]
    for i in (5, 6):  # x = y x z
        frames[i, 0, 0] = frames[i, 1, 1] * frames[i, 2, 2] - frames[i, 2, 1] * frames[i, 1, 2]
        frames[i, 1, 0] = frames[i, 2, 1] * frames[i, 0, 2] - frames[i, 0, 1] * frames[i, 2, 2]
        frames[i, 2, 0] = frames[i, 0, 1] * frames[i, 1, 2] - frames[i, 1, 1] * frames[i, 0, 2]
    return STATUS_FEASIBLE


@jit
def joint_angle(frames, fixed, i):
    """Angle of joint i+1 in (-pi, pi] from frames i and i+1: ``atan2(x . v, x . u)`` [rad].

    x is the x axis of frame i+1 and (u, v) the x and y axes of frame i turned by the fixed
    part ``fixed[i]`` of the joint.
    """
    # l = R_i^T x_{i+1} (x_{i+1} in frame i)
    l0 = frames[i, 0, 0] * frames[i + 1, 0, 0]
    l1 = frames[i, 0, 1] * frames[i + 1, 0, 0]
    l2 = frames[i, 0, 2] * frames[i + 1, 0, 0]
    for k in range(1, 3):
        l0 += frames[i, k, 0] * frames[i + 1, k, 0]
        l1 += frames[i, k, 1] * frames[i + 1, k, 0]
        l2 += frames[i, k, 2] * frames[i + 1, k, 0]
    cos_q = l0 * fixed[i, 0, 0] + l1 * fixed[i, 1, 0] + l2 * fixed[i, 2, 0]
    sin_q = l0 * fixed[i, 0, 1] + l1 * fixed[i, 1, 1] + l2 * fixed[i, 2, 1]
    return math.atan2(sin_q, cos_q)


@jit
def joint_angles(frames, fixed, q):
    """All 7 joint angles in (-pi, pi] (:func:`joint_angle`).

    Args:
        frames: (8, 3, 3) frames 0..7 (from :func:`branch_frames` or :func:`forward_frames`).
        fixed: (7, 3, 3) fixed rotations ``RotX(alpha_{i-1}) RotZ(theta_i^home)`` of the joints.
        q: Output, 7 angles [rad].
    """
    for i in range(7):
        q[i] = joint_angle(frames, fixed, i)


@jit(allocates=True)
def forward_frames(q, fixed, offsets, frames, origins):
    """Forward kinematics of the D-H chain (eq. 14): frames 0..7 and origins O0..O7.

    Args:
        q: Joint angles [rad].
        fixed: (7, 3, 3) ``RotX(alpha_{i-1}) RotZ(theta_i^home)``.
        offsets: (7, 3) origin of frame i in frame i-1 [m].
        frames, origins: Outputs as in :func:`branch_frames`.
    """
    for r in range(3):
        origins[0, r] = 0.0
        for k in range(3):
            frames[0, r, k] = 1.0 if r == k else 0.0
    rot = np.empty((3, 3))
    for i in range(7):
        cq = math.cos(q[i])
        sq = math.sin(q[i])
        for r in range(3):
            for k in range(3):
                rot[r, k] = (
                    frames[i, r, 0] * fixed[i, 0, k]
                    + frames[i, r, 1] * fixed[i, 1, k]
                    + frames[i, r, 2] * fixed[i, 2, k]
                )
            origins[i + 1, r] = origins[i, r] + (
                frames[i, r, 0] * offsets[i, 0]
                + frames[i, r, 1] * offsets[i, 1]
                + frames[i, r, 2] * offsets[i, 2]
            )
            frames[i + 1, r, 0] = rot[r, 0] * cq + rot[r, 1] * sq
            frames[i + 1, r, 1] = -rot[r, 0] * sq + rot[r, 1] * cq
            frames[i + 1, r, 2] = rot[r, 2]


@jit(allocates=True)
def branch_of_frames(frames, origins, c):
    """The branch (0..7) of a configuration given by its frames (see :func:`branch_frames`).

    A sign that is undefined (singular configuration) counts as +1.
    """
    e_o = frames[4, :, 2]
    z2 = frames[2, :, 2]
    z6 = frames[6, :, 2]
    e_e = frames[7, :, 2]
    # shoulder: z2 . (e_o x e_b), e_o x e_b = (-e_oz, 0, e_ox)
    shoulder = -z2[0] * e_o[2] + z2[2] * e_o[0]
    cross = np.empty(3)
    cross_into(e_o, e_e, cross)
    wrist = dot3(z6, cross)
    w = np.empty(3)
    for k in range(3):
        w[k] = origins[5, k] - origins[3, k] - (c[4] + c[6]) * e_o[k]
    n = np.empty(3)
    cross_into(e_o, w, n)
    elbow = frames[3, 0, 0] * n[0] + frames[3, 1, 0] * n[1] + frames[3, 2, 0] * n[2]
    branch = 0
    if shoulder < 0.0:
        branch += 1
    if elbow < 0.0:
        branch += 2
    if wrist < 0.0:
        branch += 4
    return branch


@jit
def representation(angle, reference, lower, upper, continuous):
    """The value ``angle + 2 pi k`` a joint takes, or nan when none is allowed [rad].

    Args:
        angle: The angle (any value) [rad].
        reference: The previous (or seed) value of the joint [rad].
        lower, upper: Joint limits [rad].
        continuous: Tracking: the value must be the representation nearest ``reference``
            (a smooth continuation, within pi of it); it is not allowed when outside the
            limits (the joint would have to jump by 2 pi). Otherwise: the representation
            within the limits nearest ``reference``.
    """
    two_pi = 2.0 * math.pi
    k = math.floor((reference - angle) / two_pi + 0.5)
    nearest = angle + k * two_pi
    if continuous:
        if lower <= nearest <= upper:
            return nearest
        return math.nan
    best = math.inf
    value = math.nan
    # The limits span a few turns at most; search the turns around the nearest one.
    for dk in range(-4, 5):
        candidate = nearest + dk * two_pi
        if lower <= candidate <= upper:
            gap = abs(candidate - reference)
            if gap < best:
                best = gap
                value = candidate
    return value


@jit
def nearest_representation(q_raw, q_ref, lower, upper, continuous, q_out):
    """:func:`representation` of every joint.

    Returns:
        False when some joint has no allowed value.
    """
    for i in range(q_raw.shape[0]):
        value = representation(q_raw[i], q_ref[i], lower[i], upper[i], continuous)
        if value != value:  # nan
            return False
        q_out[i] = value
    return True


# ----------------------------------------------------------------------------- Python API
@dataclass(frozen=True)
class KinematicConstants:
    """The arrays the compiled solver needs, built once per robot.

    Attributes:
        c: Link parameters c0..c8 [m].
        fixed: (7, 3, 3) ``RotX(alpha_{i-1}) RotZ(theta_i^home)`` per joint.
        offsets: (7, 3) origin of frame i in frame i-1 [m].
        lower: Lower joint limits [rad].
        upper: Upper joint limits [rad].
    """

    c: np.ndarray
    fixed: np.ndarray
    offsets: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def limits_cover_atan2_range(self) -> bool:
        """Whether every angle in [-pi, pi] is within limits (then limits never bind)."""
        return bool(np.all(self.lower <= -math.pi) and np.all(self.upper >= math.pi))


#: The alpha_{i-1} and home angles the closed form assumes (Table 1) [rad].
_LAYOUT = tuple((row.alpha_rad, row.theta_home_rad) for row in SSRMS_DH)


def kinematic_constants(robot: Robot) -> KinematicConstants:
    """The solver constants of an SSRMS-type robot.

    Raises:
        ModelError: the robot is not SSRMS-type or its D-H table is not laid out as Table 1
            (the closed form depends on the twists and home angles, not on the lengths).
    """
    if not robot.is_ssrms or robot.ssrms is None:
        raise ModelError(f"robot {robot.name!r} is not SSRMS-type: no elbow-orientation solver")
    table = robot.ssrms.table
    layout = tuple((row.alpha_rad, row.theta_home_rad) for row in table)
    a_ok = all(row.a_m == 0.0 for k, row in enumerate(table) if k not in (3, 4))
    if len(table) != 7 or not np.allclose(layout, _LAYOUT, atol=1e-12) or not a_ok:
        raise ModelError(
            f"robot {robot.name!r}: the D-H table is not laid out as Table 1 of the paper"
        )
    c = np.array([robot.ssrms.c(i) for i in range(9)], dtype=float)
    fixed = np.empty((7, 3, 3))
    offsets = np.empty((7, 3))
    for i, row in enumerate(table):
        ca, sa = math.cos(row.alpha_rad), math.sin(row.alpha_rad)
        ct, st = math.cos(row.theta_home_rad), math.sin(row.theta_home_rad)
        rot_x = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        rot_z = np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
        fixed[i] = rot_x @ rot_z
        offsets[i] = (row.a_m, -row.d_m * sa, row.d_m * ca)
    return KinematicConstants(
        c=c,
        fixed=fixed,
        offsets=offsets,
        lower=robot.lower_rad.astype(float),
        upper=robot.upper_rad.astype(float),
    )


@dataclass(frozen=True)
class ElbowCircle:
    """The circle of feasible-by-eq.-(31) elbow orientations of a target.

    Attributes:
        axis: Unit vector p = [O6 - O1].
        d: Distance of the circle plane from the origin, D / |O6 - O1|.
        radius: rho = sqrt(1 - d^2).
        wrist_distance_m: |O6 - O1| [m].
        reference: Unit r of the azimuth (the paper's e_r0 direction).
        binormal: s = axis x r.
    """

    axis: np.ndarray
    d: float
    radius: float
    wrist_distance_m: float
    reference: np.ndarray
    binormal: np.ndarray

    def orientation(self, azimuth_rad: float) -> np.ndarray:
        """e_o at an azimuth [rad] measured from ``reference``."""
        return self.d * self.axis + self.radius * (
            math.cos(azimuth_rad) * self.reference + math.sin(azimuth_rad) * self.binormal
        )

    def azimuth(self, e_o: np.ndarray) -> float:
        """Azimuth of e_o in [0, 2 pi) [rad]."""
        return float(np.arctan2(e_o @ self.binormal, e_o @ self.reference) % (2.0 * math.pi))


def elbow_circle(robot: Robot, target: pin.SE3) -> ElbowCircle | None:
    """The elbow-orientation circle of ``target`` with the paper's azimuth reference.

    Returns:
        ``None`` when the target has no circle (|O6 - O1| <= c2 + c4 + c6).
    """
    constants = kinematic_constants(robot)
    H = np.ascontiguousarray(check_pose(target).homogeneous)
    circle = np.empty(6)
    if not target_circle(H, constants.c, circle):
        return None
    basis = np.empty(6)
    paper_basis(circle, basis)
    return ElbowCircle(
        axis=circle[:3].copy(),
        d=float(circle[3]),
        radius=float(circle[4]),
        wrist_distance_m=float(circle[5]),
        reference=basis[:3].copy(),
        binormal=basis[3:].copy(),
    )


def branch_signs(branch: int) -> tuple[int, int, int]:
    """The (shoulder, elbow, wrist) signs +-1 of a branch number 0..7."""
    if not 0 <= branch < BRANCH_COUNT:
        raise InvalidInputError(f"branch must be in 0..7, got {branch!r}")
    return tuple(-1 if branch & bit else 1 for bit in (1, 2, 4))  # type: ignore[return-value]


def solve_branch(
    robot: Robot, target: pin.SE3, e_o: np.ndarray, branch: int
) -> tuple[np.ndarray | None, int]:
    """The closed-form joint angles of one branch, in (-pi, pi], without joint limits.

    Args:
        robot: An SSRMS-type robot.
        target: Tool pose.
        e_o: Elbow orientation; must satisfy eq. (31) for the target (see :func:`elbow_circle`).
        branch: 0..7.

    Returns:
        ``(q, status)``; q is ``None`` unless the status is :data:`STATUS_FEASIBLE`.
    """
    branch_signs(branch)
    constants = kinematic_constants(robot)
    H = np.ascontiguousarray(check_pose(target).homogeneous)
    e_o = np.asarray(e_o, dtype=float).reshape(3)
    if not np.all(np.isfinite(e_o)) or abs(np.linalg.norm(e_o) - 1.0) > 1e-9:
        raise InvalidInputError(f"e_o must be a finite unit 3-vector, got {e_o.tolist()}")
    frames = np.empty((8, 3, 3))
    origins = np.empty((8, 3))
    plane = np.empty(17)
    prepare_frames(H, constants.c, frames, origins)
    status = int(branch_frames(e_o, branch, H, constants.c, frames, origins, plane))
    if status != STATUS_FEASIBLE:
        return None, status
    q = np.empty(7)
    joint_angles(frames, constants.fixed, q)
    return q, status


def solve_all_branches(
    robot: Robot, target: pin.SE3, e_o: np.ndarray
) -> list[tuple[np.ndarray | None, int]]:
    """:func:`solve_branch` for the 8 branches, in branch order."""
    return [solve_branch(robot, target, e_o, b) for b in range(BRANCH_COUNT)]


def branch_of(robot: Robot, q: np.ndarray) -> int:
    """The branch 0..7 of configuration ``q`` [rad] (a singular sign counts as +1)."""
    constants = kinematic_constants(robot)
    q = robot.check_q(q)
    frames = np.empty((8, 3, 3))
    origins = np.empty((8, 3))
    forward_frames(q, constants.fixed, constants.offsets, frames, origins)
    return int(branch_of_frames(frames, origins, constants.c))
