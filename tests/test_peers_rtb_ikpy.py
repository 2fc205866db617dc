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
            judge_of_robot = Judge(robot, 1e-6, 1e-6)
            compiled = judge_of_robot(target, q)
            reference = judge(robot, data, target, q, 1e-6, 1e-6)
            # measure: the verdict's found and errors (inf when not found), without a Verdict
            measured = judge_of_robot.measure(target, q, target.homogeneous)
            errors_found = (compiled.position_error_m, compiled.orientation_error_rad)
            assert measured == (
                (True, *errors_found) if compiled.found else (False, np.inf, np.inf)
            )
            # answer: the library's float array itself, and measure of it
            kept, *measured_again = judge_of_robot.answer(target, q, target.homogeneous)
            assert kept is q
            assert tuple(measured_again) == measured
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
        for odd in (bad, short, list(q), q.reshape(1, -1), q.astype(np.float32)):
            verdict = Judge(robot, 1e-6, 1e-6)(target, odd)
            measured = Judge(robot, 1e-6, 1e-6).measure(target, odd, target.homogeneous)
            assert measured[0] == verdict.found
            copied, *measured_again = Judge(robot, 1e-6, 1e-6).answer(
                target, odd, target.homogeneous
            )
            assert np.array_equal(copied, np.array(odd, dtype=float), equal_nan=True)
            as_is = isinstance(odd, np.ndarray) and odd.dtype == np.float64 and odd.ndim == 1
            assert copied.dtype == np.float64 and (copied is odd) == as_is
            assert measured_again[0] == verdict.found


@requires_rtb
def test_a_solve_draws_the_restarts_of_a_generator_seeded_at_its_start(ssrms):
    """solve makes its generator at the first restart: the same draws as one made up front."""
    method = make_method("rtb-lm", ssrms, ilimit=8, slimit=50, seed=3)
    _, poses = hidden_poses(ssrms, 6, seed=21)
    restarted = 0
    for target in poses:
        lazy = method.solve(target, THETA_INI)
        eager = method._search(
            target, target.homogeneous, THETA_INI.copy(), np.random.default_rng(3)
        )
        assert np.array_equal(lazy.q, eager.q)
        assert lazy.extras["searches"] == eager.extras["searches"]
        restarted += lazy.extras["searches"] > 1
    assert restarted >= 2


# ---------------------------------------------------------------- the thin public call
# The peers' public step/solve (PeerMethod: the guard's checks once, the found-rule's measures
# without a Verdict, the found result built directly) against the path they replaced: the
# base class's IKMethod.step / solve (target check, clock, guard's result check of every
# result) around the search as it was written before (below, verbatim but for the names),
# which judges with Judge.__call__ and builds its extras with peer_extras.


def _reference_rtb_search(method, target, start, rng):
    import math
    import time

    from ssrms_compare.methods._peer_common import NO_SEARCH, peer_extras
    from ssrms_compare.methods.base import StepResult

    opts = method.options
    goal = target.homogeneous
    rejected = iterations = 0
    first = None
    verdict = NO_SEARCH
    lib_success = False
    residual = math.inf
    q0 = start
    searches = 0
    clock = 0.0
    for search in range(opts.slimit):
        if search > 0:
            if rng is None:
                rng = np.random.default_rng(opts.seed)
            started = time.perf_counter()
            q0 = rng.uniform(method._lower, method._upper)
        else:
            started = time.perf_counter()
        solution = method._solver(goal, q0=q0, **method._kwargs)
        clock += time.perf_counter() - started
        searches += 1
        iterations += int(solution.iterations)
        q = np.array(solution.q, dtype=float)
        lib_success = bool(solution.success)
        residual = float(solution.residual)
        verdict = method._judge(target, q, goal)
        if lib_success and not verdict.found:
            rejected += 1
        if verdict.found:
            extras = peer_extras(verdict, lib_success, rejected, searches, {"residual": residual})
            return StepResult(
                q=q, found=True, solve_time_s=clock, iterations=iterations, extras=extras
            )
        if first is None:
            first = (q, lib_success, verdict)
    q, lib_first, verdict_first = first
    if math.isfinite(verdict_first.position_error_m) and method.robot.within_limits(q):
        verdict, lib_success = verdict_first, lib_first
    else:
        q = start.copy()
    extras = peer_extras(verdict, lib_success, rejected, searches, {"residual": residual})
    extras["reason"] = f"no search of {searches} found: {verdict.reason or 'first kept'}"
    return StepResult(q=q, found=False, solve_time_s=clock, iterations=iterations, extras=extras)


