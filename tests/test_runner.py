"""The runner: one measurement for every method, the run directory, reproducibility, failures.

Numbers in the run directory are checked against independent computations: forward kinematics
and frame 4 by the modified D-H chain of Table 1 (not Pinocchio), the manipulability from a
finite-difference Jacobian, the rotation angle from scipy, clearances from the closed-form
capsule-sphere distance.
"""

from __future__ import annotations

import concurrent.futures
import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from ssrms_compare import (
    ClearanceQuery,
    ConfigError,
    InvalidInputError,
    MethodNotApplicableError,
    SolverNotInstalledError,
    StepResult,
    UnknownMethodError,
    pose_from_paper,
)
from ssrms_compare.experiment import load_config, plan_experiment, run_experiment
from ssrms_compare.experiment.schema import StartConfig
from ssrms_compare.methods import base as method_module
from ssrms_compare.model.collision import capsule_sphere_distance
from ssrms_compare.model.dh import BASE_ROTATION, SSRMS_DH, dh_transform, ssrms_capsules
from ssrms_compare.model.paper import THETA_INI, X_INI
from ssrms_compare.rundir.format import SUMMARY_COLUMNS, steps_columns

REPO = Path(__file__).resolve().parents[1]
EXPERIMENTS = REPO / "ssrms_compare" / "experiments"
SMOKE = EXPERIMENTS / "smoke.toml"
LIMIT = math.radians(270.0)


# ---------------------------------------------------------------------- helpers
def dh_frames(q):
    """Frames 1..7 of Table 1 by the modified D-H chain (independent of the URDF), in the world."""
    T = np.eye(4)
    T[:3, :3] = BASE_ROTATION  # the paper frame: world = W frame 0
    frames = []
    for row, qi in zip(SSRMS_DH, q, strict=True):
        T = T @ dh_transform(row, qi)
        frames.append(T.copy())
    return frames


def read_rows(path):
    with open(path, newline="") as stream:
        reader = csv.DictReader(stream)
        return reader.fieldnames, list(reader)


def floats(rows, key):
    return np.array([float(r[key]) if r[key] != "" else np.nan for r in rows])


def quick_config(tmp_path, text_edits=(), name="quick.toml"):
    text = SMOKE.read_text()
    for old, new in text_edits:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


@dataclass(frozen=True)
class RecorderOptions:
    collision_distance_m: float = 1.0
    safety_margin_m: float = 1.0
    seed: int = 99
    fail_at_step: int = -1


CALLS: list[tuple] = []


class Recorder(method_module.IKMethod):
    """A test method: records its calls, moves a little each step, returns every kind of extra."""

    name: ClassVar[str] = "recorder"
    description: ClassVar[str] = "test method"
    Options: ClassVar[type] = RecorderOptions
    # Declared traces go to traces/: the first to recorder.csv, a second to recorder.<key>.csv;
    # "vector", an array it does not declare, is written nowhere.
    TRACE_EXTRAS: ClassVar[tuple[str, ...]] = ("history", "residuals")

    def prepare(self, waypoints, q0):
        CALLS.append(("prepare", len(waypoints), np.array(q0)))
        return {"trained_on": len(waypoints), "array": np.arange(2)}

    def _reset(self, q0):
        CALLS.append(("reset", np.array(q0)))
        self._k = 0

    def _step(self, target, dt, q_prev):
        k = self._k
        self._k += 1
        if k == self.options.fail_at_step:
            raise KeyboardInterrupt
        extras = {
            "history": np.linspace(1.0, 0.1, 4) + k,
            "residuals": [10.0 * k] if k < 2 else [],
            "branch_switch": k % 10 == 3,
            "azimuth_rad": 0.5 * k,
            "reason": "text is not a column",
            "vector": np.zeros(3),
        }
        if k % 2:
            extras["only_odd"] = k
        return StepResult(q=q_prev + 1e-3, found=k % 4 != 0, iterations=k, extras=extras)

    def _solve(self, target, q_seed):
        return StepResult(q=q_seed.copy(), found=False)


