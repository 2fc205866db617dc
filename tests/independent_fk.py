"""Forward kinematics of the paper-frame SSRMS arm written out by hand (not the URDF, not
``model/dh.py``): the modified D-H chain ``Rx(alpha) Tx(a) Rz(theta) Tz(d)`` of Table 1 with
c0..c8 of Section V (c8 = 0.40 m), the paper frame's home angles, world = frame 0 turned to
``(-y, -x, -z)``. Tests compare the package's FK and every ``found`` claim against it."""

from __future__ import annotations

import math

import numpy as np

#: c0..c8 [m]: Section V, c8 = 0.40 m (docs/model.md).
C = (0.21, 0.2515, 0.24, 1.5, 0.2265, 1.5, 0.24, 0.2515, 0.40)
_H = math.pi / 2
#: (a, alpha, d, home angle) of rows 1..7, paper frame (joint 5 at -90 deg, joint 7 at 180 deg).
ROWS = (
    (0.0, -_H, C[0], 0.0), (0.0, _H, C[1], 0.0), (0.0, -_H, C[2], -_H), (C[3], 0.0, C[4], 0.0),
    (C[5], 0.0, C[6], -_H), (0.0, -_H, C[7], 0.0), (0.0, _H, C[8], math.pi),
)  # fmt: skip
#: World <- D-H frame 0.
WORLD = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _rot(axis: int, angle: float) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


def _shift(axis: int, length: float) -> np.ndarray:
    T = np.eye(4)
    T[axis, 3] = length
    return T


def ssrms_tool_pose(q) -> np.ndarray:
    """The 4x4 tool pose in the world for joint angles q [rad]."""
    T = np.eye(4)
    T[:3, :3] = WORLD
    for (a, alpha, d, home), qi in zip(ROWS, q, strict=True):
        T = T @ _rot(0, alpha) @ _shift(0, a) @ _rot(2, home + float(qi)) @ _shift(2, d)
    return T
