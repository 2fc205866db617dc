"""Tests written for the mutants that survived (scripts/mutation.py, docs/testing.md).

Each test pins a number or a message a plausible one-line bug would change, computed here
from the documented rule, not from the code under test.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import load_ssrms
from ssrms_compare.errors import InvalidInputError, SolverError
from ssrms_compare.methods._guard import check_target, checked_result, run_solver
from ssrms_compare.methods.base import StepResult
from ssrms_compare.model.paper import THETA_INI

Q = np.array(THETA_INI)


@pytest.fixture(scope="module")
def robot():
    return load_ssrms()


# ----------------------------------------------------------------- methods/_guard.py
def test_guard_run_solver_names_third_party_failures():
    class OSQPException(Exception):  # noqa: N818 (the name osqp gives it)
        pass

    OSQPException.__module__ = "osqp"

    def fail(exc):
        def call():
            raise exc

        return call

    with pytest.raises(SolverError, match=r"^qp: the solver failed \(osqp.OSQPException: bad\)$"):
        run_solver("qp", fail(OSQPException("bad\nsecond line")))
    with pytest.raises(SolverError, match=r"^m: the solver failed \(OverflowError: big\)$"):
        run_solver("m", fail(OverflowError("  big  ")))
    with pytest.raises(SolverError, match=r"\(RuntimeError: \(no message\)\)$"):
        run_solver("m", fail(RuntimeError("   ")))
    for bug in (TypeError("t"), KeyError("k"), IndexError("i"), AssertionError("a")):
        with pytest.raises(type(bug)):
            run_solver("m", fail(bug))  # a programming error keeps its traceback
    with pytest.raises(InvalidInputError, match="^mine$"):
        run_solver("m", fail(InvalidInputError("mine")))
    assert run_solver("m", lambda: 42) == 42


def test_guard_check_target_refuses_non_rotations_and_far_targets(robot):
    good = robot.fk(Q)
    assert check_target("dls", robot, good) is None
    scaled = pin.SE3(good.rotation * (1.0 + 2e-6), good.translation)
    with pytest.raises(InvalidInputError, match=r"^dls: target rotation is not orthonormal"):
        check_target("dls", robot, scaled)
    nearly = pin.SE3(good.rotation * (1.0 + 5e-7), good.translation)  # within 1e-6: check_pose
    with pytest.raises(InvalidInputError, match="not orthonormal"):
        check_target("dls", robot, nearly)
    far = pin.SE3(good.rotation, np.array([1e9, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match=r"^jpi: .*times its reach"):
        check_target("jpi", robot, far)
    with pytest.raises(InvalidInputError, match="non-finite"):
        check_target("dls", robot, pin.SE3(good.rotation, np.array([np.nan, 0.0, 0.0])))


def test_guard_non_finite_or_misshapen_joints_return_the_previous_configuration(robot):
    target = robot.fk(Q)
    before = Q - 0.2
    non_finite = "the method returned non-finite joints"
    for q, reason in (
        (np.full(7, np.nan), non_finite),
        (np.r_[Q[:6], np.inf], non_finite),
        (Q[:6], "the method returned 6 joints for an arm of 7"),
    ):
        result = checked_result(robot, target, StepResult(q=q, found=True, extras={"a": 1}), before)
        assert not result.found
        np.testing.assert_array_equal(result.q, before)
        assert result.q is not before
        assert result.extras == {"a": 1, "reason": reason}


def test_guard_not_found_reason_says_how_far_and_keeps_a_given_reason(robot):
    q_off = Q + np.array([0.1, 0, 0, 0, 0, 0, 0])
    target = robot.fk(Q)
    reached = robot.fk(q_off)
    miss_m = float(np.linalg.norm(target.translation - reached.translation))
    miss_rad = float(np.linalg.norm(pin.log3(target.rotation @ reached.rotation.T)))
    result = checked_result(
        robot, target, StepResult(q=list(q_off), found=False, iterations=17), Q.copy()
    )
    assert isinstance(result.q, np.ndarray)
    np.testing.assert_array_equal(result.q, q_off)
    assert result.extras["reason"] == (
        f"not converged in 17 iterations: {miss_m:.3g} m and {miss_rad:.3g} rad from the target"
    )
    own = StepResult(q=q_off, found=False, extras={"reason": "my own"})
    kept_own = checked_result(robot, target, own, Q.copy())
    assert not kept_own.found and kept_own.extras == {"reason": "my own"}
    np.testing.assert_array_equal(kept_own.q, q_off)
    # a found result within every bound is returned as it is, its extras untouched
    fine = StepResult(q=Q.copy(), found=True, extras={"x": 2})
    kept = checked_result(robot, target, fine, Q - 0.1)
    assert kept.found and kept.extras == {"x": 2} and kept.iterations == 0
    np.testing.assert_array_equal(kept.q, Q)


def test_guard_found_at_the_limit_tolerance(robot):
    """Joints 1e-9 rad outside a limit are still within it; 1e-8 rad are not (the reason gives
    the excess)."""
    for excess, found in ((5e-10, True), (1e-8, False)):
        q = Q.copy()
        q[2] = robot.lower_rad[2] - excess
        result = checked_result(robot, robot.fk(q), StepResult(q=q, found=True), Q.copy())
        assert result.found is found
        if not found:
            assert result.extras["reason"] == f"joints outside their limits by {excess:.3g} rad"
    assert math.isclose(robot.lower_rad[2], -math.radians(270.0)) or robot.lower_rad[2] < 0


# ----------------------------------------------------------------- the convergence index (52)
def test_convergence_index_52_by_hand():
    """c_g = (F_g - F_last) / (F_0 - F_last) per step; rows in step order whatever the trace's
    order; a flat step (F_0 == F_last to 1e-12 relative) and a step with a missing or
    non-finite generation are undefined and counted."""
    from ssrms_compare.report.analysis import convergence_index, signed_extreme

    rows = [  # (step, generation, best fitness), shuffled
        (5, 2, 1.0), (2, 0, 4.0), (2, 2, 1.0), (2, 1, 2.5), (5, 0, 3.0), (5, 1, 1.5),
        (7, 0, 2.0), (7, 1, 2.0), (7, 2, 2.0 + 1e-13),  # flat: undefined
        (9, 0, 2.0), (9, 1, math.inf), (9, 2, 1.0),  # a non-finite generation: undefined
        (11, 0, 1e6), (11, 1, 1e6 - 4.0), (11, 2, 1e6 - 8.0),  # a large fitness
        (13, 0, 1e15), (13, 1, 1e15 - 4.0), (13, 2, 1e15 - 8.0),  # flat to 1e-12 relative
    ]  # fmt: skip
    step, generation, fitness = (np.array(c) for c in zip(*rows, strict=True))
    ci = convergence_index({"step": step, "generation": generation, "best_fitness": fitness})
    np.testing.assert_array_equal(ci.steps, [2, 5, 7, 9, 11, 13])
    np.testing.assert_allclose(ci.index[0], [1.0, 0.5, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ci.index[1], [1.0, 0.25, 0.0], rtol=0, atol=1e-15)
    assert np.all(np.isnan(ci.index[2])) and np.all(np.isnan(ci.index[3]))
    np.testing.assert_allclose(ci.index[4], [1.0, 0.5, 0.0], rtol=0, atol=1e-15)
    assert np.all(np.isnan(ci.index[5]))
    assert ci.undefined == 3
    # a step that lacks its last generation is padded with NaN and undefined
    short = convergence_index(
        {"step": [0, 0, 0, 1, 1], "generation": [0, 1, 2, 0, 1], "best_fitness": [3, 2, 1, 3, 2]}
    )
    np.testing.assert_allclose(short.index[0], [1.0, 0.5, 0.0])
    assert np.all(np.isnan(short.index[1])) and short.undefined == 1
    assert signed_extreme(np.array([0.5, -2.0, np.nan, 1.5, -np.inf])) == -2.0
    assert signed_extreme(np.array([0.5, 2.0, -1.0])) == 2.0
    assert math.isnan(signed_extreme(np.array([np.nan, np.inf])))


# ----------------------------------------------------------------- Table 2's assembly
def test_table2_rows_are_the_papers_print_beside_the_measured():
    """The paper's Table 2 (as printed, its text's figure for ref. [1]) with every measured
    value in its column, 4 significant digits; methods not run, not implemented, extra ones."""
    from ssrms_compare.report.table2 import TABLE2_HEADER, MeasuredMethod, table2

    measured = [
        MeasuredMethod("ik-han", "ik-han", 0.7315, 0.05912, 2.91749, 2.5, "o(n)", "$o(n)$"),
        MeasuredMethod("dls", "dls", 1.234567e-5, 2.5e-7, 0.0123456, 0.0111, "O(n)", "$O(n)$"),
        MeasuredMethod("jpi", "jpi (pinv)", 28.96, 1.0, 3.6001, 3.5, ""),
        MeasuredMethod("ik-clo", "ik-clo", 20.0, 2.0, 2.0, 2.0, "O(n^2)", "$O(n^2)$"),
        MeasuredMethod("qp", "qp (daqp)", 1.0, 1.0, 1.0, 1.0, ""),
    ]
    table = table2(measured, "dyn", notes=("mine",), measured_on="seed 0")
    assert table.name == "table2"
    assert (
        table.header == TABLE2_HEADER
        and len(table.header) == 12
        and table.header[-1] == "measured on"
    )
    assert table.title == (
        "Table 2 of the paper (computational performance), printed and measured on run dyn (seed 0)"
    )
    assert table.notes[0] == "mine" and len(table.notes) == 2
    text = [[cell.text for cell in row] for row in table.rows]
    ik_han, jpi, clo, clo_text, rbf, dls, qp = text
    # the paper's printed values (ik-han.txt, Table 2 and Section V-C-1)
    assert ik_han[:3] == [
        "IK-HAN (ik-han)", "own experiment: dynamic obstacles (V-B, Fig. 19)", "0.731"
    ]  # fmt: skip
    assert (ik_han[4], ik_han[6]) == ("0.059", "2.917")
    assert ik_han[3:9:2] == ["0.7315", "0.05912", "2.917"]  # 4 significant digits
    assert ik_han[8] == "2.5" and ik_han[9:] == ["o(n_H)", "o(n)", "seed 0"]
    assert (table.rows[0][9].latex, table.rows[0][10].latex) == ("$o(n_H)$", "$o(n)$")
    assert jpi[0] == "IK-JPI (jpi (pinv))"
    assert (jpi[2], jpi[6]) == ("29", "3.6") and jpi[3] == "28.96"
    # ik-clo implements ref. [1], not the printed row's [3]: that row is only quoted
    assert clo[0] == "IK-CLO" and (clo[2], clo[6]) == ("1", ">30")
    assert clo[3] == clo[5] == clo[7] == clo[8] == "not implemented"
    assert clo[10] == "" and table.rows[2][10].latex is None
    assert clo_text[0] == "IK-CLO of ref. [1], text of V-C-1 (ik-clo)"
    assert clo_text[2] == "25" and clo_text[6].startswith("75 %") and clo_text[3] == "20"
    assert clo_text[10] == "O(n^2)" and table.rows[3][10].latex == "$O(n^2)$"
    assert rbf[0] == "RBF-NN (rbf-nn)" and (rbf[2], rbf[6]) == ("3.41", ">100")
    assert rbf[3] == rbf[5] == rbf[7] == rbf[8] == "not run"
    assert rbf[10] == "" and table.rows[4][10].latex is None
    # the methods of the run that are not paper rows come last, in run order
    assert dls[:11] == [
        "dls",
        "",
        "",
        "1.235e-05",
        "",
        "2.500e-07",
        "",
        "0.01235",
        "0.0111",
        "",
        "O(n)",
    ]
    assert dls[11] == "seed 0" and clo[11] == "" and rbf[11] == ""  # not run: no "measured on"
    assert table.rows[5][10].latex == "$O(n)$"
    assert qp[0] == "qp (daqp)" and qp[3] == "1"
    assert table2([], None).title.endswith("printed and measured")


# ----------------------------------------------------------------- study/sweep_stats.py
def _write_steps(path, fitness):
    path.parent.mkdir(parents=True, exist_ok=True)
    cells = ["" if f is None else f for f in fitness]
    lines = ["step,extra_fitness"] + [f"{k},{cell}" for k, cell in enumerate(cells)]
    path.write_text("\n".join(lines) + "\n")


def test_fitness_mean_and_gap_to_the_grid_by_hand(tmp_path):
    from ssrms_compare.study.sweep_stats import fitness_columns

    _write_steps(tmp_path / "steps" / "ik-han-grid.csv", [1.0, 2.0, None, 4.0])
    _write_steps(tmp_path / "steps" / "ik-han.csv", [1.5, 2.0, 3.0, None])
    _write_steps(tmp_path / "steps" / "ik-locked.csv", [1.0, 2.0])  # another length: no gap
    (tmp_path / "steps" / "dls.csv").write_text("step,pos_err_m\n0,1e-9\n")
    columns = fitness_columns(tmp_path, ["ik-han", "ik-locked", "dls", "absent"])
    # mean over the finite steps; the gap over the steps where both found: (0.5 + 0) / 2
    assert columns["ik-han"] == {"fitness_mean": pytest.approx(6.5 / 3), "fitness_gap": 0.25}
    assert columns["ik-locked"] == {"fitness_mean": 1.5, "fitness_gap": None}
    assert columns["dls"] == columns["absent"] == {"fitness_mean": None, "fitness_gap": None}
    _write_steps(tmp_path / "nogrid" / "steps" / "ik-han.csv", [None, None])
    assert fitness_columns(tmp_path / "nogrid", ["ik-han"])["ik-han"]["fitness_mean"] is None


def test_seed_statistics_are_order_statistics_by_hand():
    """21 seeds: numpy's linear percentiles are exactly the 2nd, 11th and 20th smallest values;
    5 seeds: p5 = v0 + 0.2 (v1 - v0), p95 = v3 + 0.8 (v4 - v3)."""
    from ssrms_compare.study.sweep_stats import key_columns, seed_statistics, spread

    rng = np.random.default_rng(2)
    values = rng.permutation(np.arange(21.0) ** 2)
    rows = [
        {"point": "p0", "dt_s": "0.1", "seed": str(s), "method": "dls", "status": "done",
         "pos_err_max_mm": repr(float(v)), "rot_err_max_deg": ""}
        for s, v in enumerate(values)
    ]  # fmt: skip
    rows.append({**rows[0], "status": "failed", "pos_err_max_mm": "1e9"})
    five = [3.0, 1.0, 4.0, 1.5, 9.0]
    rows += [
        {"point": "p1", "dt_s": "0.5", "seed": str(s), "method": "qp", "status": "done",
         "pos_err_max_mm": repr(v), "rot_err_max_deg": "x"}
        for s, v in enumerate(five)
    ]  # fmt: skip
    assert key_columns(list(rows[0])) == ["point", "dt_s"]
    table = seed_statistics(rows, metrics=("pos_err_max_mm", "rot_err_max_deg"))
    assert [(r["point"], r["dt_s"], r["method"], r["n_seeds"]) for r in table] == [
        ("p0", "0.1", "dls", 21),
        ("p1", "0.5", "qp", 5),
    ]
    first, second = table
    assert (first["pos_err_max_mm_median"], first["pos_err_max_mm_p5"]) == (100.0, 1.0)
    assert first["pos_err_max_mm_p95"] == 361.0
    assert first["rot_err_max_deg_median"] is None and first["rot_err_max_deg_p95"] is None
    ordered = sorted(five)
    assert second["pos_err_max_mm_median"] == 3.0
    assert second["pos_err_max_mm_p5"] == pytest.approx(ordered[0] + 0.2 * (ordered[1] - 1.0))
    assert second["pos_err_max_mm_p95"] == pytest.approx(4.0 + 0.8 * (9.0 - 4.0))
    assert spread([None, math.nan, 2.0, math.inf]) == (2.0, 2.0, 2.0)
    assert spread([]) is None and seed_statistics([]) == []


def test_guard_returns_float_vectors_whatever_the_method_gave(robot):
    """A list, a (1, 7) row or integers: the result's q is a float (7,) array, found kept."""
    q_int = np.zeros(7, dtype=int)
    for given, expected in ((list(Q), Q), (Q.reshape(1, 7), Q), (q_int, np.zeros(7))):
        target = robot.fk(np.asarray(expected, dtype=float))
        result = checked_result(robot, target, StepResult(q=given, found=True), Q - 0.1)
        assert result.found, result.extras
        assert isinstance(result.q, np.ndarray) and result.q.dtype == np.float64
        assert result.q.shape == (7,)
        np.testing.assert_array_equal(result.q, expected)
    # outside the limits: not found, and the configuration is the method's
    q = Q.copy()
    q[0] = robot.upper_rad[0] + 1e-3
    result = checked_result(robot, robot.fk(q), StepResult(q=q, found=True), Q.copy())
    assert not result.found
    np.testing.assert_array_equal(result.q, q)


