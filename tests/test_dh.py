"""Forward kinematics of the URDF (through Pinocchio) against an independent D-H implementation.

The implementation below is written from Table 1 of the paper and the Section V parameters,
without using ``ssrms_compare.model.dh``: it is the second implementation the model is checked with.
Two readings: the literal one (robot ``ssrms-table1``: world = frame 0, home angles as printed,
c8 = 0.6245 m; the reference cases of ``../shared/reference/dh_fk_cases.json`` are of it) and the
paper frame (the default ``ssrms``: joint 5 home -90 deg, joint 7 home 180 deg, c8 = 0.40 m,
world = W frame 0 with W a half turn about (1, -1, 0)/sqrt 2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import REPO, load_reference

from ssrms_compare.model.dh import ssrms_urdf, table1_urdf

C = [0.21, 0.2515, 0.24, 1.5, 0.2265, 1.5, 0.24, 0.2515, 0.6245]  # c0..c8 [m], as printed
# Table 1: (a_{i-1}, alpha_{i-1} [deg], d_i, theta_i at home [deg])
TABLE_1 = [
    (0.0, -90.0, C[0], 0.0),
    (0.0, 90.0, C[1], 0.0),
    (0.0, -90.0, C[2], -90.0),
    (C[3], 0.0, C[4], 0.0),
    (C[5], 0.0, C[6], 90.0),
    (0.0, -90.0, C[7], 0.0),
    (0.0, 90.0, C[8], 0.0),
]
# The paper frame: joint 5 home -90 deg, joint 7 home 180 deg, c8 = 0.40 m.
PAPER_FRAME = [*TABLE_1[:4], (C[5], 0.0, C[6], -90.0), TABLE_1[5], (0.0, 90.0, 0.40, 180.0)]
W = np.array([[0.0, -1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0, 0, 0, 1.0]])
READINGS = {"ssrms-table1": (TABLE_1, np.eye(4)), "ssrms": (PAPER_FRAME, W)}


def mdh(a, alpha, d, theta):
    """Eq. (13), written out element by element."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1],
        ]
    )


def independent_fk(q, reading="ssrms-table1"):
    """Frames 1..7 of eq. (14) in the world of the reading (frame 0 for the literal one)."""
    table, T = READINGS[reading]
    frames = []
    for (a, alpha_deg, d, theta_deg), qi in zip(table, q, strict=True):
        T = T @ mdh(a, math.radians(alpha_deg), d, math.radians(theta_deg) + qi)
        frames.append(T)
    return frames


def test_fk_matches_independent_dh_on_random_configurations(ssrms_any, rng):
    worst = 0.0
    for _ in range(300):
        q = rng.uniform(ssrms_any.lower_rad, ssrms_any.upper_rad)
        expected = independent_fk(q, ssrms_any.name)
        got = ssrms_any.joint_frames(q)
        for T_expected, T_got in zip(expected, got[:7], strict=True):
            worst = max(worst, np.max(np.abs(T_expected - T_got.homogeneous)))
        worst = max(worst, np.max(np.abs(expected[-1] - ssrms_any.fk(q).homogeneous)))
    assert worst < 1e-12, worst


def test_the_two_readings_differ_by_the_home_shift_and_w(ssrms, ssrms_table1, rng):
    # Frames 1..6 of the paper frame are W times the literal ones at q + (0, 0, 0, 0, pi, 0, pi)
    # (90 + (q5 + pi) = q5 - 90 mod 2 pi; the same for joint 7); only c8 differs at frame 7.
    shift = np.array([0.0, 0.0, 0.0, 0.0, math.pi, 0.0, math.pi])
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, 7)
        paper = ssrms.joint_frames(q)
        literal = ssrms_table1.joint_frames(q + shift)
        for T_p, T_l in zip(paper[:6], literal[:6], strict=True):
            np.testing.assert_allclose(T_p.homogeneous, W @ T_l.homogeneous, atol=1e-12)
        np.testing.assert_allclose(paper[6].rotation, W[:3, :3] @ literal[6].rotation, atol=1e-12)


