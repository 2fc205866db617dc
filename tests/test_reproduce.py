"""``reproduce``: every experiment, the complexity study and the report, end to end.

The end-to-end test runs ``reproduce --quick`` for real (about two minutes: marked slow); the
wiring and ``export_paper_figures`` are tested on reports of tiny runs.
"""

from __future__ import annotations

import contextlib
import csv
import json
import re
from pathlib import Path

import pytest
from rundir_fixture import write_tiny_run

import ssrms_compare.report.reproduce as module
from ssrms_compare import ConfigError
from ssrms_compare.report import write_report
from ssrms_compare.report.reproduce import (
    CASES,
    PAPER_FIGS_FILES,
    REGENERATE_COMMAND,
    export_paper_figures,
    reproduce,
)
from ssrms_compare.study import ComplexitySettings
from ssrms_compare.study.sweep import SweepResult


def _tiny_complexity(monkeypatch, particles: tuple[int, ...]) -> None:
    """reproduce's complexity study on a tiny grid (the real grids have tests of their own)."""
    tiny = ComplexitySettings(
        particles=particles,
        iterations=(5, 10),
        dofs=(7, 10),
        split_steps=5,
        dof_methods=("dls",),
        timed_steps=3,
        warmup_steps=1,
        min_timed_steps=2,
    )
    study = module.run_complexity_study
    monkeypatch.setattr(module, "run_complexity_study", lambda out, quick=False: study(out, tiny))