# ----------------------------------------------------------------- experiment/metrics.py
def test_step_meter_columns_by_hand(robot):
    """Errors by the hand D-H chain and scipy, manipulability from a finite-difference
    Jacobian, limit margins, jumps (chained and from the seed), e_o, clearance by hand."""
    from independent_fk import ssrms_tool_pose
    from scipy.spatial.transform import Rotation

    from ssrms_compare.experiment.metrics import StepMeter
    from ssrms_compare.model.collision import SphereObstacle

    rng = np.random.default_rng(4)
    qs = Q + rng.normal(0.0, 0.3, (4, 7))
    targets = [robot.fk(Q + rng.normal(0.0, 0.05, 7)) for _ in range(4)]
    obstacle = SphereObstacle((-0.714, 0.129, -1.725), 0.1, "s1")
    meter = StepMeter(robot, [obstacle])
    q_before = Q - 0.05
    columns = meter.measure(targets, qs, q_before)
    seeded = meter.measure(targets, qs, q_before, chained=False)
    lower, upper = robot.lower_rad, robot.upper_rad
    for k, (q, target) in enumerate(zip(qs, targets, strict=True)):
        tool = ssrms_tool_pose(q)
        np.testing.assert_allclose(
            columns["pos_err_xyz_m"][k], target.translation - tool[:3, 3], atol=1e-12
        )
        assert columns["pos_err_m"][k] == pytest.approx(
            np.linalg.norm(target.translation - tool[:3, 3])
        )
        angle = Rotation.from_matrix(target.rotation @ tool[:3, :3].T).magnitude()
        assert columns["rot_err_rad"][k] == pytest.approx(angle, abs=1e-9)
        J = np.zeros((6, 7))
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = 1e-6
            Tp, Tm = ssrms_tool_pose(q + dq), ssrms_tool_pose(q - dq)
            J[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / 2e-6
            J[3:, j] = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / 2e-6
        assert columns["manipulability"][k] == pytest.approx(
            math.sqrt(np.linalg.det(J @ J.T)), rel=1e-6
        )
        assert columns["limit_margin_rad"][k] == pytest.approx(
            min(np.min(q - lower), np.min(upper - q))
        )
        previous = q_before if k == 0 else qs[k - 1]
        assert columns["joint_jump_rad"][k] == pytest.approx(np.linalg.norm(q - previous))
        assert seeded["joint_jump_rad"][k] == pytest.approx(np.linalg.norm(q - q_before))
        np.testing.assert_allclose(columns["eo"][k], robot.elbow_orientation(q), atol=1e-12)
        assert columns["min_clearance_m"][k] == pytest.approx(
            meter.clearance(q).min_distance_m, abs=1e-12
        )
    assert np.all(np.isnan(StepMeter(robot).measure(targets, qs, q_before)["min_clearance_m"]))


def test_summary_row_by_hand():
    from ssrms_compare.experiment.metrics import summarize

    columns = {
        "pos_err_m": np.array([1e-3, 3e-3, 2e-3, 0.0]),
        "rot_err_rad": np.array([0.0, 0.01, math.pi / 180, 0.02]),
        "step_time_s": np.array([1e-6, 3e-6, 2e-6, 10e-6]),
        "min_clearance_m": np.array([0.2, -0.01, 0.0, np.nan]),
        "joint_jump_rad": np.array([0.1, 0.4, 0.2, 0.3]),
        "manipulability": np.array([2.0, 1.5, 3.0, 2.5]),
        "limit_margin_rad": np.array([0.5, 0.2, -0.1, 0.3]),
        "found": np.array([True, True, False, True]),
        "iterations": np.array([3, 5, 4, 10]),
        "extra_branch_switch": np.array([0.0, 1.0, np.nan, 1.0]),
    }
    row = summarize("m", columns, solve_tolerances=(2.5e-3, 0.015))
    expected = {
        "method": "m", "n_steps": 4, "found_rate": 0.75,
        "pos_err_max_mm": 3.0, "pos_err_mean_mm": 1.5,
        "pos_err_rms_mm": math.sqrt((1 + 9 + 4) / 4),
        "rot_err_max_deg": math.degrees(0.02),
        "rot_err_mean_deg": math.degrees(0.03 + math.pi / 180) / 4,
        "step_time_median_us": 2.5, "step_time_p95_us": 3.0 + 0.85 * 7.0, "step_time_max_us": 10.0,
        "collisions": 2, "min_clearance_m": -0.01, "max_joint_jump_rad": 0.4,
        "manipulability_min": 1.5, "limit_margin_min_rad": -0.1, "branch_switches": 2,
        # success: within 2.5 mm, 0.015 rad and the limits: step 0 only (1 fails on the
        # position, 2 on the limits, 3 on the rotation)
        "success_rate": 0.25, "iterations_median": 4.5,
    }  # fmt: skip
    assert row.keys() == expected.keys()
    assert row.pop("method") == expected.pop("method")
    for key, value in expected.items():
        assert row[key] == pytest.approx(value, rel=1e-12), key
    tracking = summarize("m", {**columns, "min_clearance_m": np.full(4, np.nan)})
    assert tracking["collisions"] == 0 and tracking["min_clearance_m"] is None
    assert "success_rate" not in tracking


# ----------------------------------------------------------------- experiment/trajectories.py
def test_normal_orientation_by_hand_and_its_refusals():
    from ssrms_compare.experiment.trajectories import normal_orientation

    e_b = np.array([0.0, 1.0, 0.0])
    n = np.array([-0.0995, 0.0, -0.9950])
    unit = n / np.linalg.norm(n)
    x = np.cross(e_b, unit) / np.linalg.norm(np.cross(e_b, unit))
    expected = np.column_stack([x, np.cross(unit, x), unit])
    for given, base in ((n, e_b), (3.0 * n, [0, 1, 0]), ([0, 0, -2], [0, 2, 0])):
        rotation = normal_orientation(list(given), base)
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-15)
        assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(rotation[:, 2], np.asarray(given) / np.linalg.norm(given))
    np.testing.assert_allclose(normal_orientation(n, e_b), expected, atol=1e-15)
    np.testing.assert_allclose(
        normal_orientation([0, 0, -2], [0, 1, 0]), [[-1, 0, 0], [0, 1, 0], [0, 0, -1]], atol=1e-15
    )
    for bad in ([0, 0, 0], [1, 0], [np.nan, 0, 1], [np.inf, 0, 0]):
        with pytest.raises(InvalidInputError, match=r"^normal must be 3 finite numbers, not all"):
            normal_orientation(bad, e_b)
    with pytest.raises(InvalidInputError, match=r"is parallel to the base axis \[0.0, 1.0, 0.0\]"):
        normal_orientation([0, -3, 0], e_b)
    nearly = normal_orientation([1e-8, 1, 0], e_b)  # |e_b x n| = 1e-8: still a rotation
    np.testing.assert_allclose(nearly[:, 0], [0, 0, -1], atol=1e-12)


