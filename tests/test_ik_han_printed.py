"""ik-han-printed: the paper's eqs. (35)-(38), (1)-(28), (43)-(47) as printed.

Checked against Pinocchio's forward kinematics (the closed form on the exact circle is exact)
and against the algebra of the printed parametrisation (the violation of eq. 31 is
``|p16| [p16] . e_r0`` for every azimuth).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssrms_compare import load_ssrms, make_method
from ssrms_compare.ik_han.geometry import kinematic_constants
from ssrms_compare.ik_han.printed import (
    circle_axis,
    closed_form,
    initial_azimuth,
    printed_orientation,
    x2_printed,
)
from ssrms_compare.model.paper import THETA_INI

ROBOT = load_ssrms()
K = kinematic_constants(ROBOT)


def _frame0(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    H0 = K.to_frame0(ROBOT.fk(q).homogeneous)
    e_o = K.base.T @ ROBOT.joint_frames(q)[3].rotation[:, 2]
    return H0, e_o


def test_closed_form_inverts_the_forward_kinematics_on_the_circle():
    """Eqs. (1)-(28) with the five fixes return q (mod 2 pi) from FK(q) and its e_o."""
    rng = np.random.default_rng(3)
    for _ in range(30):
        q = rng.uniform(-math.pi, math.pi, 7)
        H0, e_o = _frame0(q)
        signs = (
            1 if math.sin(q[1]) >= 0 else -1,
            1 if -math.sin(q[3]) >= 0 else -1,
            1 if -math.sin(q[5]) >= 0 else -1,
        )
        geom = closed_form(H0, e_o[None, :], K.c, signs)
        assert geom.feasible[0]
        gap = (geom.q[0] - q + math.pi) % (2 * math.pi) - math.pi
        np.testing.assert_allclose(gap, 0.0, atol=1e-9)


def test_printed_orientation_violates_eq31_by_the_reference_component():
    """A(phi) turns about [p16]: p16 . e_o - D = |p16| [p16] . e_r0 for every phi."""
    H0, e_o = _frame0(np.array(THETA_INI))
    axis, d, p16 = circle_axis(H0, K.c)
    D = K.c[2] + K.c[4] + K.c[6]
    e_r0 = np.array([e_o[1], -e_o[0], 0.0])
    phis = np.linspace(0.0, 2.0 * math.pi, 13)
    out = printed_orientation(axis, d, e_r0, phis)
    violation = p16 * (out @ axis) - D
    np.testing.assert_allclose(violation, p16 * float(axis @ e_r0), atol=1e-12)
    assert abs(violation[0]) > 0.1  # measured 0.79 m at theta_ini: far off the circle
    # initial_azimuth inverts the unitised quaternion's angle 2 atan(d tan(phi/2)).
    r = e_r0 - (e_r0 @ axis) * axis
    for phi in (0.3, -1.2, 2.5):
        target = printed_orientation(axis, d, r, np.array([phi]))[0]
        assert initial_azimuth(axis, d, r, target) == pytest.approx(phi, abs=1e-9)


def test_x2_as_printed_jumps_at_the_safety_distance():
    """Eq. (47) as printed is not 0 at d_s: 1/xi^2 - 1/(xi - xi0)^2 there."""
    xi0, xi = 0.11325, 0.05
    u = np.array([[1.0, 0.0, 0.0]])
    zero = np.zeros((1, 3))
    for x, expected in (
        (xi0 + xi + 1e-9, 0.0),
        (xi0 + xi - 1e-12, 1.0 / xi**2 - 1.0 / (xi - xi0) ** 2),
        (xi0, math.inf),
    ):
        value, d = x2_printed(u, zero, np.array([[x, 0.3, 0.0]]), xi0, xi)
        assert d[0, 0] == pytest.approx(x)
        assert value[0] == pytest.approx(expected, rel=1e-6)


@pytest.mark.slow
def test_method_on_the_circle_is_exact_and_as_printed_is_not():
    """eo = "circle": FK error < 1e-9 m; eo = "printed": the first step misses by > 0.1 m."""
    q0 = np.array(THETA_INI)
    target = ROBOT.fk(q0)
    exact = make_method("ik-han-printed", ROBOT, eo="circle", particles=5, iterations=4)
    exact.reset(q0)
    result = exact.step(target, 0.1)
    assert result.found
    assert np.linalg.norm(ROBOT.fk(result.q).translation - target.translation) < 1e-9
    printed = make_method("ik-han-printed", ROBOT, eo="printed", particles=5, iterations=4)
    printed.reset(q0)
    result = printed.step(target, 0.1)
    assert abs(result.extras["eo_plane_error_m"]) > 0.1
    assert np.linalg.norm(ROBOT.fk(result.q).translation - target.translation) > 0.1


def test_the_hand_cross_and_norms_are_numpys_bit_for_bit():
    from ssrms_compare.ik_han.printed import cross, norms

    rng = np.random.default_rng(11)
    a = rng.normal(size=(257, 3)) * 10.0 ** rng.integers(-8, 8, size=(257, 1))
    b = rng.normal(size=(257, 3))
    for x, y in ((a, b), (a[0], b), (a, b[3]), (a[5], b[7])):
        assert np.array_equal(cross(x, y), np.cross(x, y))
    assert np.array_equal(norms(a), np.linalg.norm(a, axis=-1))
    assert np.array_equal(norms(a[:1]), np.linalg.norm(a[:1], axis=1))
    assert cross(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])).tolist() == [0, 0, 1]