def _reference_ikpy_search(method, target, start, rng):
    import math
    import time
    import warnings

    from ssrms_compare.methods._peer_common import NO_SEARCH, peer_extras
    from ssrms_compare.methods.base import StepResult

    opts = method.options
    first = None
    verdict = NO_SEARCH
    q0 = start
    searches = 0
    clock = 0.0
    for search in range(opts.restarts + 1):
        if search > 0:
            if rng is None:
                rng = np.random.default_rng(opts.seed)
            started = time.perf_counter()
            q0 = rng.uniform(method._lower, method._upper)
        else:
            started = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            answer = method._chain.inverse_kinematics(
                target.translation,
                target.rotation,
                orientation_mode="all",
                initial_position=method._full(q0),
                **method._kwargs,
            )
        clock += time.perf_counter() - started
        searches += 1
        q = np.asarray(answer, dtype=float)[method._active]
        verdict = method._judge(target, q)
        if verdict.found:
            extras = peer_extras(verdict, None, 0, searches)
            return StepResult(
                q=q, found=True, solve_time_s=clock, iterations=searches, extras=extras
            )
        if first is None:
            first = (q, verdict)
    q, verdict = first
    if not (math.isfinite(verdict.position_error_m) and method.robot.within_limits(q)):
        q = start.copy()
    extras = peer_extras(verdict, None, 0, searches)
    extras["reason"] = f"no search of {searches} found: {verdict.reason}"
    return StepResult(q=q, found=False, solve_time_s=clock, iterations=searches, extras=extras)


def _reference_peer(name, robot, **options):
    """The peer whose public call is the base class's, around the search written before."""
    from ssrms_compare.methods.base import IKMethod

    method = make_method(name, robot, **options)
    search = _reference_ikpy_search if name == "ikpy" else _reference_rtb_search
    method._search = lambda target, homogeneous, start, rng: search(method, target, start, rng)
    method.step = lambda target, dt: IKMethod.step(method, target, dt)
    method.solve = lambda target, q_seed: IKMethod.solve(method, target, q_seed)
    return method


def _same_results(fast, reference):
    """Bit for bit: joints (and their dtype), found, iterations and every extra."""
    assert fast.q.dtype == reference.q.dtype == np.float64 and fast.q.shape == reference.q.shape
    assert np.array_equal(fast.q, reference.q)
    assert fast.found == reference.found and fast.iterations == reference.iterations
    assert fast.extras == reference.extras
    assert list(fast.extras) == list(reference.extras)  # the same columns, in the same order
    for key, value in fast.extras.items():
        assert type(value) is type(reference.extras[key]), key
    assert fast.solve_time_s > 0


def _seed_c_rand(seed: int) -> None:
    """Seed C's ``rand()``: the Toolbox's answer to a failed search is drawn from it (with
    ``slimit = 1`` too), so the two paths compared are given the same stream."""
    import ctypes

    ctypes.CDLL(None).srand(seed)


def _bench_workload(robot, line_steps: int, poses: int):
    """bench_peers.py's workloads: the free-motion line from x_ini, and random reachable poses."""
    from baselines_helpers import free_motion_poses, straight_segment

    x_ini, x_t = free_motion_poses()
    rng = np.random.default_rng(0)
    targets = [robot.fk(robot.random_q(rng)) for _ in range(poses)]
    return straight_segment(x_ini, x_t, line_steps / 350, line_steps), targets