def test_circle_start_keeps_or_sets_the_orientation_and_dt_is_checked():
    from ssrms_compare.experiment.trajectories import CircleSegment, HoldSegment, sample_trajectory

    turned = pin.exp3(np.array([0.0, 0.0, 0.5]))
    keep = CircleSegment(10.0, (1.0, 0.0, 0.0), (0.2, 0.0, 0.0), (0.0, 0.2, 0.0), 0.1)
    fixed = CircleSegment(10.0, (1.0, 0.0, 0.0), (0.2, 0.0, 0.0), (0.0, 0.2, 0.0), 0.1, turned)
    np.testing.assert_array_equal(keep.start_pose(np.eye(3)).rotation, np.eye(3))
    np.testing.assert_array_equal(fixed.start_pose(np.eye(3)).rotation, turned)
    np.testing.assert_allclose(fixed.start_pose(np.eye(3)).translation, [1.2, 0.0, 0.0])
    start = pin.SE3.Identity()
    for dt in (0.0, -0.1, math.nan, math.inf):
        with pytest.raises(
            InvalidInputError, match=r"^trajectory: dt_s must be a finite number > 0 \[s\]"
        ):
            sample_trajectory([HoldSegment(1.0)], start, dt)
    with pytest.raises(InvalidInputError, match=r"^trajectory: no segment"):
        sample_trajectory([], start, 0.1)
    waypoints = sample_trajectory([HoldSegment(1.0)], start, 0.25)
    assert len(waypoints.poses) == 4
    stack = waypoints.homogeneous()
    assert stack.shape == (4, 4, 4) and len(waypoints) == 4
    np.testing.assert_array_equal(stack[2], np.eye(4))


