"""The paper in its own frame (issue 9): theta_ini, x_ini, the obstacles and eqs. (18)-(26).

Independent of the package's closed form: the paper's own closed form (Section II, eqs. 1-28)
is written here in numpy, with the misprints fixed (each fix is commented where it is made),
and checked against the package's forward kinematics (Pinocchio) and the paper's numbers of
Section V (theta_ini, x_ini, b1, b2).

**The paper-frame reading** (issue 9): Table 1's a, alpha, d and home angles, except that
joint 5's home angle is -90 deg (Table 1 prints +90) and joint 7's is 180 deg (Table 1: 0; a
roll of the tool). The paper's world is D-H frame 0 turned by 180 deg about (1, -1, 0)/sqrt 2:
``(x, y, z)_world = (-y, -x, -z)_frame0``, so the joint-1 axis e_b is -x in the world.

``load_ssrms()`` is this paper-frame arm (its world is the paper's, c8 = 0.40 m); the test
was first written against the literal arm (``ssrms-table1``) with ``q = q_paper + (0, 0, 0,
0, pi, 0, pi)`` and the rotation W (the one-line switch in :func:`paper_frame_fk`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare.model.robot import load_ssrms, load_ssrms_table1

# ----------------------------------------------------------------------------- the paper
#: Section V: c0..c7 as printed; c8 is the issue-9 decision (the paper prints "c_7 = 0.6245"
#: where c8 belongs, and with 0.6245 FK(theta_ini) is 224 mm from x_ini along the tool axis).
C_LINKS = (0.21, 0.2515, 0.24, 1.5, 0.2265, 1.5, 0.24, 0.2515)
C8_RECOMMENDED = 0.40  # [m]; the rounding of theta_ini allows about [0.392, 0.409]
C8_PRINTED = 0.6245  # [m]
#: theta_ini [rad] (2 decimals) and x_ini = [x, y, z, eta0, etax, etay, etaz] of Section V.
THETA_INI = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])
X_INI = (0.5969, 0.4214, -1.7, 0.0, 0.53, -0.848, 0.0)
#: The obstacle centres of Section V-B, world [m].
B1 = np.array([-1.2297, 0.1267, -1.205])
B2 = np.array([-1.5297, 0.1067, -1.505])

#: (x, y, z)_world = W (x, y, z)_frame0; W is symmetric and its own inverse.
W = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: q_today = q_paper + this: joint 5 home +90 -> -90 deg, joint 7 home 0 -> 180 deg.
HOME_SHIFT = np.array([0.0, 0.0, 0.0, 0.0, math.pi, 0.0, math.pi])

_ROBOT = load_ssrms()
_LITERAL = load_ssrms_table1()


def links(c8: float) -> np.ndarray:
    """c0..c8 [m]."""
    return np.array([*C_LINKS, c8])


def pose_world(x: tuple[float, ...]) -> np.ndarray:
    """[p, eta] (scalar-first quaternion, printed to 4 digits: normalised) -> 4x4."""
    eta = np.asarray(x[3:], dtype=float)
    eta /= np.linalg.norm(eta)
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion(*eta).toRotationMatrix()
    T[:3, 3] = x[:3]
    return T


def paper_frame_fk(
    q_paper: np.ndarray, c8: float
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """D-H origins O1..O7, the tool rotation and e_o = z4 in the paper's world, by Pinocchio.

    Args:
        q_paper: Joint angles of the paper-frame arm [rad].
        c8: The tool offset to use [m]; the model's own c8 is replaced by moving O7 along z7.

    Returns:
        (origins O1..O7 [m], rotation of frame 7, e_o), all in the paper's world.
    """
    # The switch (flipped): load_ssrms() is the paper-frame arm. On the literal arm
    # (load_ssrms_table1()) this line was `q_model, to_world = q_paper + HOME_SHIFT, W`.
    q_model, to_world = q_paper, np.eye(3)
    frames = _ROBOT.joint_frames(q_model)[:7]
    assert _ROBOT.ssrms is not None
    model_c8 = _ROBOT.ssrms.c(8)
    origins = [to_world @ f.translation for f in frames]
    rotation = to_world @ frames[6].rotation
    origins[6] = origins[6] + (c8 - model_c8) * rotation[:, 2]
    return origins, rotation, to_world @ frames[3].rotation[:, 2]


# ----------------------------------------------------------------------------- eqs. (1)-(28)
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> float:
    """Eqs. (16)-(17): sgn([a x b . axis]) <a, b>, <a, b> = arccos(a.b / |a||b|) [rad]."""
    cos = float(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))
    sign = 1.0 if np.cross(a, b) @ axis >= 0.0 else -1.0
    return sign * math.acos(cos)


def paper_circle(T: np.ndarray, c: np.ndarray, e_b: np.ndarray) -> tuple[np.ndarray, float]:
    """Eqs. (29)-(34): the unit axis [p16] and d = D / |p16|, D = a2 + a4 + a6."""
    p16 = T[:3, 3] - c[8] * T[:3, 2] - c[0] * e_b
    return _unit(p16), (c[2] + c[4] + c[6]) / float(np.linalg.norm(p16))


def paper_elbow_orientation(T: np.ndarray, c: np.ndarray, e_b: np.ndarray, phi: float):
    """Eqs. (33)-(38): e_o(phi) = d [p16] + A(phi) e_r0, e_r0 = rho [p_y, -p_x, 0] normalised.

    Eq. (35) prints e_r0 = [e_oy, -e_ox, 0]; only a vector perpendicular to the axis [p16] can
    be turned about it onto the circle, so it is read with the axis (and scaled to the circle
    radius rho = sqrt(1 - d^2)). Frame-dependent: in frame 0 here.
    """
    axis, d = paper_circle(T, c, e_b)
    r0 = np.array([axis[1], -axis[0], 0.0])
    r0 = _unit(r0 - (r0 @ axis) * axis) * math.sqrt(1.0 - d * d)
    eta0, eta_v = math.cos(phi / 2.0), math.sin(phi / 2.0) * axis  # eta(phi), about e_d
    skew = np.array([[0, -eta_v[2], eta_v[1]], [eta_v[2], 0, -eta_v[0]], [-eta_v[1], eta_v[0], 0]])
    A = (2.0 * eta0**2 - 1.0) * np.eye(3) + 2.0 * eta0 * skew + 2.0 * np.outer(eta_v, eta_v)
    return d * axis + A @ r0


def paper_closed_form(
    T: np.ndarray,
    e_o: np.ndarray,
    c: np.ndarray,
    signs: tuple[int, int, int] = (1, 1, 1),
    home7_rad: float = math.pi,
    eq12_as_printed: bool = False,
) -> np.ndarray:
    """Section II-D of the paper: theta_1..theta_7 from the tool pose and the elbow orientation.

    Written in D-H frame 0 (e_b = z1 = +y there); every formula is rotation-covariant, so the
    joint angles are the same in the paper's world.

    Args:
        T: Tool pose (D-H frame 7) in D-H frame 0, 4x4 [m].
        e_o: Unit elbow orientation satisfying eq. (31) for T.
        c: c0..c8 [m] (the paper's a_0..a_8 of eqs. 5-12).
        signs: (shoulder, elbow, wrist) signs; (1, 1, 1) is the paper's one branch (with the
            fixes below): theta2 in (0, pi), theta4 in (-pi, 0), theta6 in (-pi, 0).
        home7_rad: Joint 7's home angle (eq. 27 evaluates 0T7 at theta7 = 0) [rad].
        eq12_as_printed: Use eq. (12) with its printed sign (to show that it fails).

    Returns:
        theta [rad], each in [-pi, pi].
    """
    s_s, s_e, s_w = signs
    e_e, x_d7, p07 = T[:3, 2], T[:3, 0], T[:3, 3]
    z1 = np.array([0.0, 1.0, 0.0])  # (1) z1 = e_b
    # (2) printed z2 = [z3 x z1]. In D-H, z3 = cos(t2) z1 - sin(t2) x1, so
    # z3 x z1 = -sin(t2) z2: the printed form is the theta2 < 0 branch, and eq. (18)'s sign
    # is then always -1. FIX: z2 = [z1 x z3] = [e_b x e_o] (theta_ini has theta2 = 1.57 > 0).
    z2 = s_s * _unit(np.cross(z1, e_o))
    z3 = e_o  # (3) z3 = z5 = e_o
    # (4) printed z6 = [z5 x z7]. In D-H, z7 = sin(t6) x5 + cos(t6) z5, so
    # z5 x z7 = sin(t6) z6: the printed form is the theta6 > 0 branch. FIX: z6 = [e_e x e_o]
    # (theta_ini has theta6 = -1.34 < 0; eq. (19)'s sign is then always -1).
    z6 = s_w * _unit(np.cross(e_e, e_o))
    p_o1 = c[0] * z1  # (5)
    p_o2 = c[1] * z2 + p_o1  # (6)
    p_o3 = c[2] * z3 + p_o2  # (7)
    p_o6 = -c[8] * e_e + p07  # (8)
    p_o5 = -c[7] * z6 + p_o6  # (9)
    # (12) printed p35' = p_O5 - p_O3 + (a4 + a6) e_o. O5 = O3 + a3 x3 + a5 x4 + (a4 + a6) e_o
    # (d4 = a4 and d5 = a6 both along +z4 = +z5 = e_o), so O5' (O5 moved into the plane of
    # O3 parallel to the arm plane) is O5 - (a4 + a6) e_o. FIX: the sign of the e_o term.
    p35 = p_o5 - p_o3 + (1.0 if eq12_as_printed else -1.0) * (c[4] + c[6]) * e_o
    n35 = float(np.linalg.norm(p35))
    a3, a5 = c[3], c[5]
    # (20); clipped so that an open or folded triangle gives an answer (checked by callers)
    th3p = math.acos(min(1.0, max(-1.0, (a3**2 - a5**2 + n35**2) / (2.0 * a3 * n35))))
    th4p = math.acos(min(1.0, max(-1.0, (a3**2 + a5**2 - n35**2) / (2.0 * a3 * a5))))
    p_o4p = (  # (21): as printed (the elbow sign s_e = +1 gives theta4 < 0)
        p_o3
        + a3 * math.cos(th3p) * _unit(p35)
        + s_e * a3 * a5 * math.sin(th4p) / n35 * _unit(np.cross(e_o, p35))
    )
    p34 = p_o4p - p_o3  # (22)
    p45 = p_o3 + p35 - p_o4p  # (23)
    p56 = p_o6 - p_o5
    # (15)-(17) print |theta1| = <-e_b, z2>, which is 90 deg always (z2 is perpendicular to
    # z1 = e_b). READING: the angle of z2 from its direction at theta1 = 0, which is z0 of
    # frame 0 (= -z of the paper's world, so "-e_b" is probably "-e_z"), signed about z1.
    theta1 = _signed_angle(np.array([0.0, 0.0, 1.0]), z2, z1)
    theta2 = _signed_angle(z1, e_o, z2)  # (18)
    theta3 = _signed_angle(z2, p34, e_o)  # (24)
    sgn4 = 1.0 if np.cross(p34, p45) @ e_o >= 0.0 else -1.0  # (25)
    theta4 = sgn4 * (math.pi - th4p)
    # (26): measured from p4'5' (= x4), i.e. x5 = -y4 at theta5 = 0: joint 5's home angle
    # is -90 deg. Under Table 1's +90 deg this formula is off by pi.
    theta5 = _signed_angle(p45, p56, e_o)
    theta6 = _signed_angle(e_o, e_e, z6)  # (19)
    # (27) prints x7 = 0T7(theta1..6, 0) [0; 0; 1; 0], which is z7; READING: [1; 0; 0; 0].
    # At theta7 = 0: x7 = RotX(90) RotZ(home7) x in frame 6 = cos(home7) x6 + sin(home7) z6,
    # with z7 = -y6 = e_e, so x6 = z6 x e_e.
    x7 = math.cos(home7_rad) * np.cross(z6, e_e) + math.sin(home7_rad) * z6
    theta7 = _signed_angle(x7, x_d7, e_e)  # (28)
    return np.array([theta1, theta2, theta3, theta4, theta5, theta6, theta7])


def nearest_on_circle(T: np.ndarray, c: np.ndarray, e_o: np.ndarray) -> np.ndarray:
    """The point of T's elbow circle (eqs. 31-32) nearest to ``e_o``."""
    axis, d = paper_circle(T, c, np.array([0.0, 1.0, 0.0]))
    radial = _unit(e_o - (e_o @ axis) * axis)
    return d * axis + math.sqrt(1.0 - d * d) * radial