THIN_CALL_CASES = [
    pytest.param("rtb-lm", {}, 350, 30, marks=requires_rtb),
    pytest.param("rtb-gn", {}, 350, 30, marks=requires_rtb),
    pytest.param("rtb-nr", {}, 350, 30, marks=requires_rtb),
    # few iterations a search: restarts, rejected library successes and searches not found
    pytest.param("rtb-lm", {"ilimit": 4, "slimit": 6, "tol": 1e-6}, 60, 30, marks=requires_rtb),
    # tolerances wider than the guard's 0.5 m / 0.5 rad: answers the rule finds, the guard not
    pytest.param(
        "rtb-lm",
        {"ilimit": 1, "slimit": 1, "position_tolerance_m": 3.0, "orientation_tolerance_rad": 3.0},
        10,
        30,
        marks=requires_rtb,
    ),
    pytest.param("ikpy", {}, 25, 6, marks=requires_ikpy),
    pytest.param("ikpy", {"restarts": 2, "optimizer_budget": 3}, 5, 4, marks=requires_ikpy),
]


@pytest.mark.parametrize(("name", "options", "line_steps", "poses"), THIN_CALL_CASES)
def test_the_thin_call_returns_what_the_reference_path_returns(
    ssrms, name, options, line_steps, poses
):
    """The fused step/solve against the base class's calls around the search as written
    before, on the benchmark's workloads: the same joints bit for bit, decisions and extras;
    every found answer found by the reference ``judge`` (Pinocchio's FK) too, and left as it
    is by the guard's result check the fused call skips for it."""
    from ssrms_compare.methods._peer_common import judge

    fast, reference = make_method(name, ssrms, **options), _reference_peer(name, ssrms, **options)
    line, targets = _bench_workload(ssrms, line_steps, poses)
    q0 = start_configuration(ssrms)
    data = ssrms.new_data()
    fast.reset(q0)
    reference.reset(q0)
    outcomes = {True: 0, False: 0}
    refused: list = []
    seed = THETA_INI.copy()
    calls = [(target, None) for target in line] + [(target, seed) for target in targets]
    for k, (target, seed) in enumerate(calls):
        if seed is None:
            _seed_c_rand(k)
            got = fast.step(target, 0.1)
            _seed_c_rand(k)
            want = reference.step(target, 0.1)
            assert np.array_equal(fast.q, reference.q)
        else:
            _seed_c_rand(k)
            got = fast.solve(target, seed)
            assert np.array_equal(seed, THETA_INI)  # the seed is not copied: never written
            _seed_c_rand(k)
            want = reference.solve(target, seed)
        _same_results(got, want)
        outcomes[got.found] += 1
        refused.append(got)
        if got.found:
            tolerances = (fast.options.position_tolerance_m, fast.options.orientation_tolerance_rad)
            verdict = judge(ssrms, data, target, got.q, *tolerances)
            assert verdict.found
            assert got.extras["position_error_m"] == pytest.approx(
                verdict.position_error_m, abs=4e-15
            )
            assert fast._guard.result(target, target.homogeneous, got, q0) is got
    assert outcomes[True] > 0
    if options:  # the not-found paths (and the restarts, if any) were exercised
        assert outcomes[False] > 0
        if options.get("slimit", 1) > 1 or options.get("restarts", 0) > 0:
            searches = [fast.solve(t, THETA_INI).extras["searches"] for t in targets]
            assert max(searches) > 1
    if "position_tolerance_m" in options:  # found by the rule, refused by the guard
        assert any("found means within" in r.extras.get("reason", "") for r in refused)


@requires_rtb
@pytest.mark.parametrize("bad", ["nan", "outside"])
def test_the_thin_call_keeps_a_lying_library_out_as_the_reference_path(ssrms, bad):
    """Library answers that are non-finite or outside the limits: the same results."""
    q_true = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    answer = np.full(7, np.nan) if bad == "nan" else q_true + np.array([0, 0, 0, 0, 0, 0, 9.0])

    def lying_solver(goal, q0, **kwargs):
        return SimpleNamespace(q=answer.copy(), success=True, iterations=1, residual=0.0)

    fast, reference = (
        make_method("rtb-lm", ssrms, slimit=3),
        _reference_peer("rtb-lm", ssrms, slimit=3),
    )
    fast._solver = reference._solver = lying_solver
    target, seed = ssrms.fk(q_true), q_true + 0.1
    _same_results(fast.solve(target, seed), reference.solve(target, seed))
    fast.reset(seed)
    reference.reset(seed)
    _same_results(fast.step(target, 0.1), reference.step(target, 0.1))
    assert np.array_equal(fast.q, seed) and np.array_equal(reference.q, seed)