def test_line_circle_hold_waypoints_by_hand(robot):
    """hold to 1 s, a line without 'to' to 3 s (it ends where the circle starts), a circle to
    5 s, a hold to 6 s, every 0.5 s: each waypoint from the segment formulas written here."""
    from ssrms_compare.experiment.trajectories import (
        CircleSegment,
        HoldSegment,
        LineSegment,
        interpolate_pose,
        random_configurations,
        sample_trajectory,
    )

    start = pin.SE3(np.eye(3), np.array([0.5, 0.0, 0.0]))
    c, a, b, w = np.array([1.0, 0.0, 0.0]), np.array([0.2, 0.0, 0.0]), np.array([0, 0.2, 0]), 0.7
    turned = pin.exp3(np.array([0.0, 0.0, 0.4]))
    circle = CircleSegment(5.0, tuple(c), tuple(a), tuple(b), w, turned)
    segments = [HoldSegment(1.0), LineSegment(3.0), circle, HoldSegment(6.0)]
    waypoints = sample_trajectory(segments, start, 0.5)
    assert len(waypoints) == 12
    np.testing.assert_allclose(waypoints.times_s, 0.5 * np.arange(1, 13))
    np.testing.assert_array_equal(waypoints.segment_index, [0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3])
    assert waypoints.segment_index.dtype.kind == "i"
    circle_start = c + a
    end_of_circle = c + a * math.cos(2 * w) + b * math.sin(2 * w)
    for t, pose in zip(waypoints.times_s, waypoints.poses, strict=True):
        if t <= 1.0:
            expected_p, expected_angle = start.translation, 0.0
        elif t <= 3.0:
            s = (t - 1.0) / 2.0
            expected_p, expected_angle = (1 - s) * start.translation + s * circle_start, 0.4 * s
        elif t <= 5.0:
            tau = t - 3.0
            expected_p = c + a * math.cos(w * tau) + b * math.sin(w * tau)
            expected_angle = 0.4
        else:
            expected_p, expected_angle = end_of_circle, 0.4
        np.testing.assert_allclose(pose.translation, expected_p, atol=1e-12, err_msg=str(t))
        angle = np.linalg.norm(pin.log3(pose.rotation))
        assert angle == pytest.approx(expected_angle, abs=1e-12), t
    # one waypoint is allowed; a duration off the grid, an end not after the last, not a
    # segment, a circle away from where the arm is, a line without 'to' before no circle
    assert len(sample_trajectory([HoldSegment(1.0)], start, 1.0)) == 1
    with pytest.raises(InvalidInputError, match=r"^t: the last end_s \(1.0 s\) must be a multiple"):
        sample_trajectory([HoldSegment(1.0)], start, 0.3, "t")
    with pytest.raises(InvalidInputError, match=r"segments\[1\].end_s must be > 1.0 \[s\]"):
        sample_trajectory([HoldSegment(1.0), HoldSegment(1.0)], start, 0.5)
    with pytest.raises(InvalidInputError, match=r"^t: segments\[0\] is not a segment: namesp"):
        sample_trajectory([SimpleNamespace(end_s=1.0)], start, 0.5, "t")
    moved = pin.SE3(np.eye(3), circle_start + np.array([0.0, 0.0, 1e-3]))
    with pytest.raises(InvalidInputError, match=r"segments\[0\] \(circle\) starts 0.001 m and 0.4"):
        sample_trajectory([circle], moved, 0.5)
    rotated = pin.SE3(np.eye(3), circle_start)  # the right place, the wrong orientation
    with pytest.raises(InvalidInputError, match=r"\(circle\) starts 0 m and 0.4 rad"):
        sample_trajectory([circle], rotated, 0.5)
    keep = CircleSegment(5.0, tuple(c), tuple(a), tuple(b), w)
    kept = sample_trajectory([LineSegment(1.0), keep], pin.SE3(turned, start.translation), 1.0)
    np.testing.assert_allclose(kept.poses[-1].rotation, turned, atol=1e-15)
    with pytest.raises(InvalidInputError, match=r"segments\[0\] \(line\) has no 'to'"):
        sample_trajectory([LineSegment(1.0), HoldSegment(2.0)], start, 0.5)
    with pytest.raises(InvalidInputError, match=r"segments\[0\] \(line\) has no 'to'"):
        sample_trajectory([LineSegment(1.0)], start, 0.5)
    # slerp clamps the fraction to [0, 1]
    end = pin.SE3(turned, np.array([1.0, 1.0, 1.0]))
    beyond = interpolate_pose(start, end, 1.7)
    np.testing.assert_allclose(beyond.homogeneous, end.homogeneous, atol=1e-15)
    before = interpolate_pose(start, end, -0.5)
    np.testing.assert_allclose(before.homogeneous, start.homogeneous, atol=1e-15)
    # random configurations: within the shrunk limits; refusals
    rng = np.random.default_rng(0)
    qs = random_configurations(robot, 1, rng, margin_rad=0.1)
    assert qs.shape == (1, 7)
    assert np.all(qs >= robot.lower_rad + 0.1) and np.all(qs <= robot.upper_rad - 0.1)
    with pytest.raises(InvalidInputError, match=r"^count must be >= 1, got 0$"):
        random_configurations(robot, 0, rng)
    half = float(np.min(robot.upper_rad - robot.lower_rad)) / 2
    with pytest.raises(InvalidInputError, match=r"leaves no range within the limits"):
        random_configurations(robot, 3, rng, margin_rad=half)


