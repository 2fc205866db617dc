"""The forward direction of the closed form, compiled: frames of a configuration, its branch.

:func:`forward_frames` is the D-H chain of eq. (14) on the arrays of
:func:`~ssrms_compare.ik_han.geometry.kinematic_constants`; :func:`branch_of_frames` reads the
three signs (shoulder, elbow, wrist) of :mod:`ssrms_compare.ik_han.closed_form` back from the
frames, so a step knows the branch of its previous configuration.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.ik_han._jit import jit

__all__ = ["branch_of_frames", "cross_into", "dot3", "forward_frames"]


@jit
def cross_into(a, b, out):
    """The cross product a x b of 3-vectors, into ``out``."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@jit
def dot3(a, b):
    """The dot product a . b of 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit(allocates=True)
def forward_frames(q, fixed, offsets, frames, origins):
    """Forward kinematics of the D-H chain (eq. 14): frames 0..7 and origins O0..O7.

    Args:
        q: Joint angles [rad].
        fixed: (7, 3, 3) ``RotX(alpha_{i-1}) RotZ(theta_i^home) S_i``, S_i = diag(1, s_i, s_i).
        offsets: (7, 4) origin of frame i in frame i-1 [m], then the sign s_i of joint i
            (+-1: frame i turns by ``s_i q_i``, so ``frame_i = frame_{i-1} fixed RotZ(q) S_i``);
            (7, 3): every sign +1.
        frames: Output (8, 3, 3): ``frames[i][:, k]`` is axis k of D-H frame i in the world.
        origins: Output (8, 3): O0..O7 [m].
    """
    for r in range(3):
        origins[0, r] = 0.0
        for k in range(3):
            frames[0, r, k] = 1.0 if r == k else 0.0
    rot = np.empty((3, 3))
    signed = offsets.shape[1] > 3
    for i in range(7):
        cq = math.cos(q[i])
        sq = math.sin(q[i])
        sign = offsets[i, 3] if signed else 1.0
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
            frames[i + 1, r, 1] = sign * (-rot[r, 0] * sq + rot[r, 1] * cq)
            frames[i + 1, r, 2] = sign * rot[r, 2]


@jit(allocates=True)
def branch_of_frames(frames, origins, c):
    """The branch (0..7) of a configuration given by its frames.

    The branch numbering is that of :func:`~ssrms_compare.ik_han.closed_form.branch_frames`.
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