@pytest.fixture()
def recorder(monkeypatch):
    CALLS.clear()
    monkeypatch.setitem(method_module._REGISTRY, "recorder", Recorder)
    return Recorder


# ---------------------------------------------------------------------- the run directory
def test_run_directory_follows_the_contract(tmp_path):
    run = run_experiment(SMOKE, tmp_path / "run", methods=["dls"])
    assert sorted(p.name for p in run.iterdir()) == [
        "manifest.json",
        "steps",
        "summary.csv",
        "waypoints.csv",
    ]
    assert not list(tmp_path.glob(".*"))  # no staging or temporary file left
    manifest = json.loads((run / "manifest.json").read_text())
    keys = "format experiment mode robot config config_path seed methods method_options dt_s q0"
    keys += " obstacles safety machine versions git_commit started_utc wall_time_s"
    for key in keys.split(" "):
        assert key in manifest, key
    assert manifest["format"] == 1 and manifest["experiment"] == "smoke"
    assert set(manifest["files"]) == {"summary.csv", "waypoints.csv", "steps/dls.csv"}
    assert manifest["methods"] == ["dls"] and manifest["mode"] == "track"
    assert manifest["method_options"]["dls"]["step_iterations"] == 10
    assert manifest["obstacles"] == [
        {"name": "s1", "center_m": [-0.714, 0.129, -1.725], "radius_m": 0.1}
    ]
    assert manifest["machine"]["cores"] >= 1 and "pinocchio" in manifest["versions"]

    header, _ = read_rows(run / "summary.csv")
    assert header == list(SUMMARY_COLUMNS)
    header, steps = read_rows(run / "steps" / "dls.csv")
    assert header == steps_columns(7, ["error_norm"])
    header, waypoints = read_rows(run / "waypoints.csv")
    assert header == ["step", "t", "x", "y", "z", "qw", "qx", "qy", "qz"]
    assert len(steps) == len(waypoints) == 50
    # The waypoints are the config's: line x_ini -> x_t in 3.5 s, then x_t; the sign of the
    # quaternion is the one written in the config.
    x_ini = np.array(X_INI)
    x_t = np.array([0.625, 0.255, -3.422, 0.0, 0.5299, -0.848, 0.0])
    for k in (0, 20, 34, 49):
        s = min((k + 1) * 0.1 / 3.5, 1.0)
        row = waypoints[k]
        np.testing.assert_allclose(
            [float(row[c]) for c in "xyz"], x_ini[:3] + s * (x_t[:3] - x_ini[:3]), atol=1e-12
        )
        assert float(row["qx"]) > 0.52 and float(row["qy"]) < -0.84
    np.testing.assert_allclose(floats(waypoints, "t"), 0.1 * np.arange(1, 51), atol=1e-12)