# ----------------------------------------------------------------- model/collision.py
def test_clearance_pairs_name_their_link_joint_and_obstacle(robot):
    from ssrms_compare.model.collision import (
        Clearance,
        ClearanceQuery,
        SphereObstacle,
        capsule_sphere_distance,
    )

    ob = SphereObstacle([1, 2, 3], 0, "far")  # a list of integers, radius 0
    assert ob.center_m == (1.0, 2.0, 3.0) and isinstance(ob.center_m[0], float)
    assert isinstance(ob.radius_m, float) and ob.radius_m == 0.0
    np.testing.assert_array_equal(ob.center, [1.0, 2.0, 3.0])
    with pytest.raises(InvalidInputError, match=r"^obstacle 'b': radius must be finite and >= 0"):
        SphereObstacle((0, 0, 0), math.inf, "b")
    with pytest.raises(
        InvalidInputError, match=r"^obstacle names must be unique, got \['a', 'a'\]"
    ):
        ClearanceQuery(robot, [SphereObstacle((0, 0, 0), 0.1, "a")] * 2)
    geoms = robot.collision_model.ngeoms
    near = SphereObstacle((-1.2297, 0.1267, -1.205), 0.05, "near")
    query = ClearanceQuery(robot, [near, SphereObstacle((5.0, 5.0, 5.0), 0.2, "far")])
    assert robot.collision_model.ngeoms == geoms  # the robot's model is not changed
    assert len(query.geometry_model.collisionPairs) == 2 * geoms  # link-obstacle pairs only
    clearance = query(Q)
    assert isinstance(clearance, Clearance) and len(clearance.pairs) == 2 * geoms
    names = [g.name for g in robot.collision_model.geometryObjects]
    joints = [g.parentJoint for g in robot.collision_model.geometryObjects]
    assert [p.link for p in clearance.pairs[::2]] == names
    assert [p.joint_id for p in clearance.pairs[::2]] == joints
    assert {p.obstacle for p in clearance.pairs} == {"near", "far"}
    closest = clearance.closest
    assert (
        closest.distance_m == clearance.min_distance_m == min(p.distance_m for p in clearance.pairs)
    )
    assert closest.obstacle == "near"
    for pair in clearance.pairs:
        centre = near.center if pair.obstacle == "near" else np.array([5.0, 5.0, 5.0])
        radius = 0.05 if pair.obstacle == "near" else 0.2
        assert np.linalg.norm(pair.point_on_obstacle_m - centre) == pytest.approx(radius, abs=1e-9)
        assert np.linalg.norm(pair.normal) == pytest.approx(1.0, abs=1e-9)
    empty = ClearanceQuery(robot, [])(Q)
    assert empty.min_distance_m == math.inf and empty.pairs == () and empty.closest is None
    assert capsule_sphere_distance([0, 0, 0], [1, 0, 0], 0.1, [0.5, 1.0, 0], 0.2) == pytest.approx(
        0.7
    )


