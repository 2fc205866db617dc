"""The closed form of ``ik_han/closed_form.py`` against the hand D-H chain, a few poses, fast.

Written for mutation testing (scripts/mutation.py, docs/testing.md): the geometry tests of
``test_ik_han_geometry.py`` run thousands of poses, minutes per mutant in pure Python
(``NUMBA_DISABLE_JIT=1``). Here six poses and a few elbow orientations each, every output of
the kernels checked against ``independent_fk.py``'s D-H chain (Table 1 written out by hand) in
D-H frame 0:

* the elbow circle of eqs. (29)-(35) and (38): axis O6 - O1, d = (c2 + c4 + c6) / |O6 - O1|,
  the paper's reference [p_y, -p_x, 0], the azimuth both ways;
* every feasible branch: all eight frames and origins of the hand chain at the returned joints
  (so the target to 1e-9), the three signs read back from the frames, the arm-plane triangle;
* the statuses (singular shoulder or wrist, the open triangle) from the triangle's sides.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from independent_fk import ROWS, C

from ssrms_compare.ik_han import closed_form as cf
from ssrms_compare.ik_han import geometry as geo

E_B = np.array([0.0, 1.0, 0.0])  # joint 1's axis in D-H frame 0
D = C[2] + C[4] + C[6]  # eq. (31): e_o . (O6 - O1) = D [m]
CIRCLE_C = np.array(C)


def _rot(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    T = np.eye(4)
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


def _shift(axis, length):
    T = np.eye(4)
    T[axis, 3] = length
    return T


def chain(q):
    """D-H frames 0..7 in frame 0 (4x4 each), the modified D-H rows of Table 1 by hand."""
    T = np.eye(4)
    out = [T]
    for (a, alpha, d, home), qi in zip(ROWS, q, strict=True):
        T = T @ _rot(0, alpha) @ _shift(0, a) @ _rot(2, home + float(qi)) @ _shift(2, d)
        out.append(T)
    return out


def _unit(v):
    return v / np.linalg.norm(v)


#: Joint angles of the six targets [rad]: theta_ini's neighbourhood and spread-out ones.
POSES = (
    (-1.35, 2.07, 1.67, -4.11, -0.27, -0.54, 0.08),
    (0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2),
    (2.0, -1.2, 0.7, 2.4, -1.5, 1.1, -2.6),
    (-0.7, 0.4, 2.9, -0.9, 2.2, 2.8, 1.3),
    (1.1, 2.6, -2.2, 0.5, -2.7, -1.9, 3.0),
    (-2.8, -2.3, -1.0, -2.0, 1.0, 0.6, -1.1),
)


def _circle(H):
    circle = np.empty(6)
    assert cf.target_circle(H, CIRCLE_C, circle)
    return circle


def test_elbow_circle_and_its_azimuth_by_hand():
    """Eqs. (29)-(35), (38): p = (O6 - O1) / L with O1 = (0, c0, 0), O6 = O7 - c8 e_e; d = D / L,
    rho = sqrt(1 - d^2); q's own e_o is on it; the paper's reference r = [p_y, -p_x, 0] / |.|,
    s = p x r; e_o(phi) = d p + rho (cos phi r + sin phi s) and its azimuth is phi again."""
    for q in POSES:
        frames = chain(q)
        H = np.ascontiguousarray(frames[7])
        o6 = H[:3, 3] - C[8] * H[:3, 2]
        o1 = np.array([0.0, C[0], 0.0])
        length = np.linalg.norm(o6 - o1)
        p = (o6 - o1) / length
        d = D / length
        circle = _circle(H)
        np.testing.assert_allclose(circle, [*p, d, math.sqrt(1 - d * d), length], atol=1e-12)
        assert frames[3][:3, 2] @ p == pytest.approx(d, abs=1e-12)  # q's e_o on the circle
        basis = np.empty(6)
        cf.paper_basis(circle, basis)
        r = _unit(np.array([p[1], -p[0], 0.0]))
        np.testing.assert_allclose(basis, [*r, *np.cross(p, r)], atol=1e-12)
        for phi in (-3.0, -1.2, 0.0, 0.4, 2.5, math.pi):
            e_o = np.empty(3)
            cf.orientation_on_circle(circle, basis, phi, e_o)
            expected = d * p + math.sqrt(1 - d * d) * (
                math.cos(phi) * r + math.sin(phi) * np.cross(p, r)
            )
            np.testing.assert_allclose(e_o, expected, atol=1e-12)
            assert cf.azimuth_on_circle(basis, e_o) == pytest.approx(phi, abs=1e-9)
        own = np.empty(6)  # the basis from q's e_o: r along its projection, azimuth 0
        assert cf.circle_basis(circle, frames[3][:3, 2], own)
        r_own = _unit(frames[3][:3, 2] - d * p)
        np.testing.assert_allclose(own, [*r_own, *np.cross(p, r_own)], atol=1e-12)
        assert cf.azimuth_on_circle(own, frames[3][:3, 2]) == pytest.approx(0.0, abs=1e-12)


def test_elbow_circle_edge_cases():
    """No circle when |O6 - O1| <= D (L still written) or the pose is not finite; no basis from
    a reference along the axis; the paper's reference falls back to x for an axis along z."""
    H = np.eye(4)
    H[:3, 3] = (0.0, C[0] + 0.5 * D, C[8])  # O6 = O1 + (0, D / 2, 0)
    circle = np.zeros(6)
    assert not cf.target_circle(H, CIRCLE_C, circle)
    assert circle[5] == pytest.approx(0.5 * D, abs=1e-15)
    H[:3, 3] = (0.0, C[0] + D, C[8])  # |O6 - O1| = D exactly: the circle is a point
    assert not cf.target_circle(H, CIRCLE_C, circle)
    H[:3, 3] = (0.0, C[0] + 1.0001 * D, C[8])
    assert cf.target_circle(H, CIRCLE_C, circle)
    H[0, 3] = math.nan
    assert not cf.target_circle(H, CIRCLE_C, circle)
    axis_z = np.array([0.0, 0.0, 1.0, 0.3, math.sqrt(1 - 0.09), 2.0])
    basis = np.empty(6)
    assert not cf.circle_basis(axis_z, np.array([0.0, 0.0, -2.0]), basis)
    assert cf.circle_basis(axis_z, np.array([0.0, 3.0, 5.0]), basis)
    np.testing.assert_allclose(basis, [0, 1, 0, -1, 0, 0], atol=1e-15)
    cf.paper_basis(axis_z, basis)
    np.testing.assert_allclose(basis, [1, 0, 0, 0, 1, 0], atol=1e-15)