@requires_rtb
def test_the_thin_call_refuses_what_the_base_class_refuses(ssrms):
    """Bad targets, dt, seeds and a step before reset: the base class's errors, word for word;
    a dt given as an int or numpy float is taken as the base class takes it."""
    from ssrms_compare.errors import InvalidInputError
    from ssrms_compare.methods.base import IKMethod

    method = make_method("rtb-lm", ssrms)
    good = ssrms.fk(THETA_INI)
    far = pin_se3(np.eye(3), [1e6, 0.0, 0.0])
    nan = pin_se3(np.eye(3), [np.nan, 0.0, 0.0])
    skew = pin_se3(np.diag([1.0, 1.0, 1.5]), [1.0, 0.0, 0.0])

    def message(call, *arguments):
        with pytest.raises(InvalidInputError) as caught:
            call(*arguments)
        return str(caught.value)

    assert message(method.step, good, 0.1) == message(IKMethod.step, method, good, 0.1)
    method.reset(THETA_INI)
    for target, dt in [(far, 0.1), (nan, 0.1), (skew, 0.1), (good, -0.1), (good, np.nan)]:
        assert message(method.step, target, dt) == message(IKMethod.step, method, target, dt)
    for target, seed in [(far, THETA_INI), (good, np.full(7, np.nan)), (good, np.zeros(6))]:
        assert message(method.solve, target, seed) == message(IKMethod.solve, method, target, seed)
    reference = _reference_peer("rtb-lm", ssrms)
    reference.reset(THETA_INI)
    for dt in (1, np.float64(0.1)):
        _same_results(method.step(good, dt), reference.step(good, dt))
    # seeds the fused check does not take (a list, ints, a column): the guard's path, the same
    for seed in (list(THETA_INI), np.zeros(7, dtype=int), THETA_INI.reshape(-1, 1)):
        _same_results(method.solve(good, seed), reference.solve(good, seed))


def pin_se3(rotation, translation):
    import pinocchio as pin

    return pin.SE3(np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float))


def test_found_result_is_the_step_result_the_constructor_makes():
    from ssrms_compare.methods._peer_common import found_result
    from ssrms_compare.methods.base import StepResult

    q, extras = np.arange(7.0), {"searches": 1}
    made = found_result(q, 1.5e-5, 3, extras)
    assert made == StepResult(q=q, found=True, solve_time_s=1.5e-5, iterations=3, extras=extras)
    assert type(made) is StepResult and vars(made) == vars(StepResult(q, True, 1.5e-5, 3, extras))
    # what found_result leaves out of the dataclass's __init__ must not exist
    assert not hasattr(StepResult, "__post_init__") and not hasattr(StepResult, "__slots__")


@pytest.mark.parametrize("name", PEERS)
def test_the_answers_a_peer_returns_share_no_memory(ssrms, name):
    """A found answer is the library's own new array (not copied): no two results, and not
    the tracking state, share memory, and writing into one changes nothing else."""
    method = make_method(name, ssrms)
    q0 = start_configuration(ssrms)
    method.reset(q0)
    results = [method.step(target, 0.1) for target in paper_segment(8)]
    results += [method.solve(target, THETA_INI) for target in hidden_poses(ssrms, 3)[1]]
    assert all(r.found for r in results)
    arrays = [r.q for r in results] + [method._q]
    for i, a in enumerate(arrays):
        assert a.dtype == np.float64 and a.ndim == 1 and a.flags.writeable
        for b in arrays[i + 1 :]:
            assert not np.shares_memory(a, b)
    state = method.q
    results[-4].q[:] = np.nan  # the last step's answer, written into by its user
    assert np.array_equal(method.q, state)