def test_convergence_index_reads_csv_text_in_numeric_order_and_small_spans():
    """Columns read from a CSV as text: steps and generations in numeric order (10 after 9,
    not after 1); a span of 1.5e-12 at |F_0| < 1 is defined (the tolerance is 1e-12 there)."""
    from ssrms_compare.report.analysis import convergence_index

    generations = 12
    steps = [3, 10, 2]
    rows = [(s, g, 1.0 + s - g / (generations - 1)) for s in steps for g in range(generations)]
    rows += [(20, g, 0.5 - 1.5e-12 * g / (generations - 1)) for g in range(generations)]
    step, generation, fitness = zip(*rows, strict=True)
    trace = {
        "step": [str(s) for s in step],
        "generation": [str(g) for g in generation],
        "best_fitness": [repr(f) for f in fitness],
    }
    ci = convergence_index(trace)
    np.testing.assert_array_equal(ci.steps, [2, 3, 10, 20])
    expected = 1.0 - np.arange(generations) / (generations - 1)
    for row in ci.index[:3]:
        np.testing.assert_allclose(row, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ci.index[3], expected, rtol=0, atol=1e-3)
    assert ci.undefined == 0


def test_seed_statistics_of_rows_without_status_and_single_seeds():
    from ssrms_compare.study.sweep_stats import seed_statistics

    rows = [{"point": "p", "seed": "0", "method": "dls", "pos_err_max_mm": "2.0"}]
    (only,) = seed_statistics(rows, metrics=("pos_err_max_mm",))
    assert only == {
        "point": "p", "method": "dls", "n_seeds": 1,
        "pos_err_max_mm_median": 2.0, "pos_err_max_mm_p5": 2.0, "pos_err_max_mm_p95": 2.0,
    }  # fmt: skip
    rows.append({"point": "q", "seed": "0", "method": "dls", "pos_err_max_mm": "3.0"})
    rows.append({"point": "p", "seed": "1", "method": "dls", "pos_err_max_mm": "4.0"})
    table = seed_statistics(rows, metrics=("pos_err_max_mm",))
    assert [(r["point"], r["n_seeds"], r["pos_err_max_mm_median"]) for r in table] == [
        ("p", 2, 3.0),
        ("q", 1, 3.0),
    ]


