"""The compile plan: up to date, well formed, scheduled callees first, and complete."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numba
import pytest
from numba.core.registry import CPUDispatcher

from ssrms_compare.methods import precompile
from ssrms_compare.methods.precompile import (
    PLAN_FILE,
    CompilePlan,
    PlanEntry,
    compile_in_parallel,
    load_plan,
    roots,
)

REPO = Path(__file__).resolve().parents[1]


def _stored_plan() -> CompilePlan:
    import pickle

    return pickle.loads(PLAN_FILE.read_bytes())


def test_the_plan_is_of_these_sources():
    plan = _stored_plan()
    if plan.numba_version != numba.__version__:
        pytest.skip(
            f"the plan was made with numba {plan.numba_version}, this is {numba.__version__}: "
            "it is not used (compile runs on one process); run scripts/compile_plan.py"
        )
    assert plan.digest == precompile.plan_digest(), (
        "a compiled module changed since the compile plan was made: "
        "run `python scripts/compile_plan.py` and commit ssrms_compare/methods/compile_plan.pkl"
    )
    assert load_plan() == plan


def test_the_plan_is_well_formed():
    plan = _stored_plan()
    assert len(plan.entries) >= 40
    seen = set()
    for k, entry in enumerate(plan.entries):
        assert all(c < k for c in entry.calls), (entry.name, entry.calls)  # callees first
        assert entry.seconds >= 0.0
        function = getattr(__import__(entry.module, fromlist=[entry.name]), entry.name)
        assert isinstance(function, CPUDispatcher), entry
        key = (entry.module, entry.name, entry.args)
        assert key not in seen, key
        seen.add(key)
    names = {entry.name for entry in roots(plan)}
    assert {"_solve_one", "score_solutions", "target_ok"} <= names  # solve_pose: Python
    # the IK step calls the search, which calls the fitness: the chain is recorded
    by_name = {e.name: k for k, e in enumerate(plan.entries)}
    solve_one = plan.entries[by_name["_solve_one"]]
    assert by_name["branch_search"] in solve_one.calls


def _fake_plan() -> CompilePlan:
    """f calls g and h; g has two specialisations; h calls g(int)."""
    entries = (
        PlanEntry("m", "g", ("int",), (), 0.02),
        PlanEntry("m", "g", ("float",), (), 0.02),
        PlanEntry("m", "h", ("int",), (0,), 0.01),
        PlanEntry("m", "f", ("int",), (0, 1, 2), 0.01),
        PlanEntry("m", "k", ("int",), (), 0.03),
    )
    return CompilePlan(1, numba.__version__, "x", entries)


def test_the_schedule_runs_callees_first_and_one_specialisation_at_a_time():
    plan = _fake_plan()
    lock = threading.Lock()
    running: dict[str, int] = {}
    log: list[tuple[str, str, str]] = []
    seconds = {(e.name, e.args): e.seconds for e in plan.entries}

    def fake(_fn, module, name, args):
        with lock:
            running[name] = running.get(name, 0) + 1
            assert running[name] == 1, f"two specialisations of {name} at once"
            log.append(("start", name, args[0]))
        time.sleep(seconds[(name, args)])
        with lock:
            running[name] -= 1
            log.append(("end", name, args[0]))
        return 1

    with ThreadPoolExecutor(3) as pool:

        def submit(fn, *args) -> Future:
            return pool.submit(fake, fn, *args)

        result = compile_in_parallel(submit, plan, workers=3)
    assert result["entries"] == 5 and result["compilations"] == 5 and result["failed"] == 0
    order = list(log)
    end = {(n, a): i for i, (e, n, a) in enumerate(order) if e == "end"}
    start = {(n, a): i for i, (e, n, a) in enumerate(order) if e == "start"}
    assert start[("h", "int")] > end[("g", "int")]
    assert start[("f", "int")] > max(end[("g", "int")], end[("g", "float")], end[("h", "int")])
    # at most 3 at once, and the two g's never overlap (checked in fake)
    assert len(start) == 5


def test_a_failing_entry_is_left_to_the_warm_up():
    plan = _fake_plan()

    def submit(_fn, module, name, args) -> Future:
        future: Future = Future()
        if name == "h":
            future.set_exception(RuntimeError("typing failed"))
        else:
            future.set_result(1)
        return future

    result = compile_in_parallel(submit, plan, workers=2)
    assert result == {**result, "entries": 5.0, "compilations": 4.0, "failed": 1.0}


def test_a_stale_or_foreign_plan_is_not_used(tmp_path):
    import pickle
    from dataclasses import replace

    plan = _stored_plan()
    for stale in (replace(plan, digest="0" * 40), replace(plan, numba_version="0.1.0")):
        path = tmp_path / "plan.pkl"
        path.write_bytes(pickle.dumps(stale))
        assert load_plan(path) is None
    (tmp_path / "bad.pkl").write_bytes(b"not a pickle")
    assert load_plan(tmp_path / "bad.pkl") is None
    assert load_plan(tmp_path / "absent.pkl") is None


_SUBTREE = """
import json, sys
from ssrms_compare.experiment.pool import LocalPool
from ssrms_compare.methods.precompile import (
    CompilePlan, _dispatcher, compile_in_parallel, counting_compilations, load_plan,
)

if __name__ == "__main__":
    plan = load_plan()
    by_name = {e.name: k for k, e in enumerate(plan.entries)}
    top = by_name[sys.argv[1]]
    keep, todo = set(), [top]
    while todo:  # the entry and everything it calls, transitively
        k = todo.pop()
        if k not in keep:
            keep.add(k)
            todo.extend(plan.entries[k].calls)
    old = sorted(keep - {top})
    new = {k: i for i, k in enumerate(old)}
    entries = tuple(
        type(plan.entries[k])(**{**plan.entries[k].__dict__,
                                 "calls": tuple(new[c] for c in plan.entries[k].calls)})
        for k in old
    )
    pool = LocalPool(2)
    report = compile_in_parallel(pool.submit, CompilePlan(1, "", "", entries), 2)
    pool.shutdown()
    entry = plan.entries[top]
    with counting_compilations() as here:  # the callees are cached: only the entry itself
        _dispatcher(entry.module, entry.name).compile(entry.args)
    print(json.dumps({**report, "callees": len(entries), "here": here[0]}))
"""


@pytest.mark.slow
def test_callees_compiled_on_the_pool_are_loaded_not_compiled_again(tmp_path):
    """On an empty cache: the pool compiles golden_section's callees, this process only it."""
    if load_plan() is None:
        pytest.skip("no compile plan for these sources and this numba")
    script = tmp_path / "subtree.py"
    script.write_text(_SUBTREE)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, str(script), "golden_section"],
        env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["callees"] >= 5  # evaluate, the closed form's parts, the tasks...
    assert result["compilations"] == result["entries"] == result["callees"]
    assert result["failed"] == 0
    assert result["here"] == 1  # golden_section itself; every callee came from the cache


def test_compile_json_on_a_filled_cache(tmp_path):
    """The README's test command compiled the kernels: nothing left, the pool not started."""
    out = tmp_path / "compile.json"
    argv = [sys.executable, "-m", "ssrms_compare.cli", "compile", "--jobs", "2", "--json", out]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    record = json.loads(out.read_text())
    assert record["compilations"] == 0 and record["plan"] is None and record["cold"] is False
    assert record["jobs"] == 2 and record["machine"]["cores"] >= 1
    assert "0 specialisations compiled" in done.stdout