def test_step_columns_are_the_one_measurement(tmp_path, ssrms):
    """Every per-step number against an independent computation."""
    run = run_experiment(SMOKE, tmp_path / "run", methods=["dls"])
    _, steps = read_rows(run / "steps" / "dls.csv")
    _, waypoints = read_rows(run / "waypoints.csv")
    config = load_config(SMOKE)
    obstacle = config.obstacles[0]
    q_prev = np.array(config.start.q0)
    for k in range(0, 50, 7):
        row = steps[k]
        q = np.array([float(row[f"q{i}"]) for i in range(1, 8)])
        wp = waypoints[k]
        p_d = np.array([float(wp[c]) for c in "xyz"])
        R_d = Rotation.from_quat([float(wp[c]) for c in ("qx", "qy", "qz", "qw")])
        frames = dh_frames(q)
        tool = frames[6]
        err = [float(row[f"pos_err_{c}_m"]) for c in "xyz"]
        np.testing.assert_allclose(err, p_d - tool[:3, 3], atol=1e-12)
        assert float(row["pos_err_m"]) == pytest.approx(np.linalg.norm(err), abs=1e-15)
        angle = (R_d * Rotation.from_matrix(tool[:3, :3]).inv()).magnitude()
        # dls tracks to 1e-11 rad: compare at the rounding of the two FKs, not at 1e-9
        assert float(row["rot_err_rad"]) == pytest.approx(angle, rel=1e-6, abs=1e-14)
        np.testing.assert_allclose([float(row[f"eo_{c}"]) for c in "xyz"], frames[3][:3, 2])
        # Manipulability from a central-difference Jacobian of the D-H chain.
        J = np.zeros((6, 7))
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = 1e-6
            Tp, Tm = dh_frames(q + dq)[6], dh_frames(q - dq)[6]
            J[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / 2e-6
            J[3:, j] = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / 2e-6
        manip = math.sqrt(np.linalg.det(J @ J.T))
        assert float(row["manipulability"]) == pytest.approx(manip, rel=1e-6)
        margin = np.min(np.minimum(q + LIMIT, LIMIT - q))
        assert float(row["limit_margin_rad"]) == pytest.approx(margin, abs=1e-12)
        if k > 0:
            q_prev = np.array([float(steps[k - 1][f"q{i}"]) for i in range(1, 8)])
        assert float(row["joint_jump_rad"]) == pytest.approx(np.linalg.norm(q - q_prev), abs=1e-12)
        # Clearance: closed-form capsule-sphere distances on the D-H frames.
        distances = []
        for cap in ssrms_capsules():
            T = np.eye(4) if cap.frame_index == 0 else frames[cap.frame_index - 1]
            start = T[:3, :3] @ np.array(cap.start_m) + T[:3, 3]
            end = T[:3, :3] @ np.array(cap.end_m) + T[:3, 3]
            distances.append(
                capsule_sphere_distance(
                    start, end, cap.radius_m, obstacle.center, obstacle.radius_m
                )
            )
        measured = float(row["min_clearance_m"])
        if min(distances) > 0:
            assert measured == pytest.approx(min(distances), abs=1e-9)
        else:
            assert measured <= 0
        assert row["found"] in ("0", "1") and int(row["iterations"]) >= 0
        assert float(row["step_time_s"]) > 0


def test_summary_is_computed_from_the_steps(tmp_path):
    run = run_experiment(SMOKE, tmp_path / "run", methods=["dls"])
    _, (summary,) = read_rows(run / "summary.csv")
    _, steps = read_rows(run / "steps" / "dls.csv")
    pos_mm = floats(steps, "pos_err_m") * 1e3
    times_us = floats(steps, "step_time_s") * 1e6
    clearance = floats(steps, "min_clearance_m")
    expected = {
        "n_steps": 50,
        "found_rate": np.mean(floats(steps, "found")),
        "pos_err_max_mm": pos_mm.max(),
        "pos_err_mean_mm": pos_mm.mean(),
        "pos_err_rms_mm": math.sqrt(np.mean(pos_mm**2)),
        "rot_err_max_deg": math.degrees(floats(steps, "rot_err_rad").max()),
        "rot_err_mean_deg": math.degrees(floats(steps, "rot_err_rad").mean()),
        "step_time_median_us": np.median(times_us),
        "step_time_p95_us": np.percentile(times_us, 95),
        "step_time_max_us": times_us.max(),
        "collisions": int(np.sum(clearance <= 0)),
        "min_clearance_m": clearance.min(),
        "max_joint_jump_rad": floats(steps, "joint_jump_rad").max(),
        "manipulability_min": floats(steps, "manipulability").min(),
        "limit_margin_min_rad": floats(steps, "limit_margin_rad").min(),
    }
    for key, value in expected.items():
        assert float(summary[key]) == pytest.approx(value, rel=1e-12, abs=1e-15), key
    assert summary["branch_switches"] == ""  # dls has no branches
    assert expected["collisions"] > 0  # the quick case's obstacle is on the elbow's path


def test_extras_traces_prepare_and_call_order(tmp_path, recorder):
    run = run_experiment(SMOKE, tmp_path / "run", methods=["recorder"])
    assert [c[0] for c in CALLS] == ["prepare", "reset"]
    q0 = np.array(load_config(SMOKE).start.q0)
    assert CALLS[0][1] == 50
    np.testing.assert_array_equal(CALLS[0][2], q0)
    np.testing.assert_array_equal(CALLS[1][1], q0)
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["prepare"]["recorder"]["result"] == {"trained_on": 50, "array": [0, 1]}
    # Options the method has and the config does not set come from [safety] and the seed.
    assert manifest["method_options"]["recorder"] == {
        "collision_distance_m": pytest.approx(0.11325),
        "safety_margin_m": 0.05,
        "seed": 0,
        "fail_at_step": -1,
    }
    header, steps = read_rows(run / "steps" / "recorder.csv")
    assert header[-3:] == ["extra_branch_switch", "extra_azimuth_rad", "extra_only_odd"]
    assert [r["extra_branch_switch"] for r in steps[:5]] == ["0", "0", "0", "1", "0"]
    assert [r["extra_only_odd"] for r in steps[:4]] == ["", "1", "", "3"]
    assert float(steps[7]["extra_azimuth_rad"]) == 3.5
    # found: what the method says (k % 4 != 0), and only within the contract's tolerances of
    # the target (the recorder drifts off the line: later steps miss it by more than 0.5 m).
    near = (floats(steps, "pos_err_m") <= 0.5) & (floats(steps, "rot_err_rad") <= 0.5)
    said = np.arange(50) % 4 != 0
    assert [r["found"] == "1" for r in steps] == (said & near).tolist()
    assert 0 < near.sum() < 50  # both sides of the tolerance occur
    _, (summary,) = read_rows(run / "summary.csv")
    assert summary["branch_switches"] == "5"  # k = 3, 13, 23, 33, 43
    assert float(summary["found_rate"]) == (said & near).sum() / 50
    header, traces = read_rows(run / "traces" / "recorder.csv")
    assert header == ["step", "t", "generation", "best_fitness"]
    assert len(traces) == 50 * 4
    assert traces[5] == {"step": "1", "t": "0.2", "generation": "1", "best_fitness": "1.7"}
    header, residuals = read_rows(run / "traces" / "recorder.residuals.csv")
    assert header == ["step", "t", "generation", "best_fitness"]
    assert [(r["step"], r["generation"], r["best_fitness"]) for r in residuals] == [
        ("0", "0", "0.0"),
        ("1", "0", "10.0"),
    ]
    assert sorted(p.name for p in (run / "traces").iterdir()) == [
        "recorder.csv",
        "recorder.residuals.csv",
    ]


def test_shared_options_given_explicitly_win(tmp_path, recorder):
    config = quick_config(
        tmp_path, [("[[obstacles]]", "[options.recorder]\nseed = 5\n\n[[obstacles]]")]
    )
    plan = plan_experiment(config, methods=["recorder"], seed=3)
    assert plan.method_options["recorder"]["seed"] == 5
    assert plan.config.seed == 3


def test_all_skips_what_cannot_run_and_a_named_method_must_run(tmp_path, monkeypatch):
    class NotForSsrms(Recorder):
        name = "not-for-ssrms"

        @classmethod
        def not_applicable_reason(cls, robot):
            return "a test method for other arms"

    class Uninstalled(Recorder):
        name = "uninstalled"

        def __init__(self, robot, obstacles=(), **options):
            raise SolverNotInstalledError("backend 'x' is not installed: pip install y")

    monkeypatch.setitem(method_module._REGISTRY, NotForSsrms.name, NotForSsrms)
    monkeypatch.setitem(method_module._REGISTRY, Uninstalled.name, Uninstalled)
    plan = plan_experiment(SMOKE)  # methods = "all"
    assert "not-for-ssrms" not in plan.methods and "uninstalled" not in plan.methods
    assert "dls" in plan.methods
    assert dict(plan.skipped)["not-for-ssrms"].endswith("a test method for other arms")
    assert any("uninstalled" in w and "pip install y" in w for w in plan.warnings)
    run = run_experiment(SMOKE, tmp_path / "run", methods=None)
    manifest = json.loads((run / "manifest.json").read_text())
    assert {s["method"] for s in manifest["skipped_methods"]} >= {"not-for-ssrms", "uninstalled"}
    with pytest.raises(MethodNotApplicableError, match="--methods: method 'not-for-ssrms'"):
        plan_experiment(SMOKE, methods=["not-for-ssrms"])
    with pytest.raises(SolverNotInstalledError, match="pip install y"):
        plan_experiment(SMOKE, methods=["uninstalled"])
    named = quick_config(tmp_path, [('methods = "all"', 'methods = ["dls", "uninstalled"]')])
    with pytest.raises(SolverNotInstalledError, match=r"quick\.toml: key 'experiment\.methods'"):
        plan_experiment(named)


# ---------------------------------------------------------------------- reproducibility
TIME_COLUMNS = {"step_time_s", "step_time_median_us", "step_time_p95_us", "step_time_max_us"}
TIME_KEYS = {"started_utc", "wall_time_s", "prepare", "method_wall_time_s", "jobs", "executor"}
TIME_KEYS |= {"files"}  # the checksums cover the step times


def assert_same_run(a: Path, b: Path):
    """Every file equal, except the times."""
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    for rel in files:
        if rel.suffix == ".csv":
            header_a, rows_a = read_rows(a / rel)
            header_b, rows_b = read_rows(b / rel)
            assert header_a == header_b
            keep = [c for c in header_a if c not in TIME_COLUMNS]
            assert [[r[c] for c in keep] for r in rows_a] == [[r[c] for c in keep] for r in rows_b]
        else:
            ma, mb = (json.loads((d / rel).read_text()) for d in (a, b))
            for key in TIME_KEYS:
                ma.pop(key, None), mb.pop(key, None)
            assert ma == mb


def _with_count(path: Path, count: int) -> str:
    """The config text with ``count = <count>`` (the line must be there: no silent no-op)."""
    text = path.read_text()
    lines = [line for line in text.splitlines() if line.startswith("count = ")]
    assert len(lines) == 1, path
    return text.replace(lines[0], f"count = {count}")


def test_same_config_and_seed_reproduce_every_number_but_the_times(tmp_path):
    first = run_experiment(SMOKE, tmp_path / "a", methods=["dls"])
    second = run_experiment(SMOKE, tmp_path / "b", methods=["dls"])
    assert_same_run(first, second)
    solve = tmp_path / "solve.toml"
    solve.write_text(_with_count(EXPERIMENTS / "quick/random_poses.toml", 30))
    first = run_experiment(solve, tmp_path / "c", methods=["dls"], seed=4)
    second = run_experiment(solve, tmp_path / "d", methods=["dls"], seed=4)
    assert_same_run(first, second)
    other = run_experiment(solve, tmp_path / "e", methods=["dls"], seed=5)
    _, poses_4 = read_rows(first / "waypoints.csv")
    _, poses_5 = read_rows(other / "waypoints.csv")
    assert len(poses_4) == len(poses_5) == 30  # the count was changed
    assert poses_4[0]["x"] != poses_5[0]["x"]


def test_process_pool_and_other_executors_give_the_same_numbers(tmp_path):
    serial = run_experiment(SMOKE, tmp_path / "serial", methods=["dls"])
    pooled = run_experiment(SMOKE, tmp_path / "pool", methods=["dls"], jobs=2)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as executor:
        threaded = run_experiment(SMOKE, tmp_path / "thread", methods=["dls"], executor=executor)
    assert_same_run(serial, pooled)
    assert_same_run(serial, threaded)
    assert json.loads((pooled / "manifest.json").read_text())["executor"] == "LocalPool"


# ---------------------------------------------------------------------- solve mode
def test_solve_mode(tmp_path, ssrms):
    solve = tmp_path / "solve.toml"
    solve.write_text(_with_count(EXPERIMENTS / "quick/random_poses.toml", 40))
    run = run_experiment(solve, tmp_path / "run", methods=["dls"])
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["mode"] == "solve" and manifest["q_seed"] == list(THETA_INI)
    header, (summary,) = read_rows(run / "summary.csv")
    assert header[-2:] == ["success_rate", "iterations_median"]
    _, steps = read_rows(run / "steps" / "dls.csv")
    _, poses = read_rows(run / "waypoints.csv")
    assert len(steps) == len(poses) == 40  # the count was changed
    assert [r["t"] for r in poses[:3]] == ["0.0", "1.0", "2.0"]
    success = (floats(steps, "pos_err_m") <= 1e-6) & (floats(steps, "rot_err_rad") <= 1e-6)
    assert [r["success"] for r in steps] == ["1" if s else "0" for s in success]
    assert float(summary["success_rate"]) == pytest.approx(success.mean())
    assert float(summary["iterations_median"]) == np.median(floats(steps, "iterations"))
    assert 0 < success.mean() <= 1
    # Every target is reachable: FK of a configuration within the limits, from the seed.
    rng = np.random.default_rng(0)
    q = rng.uniform(ssrms.lower_rad, ssrms.upper_rad, size=(40, 7))[0]
    np.testing.assert_allclose(
        [float(poses[0][c]) for c in "xyz"], ssrms.fk(q).translation, atol=1e-12
    )
    seed = np.array(THETA_INI)
    q_first = np.array([float(steps[0][f"q{i}"]) for i in range(1, 8)])
    assert float(steps[0]["joint_jump_rad"]) == pytest.approx(np.linalg.norm(q_first - seed))
    assert manifest["solve_tolerances"] == {"position_m": 1e-6, "rotation_rad": 1e-6}


# ---------------------------------------------------------------------- failures
def test_nothing_is_written_when_validation_fails(tmp_path):
    bad_q0 = quick_config(tmp_path, [("-1.341008112542", "-1.241008112542")])
    with pytest.raises(ConfigError, match=r"key 'start\.q0' does not reach start\.pose"):
        run_experiment(bad_q0, tmp_path / "run")
    outside = quick_config(tmp_path, [("1.570887965509", "5.070887965509")])
    with pytest.raises(ConfigError, match=r"key 'start\.q0' is outside the joint limits"):
        run_experiment(outside, tmp_path / "run")
    with pytest.raises(UnknownMethodError, match="--methods: unknown method 'nope'"):
        run_experiment(SMOKE, tmp_path / "run", methods=["nope"])
    with pytest.raises(InvalidInputError, match="--jobs must be an integer >= 1"):
        run_experiment(SMOKE, tmp_path / "run", jobs=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["quick.toml"]
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("keep me")
    with pytest.raises(InvalidInputError, match="exists and is not a run directory"):
        run_experiment(SMOKE, tmp_path / "notes", methods=["dls"])
    assert (tmp_path / "notes" / "todo.txt").read_text() == "keep me"


def test_an_interrupted_run_leaves_nothing_and_keeps_the_previous_run(tmp_path, recorder):
    out = tmp_path / "run"
    previous = run_experiment(SMOKE, out, methods=["dls"])
    before = (previous / "summary.csv").read_text()
    failing = quick_config(
        tmp_path, [("[[obstacles]]", "[options.recorder]\nfail_at_step = 20\n\n[[obstacles]]")]
    )
    with pytest.raises(KeyboardInterrupt):
        run_experiment(failing, out, methods=["dls", "recorder"])
    assert (out / "summary.csv").read_text() == before
    assert sorted(p.name for p in (out / "steps").iterdir()) == ["dls.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["quick.toml", "run"]  # no staging
    with pytest.raises(KeyboardInterrupt):
        run_experiment(failing, tmp_path / "new", methods=["recorder"])
    assert not (tmp_path / "new").exists()
    # A complete run replaces the previous one.
    replaced = run_experiment(SMOKE, out, methods=["recorder"])
    assert sorted(p.name for p in (replaced / "steps").iterdir()) == ["recorder.csv"]


def test_a_method_error_names_the_method_and_step(tmp_path, monkeypatch, recorder):
    def broken(self, target, dt, q_prev):
        raise InvalidInputError("no good")

    monkeypatch.setattr(Recorder, "_step", broken)
    with pytest.raises(InvalidInputError, match=r"method 'recorder' failed at step 0 .*no good"):
        run_experiment(SMOKE, tmp_path / "run", methods=["recorder"])
    assert not (tmp_path / "run").exists()


# ---------------------------------------------------------------------- the paper cases
def test_the_start_of_the_paper_cases(ssrms):
    """The explicit q0 of the smoke case: FK(q0) = x_ini, and the nearest solution to theta_ini.

    q0 is a stationary point of |q - theta_ini|^2 on the self-motion manifold of x_ini (the
    gradient q - theta_ini has no component along the null space of the Jacobian): the
    first-order condition of the nearest solution. In the paper frame it is theta_ini to its
    rounding (4.4e-3 rad), so the paper cases start at theta_ini itself.
    """
    q0 = np.array(load_config(SMOKE).start.q0)
    x_ini = pose_from_paper(X_INI, normalize=True)
    reached = ssrms.fk(q0)
    assert np.linalg.norm(reached.translation - x_ini.translation) < 1e-9
    assert np.linalg.norm(pin.log3(reached.rotation.T @ x_ini.rotation)) < 1e-9
    null = np.linalg.svd(ssrms.jacobian(q0))[2][-1]
    gradient = q0 - np.array(THETA_INI)
    assert abs(null @ gradient) < 1e-6 * np.linalg.norm(gradient)
    assert np.linalg.norm(gradient) == pytest.approx(0.00436, abs=1e-5)
    assert load_config(EXPERIMENTS / "free_motion.toml").start.q0 == THETA_INI


#: The literal reading's start (robot ssrms-table1): the x_ini solution nearest theta_ini,
#: wrapped into [-pi, pi) (the paper cases' start before issue 9).
LITERAL_Q0 = (-1.354663861070, 2.073489358900, 1.669355089743, 2.173115884125,
              -0.273274507401, -0.543506316171, 0.081694318235)  # fmt: skip


def test_the_unwrapped_nearest_start_cannot_reach_x_t(tmp_path):
    """Literal reading: why its start was wrapped into [-pi, pi): from q4 = -4.11 rad the elbow
    must straighten past the -270 deg limit to reach x_t; from the same configuration with
    q4 = +2.17 rad a method without any limit handling (dls) tracks the whole free motion."""
    config = load_config(EXPERIMENTS / "free_motion.toml").replace(robot="ssrms-table1")
    q0 = LITERAL_Q0
    unwrapped = (*q0[:3], q0[3] - 2 * math.pi, *q0[4:])
    x_ini = load_config(SMOKE).start.pose  # x_ini, normalised
    for q, expect_tracked in ((q0, True), (unwrapped, False)):
        start = StartConfig(pose=x_ini, q0=q)
        case = config.replace(start=start, check_reachability=False, methods=("dls",))
        run = run_experiment(case, tmp_path / f"run{expect_tracked}")
        _, (summary,) = read_rows(run / "summary.csv")
        if expect_tracked:
            assert float(summary["pos_err_max_mm"]) < 1e-6
        else:
            assert float(summary["pos_err_max_mm"]) > 100.0
            assert float(summary["limit_margin_min_rad"]) < 1e-9


def static_case():
    config = load_config(EXPERIMENTS / "static_obstacles.toml")
    start = StartConfig(pose=config.start.pose, q0=load_config(SMOKE).start.q0)
    return config.replace(start=start, check_reachability=False)


def test_static_case_a_method_without_collision_term_collides(tmp_path):
    """The design of static_obstacles.toml: dls (no collision term) comes within xi_0."""
    run = run_experiment(static_case(), tmp_path / "run", methods=["dls"])
    _, (summary,) = read_rows(run / "summary.csv")
    assert float(summary["pos_err_max_mm"]) < 1e-6  # it tracks the free motion...
    assert float(summary["min_clearance_m"]) < -0.2  # ... through the obstacle
    assert int(summary["collisions"]) > 100
    _, steps = read_rows(run / "steps" / "dls.csv")
    clearance = floats(steps, "min_clearance_m")
    assert clearance[0] > 0.05  # it starts clear of it, outside the safety distance (0.076 m)


def test_static_case_is_avoidable(ssrms):
    """A collision-aware reference (SLSQP: nearest exact IK with clearance >= xi + 0.01 m) tracks
    the first 40 s exactly while keeping clear of the obstacle: the case can be solved."""
    from ssrms_compare.experiment.trajectories import base_axis, sample_trajectory

    config = static_case()
    x_ini = ssrms.fk(np.array(config.start.q0))
    segments = [s.build(base_axis(ssrms)) for s in config.trajectory.segments]
    waypoints = sample_trajectory(segments, x_ini, 0.1)
    query = ClearanceQuery(ssrms, config.obstacles)
    bounds = list(zip(ssrms.lower_rad, ssrms.upper_rad, strict=True))
    q = np.array(config.start.q0)
    worst_clearance, worst_error = np.inf, 0.0
    for target in waypoints.poses[:400:2]:
        previous = q

        def pose_error(x, target=target):
            return pin.log6(ssrms.fk(x).actInv(target)).vector

        result = minimize(
            lambda x, p=previous: 0.5 * np.sum((x - p) ** 2),
            previous,
            jac=lambda x, p=previous: x - p,
            constraints=[
                {"type": "eq", "fun": pose_error},
                {"type": "ineq", "fun": lambda x: query.min_distance(x) - 0.06},
            ],
            bounds=bounds,
            method="SLSQP",
            options={"maxiter": 200, "ftol": 1e-12},
        )
        q = result.x
        worst_clearance = min(worst_clearance, query.min_distance(q))
        worst_error = max(worst_error, np.linalg.norm(pose_error(q)))
    assert worst_error < 1e-8
    assert worst_clearance > 0.05


def test_paper_start_resolves_to_the_wrapped_nearest_solution():
    plan = plan_experiment(EXPERIMENTS / "free_motion.toml", methods=["dls"])
    np.testing.assert_allclose(plan.tasks[0].q_start, THETA_INI, atol=0)  # the paper's start
    assert plan.start["source"] == "start.q0" and plan.start["q0"] == list(THETA_INI)
    # the nearest-solution start stays available: x_ini + theta_ini give the smoke case's q0
    config = load_config(EXPERIMENTS / "free_motion.toml")
    x_ini = load_config(SMOKE).start.pose
    nearest = config.replace(start=StartConfig(pose=x_ini, q_ref=THETA_INI))
    plan = plan_experiment(nearest, methods=["dls"])
    np.testing.assert_allclose(plan.tasks[0].q_start, load_config(SMOKE).start.q0, atol=1e-9)
    assert plan.start["source"].startswith("nearest_configuration")


def test_static_case_with_ik_han(tmp_path):
    """IK-HAN without X2 comes within the collision distance; with X2 it keeps clear."""
    config = load_config(EXPERIMENTS / "static_obstacles.toml")
    without_x2 = config.replace(
        method_options={"ik-han": {"tasks": ["X1", "X3", "X4"]}}, methods=("ik-han",)
    )
    run = run_experiment(without_x2, tmp_path / "without")
    _, (summary,) = read_rows(run / "summary.csv")
    assert int(summary["collisions"]) > 0
    run = run_experiment(config, tmp_path / "with", methods=["ik-han"])
    _, (summary,) = read_rows(run / "summary.csv")
    assert int(summary["collisions"]) == 0


def test_unreachable_waypoint_of_a_paper_case_is_a_config_error(tmp_path):
    text = (EXPERIMENTS / "free_motion.toml").read_text()
    far = text.replace("[0.625, 0.255, -3.422,", "[0.625, 0.255, -9.422,")
    path = tmp_path / "far.toml"
    path.write_text(far)
    with pytest.raises(ConfigError, match=r"far\.toml: key 'trajectory\.segments\[0\]': waypoint"):
        run_experiment(path, tmp_path / "run")
    assert not (tmp_path / "run").exists()