def test_metrics_edges_home_configuration_panda_nan_and_exact_tolerances(robot):
    from ssrms_compare import load_panda
    from ssrms_compare.experiment.metrics import StepMeter, solve_success, summarize

    meter = StepMeter(robot)
    home = meter.measure([robot.fk(np.zeros(7))], [[0, 0, 0, 0, 0, 0, 0]], [0, 0, 0, 0, 0, 0, 1])
    assert home["manipulability"][0] < 1e-9  # singular at home (rank 3): sqrt(det) = 0, not 1
    assert home["pos_err_m"][0] < 1e-12 and home["joint_jump_rad"][0] == 1.0
    panda = load_panda()
    q = np.zeros(7)
    assert np.all(np.isnan(StepMeter(panda).measure([panda.fk(q)], q[None, :], q)["eo"]))
    exact = {
        "pos_err_m": np.array([1e-6, 1e-6]),
        "rot_err_rad": np.array([2e-6, 2e-6 + 1e-12]),
        "limit_margin_rad": np.array([0.0, 0.0]),
    }
    np.testing.assert_array_equal(solve_success(exact, (1e-6, 2e-6)), [True, False])
    columns = {
        "pos_err_m": np.array([1e-3]),
        "rot_err_rad": np.array([0.0]),
        "step_time_s": np.array([1e-6]),
        "min_clearance_m": np.array([np.nan]),
        "joint_jump_rad": np.array([0.1]),
        "manipulability": np.array([np.nan]),
        "limit_margin_rad": np.array([0.5]),
        "found": np.array([True]),
    }
    row = summarize("m", columns)
    assert row["manipulability_min"] is None  # NaN becomes an empty cell
    assert row["pos_err_max_mm"] == 1.0 and row["branch_switches"] is None


# ----------------------------------------------------------------- ik_han/tasks.py
def test_x2_sums_eq_47_over_the_obstacles():
    """X2 over three obstacles, by hand: 1/(d - xi_0)^2 - 1/xi^2 inside the safety distance,
    0 outside, inf at contact."""
    from ssrms_compare.ik_han.tasks import x2_obstacles

    xi0, xi = 0.11325, 0.05
    d = np.array([0.14, 0.15, 0.5])
    expected = sum(1.0 / (v - xi0) ** 2 - 1.0 / xi**2 for v in d[:2])
    assert x2_obstacles(d, xi0, xi) == pytest.approx(expected, rel=1e-12)
    assert x2_obstacles(d[::-1].copy(), xi0, xi) == pytest.approx(expected, rel=1e-12)
    assert x2_obstacles(np.array([0.5, 0.11]), xi0, xi) == math.inf
    assert x2_obstacles(np.array([0.5, xi0 + xi]), xi0, xi) == 0.0
