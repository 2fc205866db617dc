"""External check of the toolkit's all-branch closed form against EAIK (issue 13, deliverable 2).

For random poses (FK of seeded random q within the limits), on both readings of the arm (the
default paper frame and the literal ``ssrms-table1``), and the locked joint (q1, then q7)
at its true value, EAIK's exact solution set of the remaining 6R arm must equal the toolkit's
closed-form set at the corresponding elbow orientations, to 1e-9 rad modulo 2 pi.

The corresponding elbow orientations: with q1 fixed, z2 is fixed, and every solution has e_o
perpendicular to z2 (z2 = s_s [e_o x e_b]); with q7 fixed, z6 is fixed in the world and every
solution has e_o perpendicular to z6 (z6 = s_w [e_o x e_e]). So e_o is where the target's
circle of elbow orientations meets the plane perpendicular to that axis: at most two azimuths,
``A cos(phi) + B sin(phi) = -C``. At each, the 8 branches of
:func:`ssrms_compare.ik_han.queries.all_branch_solutions` are taken, and those whose locked
joint equals the true value (the other shoulder or wrist sign turns it by pi) form the set.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from ssrms_compare.ik_han.queries import all_branch_solutions, elbow_circle

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("eaik") is None,
    reason="EAIK is not installed: pip install 'ssrms_compare[eaik]'",
)

#: Poses per locked joint, on both readings (paper frame, literal ``ssrms-table1``).
POSES = {"ssrms": 500, "ssrms-table1": 500}
TOLERANCE_RAD = 1e-9


def _wrapped(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _azimuths(circle, axis: np.ndarray) -> list[float]:
    """Azimuths where the circle's e_o is perpendicular to ``axis``."""
    a = circle.radius * float(circle.reference @ axis)
    b = circle.radius * float(circle.binormal @ axis)
    c = circle.d * float(circle.axis @ axis)
    r = math.hypot(a, b)
    if r < abs(c):
        return []
    base = math.atan2(b, a)
    spread = math.acos(max(-1.0, min(1.0, -c / r)))
    return [base + spread, base - spread]


def _toolkit_set(robot, target, axis, locked_index, locked_value):
    circle = elbow_circle(robot, target)
    assert circle is not None
    found = []
    for phi in _azimuths(circle, axis):
        for q, _status in all_branch_solutions(robot, target, circle.orientation(phi)):
            if q is not None and abs(_wrapped(q[locked_index] - locked_value)) < 1e-7:
                found.append(q)
    return found


def _matched(a: list[np.ndarray], b: list[np.ndarray]) -> tuple[int, float]:
    """How many of ``a`` have a partner in ``b`` within the tolerance, and the worst gap."""
    worst = 0.0
    hits = 0
    for q in a:
        gaps = [float(np.max(np.abs(_wrapped(q - p)))) for p in b]
        gap = min(gaps) if gaps else math.inf
        worst = max(worst, gap if math.isfinite(gap) else 0.0)
        hits += gap < TOLERANCE_RAD
    return hits, worst


@pytest.mark.parametrize("locked_joint", [1, 7])
@pytest.mark.slow
def test_eaik_solution_set_equals_the_closed_form(ssrms_any, locked_joint):
    from ssrms_compare.methods.ik_locked import Locked6R

    ssrms = ssrms_any
    poses = POSES[ssrms.name]
    index = locked_joint - 1
    arm = Locked6R(ssrms, index)
    assert arm.family == "6R-THREE_INNER_PARALLEL"
    rng = np.random.default_rng(20261213 + locked_joint)
    total_eaik = total_toolkit = 0
    worst = 0.0
    for _ in range(poses):
        q_true = ssrms.random_q(rng)
        target = ssrms.fk(q_true)
        frames = ssrms.joint_frames(q_true)
        axis = frames[1 if index == 0 else 5].rotation[:, 2]  # z2 or z6 (the D-H frames 2, 6)
        toolkit = _toolkit_set(ssrms, target, axis, index, q_true[index])
        solutions, exact = arm.solve(np.ascontiguousarray(target.homogeneous), q_true[index])
        eaik = [np.where(np.arange(7) == index, q_true[index], q) for q in solutions[exact]]
        # Each set contains the true configuration, and each is in the other.
        assert _matched([q_true], toolkit)[0] == 1
        assert _matched([q_true], eaik)[0] == 1
        hits_e, worst_e = _matched(eaik, toolkit)
        hits_t, worst_t = _matched(toolkit, eaik)
        assert hits_e == len(eaik), (q_true.tolist(), worst_e)
        assert hits_t == len(toolkit), (q_true.tolist(), worst_t)
        total_eaik += len(eaik)
        total_toolkit += len(toolkit)
        worst = max(worst, worst_e, worst_t)
    print(
        f"{ssrms.name}, q{locked_joint} locked: {poses} poses, {total_eaik} EAIK exact solutions, "
        f"{total_toolkit} closed-form solutions, worst gap {worst:.2e} rad"
    )
    assert total_eaik == total_toolkit >= 2 * poses