def _signs(frames, branch):
    return tuple(-1.0 if branch & bit else 1.0 for bit in (1, 2, 4))


def test_every_branch_is_the_hand_chain_at_its_joints(ssrms):
    """Six poses, seven elbow orientations each (q's own among them), eight branches: each
    feasible branch's frames and origins are the hand chain's at the joints it returns (the
    target to 1e-9), its shoulder, elbow and wrist signs are those of its number (z2 along
    s (e_o x e_b), the elbow corner O4' on the side s (e_o x w), z6 along s (e_o x e_e)),
    the arm plane is the triangle O3 - O4' - O5'; branch_reach and branch_points agree; the
    eight solutions differ, and one of those at q's own e_o is q."""
    fixed = geo.kinematic_constants(ssrms).fixed
    feasible = 0
    for q in POSES:
        hand = chain(q)
        H = np.ascontiguousarray(hand[7])
        circle = _circle(H)
        basis = np.empty(6)
        cf.paper_basis(circle, basis)
        own = cf.azimuth_on_circle(basis, hand[3][:3, 2])
        for phi in (own, -2.9, -1.7, -0.6, 0.5, 1.6, 2.7):
            e_o = np.empty(3)
            cf.orientation_on_circle(circle, basis, phi, e_o)
            solutions = []
            for branch in range(8):
                # NaN-filled: every entry the hand chain is compared with must be written
                frames, origins, plane = _nan((8, 3, 3)), _nan((8, 3)), _nan(17)
                cf.prepare_frames(H, CIRCLE_C, frames, origins)
                status = cf.branch_frames(e_o, branch, H, CIRCLE_C, frames, origins, plane)
                reach_status = cf.branch_reach(e_o, branch, H, CIRCLE_C, origins[6], np.empty(9))
                points = (_nan((8, 3, 3)), _nan((8, 3)), _nan(17))
                cf.prepare_frames(H, CIRCLE_C, points[0], points[1])
                assert cf.branch_points(e_o, branch, H, CIRCLE_C, *points) == status
                assert reach_status == status
                if status != 0:
                    continue
                q_b = np.empty(7)
                cf.joint_angles(frames, fixed, q_b)
                got = chain(q_b)
                stacked = np.array(got)
                assert np.max(np.abs(frames - stacked[:, :3, :3])) < 1e-9
                assert np.max(np.abs(origins - stacked[:, :3, 3])) < 1e-9
                assert np.max(np.abs(stacked[7] - H)) < 1e-9  # the target
                assert np.max(np.abs(points[1][2:6] - origins[2:6])) < 1e-12
                assert np.max(np.abs(points[2][:8] - plane[:8])) < 1e-12
                _check_signs_and_plane(got, e_o, plane, branch)
                solutions.append(q_b)
                feasible += 1
            gaps = [np.max(np.abs(np.angle(np.exp(1j * (a - b)))))
                    for k, a in enumerate(solutions) for b in solutions[k + 1:]]  # fmt: skip
            assert min(gaps, default=1.0) > 1e-3  # distinct solutions
            if phi == own:
                assert any(np.max(np.abs(np.angle(np.exp(1j * (s - q))))) < 1e-9 for s in solutions)
    assert feasible >= 200  # of 6 x 7 x 8 = 336


