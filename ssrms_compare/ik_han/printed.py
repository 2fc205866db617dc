"""IK-HAN's elbow orientation and closed form as the paper prints them, in plain numpy.

The toolkit's ``ik-han`` parametrises the circle of eqs. (31)-(32) exactly and solves the
closed form by atan2 of frame axes (:mod:`ssrms_compare.ik_han.closed_form`). This module is
the paper's own version, vectorised over candidates, for ``ik-han-printed``
(:mod:`ssrms_compare.methods.han_printed`); it is not compiled.

* **Eqs. (33)-(38) as printed.** ``e_d = d [p16]``, ``e_r0 = [e_oy, -e_ox, 0]`` of the
  *previous* step's elbow orientation (in the paper's world, or D-H frame 0), the unit
  quaternion ``eta = [[cos(phi/2), sin(phi/2) e_d]]`` (the printed e_d has length d, so the
  unitised quaternion turns by ``2 atan(d tan(phi/2))``, not phi), ``A(phi)`` of eq. (37) and
  ``e_o = e_d + A(phi) e_r0``. Nothing makes this e_o a unit vector or puts it on the plane
  (31): ``A`` turns about [p16], so ``p16 . e_o - D = |p16| ([p16] . e_r0)`` whatever phi.
* **Eqs. (1)-(28)**, with only the fixes without which no configuration reaches the target
  even from an e_o on the circle (the same fixes as ``tests/test_paper_frame.py``, where each
  is shown to be needed):

  1. eqs. (2), (4): the printed ``z2 = [z3 x z1]`` and ``z6 = [z5 x z7]`` are one branch each;
     the shoulder and wrist signs of the previous configuration are taken (theta_ini needs
     ``z2 = [z1 x z3]``, ``z6 = [z7 x z5]``);
  2. eq. (12): ``p35' = p_O5 - p_O3 - (a4 + a6) e_o`` (printed ``+``; theta_ini is missed by
     0.256 rad with it);
  3. eq. (15): theta1 is measured from z0 (printed ``-e_b``, perpendicular to z2 always:
     |theta1| would be 90 deg);
  4. eq. (26): theta5 measured from p4'5' is the paper-frame home -90 deg of joint 5;
  5. eq. (27): ``x7 = 0T7(theta1..6, 0) [1; 0; 0; 0]`` (printed ``[0; 0; 1; 0]`` is z7).

  The vectors are used as the equations use them: where an equation unitises (``[[.]]``,
  eq. 16's norms) the vector is unitised; elsewhere e_o enters with its length (eqs. 7, 12).
  Eq. (27) is evaluated by the robot's forward kinematics in :mod:`~ssrms_compare.methods.
  han_printed` for the chosen candidate; for the candidates' joint-limit test theta7 is taken
  from the geometric x7 (the same to rounding when e_o is on the circle).
* **X2 of eq. (43) with eq. (47) as printed**: ``d_i = [p34' - p4'5'] . p_b`` (a projection of
  the obstacle centre in the world, not a distance), ``X2 = 0`` for ``d_i >= d_s``, ``inf``
  for ``d_i <= xi_0``, else ``1/(d_i - xi_0)^2 - 1/(xi - xi_0)^2``.

All arrays are in D-H frame 0 unless named ``_world``; ``n`` candidates along axis 0.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "PrintedGeometry",
    "circle_axis",
    "closed_form",
    "initial_azimuth",
    "printed_orientation",
    "reference_vector",
    "signed_angles",
    "x2_printed",
]

#: e_b = z1 in D-H frame 0.
_Z1 = np.array([0.0, 1.0, 0.0])
#: z0 in D-H frame 0 (the direction of z2 at theta1 = 0).
_Z0 = np.array([0.0, 0.0, 1.0])


def circle_axis(H0: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Eqs. (5), (8), (29)-(34): ``([p16], d, |p16|)``; ``d = D / |p16|``, ``D = a2 + a4 + a6``."""
    p16 = H0[:3, 3] - c[8] * H0[:3, 2] - c[0] * _Z1
    norm = float(np.linalg.norm(p16))
    return p16 / norm, (c[2] + c[4] + c[6]) / norm, norm


def reference_vector(e_o_prev: np.ndarray, base: np.ndarray, frame: str) -> np.ndarray:
    """Eq. (35): ``e_r0 = [e_oy, -e_ox, 0]`` of the previous e_o, returned in frame 0.

    Args:
        e_o_prev: The previous step's e_o in frame 0 (as eq. 38 produced it).
        base: World <- frame 0 rotation.
        frame: ``"world"`` (components in the paper's world, where Section V's numbers are)
            or ``"frame0"`` (in D-H frame 0).
    """
    e = base @ e_o_prev if frame == "world" else e_o_prev
    r = np.array([e[1], -e[0], 0.0])
    return base.T @ r if frame == "world" else r


