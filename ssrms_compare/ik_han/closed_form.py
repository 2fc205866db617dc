"""The exact, complete closed form of Section II: joint angles from the elbow orientation.

For one elbow orientation e_o on the target's circle and the three signs (shoulder, elbow,
wrist: 8 branches) every D-H frame and joint angle follows exactly (atan2 of frame axes, not
the paper's arccos rules); singular or unreachable cases are statuses, never NaN. Compiled
(numba), on preallocated arrays. Derivation and notation: docs/ik_han.md, section 1.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.ik_han._jit import jit

__all__ = [
    "BRANCH_COUNT",
    "SINGULAR_TOLERANCE",
    "STATUS_FEASIBLE",
    "STATUS_FOLDED",
    "STATUS_OUT_OF_REACH",
    "STATUS_SHOULDER_SINGULAR",
    "STATUS_TEXT",
    "STATUS_WRIST_SINGULAR",
    "azimuth_on_circle",
    "branch_frames",
    "branch_points",
    "branch_reach",
    "circle_basis",
    "joint_angle",
    "joint_angles",
    "orientation_on_circle",
    "paper_basis",
    "prepare_frames",
    "target_circle",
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
def target_circle(H, c, circle):
    """The circle of elbow orientations of a target (eqs. 29-34).

    Args:
        H: Target pose, 4x4 homogeneous ``transform_tool_to_world``.
        c: Link parameters c0..c8 [m].
        circle: Output, 6 floats: unit axis p (3), d, rho, |O6 - O1| [m].

    Returns:
        False when there is no circle (|O6 - O1| <= |D|, D = c2 + c4 + c6) or the pose is not
        finite.
    """
    px = H[0, 3] - c[8] * H[0, 2]
    py = H[1, 3] - c[8] * H[1, 2] - c[0]
    pz = H[2, 3] - c[8] * H[2, 2]
    length = math.sqrt(px * px + py * py + pz * pz)
    circle[_LENGTH] = length
    offset_sum = c[2] + c[4] + c[6]
    if not (length > abs(offset_sum)):  # also False for NaN (D < 0 on some arms)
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
        frames: (8, 3, 3) frames 0..7 (from :func:`branch_frames` or
            :func:`~ssrms_compare.ik_han.forward.forward_frames`).
        fixed: (7, 3, 3) fixed rotations ``RotX(alpha_{i-1}) RotZ(theta_i^home)`` of the joints.
        q: Output, 7 angles [rad].
    """
    for i in range(7):
        q[i] = joint_angle(frames, fixed, i)