def _in_frame0(T_world: np.ndarray) -> np.ndarray:
    T = T_world.copy()
    T[:3, :3] = W @ T_world[:3, :3]  # W^-1 = W
    T[:3, 3] = W @ T_world[:3, 3]
    return T


def _wrap(angles: np.ndarray) -> np.ndarray:
    return (np.asarray(angles) + math.pi) % (2.0 * math.pi) - math.pi


def _orientation_error_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    return math.degrees(float(np.linalg.norm(pin.log3(Ra.T @ Rb))))


# ----------------------------------------------------------------------------- (a) FK vs x_ini
def test_fk_of_theta_ini_is_x_ini_in_the_paper_frame():
    """FK(theta_ini) = x_ini to 2 mm / 0.5 deg with c8 = 0.40; 224 mm off with c8 = 0.6245."""
    target = pose_world(X_INI)
    origins, rotation, _ = paper_frame_fk(THETA_INI, C8_RECOMMENDED)
    error = origins[6] - target[:3, 3]
    assert np.linalg.norm(error) < 2e-3  # measured 0.90 mm
    assert _orientation_error_deg(rotation, target[:3, :3]) < 0.5  # measured 0.25 deg
    # With the printed 0.6245 only z is off, by (0.6245 - 0.40) along z7 = -z.
    origins_printed, _, _ = paper_frame_fk(THETA_INI, C8_PRINTED)
    error_printed = origins_printed[6] - target[:3, 3]
    assert np.hypot(error_printed[0], error_printed[1]) < 2e-3
    assert error_printed[2] == pytest.approx(-0.2242, abs=2e-3)  # measured -0.2242 m
    # The literal reading (Table 1 as printed, world = frame 0) is metres away.
    literal = _LITERAL.fk(THETA_INI).translation
    assert np.linalg.norm(literal - target[:3, 3]) == pytest.approx(2.81, abs=0.01)  # 2.8106 m


