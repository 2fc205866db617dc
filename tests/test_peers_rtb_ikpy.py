"""The outside peers rtb-lm, rtb-gn, rtb-nr (Robotics Toolbox) and ikpy, judged by our own FK.

The poses are hidden from the peers' libraries: FK (Pinocchio, the run's model) of random
in-limit configurations with a fixed seed; every answer is checked with ``robot.fk`` and the
1e-6 m / 1e-6 rad tolerances, not with what the library reports.
"""

from __future__ import annotations

import importlib.util
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from baselines_helpers import THETA_INI, paper_segment, start_configuration, track
from conftest import REPO

from ssrms_compare import SolverNotInstalledError, make_method
from ssrms_compare.errors import ModelError
from ssrms_compare.model.poses import orientation_error
from ssrms_compare.model.robot import Robot

HAVE_RTB = importlib.util.find_spec("roboticstoolbox") is not None
HAVE_IKPY = importlib.util.find_spec("ikpy") is not None
requires_rtb = pytest.mark.skipif(
    not HAVE_RTB, reason="the Robotics Toolbox is not installed: pip install 'ssrms_compare[rtb]'"
)
requires_ikpy = pytest.mark.skipif(
    not HAVE_IKPY, reason="ikpy is not installed: pip install 'ssrms_compare[ikpy]'"
)
RTB = [pytest.param(name, marks=requires_rtb) for name in ("rtb-lm", "rtb-gn", "rtb-nr")]
PEERS = [*RTB, pytest.param("ikpy", marks=requires_ikpy)]
TOLERANCE = 1e-6

_METHODS: dict[tuple[str, str], object] = {}


def peer(name: str, robot: Robot, **options):
    """One instance per (name, robot) when built with defaults (the URDF load takes seconds)."""
    if options:
        return make_method(name, robot, **options)
    key = (name, robot.name)
    if key not in _METHODS:
        _METHODS[key] = make_method(name, robot)
    return _METHODS[key]


def hidden_poses(robot: Robot, count: int, seed: int = 7):
    """``count`` (configuration, pose) pairs: FK of uniform random in-limit configurations."""
    rng = np.random.default_rng(seed)
    qs = [robot.random_q(rng) for _ in range(count)]
    return qs, [robot.fk(q) for q in qs]


def errors(robot: Robot, target, q) -> tuple[float, float]:
    reached = robot.fk(q)
    return (
        float(np.linalg.norm(reached.translation - target.translation)),
        orientation_error(target, reached),
    )


@pytest.mark.parametrize("name", PEERS)
def test_peer_solves_hidden_poses_to_our_fk(ssrms, name):
    """From a seed 0.3 rad away per joint, every peer reaches at least 9 of 10 hidden poses."""
    method = peer(name, ssrms)
    qs, poses = hidden_poses(ssrms, 10)
    rng = np.random.default_rng(3)
    found = 0
    for q_true, target in zip(qs, poses, strict=True):
        seed = np.clip(q_true + rng.uniform(-0.3, 0.3, 7), ssrms.lower_rad, ssrms.upper_rad)
        result = method.solve(target, seed)
        assert np.all(np.isfinite(result.q)) and ssrms.within_limits(result.q)
        position_error, rotation_error = errors(ssrms, target, result.q)
        if result.found:
            found += 1
            assert position_error < TOLERANCE and rotation_error < TOLERANCE
            assert result.extras["position_error_m"] == pytest.approx(position_error, abs=1e-15)
        else:
            assert "reason" in result.extras
    assert found >= 9


@requires_rtb
def test_rtb_lm_reaches_every_hidden_pose_from_theta_ini(ssrms):
    """Poses anywhere in the workspace, one far seed (theta_ini): all 10 found."""
    method = peer("rtb-lm", ssrms)
    _, poses = hidden_poses(ssrms, 10, seed=11)
    results = [method.solve(target, THETA_INI) for target in poses]
    assert all(r.found for r in results)
    for target, result in zip(poses, results, strict=True):
        assert max(errors(ssrms, target, result.q)) < TOLERANCE
    assert all(r.extras["lib_success_rejected"] == 0 for r in results)


@requires_rtb
def test_library_success_that_misses_our_tolerance_is_counted_and_not_found(ssrms):
    """With the library's default tol = 1e-6 on E = |e|^2 / 2 it stops at ~1e-4 m: rejected."""
    method = make_method("rtb-lm", ssrms, tol=1e-6, slimit=1)
    qs, poses = hidden_poses(ssrms, 6, seed=5)
    rejected = 0
    for q_true, target in zip(qs, poses, strict=True):
        result = method.solve(target, np.clip(q_true + 0.2, ssrms.lower_rad, ssrms.upper_rad))
        miss = max(errors(ssrms, target, result.q))
        if result.extras.get("lib_success") and miss >= TOLERANCE:
            assert not result.found
            assert result.extras["lib_success_rejected"] == 1
            rejected += 1
        assert result.found == (miss < TOLERANCE)
    assert rejected >= 3