def _nan(shape):
    return np.full(shape, math.nan)


def _check_signs_and_plane(frames, e_o, plane, branch):
    s_shoulder, s_elbow, s_wrist = _signs(frames, branch)
    e_e = frames[7][:3, 2]
    z2, z6 = frames[2][:3, 2], frames[6][:3, 2]
    assert z2 @ np.cross(e_o, E_B) == pytest.approx(s_shoulder * np.linalg.norm(np.cross(e_o, E_B)))
    assert z6 @ np.cross(e_o, e_e) == pytest.approx(s_wrist * np.linalg.norm(np.cross(e_o, e_e)))
    o3 = frames[3][:3, 3]
    corner = o3 + C[3] * frames[3][:3, 0]  # O4'
    w = frames[5][:3, 3] - (C[4] + C[6]) * e_o - o3  # O5' - O3
    side = (corner - o3) @ np.cross(e_o, w)
    assert np.sign(side) == s_elbow and abs(side) > 1e-6
    height = (corner - o3) - ((corner - o3) @ _unit(w)) * _unit(w)
    np.testing.assert_allclose(plane[:3], _unit(w), atol=1e-9)
    np.testing.assert_allclose(plane[3:6], s_elbow * np.cross(e_o, _unit(w)), atol=1e-9)
    assert plane[6] == pytest.approx(np.linalg.norm(w), abs=1e-9)
    assert plane[7] == pytest.approx(np.linalg.norm(height), abs=1e-9)
    assert np.linalg.norm(frames[4][:3, 3] - corner - C[4] * e_o) < 1e-9  # O4 = O4' + c4 e_o


def _hand_status(H, e_o, branch, C=C):
    """The status from the geometry: e_o along e_b or e_e is singular; otherwise the triangle
    O3 - O4' - O5' with sides c3, c5 and |w| closes iff |c3 - c5| < |w| < c3 + c5."""
    s_shoulder, _, s_wrist = _signs(None, branch)
    e_e = H[:3, 2]
    if np.linalg.norm(np.cross(e_o, E_B)) <= 1e-9:
        return cf.STATUS_SHOULDER_SINGULAR
    if np.linalg.norm(np.cross(e_o, e_e)) <= 1e-9:
        return cf.STATUS_WRIST_SINGULAR
    z2 = s_shoulder * _unit(np.cross(e_o, E_B))
    z6 = s_wrist * _unit(np.cross(e_o, e_e))
    o3 = np.array([0.0, C[0], 0.0]) + C[1] * z2 + C[2] * e_o
    o5 = H[:3, 3] - C[8] * e_e - C[7] * z6
    w = o5 - (C[4] + C[6]) * e_o - o3
    w -= (w @ e_o) * e_o
    length = np.linalg.norm(w)
    if length >= C[3] + C[5]:
        return cf.STATUS_OUT_OF_REACH
    if length <= abs(C[3] - C[5]):
        return cf.STATUS_FOLDED
    return cf.STATUS_FEASIBLE