@pytest.mark.slow
def test_reproduce_quick_end_to_end(tmp_path, monkeypatch):
    # every sweep but ik-han-printed's (15 s of plain numpy: CI's time budget; its method is
    # tested in test_ik_han_printed, its sweep runs in the README's reproduce)
    monkeypatch.setattr(module, "SWEEPS", tuple(s for s in module.SWEEPS if s != "printed"))
    # the complexity study on a tiny grid (its quick grid is 8 s alone; tests/test_complexity*)
    _tiny_complexity(monkeypatch, particles=(5, 10))
    report = reproduce(tmp_path / "out", quick=True)
    assert report == tmp_path / "out" / "report" / "report.md"
    text = report.read_text(encoding="utf-8")
    for case in CASES:
        assert f"## Case `{case.name}`" in text, case.name
    assert "## Complexity study" in text
    assert "Measured on run `dynamic_obstacles`" in text
    index = json.loads((report.parent / "index.json").read_text())
    for item in index["items"]:
        files = item["files"] if "files" in item else [item["file"]]
        for name in files:
            assert (report.parent / name).stat().st_size > 0, name
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (report.parent / link).stat().st_size > 10_000, link
    # Table 2 has measured numbers for every method that ran in the dynamic-obstacles case.
    with (report.parent / "table2.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    summary = (tmp_path / "out" / "runs" / "dynamic_obstacles").glob("**/summary.csv")
    with next(iter(summary)).open(newline="") as handle:
        methods = [row["method"] for row in csv.DictReader(handle)]
    not_measured = ("", "not run", "not implemented")  # not implemented: IK-CLO of ref. [3]
    measured = [r for r in rows if r["position [mm] measured"] not in not_measured]
    assert len(measured) == len(methods)
    timing = json.loads((tmp_path / "out" / "reproduce.json").read_text())
    assert timing["quick"] is True and set(timing["wall_time_s"]) >= {"complexity", "report"}
    # The sweeps: Table 2 and the paper cases over the seeds of the quick seeds spec, and the
    # sensitivity section with one figure per sweep and base.
    assert "## Sensitivity: seeds, PSO size, weights, start branch" in text
    assert "over the seeds of sweep seeds (median [5 %, 95 %] over 3 seeds)" in text
    with (report.parent / "table2_seeds.csv").open(newline="") as handle:
        seed_rows = list(csv.DictReader(handle))
    assert [r["method"] for r in seed_rows] == ["ik-han", "ik-han-grid", "rbf-nn", "rtb-lm"]
    assert all(r["seeds"] == "3" for r in seed_rows)
    for case in ("free_motion", "dynamic_obstacles"):
        assert (report.parent / f"{case}_seeds.csv").is_file()
        for sweep in ("pso_size", "weights", "start_branches"):
            assert (report.parent / f"sweep_{sweep}_{case}.png").is_file()
    assert set(timing["sweeps"]) == set(module.SWEEPS)


@pytest.mark.slow
def test_export_paper_figures_copies_and_indexes_what_the_report_made(tmp_path):
    run = write_tiny_run(tmp_path / "run", n_steps=20)
    report = write_report([run], tmp_path / "report")
    readme = export_paper_figures(report.parent, tmp_path / "paper_figs")
    text = readme.read_text()
    assert REGENERATE_COMMAND in text
    made = {p.name for p in (tmp_path / "paper_figs").iterdir()} - {"README.md"}
    for name in made:
        source = PAPER_FIGS_FILES[name][0]
        assert (tmp_path / "paper_figs" / name).read_bytes() == (
            report.parent / source
        ).read_bytes()
        assert f"| `{name}` |" in text
    assert "fig18b_dynamic_obstacles_convergence.png" in made
    assert "fig21_dynamic_obstacles_manipulability.png" in made
    assert "table2.tex" in made
    # Free-motion figures were not produced by this report: listed as such, not copied.
    assert "fig14ab_free_motion_configurations.png" not in made
    assert "- `fig14ab_free_motion_configurations.png`" in text


@pytest.mark.slow
def test_reproduce_wires_runner_complexity_and_report(tmp_path, monkeypatch):
    """With a stand-in runner (tiny runs from the fixture): configs, layout, report, timing."""
    calls = []

    def execute_plan(plan, out_dir, progress=False, executor=None):
        assert executor is not None  # the methods of a case run on the shared pool
        calls.append(plan)
        return write_tiny_run(out_dir / "run-0", experiment=plan.stem, n_steps=10)

    monkeypatch.setattr(module, "plan_experiment", lambda config, exclude=(): config)
    monkeypatch.setattr(module, "execute_plan", execute_plan)
    cases = (module.ReproduceCase("free_motion", ""), module.ReproduceCase("dynamic_obstacles", ""))
    monkeypatch.setattr(module, "CASES", cases)
    monkeypatch.setattr(module, "SWEEPS", ())
    _tiny_complexity(monkeypatch, particles=(5,))
    experiments = tmp_path / "experiments"
    (experiments / "quick").mkdir(parents=True)
    for case in cases:
        (experiments / f"{case.name}.toml").write_text("")
    (experiments / "quick" / "free_motion.toml").write_text("")
    report = module.reproduce(
        tmp_path / "out",
        quick=True,
        experiments_dir=experiments,
        paper_figs_dir=tmp_path / "paper_figs",
    )
    assert sorted(calls) == sorted(  # the cases run at once, the longest started first
        [experiments / "quick" / "free_motion.toml", experiments / "dynamic_obstacles.toml"]
    )
    text = report.read_text()
    assert "## Case `free_motion`" in text and "## Case `dynamic_obstacles`" in text
    assert "## Complexity study" in text
    timing = json.loads((tmp_path / "out" / "reproduce.json").read_text())
    assert set(timing["wall_time_s"]) == {"pool_start", "cases", "complexity", "report", "total"}
    assert set(timing["case_wall_time_s"]) == {"free_motion", "dynamic_obstacles"}
    assert max(timing["case_wall_time_s"].values()) <= timing["wall_time_s"]["cases"]
    assert timing["cpu_time_s"] > 0 and timing["machine"]["cores"] and timing["date_utc"]
    assert (tmp_path / "paper_figs" / "fig14ab_free_motion_configurations.png").is_file()
    assert (tmp_path / "paper_figs" / "reproduce.json").is_file()  # docs_numbers reads it
    with (tmp_path / "paper_figs" / "cases.csv").open(newline="") as handle:  # and this
        cases = [(row["case"], row["method"]) for row in csv.DictReader(handle)]
    assert {case for case, _ in cases} == {"free_motion", "dynamic_obstacles"} and cases
    assert (
        "These files come from `--quick` runs"
        in (tmp_path / "paper_figs" / "README.md").read_text()
    )
    (experiments / "dynamic_obstacles.toml").unlink()
    with pytest.raises(ConfigError, match=r"dynamic_obstacles\.toml' does not exist"):
        module.reproduce(tmp_path / "again", quick=True, experiments_dir=experiments)


def test_reproduce_runs_every_sweep_on_one_shared_pool(tmp_path, monkeypatch):
    """The quick specs in quick mode, the full ones otherwise, all in one queue on one executor;
    each sweep's time runs from the end of the one before it, so they add up."""
    calls = []

    def run_sweeps(sweeps, executor="local", workers=1, *, yes=False, progress=False, on_end):
        calls.append((sweeps, executor, workers, yes))
        for index in reversed(range(len(sweeps))):  # they may end in any order
            on_end(index, SweepResult(Path(sweeps[index][1])))
        return [SweepResult(Path(out)) for _, out in sweeps]

    monkeypatch.setattr(module, "run_sweeps", run_sweeps)
    opened = []

    @contextlib.contextmanager
    def open_executor(kind, workers):  # no real pool: 11 s of CI for two warm pools
        opened.append((kind, workers))
        yield object(), {}

    monkeypatch.setattr(module, "open_executor", open_executor)
    for quick, folder in ((True, "quick"), (False, "")):
        calls.clear()
        stages: dict[str, float] = {}
        dirs = module._run_sweeps(tmp_path / "sweeps", quick, stages, print, False)
        assert dirs == [tmp_path / "sweeps" / name for name in module.SWEEPS]
        ((sweeps, executor, workers, yes),) = calls  # one call: one queue
        queued = [n for n in module.SWEEPS if n in module.LONG_RUN_SWEEPS]  # longest runs first
        queued += [n for n in module.SWEEPS if n not in module.LONG_RUN_SWEEPS]
        assert queued[0] == "printed"
        assert sweeps == [
            (
                module.SHIPPED_EXPERIMENTS / "sweeps" / folder / f"{name}.toml",
                tmp_path / "sweeps" / name,
            )
            for name in queued
        ]
        assert all(spec.is_file() for spec, _ in sweeps)
        assert not isinstance(executor, str) and workers == module.SWEEP_WORKERS and yes
        assert set(stages) == {"sweeps_pool_start", *(f"sweep_{n}" for n in module.SWEEPS)}
        assert all(seconds >= 0 for seconds in stages.values())
    assert opened == [("local", module.SWEEP_WORKERS)] * 2


def test_cases_run_at_once_on_the_pool_and_the_first_failure_stops_them(tmp_path, monkeypatch):
    """_run_cases: every case in a thread (planned and started longest first), results in case
    order; a failing case terminates the pool and its error is raised once the others ended."""
    import threading
    import time

    class Pool:
        terminated = False

        def terminate(self):
            Pool.terminated = True

    started, overlapping, lock = [], [], threading.Lock()
    running = set()

    def execute_plan(plan, out_dir, progress=False, executor=None):
        with lock:
            started.append(out_dir.name)
            running.add(out_dir.name)
            overlapping.append(len(running))
        time.sleep(1.0 if executor is not None else 0.0)  # all five run at once
        with lock:
            running.discard(out_dir.name)
        if out_dir.name == "static_obstacles" and fail:
            raise ConfigError("static_obstacles broke")
        return out_dir

    monkeypatch.setattr(module, "plan_experiment", lambda config, exclude=(): config)
    monkeypatch.setattr(module, "execute_plan", execute_plan)
    configs = [(case, tmp_path / f"{case.name}.toml") for case in CASES]
    seen: dict[str, float] = {}
    fail = False
    dirs = module._run_cases(
        configs, tmp_path, False, Pool(), lambda t: None, seen.__setitem__, False
    )
    assert dirs == [tmp_path / case.name for case in CASES]
    by_weight = sorted(CASES, key=lambda c: -module.STAGE_WEIGHTS.get(c.name, 1.0))
    assert started == [case.name for case in by_weight] and max(overlapping) == len(CASES)
    assert set(seen) == {case.name for case in CASES} and not Pool.terminated
    fail = True
    with pytest.raises(ConfigError, match="static_obstacles broke"):
        module._run_cases(configs, tmp_path, False, Pool(), lambda t: None, seen.__setitem__, False)
    assert Pool.terminated
    started.clear()  # without a pool: one after the other, in case order
    fail = False
    module._run_cases(configs, tmp_path, False, None, lambda t: None, seen.__setitem__, False)
    assert started == [case.name for case in CASES]


def test_what_reproduce_leaves_out_is_recorded_with_its_reason():
    """plan_experiment(exclude={name: reason}): the left-out methods the config lists are in
    the plan's skipped (the manifest, the report's "Not run" lines), not in its warnings; a
    method that does not apply to the robot says that instead; --quick adds its own."""
    from ssrms_compare.experiment.plan import plan_experiment

    quick = {c.name: c for c in CASES}
    free = module.SHIPPED_EXPERIMENTS / "quick" / "free_motion.toml"
    left = {"ikpy": "because", "ik-locked-grid": "also", "no-such-method": "ignored"}
    plan = plan_experiment(free, exclude=left)
    assert set(plan.methods) >= {"ik-han", "ik-locked"}
    assert not {"ikpy", "ik-locked-grid"} & set(plan.methods)
    assert ("ikpy", "because") in plan.skipped and ("ik-locked-grid", "also") in plan.skipped
    assert not any("no-such-method" in name for name, _ in plan.skipped)
    assert not any("because" in line or "also" in line for line in plan.warnings)
    panda = plan_experiment(module.SHIPPED_EXPERIMENTS / "quick" / "panda_generality.toml",
                            exclude={"ik-locked-grid": "also"})  # fmt: skip
    (reason,) = [why for name, why in panda.skipped if name == "ik-locked-grid"]
    assert reason != "also" and "robot" in reason  # it does not apply to the Panda
    assert plan_experiment(free, exclude=("ikpy",)).skipped == ()  # names only: not recorded
    # reproduce's reasons, full and --quick
    assert set(quick["dynamic_obstacles"].skip_methods) <= set(module.LEFT_OUT)
    for case in CASES:
        assert set(case.quick_skip_methods) <= set(module.QUICK_LEFT_OUT) | set(module.LEFT_OUT)
    assert "--quick" in module.QUICK_LEFT_OUT["ik-locked-grid"]