def printed_orientation(
    axis: np.ndarray, d: float, e_r0: np.ndarray, phi: np.ndarray
) -> np.ndarray:
    """Eqs. (34), (36)-(38): ``e_o = d [p16] + A(phi) e_r0`` for each phi, as printed.

    Returns:
        (n, 3) e_o (neither unit nor on the plane 31 in general).
    """
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    e_d = d * axis
    eta0 = np.cos(phi / 2.0)
    eta_v = np.sin(phi / 2.0)[:, None] * e_d[None, :]
    norm = np.sqrt(eta0**2 + np.sum(eta_v**2, axis=1))  # [[.]] of the printed quaternion
    eta0 = eta0 / norm
    eta_v = eta_v / norm[:, None]
    # A e = (2 eta0^2 - 1) e + 2 eta0 (eta_v x e) + 2 eta_v (eta_v . e)
    rotated = (
        (2.0 * eta0**2 - 1.0)[:, None] * e_r0[None, :]
        + 2.0 * eta0[:, None] * cross(eta_v, e_r0[None, :])
        + 2.0 * eta_v * (eta_v @ e_r0)[:, None]
    )
    return e_d[None, :] + rotated


def initial_azimuth(axis: np.ndarray, d: float, e_r0: np.ndarray, e_o: np.ndarray) -> float:
    """The phi of eq. (38) whose e_o turns nearest to ``e_o`` about [p16] [rad].

    The rotation of the unitised quaternion is ``psi = 2 atan(d tan(phi / 2))``; phi is its
    inverse for the angle psi between the projections of e_r0 and e_o on the circle plane.
    """
    r = e_r0 - (e_r0 @ axis) * axis
    o = e_o - (e_o @ axis) * axis
    psi = math.atan2(float(cross(r, o) @ axis), float(r @ o))
    return 2.0 * math.atan2(math.tan(psi / 2.0), d) if abs(psi) < math.pi else math.pi


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (length 3), broadcast, with ``numpy.cross``'s operations.

    The same products and differences, in the same order, as ``numpy.cross`` (bit for bit,
    tested) without its axis handling, which was a third of this module's time per step.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def norms(v: np.ndarray) -> np.ndarray:
    """``numpy.linalg.norm(v, axis=-1)`` of a real array, without numpy's dispatch.

    numpy's own operations, ``sqrt(add.reduce(v * v, axis=-1))`` (bit for bit, tested).
    """
    return np.sqrt(np.add.reduce(v * v, axis=-1))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / norms(v)[..., None]