def test_fk_matches_reference_cases(ssrms_table1):
    ssrms = ssrms_table1
    ref = load_reference("dh_fk_cases.json")
    assert ref["params_m"]["c8"] == pytest.approx(0.6245)
    assert len(ref["cases"]) == 25
    # The reference prints q with 12 decimals: a rounding of 5e-13 rad on a lever of up to
    # 4.5 m moves the tool by up to ~3e-12 m, so the reference is met to 5e-12, not 1e-12.
    # The independent implementation above differs from it by the same amounts.
    for case in ref["cases"]:
        T = ssrms.fk(np.array(case["q"])).homogeneous
        np.testing.assert_allclose(T, np.array(case["T"]), atol=5e-12, rtol=0)
        np.testing.assert_allclose(independent_fk(case["q"])[-1], T, atol=1e-12, rtol=0)


def test_home_is_q_zero_and_paper_theta_ini_is_not_x_ini_in_the_literal_reading(ssrms_table1):
    ssrms = ssrms_table1
    home = ssrms.fk(np.zeros(7))
    np.testing.assert_allclose(
        home.translation, [0.0, C[0] + C[2] + C[4] + C[6] + C[8], 3.0], atol=1e-12
    )
    # The paper's theta_ini does not map to its x_ini under Table 1 (recorded in docs/model.md).
    theta_ini = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])
    p = ssrms.fk(theta_ini).translation
    np.testing.assert_allclose(p, [-0.699, -0.095, 0.740], atol=1e-3)
    assert np.linalg.norm(p - np.array([0.5969, 0.4214, -1.7])) > 2.0


@pytest.mark.parametrize(
    ("file", "generate"), [("ssrms.urdf", ssrms_urdf), ("ssrms_table1.urdf", table1_urdf)]
)
def test_committed_urdf_is_the_generator_output(file, generate):
    committed = (REPO / "robots" / file).read_text(encoding="utf-8")
    assert committed == generate(), "regenerate with: python -m ssrms_compare.model.dh robots/"


def test_urdf_file_loads_to_the_same_model(ssrms, ssrms_table1):
    from ssrms_compare import load_ssrms
    from ssrms_compare.model.robot import load_ssrms_table1

    q = np.array([0.3, -1.2, 0.7, 2.0, -0.4, 1.1, 0.2])
    from_file = load_ssrms(REPO / "robots" / "ssrms.urdf")
    np.testing.assert_allclose(from_file.fk(q).homogeneous, ssrms.fk(q).homogeneous, atol=0)
    literal = load_ssrms_table1(REPO / "robots" / "ssrms_table1.urdf")
    np.testing.assert_allclose(literal.fk(q).homogeneous, ssrms_table1.fk(q).homogeneous, atol=0)


def test_c8_is_one_option_away(ssrms):
    from ssrms_compare import load_ssrms

    printed = load_ssrms(c8_m=0.6245)
    q = np.array([0.3, -1.2, 0.7, 2.0, -0.4, 1.1, 0.2])
    T, T_printed = ssrms.fk(q), printed.fk(q)
    np.testing.assert_allclose(
        T_printed.translation - T.translation, 0.2245 * T.rotation[:, 2], atol=1e-12
    )
    assert printed.ssrms is not None and printed.ssrms.c(8) == 0.6245


def test_joint_limits_and_velocity_limits(ssrms):
    np.testing.assert_allclose(ssrms.upper_rad, np.full(7, math.radians(270)), rtol=0, atol=1e-15)
    np.testing.assert_allclose(ssrms.lower_rad, -np.full(7, math.radians(270)), rtol=0, atol=1e-15)
    np.testing.assert_allclose(ssrms.velocity_limit_rad_s, np.full(7, 0.35))