def test_statuses_are_the_elbow_triangle_and_the_singular_axes():
    """Targets at 2.2 to 3.6 m from the shoulder, twelve elbow orientations, eight branches:
    the status is the hand triangle's (both open and closed occur); e_o along e_b or along e_e
    is singular (shoulder first)."""
    seen = set()
    for reach, tilt in ((2.2, 0.3), (2.9, 1.0), (3.2, -0.7), (3.6, 2.0)):
        H = np.eye(4)
        H[:3, :3] = (_rot(0, tilt) @ _rot(1, 0.5 * tilt))[:3, :3]
        H[:3, 3] = np.array([0.0, C[0], 0.0]) + reach * _unit(np.array([0.6, 0.3, -0.7]))
        H[:3, 3] += C[8] * H[:3, 2]  # the wrist point O6 at that distance
        H = np.ascontiguousarray(H)
        circle = _circle(H)
        basis = np.empty(6)
        cf.paper_basis(circle, basis)
        for phi in np.linspace(-math.pi, math.pi, 12, endpoint=False):
            e_o = np.empty(3)
            cf.orientation_on_circle(circle, basis, phi, e_o)
            for branch in range(8):
                expected = _hand_status(H, e_o, branch)
                arm = np.empty(9)
                assert (
                    cf.branch_reach(e_o, branch, H, CIRCLE_C, H[:3, 3] - C[8] * H[:3, 2], arm)
                    == expected
                )
                seen.add(expected)
        e_e = np.ascontiguousarray(H[:3, 2])
        assert cf.branch_reach(E_B.copy(), 0, H, CIRCLE_C, np.zeros(3), arm) == 1
        assert cf.branch_reach(-e_e, 5, H, CIRCLE_C, np.zeros(3), arm) == 2
    assert {cf.STATUS_FEASIBLE, cf.STATUS_OUT_OF_REACH} <= seen


def test_a_shorter_forearm_folds_the_elbow_triangle():
    """An own arm with c5 = 1.0 m (c3 = 1.5 m): wrist points 0.3 to 1.2 m from the shoulder
    fold the triangle (|w| <= c3 - c5 = 0.5 m) for some elbow orientations; the status is the
    hand triangle's everywhere."""
    c = list(C)
    c[5] = 1.0
    c_array = np.array(c)
    seen = set()
    for reach, tilt in ((0.75, 0.4), (0.9, -1.1), (1.2, 2.2)):
        H = np.eye(4)
        H[:3, :3] = (_rot(0, tilt) @ _rot(2, 0.7 * tilt))[:3, :3]
        H[:3, 3] = np.array([0.0, c[0], 0.0]) + reach * _unit(np.array([-0.3, 0.8, 0.5]))
        H[:3, 3] += c[8] * H[:3, 2]
        H = np.ascontiguousarray(H)
        circle = np.empty(6)
        assert cf.target_circle(H, c_array, circle)
        basis = np.empty(6)
        cf.paper_basis(circle, basis)
        for phi in np.linspace(-math.pi, math.pi, 16, endpoint=False):
            e_o = np.empty(3)
            cf.orientation_on_circle(circle, basis, phi, e_o)
            for branch in range(8):
                o6 = H[:3, 3] - c[8] * H[:3, 2]
                status = cf.branch_reach(e_o, branch, H, c_array, o6, np.empty(9))
                assert status == _hand_status(H, e_o, branch, c)
                seen.add(status)
    assert {cf.STATUS_FEASIBLE, cf.STATUS_FOLDED} <= seen


def test_an_elbow_orientation_along_a_frame_axis(ssrms):
    """e_o = (1, 0, 0) exactly, on the circle of a target with O6 = (D, c0 + 1, 1.5) and the
    tool along z (eq. (31): e_o . (O6 - O1) = D): two of its components are 0, and every
    feasible branch is still the hand chain at its joints."""
    H = np.eye(4)
    H[:3, 3] = (D, C[0] + 1.0, 1.5 + C[8])
    e_o = np.array([1.0, 0.0, 0.0])
    circle = _circle(H)
    assert e_o @ circle[:3] == pytest.approx(circle[3], abs=1e-15)  # on the circle
    fixed = geo.kinematic_constants(ssrms).fixed
    feasible = 0
    for branch in range(8):
        frames, origins, plane = _nan((8, 3, 3)), _nan((8, 3)), _nan(17)
        cf.prepare_frames(H, CIRCLE_C, frames, origins)
        status = cf.branch_frames(e_o, branch, H, CIRCLE_C, frames, origins, plane)
        assert status == _hand_status(H, e_o, branch)
        if status:
            continue
        q = np.empty(7)
        cf.joint_angles(frames, fixed, q)
        got = np.array(chain(q))
        assert np.max(np.abs(got[7] - H)) < 1e-9
        assert np.max(np.abs(frames - got[:, :3, :3])) < 1e-9
        feasible += 1
    assert feasible == 8