@requires_rtb
@pytest.mark.parametrize("bad", ["nan", "outside"])
def test_non_finite_or_out_of_limit_library_answers_are_never_returned(ssrms, bad):
    method = make_method("rtb-lm", ssrms, slimit=3)
    q_true = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    answer = np.full(7, np.nan) if bad == "nan" else q_true + np.array([0, 0, 0, 0, 0, 0, 9.0])

    def lying_solver(goal, q0, **kwargs):
        return SimpleNamespace(q=answer.copy(), success=True, iterations=1, residual=0.0)

    method._solver = lying_solver
    seed = q_true + 0.1
    result = method.solve(ssrms.fk(q_true), seed)
    assert not result.found
    assert np.array_equal(result.q, seed)
    assert result.extras["lib_success_rejected"] == 3
    assert result.extras["searches"] == 3


@pytest.mark.parametrize("name", PEERS)
def test_peer_tracks_the_paper_segment(ssrms, name):
    """20 waypoints of the free-motion line: every step found, within 1e-6, small joint steps."""
    method = peer(name, ssrms)
    waypoints = paper_segment()
    q0 = start_configuration(ssrms)
    qs, position_errors, rotation_errors, results = track(method, q0, waypoints)
    assert all(r.found for r in results)
    for target, q in zip(waypoints, qs, strict=True):
        assert max(errors(ssrms, target, q)) < TOLERANCE
    assert max(position_errors) < TOLERANCE and max(rotation_errors) < TOLERANCE
    # Seeded with the previous configuration, no restart: no jump (0.05 of the line in 20 steps).
    assert max(r.extras["searches"] for r in results) == 1
    assert float(np.max(np.abs(np.diff(np.vstack([q0, qs]), axis=0)))) < 0.05


@pytest.mark.parametrize(
    ("name", "module", "extra"),
    [
        ("rtb-lm", "roboticstoolbox", "rtb"),
        ("rtb-nr", "roboticstoolbox", "rtb"),
        ("ikpy", "ikpy.chain", "ikpy"),
    ],
)
def test_missing_library_is_one_line_naming_the_pip_extra(ssrms, monkeypatch, name, module, extra):
    monkeypatch.setitem(sys.modules, module, None)  # makes `import module` fail
    with pytest.raises(SolverNotInstalledError) as caught:
        make_method(name, ssrms)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{name}: ")
    assert message.endswith(f"install it with: pip install 'ssrms_compare[{extra}]'")


def test_missing_library_is_skipped_by_methods_all(monkeypatch):
    """``methods = "all"`` (here: dls and the peers, to keep the plan short) skips them."""
    import ssrms_compare.methods
    from ssrms_compare.experiment.plan import plan_experiment

    names = ["dls", "rtb-lm", "rtb-gn", "rtb-nr", "ikpy"]
    monkeypatch.setattr(ssrms_compare.methods, "method_names", lambda: names)
    monkeypatch.setitem(sys.modules, "roboticstoolbox", None)
    monkeypatch.setitem(sys.modules, "ikpy.chain", None)
    plan = plan_experiment(REPO / "experiments" / "smoke.toml")
    assert [task.method for task in plan.tasks] == ["dls"]
    skipped = dict(plan.skipped)
    for name in ("rtb-lm", "rtb-gn", "rtb-nr", "ikpy"):
        assert "pip install 'ssrms_compare[" in skipped[name]


@requires_rtb
def test_rtb_lm_restarts_are_deterministic_from_the_seed(ssrms):
    """Few iterations per search force restarts; two instances with one seed agree bit for bit."""
    _, poses = hidden_poses(ssrms, 8, seed=21)

    def run(seed: int):
        method = make_method("rtb-lm", ssrms, ilimit=8, slimit=50, seed=seed)
        solved = [method.solve(target, THETA_INI) for target in poses]
        method.reset(THETA_INI)
        tracked = [method.step(target, 0.1) for target in poses[:3]]
        return solved + tracked

    first, again, other = run(4), run(4), run(5)
    assert max(r.extras["searches"] for r in first) > 1
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a.q, b.q) and a.extras["searches"] == b.extras["searches"]
    differs = [
        not np.array_equal(a.q, c.q)
        for a, c in zip(first, other, strict=True)
        if a.extras["searches"] > 1
    ]
    assert any(differs)


@requires_rtb
def test_a_urdf_that_is_not_the_run_model_is_refused(ssrms, ssrms_table1):
    """The peer checks the library's FK against the run's model: table1's URDF on ssrms fails."""
    wrong = Robot(
        ssrms.model,
        ssrms.collision_model,
        "tool",
        "ssrms",
        ssrms=ssrms.ssrms,
        urdf_xml=ssrms_table1.urdf_xml,
    )
    with pytest.raises(ModelError, match="differs from the run's"):
        make_method("rtb-lm", wrong)