def signed_angles(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Eqs. (16)-(17): ``sgn([a x b] . axis) arccos(a . b / |a| |b|)``, row by row [rad]."""
    cos = np.add.reduce(a * b, axis=-1) / (norms(a) * norms(b))  # broadcast row by row
    sign = np.where(np.add.reduce(cross(a, b) * axis, axis=-1) >= 0.0, 1.0, -1.0)
    return sign * np.arccos(np.clip(cos, -1.0, 1.0))


class PrintedGeometry:
    """The closed form's results for n candidates (frame 0).

    Attributes:
        q: (n, 7) theta1..theta7 in [-pi, pi] (theta7 from the geometric x7).
        feasible: (n,) the elbow triangle closes (eq. 20) and z2, z6 are defined.
        p34: (n, 3) p34' of eq. (22) [m].
        p45: (n, 3) p4'5' of eq. (23) [m].
    """

    def __init__(self, q: np.ndarray, feasible: np.ndarray, p34: np.ndarray, p45: np.ndarray):
        self.q = q
        self.feasible = feasible
        self.p34 = p34
        self.p45 = p45


def closed_form(
    H0: np.ndarray,
    e_o: np.ndarray,
    c: np.ndarray,
    signs: tuple[int, int, int],
    home7_rad: float = math.pi,
) -> PrintedGeometry:
    """Section II-D (eqs. 1-28, the fixes of the module docstring) for n candidate e_o.

    Args:
        H0: Target pose in frame 0, 4x4.
        e_o: (n, 3) elbow orientations (used as given: eqs. 7 and 12 take their length).
        c: c0..c8 [m].
        signs: (shoulder, elbow, wrist) signs +-1 (fix 1; the elbow sign is eq. 21's).
        home7_rad: Joint 7's home angle (the geometric x7 at theta7 = 0) [rad].
    """
    s_s, s_e, s_w = signs
    e_e, x_d7, p07 = H0[:3, 2], H0[:3, 0], H0[:3, 3]
    cross2 = cross(_Z1[None, :], e_o)
    cross6 = cross(e_e[None, :], e_o)
    n2 = norms(cross2)
    n6 = norms(cross6)
    defined = (n2 > 1e-9) & (n6 > 1e-9)
    n2 = np.where(defined, n2, 1.0)
    n6 = np.where(defined, n6, 1.0)
    z2 = s_s * cross2 / n2[:, None]  # (2), fix 1
    z6 = s_w * cross6 / n6[:, None]  # (4), fix 1
    p_o1 = c[0] * _Z1  # (5)
    p_o2 = c[1] * z2 + p_o1  # (6)
    p_o3 = c[2] * e_o + p_o2  # (7), z3 = e_o (3)
    p_o6 = p07 - c[8] * e_e  # (8)
    p_o5 = p_o6[None, :] - c[7] * z6  # (9)
    p35 = p_o5 - p_o3 - (c[4] + c[6]) * e_o  # (12), fix 2
    n35 = norms(p35)
    a3, a5 = c[3], c[5]
    cos3 = (a3**2 - a5**2 + n35**2) / (2.0 * a3 * n35)
    cos4 = (a3**2 + a5**2 - n35**2) / (2.0 * a3 * a5)
    feasible = defined & (np.abs(cos4) < 1.0) & (np.abs(cos3) <= 1.0)
    th3p = np.arccos(np.clip(cos3, -1.0, 1.0))  # (20)
    th4p = np.arccos(np.clip(cos4, -1.0, 1.0))
    side = cross(e_o, p35)
    side_n = norms(side)
    feasible &= side_n > 1e-12
    side = side / np.where(side_n > 1e-12, side_n, 1.0)[:, None]
    p_o4p = (  # (21)
        p_o3
        + (a3 * np.cos(th3p))[:, None] * (p35 / n35[:, None])
        + (s_e * a3 * a5 * np.sin(th4p) / n35)[:, None] * side
    )
    p34 = p_o4p - p_o3  # (22)
    p45 = p_o3 + p35 - p_o4p  # (23)
    p56 = p_o6[None, :] - p_o5
    q = np.empty((e_o.shape[0], 7))
    q[:, 0] = signed_angles(_Z0[None, :], z2, _Z1[None, :])  # (15)-(17), fix 3
    q[:, 1] = signed_angles(_Z1[None, :], e_o, z2)  # (18)
    q[:, 2] = signed_angles(z2, p34, e_o)  # (24)
    sgn4 = np.where(np.sum(cross(p34, p45) * e_o, axis=1) >= 0.0, 1.0, -1.0)
    q[:, 3] = sgn4 * (math.pi - th4p)  # (25)
    q[:, 4] = signed_angles(p45, p56, e_o)  # (26), fix 4
    q[:, 5] = signed_angles(e_o, e_e[None, :], z6)  # (19)
    x7 = math.cos(home7_rad) * cross(z6, e_e[None, :]) + math.sin(home7_rad) * z6
    q[:, 6] = signed_angles(x7, x_d7[None, :], e_e[None, :])  # (28), geometric (27)
    return PrintedGeometry(q, feasible, p34, p45)


def x2_printed(
    p34_world: np.ndarray,
    p45_world: np.ndarray,
    centres_world: np.ndarray,
    xi0: float,
    xi: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (43)-(47) as printed, summed over the obstacles.

    Args:
        p34_world: (n, 3) p34' in the world [m].
        p45_world: (n, 3) p4'5' in the world [m].
        centres_world: (m, 3) obstacle centres p_b in the world [m].
        xi0: Collision distance xi_0 [m].
        xi: Safety margin xi [m].

    Returns:
        ((n,) X2, (n, m) d_i of eq. 43 [m]).
    """
    n = p34_world.shape[0]
    if centres_world.shape[0] == 0:
        return np.zeros(n), np.zeros((n, 0))
    u = _unit(p34_world - p45_world)
    d = u @ centres_world.T  # (43)
    d_s = xi0 + xi  # (44)
    inner = 1.0 / np.where(d > xi0, d - xi0, 1.0) ** 2 - 1.0 / (xi - xi0) ** 2  # (47)
    x2 = np.where(d >= d_s, 0.0, np.where(d <= xi0, math.inf, inner))  # (45)-(46)
    return x2.sum(axis=1), d