# ----------------------------------------------------------------------------- (b) obstacles
def test_obstacles_sit_at_round_offsets_from_o4():
    """b1 - O4 = (-0.100, 0.001, 0.300) and b2 - O4 = (-0.400, -0.019, 0.000) to 1 mm.

    O_i in the paper (eqs. 5-9) is the origin of D-H frame i: p_O1 = a0 z1 is d1 along z1,
    p_O6 = p_O7 - a8 e_e. So O4 = O3 + a3 x3 + a4 e_o, the elbow on the joint-4 axis (O4' of
    Fig. 2 is O4 - a4 e_o, the midpoint O4M of link a4 is O4 - a4/2 e_o).
    """
    origins, _, e_o = paper_frame_fk(THETA_INI, C8_RECOMMENDED)
    o4 = origins[3]
    np.testing.assert_allclose(o4, [-1.1300, 0.1260, -1.5048], atol=1e-4)
    np.testing.assert_allclose(B1 - o4, [-0.100, 0.001, 0.300], atol=1e-3)
    np.testing.assert_allclose(B2 - o4, [-0.400, -0.019, 0.000], atol=1e-3)
    # O4' is not at round offsets (it is 0.2265 m from O4 along e_o = [0, 0.974, -0.228]).
    np.testing.assert_allclose(e_o, [-0.0008, 0.9737, -0.2280], atol=1e-4)
    o4_prime = o4 - C_LINKS[4] * e_o
    assert np.linalg.norm(B1 - o4_prime - [-0.100, 0.001, 0.300]) > 0.2