@requires_rtb
def test_rtb_lm_runs_on_the_panda_urdf(panda):
    method = peer("rtb-lm", panda)
    qs, poses = hidden_poses(panda, 5, seed=2)
    for q_true, target in zip(qs, poses, strict=True):
        seed = np.clip(q_true + 0.2, panda.lower_rad, panda.upper_rad)
        result = method.solve(target, seed)
        assert result.found
        assert max(errors(panda, target, result.q)) < TOLERANCE


def test_robots_keep_the_urdf_they_were_built_from(ssrms, panda):
    assert ssrms.urdf_xml == (REPO / "robots" / "ssrms.urdf").read_text(encoding="utf-8")
    assert panda.urdf_xml is not None and "panda_hand_tcp" in panda.urdf_xml


def test_judge_measures_as_numpy_and_pinocchio_do():
    """The peers' judgement: numpy's norm, Pinocchio's FK and the limits, bit for bit."""
    import pinocchio as pin

    from ssrms_compare.methods._peer_common import judge
    from ssrms_compare.model.poses import orientation_error
    from ssrms_compare.model.robot import load_ssrms

    robot = load_ssrms()
    data = robot.new_data()
    rng = np.random.default_rng(0)
    outside = 0
    for _ in range(200):
        q = rng.uniform(robot.lower_rad - 0.2, robot.upper_rad + 0.2)
        target = robot.fk(rng.uniform(robot.lower_rad, robot.upper_rad))
        verdict = judge(robot, data, target, q, 1e-6, 1e-6)
        pin.framesForwardKinematics(robot.model, data, q)
        reached = data.oMf[robot.tool_frame_id]
        assert verdict.position_error_m == float(
            np.linalg.norm(target.translation - reached.translation)
        )
        assert verdict.orientation_error_rad == orientation_error(target, reached)
        assert ("outside their limits" in (verdict.reason or "")) == (not robot.within_limits(q))
        outside += not robot.within_limits(q)
    assert 0 < outside < 200


def test_compiled_judge_agrees_with_the_reference_judge(ssrms, panda):
    """Judge (one compiled call) against judge (Pinocchio's FK, numpy's norm), both arms.

    Equal to rounding (the chain composes the same placements in another order), the same
    decision and reason on answers inside and outside the limits, near and far from the
    target, non-finite, and with tolerances straddling the errors.
    """
    from ssrms_compare.methods._peer_common import Judge, judge

    for robot in (ssrms, panda):
        rng = np.random.default_rng(8)
        data = robot.new_data()
        kinds = {"found": 0, "limits": 0, "far": 0}
        for k in range(400):
            q = rng.uniform(robot.lower_rad - 0.1, robot.upper_rad + 0.1)
            if k % 3 == 0:  # the target at q, nudged: small errors on both sides of 1e-6
                nudge = rng.normal(0.0, 10.0 ** rng.uniform(-9, -5), robot.nq)
                target = robot.fk(np.clip(q, robot.lower_rad, robot.upper_rad) + nudge)
                q = np.clip(q, robot.lower_rad, robot.upper_rad)
            else:
                target = robot.fk(robot.random_q(rng))
            compiled = Judge(robot, 1e-6, 1e-6)(target, q)
            reference = judge(robot, data, target, q, 1e-6, 1e-6)
            assert compiled.found == reference.found
            assert compiled.position_error_m == pytest.approx(
                reference.position_error_m, rel=1e-9, abs=4e-15
            )
            assert compiled.orientation_error_rad == pytest.approx(
                reference.orientation_error_rad, rel=1e-9, abs=4e-15
            )
            assert compiled.reason.split(" ")[:2] == reference.reason.split(" ")[:2]
            kind = "found" if compiled.found else "limits" if "limits" in compiled.reason else "far"
            kinds[kind] += 1
        assert min(kinds.values()) > 20, kinds  # every branch was exercised
        bad = np.full(robot.nq, np.nan)
        assert Judge(robot, 1e-6, 1e-6)(target, bad) == judge(robot, data, target, bad, 1, 1)
        short = np.zeros(robot.nq - 1)
        assert not Judge(robot, 1e-6, 1e-6)(target, short).found


@requires_rtb
def test_a_solve_draws_the_restarts_of_a_generator_seeded_at_its_start(ssrms):
    """solve makes its generator at the first restart: the same draws as one made up front."""
    method = make_method("rtb-lm", ssrms, ilimit=8, slimit=50, seed=3)
    _, poses = hidden_poses(ssrms, 6, seed=21)
    restarted = 0
    for target in poses:
        lazy = method.solve(target, THETA_INI)
        eager = method._search(target, THETA_INI.copy(), np.random.default_rng(3))
        assert np.array_equal(lazy.q, eager.q)
        assert lazy.extras["searches"] == eager.extras["searches"]
        restarted += lazy.extras["searches"] > 1
    assert restarted >= 2
