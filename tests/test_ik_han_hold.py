"""The hold rule of ik-han (option hold_still): a held target moves the arm only if better."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ssrms_compare import load_ssrms, make_method
from ssrms_compare.model.paper import THETA_INI

ROBOT = load_ssrms()
Q0 = np.array(THETA_INI)
WEIGHTS = (0.09, 0.89, 0.01, 0.009)


def _run(hold: bool, targets) -> list:
    ik = make_method(
        "ik-han", ROBOT, tasks=["X1", "X3", "X4"], particles=5, iterations=9, seed=3,
        hold_still=hold,
    )  # fmt: skip
    ik.reset(Q0)
    return [ik.step(target, 0.1) for target in targets]


def test_a_held_target_moves_the_arm_only_on_a_better_fitness():
    held = [ROBOT.fk(Q0)] * 30
    free = _run(False, held)
    kept = _run(True, held)
    # Without the rule the PSO moves the arm in every step (its best particle is never delta=0).
    moves = [np.abs(a.q - b.q).max() for a, b in zip(free[1:], free[:-1], strict=True)]
    assert min(moves) > 1e-6
    # With it: every step either keeps q_prev exactly or lowers the fitness of staying put.
    previous_q, previous = Q0, None
    for result in kept:
        stay = (
            WEIGHTS[2] * previous.extras["X3"] + WEIGHTS[3] * previous.extras["X4"]
            if previous is not None
            else None
        )
        if result.extras["held"]:
            np.testing.assert_allclose(result.q, previous_q, atol=1e-12)
        elif stay is not None:
            assert result.extras["fitness"] < stay
        previous_q, previous = result.q, result
    assert sum(r.extras["held"] for r in kept) >= 10  # measured 16 of 30 (q0 is not optimal)
    travel_free = sum(moves)
    travel_kept = sum(np.abs(a.q - b.q).max() for a, b in zip(kept[1:], kept[:-1], strict=True))
    assert travel_kept < 0.5 * travel_free


def test_the_rule_changes_nothing_while_the_target_moves():
    start = ROBOT.fk(Q0)
    targets = [
        pin.SE3(start.rotation, start.translation + np.array([0.0, 0.0, -0.004 * k]))
        for k in range(1, 20)
    ]
    for a, b in zip(_run(False, targets), _run(True, targets), strict=True):
        np.testing.assert_array_equal(a.q, b.q)
        assert not b.extras["held"]