# ----------------------------------------------------------------------------- (c) closed form
def test_paper_closed_form_is_exact_on_the_paper_frame_arm():
    """The fixed eqs. (1)-(28) invert the paper-frame FK on random configurations (1e-9)."""
    rng = np.random.default_rng(9)
    c = links(C8_RECOMMENDED)
    checked = 0
    for _ in range(40):
        q = rng.uniform(-math.pi, math.pi, 7)
        origins, rotation, e_o_world = paper_frame_fk(q, C8_RECOMMENDED)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = W @ rotation, W @ origins[6]  # into frame 0 (W^-1 = W)
        e_o = W @ e_o_world
        # The branch of q: z2 = sgn(sin q2) [e_b x e_o], theta4 = -s_e |theta4|,
        # z6 = -sgn(sin q6) [e_e x e_o] (see the comments on eqs. 2, 4, 21).
        signs = (
            int(np.sign(math.sin(q[1]))),
            int(-np.sign(math.sin(q[3]))),
            int(-np.sign(math.sin(q[5]))),
        )
        theta = paper_closed_form(T, e_o, c, signs)
        np.testing.assert_allclose(_wrap(theta - q), 0.0, atol=1e-9)
        # eq. (31): p16 . e_o = a2 + a4 + a6 holds exactly on the arm.
        axis, d = paper_circle(T, c, np.array([0.0, 1.0, 0.0]))
        assert float(axis @ e_o) == pytest.approx(d, abs=1e-12)
        checked += 1
    assert checked == 40


def test_paper_closed_form_returns_theta_ini_from_x_ini():
    """Eqs. (18)-(26), fixed, give theta_ini from x_ini under the paper-frame reading.

    e_o is FK(theta_ini)'s elbow orientation moved onto x_ini's circle (eq. 31 fixes e_o up
    to one azimuth; the paper does not print theta_ini's). Under the literal reading eq. (31)
    fails outright: p16 . e_o = -0.826 m, not D = c2 + c4 + c6 = 0.7065 m.
    """
    c = links(C8_RECOMMENDED)
    T = _in_frame0(pose_world(X_INI))
    e_o_fk = W @ paper_frame_fk(THETA_INI, C8_RECOMMENDED)[2]  # in frame 0
    p16 = T[:3, 3] - c[8] * T[:3, 2] - np.array([0.0, c[0], 0.0])  # eqs. (5), (8)
    # eq. (31): measured 0.7060 (0.6549 with c8 = 0.6245)
    assert float(p16 @ e_o_fk) == pytest.approx(c[2] + c[4] + c[6], abs=2e-3)
    e_o = nearest_on_circle(T, c, e_o_fk)
    theta = paper_closed_form(T, e_o, c)
    # The rounding of theta_ini is 0.005 rad; measured max 0.0042 rad (joint 7).
    np.testing.assert_allclose(_wrap(theta - THETA_INI), 0.0, atol=0.005)
    # Each fix is needed: the printed z2 or z6 (signs -1) or eq. (12) as printed miss it.
    for signs in ((-1, 1, 1), (1, 1, -1)):
        gap = np.abs(_wrap(paper_closed_form(T, e_o, c, signs) - THETA_INI)).max()
        assert gap > 1.0
    gap = np.abs(_wrap(paper_closed_form(T, e_o, c, eq12_as_printed=True) - THETA_INI)).max()
    assert gap > 0.2  # measured 0.256 rad
    # With the printed c8 = 0.6245 the same construction misses theta_ini by 0.21 rad.
    c_printed = links(C8_PRINTED)
    e_o_printed = nearest_on_circle(T, c_printed, e_o_fk)
    theta_printed = paper_closed_form(T, e_o_printed, c_printed)
    assert np.abs(_wrap(theta_printed - THETA_INI)).max() > 0.1  # measured 0.206
    # The same e_o through the azimuth parametrisation (33)-(38) of the paper.
    phis = np.linspace(0.0, 2.0 * math.pi, 3601)
    gaps = [
        np.linalg.norm(paper_elbow_orientation(T, c, np.array([0, 1.0, 0]), p) - e_o) for p in phis
    ]
    assert min(gaps) < 2e-3
    # Literal reading: x_ini in frame 0 as printed, e_o of the literal FK(theta_ini).
    T_literal = pose_world(X_INI)
    e_o_literal = _LITERAL.joint_frames(THETA_INI)[3].rotation[:, 2]
    p16 = T_literal[:3, 3] - C8_PRINTED * T_literal[:3, 2] - [0.0, c[0], 0.0]
    assert float(p16 @ e_o_literal) == pytest.approx(-0.826, abs=2e-3)


def test_the_default_model_is_the_paper_frame_arm():
    # The switch of paper_frame_fk is flipped: the model's own c8 and world are the test's.
    assert _ROBOT.ssrms is not None
    assert _ROBOT.ssrms.c(8) == C8_RECOMMENDED
    np.testing.assert_array_equal(_ROBOT.ssrms.base_rotation, W)
    e_b = _ROBOT.joint_frames(np.zeros(7))[0].rotation[:, 2]
    np.testing.assert_allclose(e_b, [-1.0, 0.0, 0.0], atol=1e-15)
