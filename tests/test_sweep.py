"""Sweeps: spec validation, resumption, failed runs, Dask, and the seed statistics."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ssrms_compare.cli import main
from ssrms_compare.errors import ConfigError, InvalidInputError
from ssrms_compare.experiment import load_config, run_experiment
from ssrms_compare.experiment.catalog import SHIPPED_EXPERIMENTS
from ssrms_compare.experiment.schema import config_to_dict
from ssrms_compare.rundir.atomic import write_csv
from ssrms_compare.rundir.read import read_csv, read_manifest
from ssrms_compare.study.sweep import config_hash, plan_sweep, run_sweep, run_sweeps
from ssrms_compare.study.sweep_spec import apply_override, load_spec
from ssrms_compare.study.sweep_stats import fitness_columns, seed_statistics, spread

SMOKE_Q0 = list(load_config(SHIPPED_EXPERIMENTS / "smoke.toml").start.q0)  # the shipped start
TIMING = ("step_time", "wall_time", "started_utc", "time_s")


def write_spec(path: Path, body: str) -> Path:
    path.write_text(body, encoding="utf-8")
    return path


def small_spec(tmp_path: Path, grid: str = '"options.ik-han.particles" = [4, 6]') -> Path:
    return write_spec(
        tmp_path / "small.toml",
        f"""
[sweep]
base = "smoke"
methods = ["ik-han", "ik-han-grid"]
seeds = 2
[grid]
{grid}
""",
    )


def untimed(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if not any(t in k for t in TIMING)} for row in rows]


# ---------------------------------------------------------------------- specs
def test_apply_override_sets_nested_keys_and_array_elements():
    data = {"a": {"b": 1}, "segments": [{"end_s": 1.0}, {"end_s": 2.0}]}
    apply_override(data, "a.b", 5)
    apply_override(data, "options.ik-han.particles", 7)  # missing tables are created
    apply_override(data, "segments[1].end_s", 3.0)
    assert data == {
        "a": {"b": 5},
        "options": {"ik-han": {"particles": 7}},
        "segments": [{"end_s": 1.0}, {"end_s": 3.0}],
    }
    with pytest.raises(ValueError, match=r"no element \[2\]"):
        apply_override(data, "segments[2].end_s", 1.0)
    with pytest.raises(ValueError, match="not a table"):
        apply_override(data, "a.b.c", 1)


def test_plan_expands_bases_grid_and_zip_with_stable_ids(tmp_path):
    spec = write_spec(
        tmp_path / "s.toml",
        """
[sweep]
base = ["smoke", "quick/free_motion"]
methods = ["ik-han"]
seeds = [3, 5]
[grid]
"options.ik-han.particles" = [4, 6, 8]
[zip]
label = ["few", "many"]
"options.ik-han.iterations" = [2, 9]
"safety.safety_margin_m" = [0.05, 0.1]
""",
    )
    plan = plan_sweep(spec)
    assert len(plan.runs) == 2 * 3 * 2 * 2 and plan.n_points == 12
    first = plan.runs[0]
    assert first.base == "smoke" and first.seed == 3 and first.label == "few"
    assert dict(first.overrides) == {
        "options.ik-han.particles": 4,
        "options.ik-han.iterations": 2,
        "safety.safety_margin_m": 0.05,
    }
    assert plan.runs[1].seed == 5 and plan.runs[1].point_id == first.point_id
    assert plan.runs[2].label == "many" and plan.runs[2].point_id != first.point_id
    again = plan_sweep(spec)
    assert [r.run_id for r in again.runs] == [r.run_id for r in plan.runs]
    assert len({r.run_id for r in plan.runs}) == len(plan.runs)
    # The id is the hash of the resolved config, derived here without the spec machinery.
    smoke = load_config(first.where)
    config = smoke.replace(
        seed=3,
        methods=("ik-han",),
        method_options={"ik-han": {"particles": 4, "iterations": 2}},
    )
    assert first.run_id == config_hash(config_to_dict(config))[:16]
    assert first.config_hash == config_hash(config_to_dict(config))


BAD_SPECS = [
    ('[sweep]\nbase = "smoke"\nseed = 3\n', "unknown key 'sweep.seed'"),
    ('[sweep]\nbase = "smoke"\n[grids]\n"a" = [1]\n', "unknown key 'grids'"),
    ('[sweep]\nbase = "no_such_case"\n', "key 'sweep.base' = \"no_such_case\""),
    ('[sweep]\nbase = "smoke"\nseeds = -1\n', "key 'sweep.seeds'"),
    ('[sweep]\nbase = "smoke"\nmethods = ["ik-hann"]\n', "unknown method 'ik-hann'"),
    (
        '[sweep]\nbase = "smoke"\n[grid]\n"trajectory.dtt" = [0.1]\n',
        "key 'grid.\"trajectory.dtt\"' = 0.1: base 'smoke': unknown key 'trajectory.dtt'",
    ),
    (
        '[sweep]\nbase = "smoke"\n[grid]\n"options.ik-han.particlez" = [5]\n',
        "key 'grid.\"options.ik-han.particlez\"' = 5: base 'smoke': key 'options.ik-han'",
    ),
    (
        '[sweep]\nbase = "smoke"\n[grid]\n"trajectory.dt_s" = ["fast"]\n',
        "key 'grid.\"trajectory.dt_s\"' = \"fast\": base 'smoke': key 'trajectory.dt_s' must be",
    ),
    (
        '[sweep]\nbase = "smoke"\n[grid]\n"trajectory.segments[7].end_s" = [1.0]\n',
        "has no element [7]",
    ),
    ('[sweep]\nbase = "smoke"\n[grid]\n"safety.safety_margin_m" = 0.1\n', "non-empty list"),
    ('[sweep]\nbase = "smoke"\n[grid]\n"experiment.seed" = [1, 2]\n', "use 'sweep.seeds'"),
    (
        '[sweep]\nbase = "smoke"\n[zip]\n"safety.safety_margin_m" = [0.1, 0.2]\n'
        '"options.ik-han.particles" = [5]\n',
        "key 'zip' lists must have one length",
    ),
]


@pytest.mark.parametrize(("body", "expected"), BAD_SPECS)
def test_a_bad_spec_is_one_line_naming_file_key_and_value(tmp_path, capsys, body, expected):
    spec = write_spec(tmp_path / "bad.toml", body)
    with pytest.raises(ConfigError) as info:
        load_spec(spec)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{spec}: ")
    assert expected in message
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == f"ssrms-compare: error: {message}"
    assert not out.exists()  # nothing written


def test_a_plan_of_too_many_runs_needs_yes(tmp_path, capsys):
    spec = write_spec(tmp_path / "big.toml", '[sweep]\nbase = "smoke"\nseeds = 201\n')
    out = tmp_path / "out"
    with pytest.raises(InvalidInputError, match="201 runs .* more than 200: pass --yes"):
        run_sweep(spec, out)
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    assert "pass --yes" in capsys.readouterr().err and not out.exists()


def test_every_shipped_spec_is_valid():
    shipped = Path(__file__).resolve().parents[1] / "ssrms_compare" / "experiments" / "sweeps"
    specs = sorted(shipped.glob("*.toml")) + sorted(shipped.glob("quick/*.toml"))
    assert {p.stem for p in specs} == {
        "seeds",
        "pso_size",
        "weights",
        "start_branches",
        "offsets",
        "avoidance",
        "fig21_seeds",
        "hold_swarms",
        "printed",
        "printed_free_motion",
        "printed_seeds",
    }
    assert len(specs) == 20  # 11 full specs, 9 quick ones
    for path in specs:
        plan = plan_sweep(path)
        assert 1 <= len(plan.runs) <= 200, path


# ---------------------------------------------------------------------- running
def test_a_run_of_a_sweep_equals_the_same_run_made_directly(tmp_path):
    spec = small_spec(tmp_path)
    result = run_sweep(spec, tmp_path / "sweep")
    assert len(result.done) == 4 and not result.failed and not result.skipped
    run = plan_sweep(spec).runs[3]  # particles 6, seed 1
    assert dict(run.overrides) == {"options.ik-han.particles": 6} and run.seed == 1
    smoke = load_config(run.where)
    config = smoke.replace(
        seed=1,
        methods=("ik-han", "ik-han-grid"),
        method_options={**smoke.method_options, "ik-han": {"particles": 6}},
    )
    direct = run_experiment(config, tmp_path / "direct")
    swept = tmp_path / "sweep" / "points" / run.run_id
    assert untimed(read_csv(swept / "summary.csv")) == untimed(read_csv(direct / "summary.csv"))
    assert read_manifest(swept)["method_options"]["ik-han"]["particles"] == 6
    # sweep.csv: one row per run x method, the override as a column, the summary after it.
    rows = read_csv(tmp_path / "sweep" / "sweep.csv")
    assert len(rows) == 8
    mine = [r for r in rows if r["run"] == run.run_id]
    assert [r["method"] for r in mine] == ["ik-han", "ik-han-grid"]
    assert mine[0]["options.ik-han.particles"] == "6" and mine[0]["seed"] == "1"
    summary = read_csv(direct / "summary.csv")
    assert mine[0]["pos_err_max_mm"] == summary[0]["pos_err_max_mm"]
    assert float(mine[1]["fitness_gap"]) == 0.0  # the grid against itself
    manifest = json.loads((tmp_path / "sweep" / "manifest.json").read_text())
    assert manifest["kind"] == "sweep" and manifest["status"] == "complete"
    assert manifest["n_runs"] == 4 and manifest["executor"] == "local"
    assert sorted(manifest["done"]) == sorted(r.run_id for r in plan_sweep(spec).runs)


def test_sweeps_on_one_queue_equal_the_same_sweeps_one_after_the_other(tmp_path):
    """run_sweeps: two sweeps sharing a run of the same config (same id) on one pool of two
    workers give the sweep.csv and points of run_sweep on each; each ends once, in order."""
    first = small_spec(tmp_path)
    second = write_spec(
        tmp_path / "other.toml",
        '[sweep]\nbase = "smoke"\nmethods = ["ik-han"]\nseeds = 2\n'
        '[grid]\n"options.ik-han.particles" = [6]\n',
    )
    shared = {r.config_hash for r in plan_sweep(first).runs} & {
        r.config_hash for r in plan_sweep(second).runs
    }
    assert not shared  # methods differ, so do the configs; the same out name below
    ended = []
    results = run_sweeps(
        [(first, tmp_path / "a"), (second, tmp_path / "b"), (first, tmp_path / "c")],
        workers=2,
        on_end=lambda index, result: ended.append((index, len(result.done))),
    )
    assert sorted(ended) == [(0, 4), (1, 2), (2, 4)] and len(ended) == 3
    assert [len(r.done) for r in results] == [4, 2, 4] and not any(r.failed for r in results)
    # "a" and "c" ran the same runs (same ids) in one queue: both complete, equal to run_sweep.
    alone = run_sweep(first, tmp_path / "alone")
    for name in ("a", "c"):
        assert untimed(read_csv(tmp_path / name / "sweep.csv")) == untimed(
            read_csv(tmp_path / "alone" / "sweep.csv")
        )
        manifest = json.loads((tmp_path / name / "manifest.json").read_text())
        assert manifest["status"] == "complete" and sorted(manifest["done"]) == sorted(alone.done)
    assert json.loads((tmp_path / "b" / "manifest.json").read_text())["n_runs"] == 2
    # A repeated directory is refused before anything runs or is written.
    with pytest.raises(InvalidInputError, match="two sweeps write to"):
        run_sweeps([(first, tmp_path / "d"), (second, tmp_path / "d")])
    assert not (tmp_path / "d").exists()


def test_a_rerun_does_no_work_and_a_lost_run_is_redone(tmp_path):
    spec = small_spec(tmp_path)
    out = tmp_path / "sweep"
    run_sweep(spec, out)
    before = {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    again = run_sweep(spec, out)
    assert again.done == [] and len(again.skipped) == 4
    after = {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    assert after.keys() == before.keys()
    for path, content in before.items():
        if path.name != "manifest.json" or path.parent != out:
            assert after[path] == content, path  # the runs and sweep.csv are untouched
    # A lost run (an interrupted sweep) and a stale one (another config) are run again.
    lost, stale = plan_sweep(spec).runs[:2]
    (out / "points" / lost.run_id / "summary.csv").unlink()
    manifest = json.loads((out / "points" / stale.run_id / "manifest.json").read_text())
    manifest["config"]["seed"] = 99
    (out / "points" / stale.run_id / "manifest.json").write_text(json.dumps(manifest))
    third = run_sweep(spec, out)
    assert sorted(third.done) == sorted([lost.run_id, stale.run_id])
    assert (out / "sweep.csv").read_bytes().count(b"\n") == 9
    assert untimed(read_csv(out / "sweep.csv")) == untimed(read_csv_bytes(before, out))
    assert not [p for p in (out / "points").iterdir() if p.name.startswith(".")]


def test_an_interrupted_sweep_keeps_the_finished_runs(tmp_path, monkeypatch):
    from ssrms_compare.study import sweep as sweep_module

    spec = small_spec(tmp_path)
    out = tmp_path / "sweep"
    publish = sweep_module._publish
    calls = []

    def interrupt_third(points_dir, run_id, *args):
        calls.append(run_id)
        if len(calls) == 3:
            raise KeyboardInterrupt
        publish(points_dir, run_id, *args)

    monkeypatch.setattr(sweep_module, "_publish", interrupt_third)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "interrupted" and manifest["done"] == calls[:2]
    rows = read_csv(out / "sweep.csv")
    assert [r["status"] for r in rows] == ["done"] * 4 + ["missing"] * 4
    monkeypatch.setattr(sweep_module, "_publish", publish)
    resumed = run_sweep(spec, out)
    assert resumed.skipped == calls[:2] and len(resumed.done) == 2
    assert not [p for p in (out / "points").iterdir() if p.name.startswith(".")]


def read_csv_bytes(files: dict[Path, bytes], out: Path) -> list[dict[str, str]]:
    copy = out.parent / "before.csv"
    copy.write_bytes(files[out / "sweep.csv"])
    return read_csv(copy)


def test_a_failed_run_is_recorded_and_the_others_go_on(tmp_path, capsys):
    outside = [10.0, *SMOKE_Q0[1:]]  # joint 1 beyond its limit: the runner rejects it
    spec = write_spec(
        tmp_path / "fail.toml",
        f"""
[sweep]
base = "smoke"
methods = ["dls"]
[grid]
"start.q0" = [{SMOKE_Q0}, {outside}]
""",
    )
    out = tmp_path / "sweep"
    assert main(["sweep", str(spec), "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "failed: ConfigError:" in err and "outside the joint limits" in err
    good, bad = plan_sweep(spec).runs
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and manifest["done"] == [good.run_id]
    assert [f["run"] for f in manifest["failed"]] == [bad.run_id]
    assert "outside the joint limits" in manifest["failed"][0]["reason"]
    assert not (out / "points" / bad.run_id).exists()
    rows = read_csv(out / "sweep.csv")
    assert [(r["run"], r["status"]) for r in rows] == [
        (good.run_id, "done"),
        (bad.run_id, "failed"),
    ]
    assert "outside the joint limits" in rows[1]["reason"] and rows[1]["pos_err_max_mm"] == ""
    again = run_sweep(spec, out)  # the failed run is tried again, the complete one skipped
    assert again.skipped == [good.run_id] and [r for r, _ in again.failed] == [bad.run_id]


def test_a_sweep_on_a_local_pool_gives_the_serial_results(tmp_path):
    spec = small_spec(tmp_path)
    run_sweep(spec, tmp_path / "serial")
    pool = run_sweep(spec, tmp_path / "pool", executor="local", workers=2)
    assert len(pool.done) == 4 and not pool.failed
    assert untimed(read_csv(tmp_path / "pool" / "sweep.csv")) == untimed(
        read_csv(tmp_path / "serial" / "sweep.csv")
    )
    manifest = json.loads((tmp_path / "pool" / "manifest.json").read_text())
    assert manifest["executor"] == "local" and manifest["workers"] == 2


@pytest.mark.slow
def test_a_sweep_on_a_dask_local_cluster_gives_the_serial_results(tmp_path):
    pytest.importorskip("distributed")
    spec = small_spec(tmp_path)
    serial = run_sweep(spec, tmp_path / "serial")
    dask = run_sweep(spec, tmp_path / "dask", executor="dask", workers=2)
    assert sorted(dask.done) == sorted(serial.done) and not dask.failed
    assert untimed(read_csv(tmp_path / "dask" / "sweep.csv")) == untimed(
        read_csv(tmp_path / "serial" / "sweep.csv")
    )
    manifest = json.loads((tmp_path / "dask" / "manifest.json").read_text())
    assert manifest["executor"] == "dask" and manifest["workers"] == 2
    assert manifest["scheduler"] == "LocalCluster" and len(manifest["worker_machines"]) == 2


# ---------------------------------------------------------------------- statistics
def test_spread_is_median_and_linear_percentiles():
    values = [3, 1, 4, 1, 5, 9, 2, 6, 5, 3]
    # Sorted 1 1 2 3 3 4 5 5 6 9: the median is (3 + 4) / 2; the 5th percentile sits at
    # rank 0.05 * 9 = 0.45 between 1 and 1, the 95th at rank 8.55: 6 + 0.55 * (9 - 6).
    assert spread(values) == pytest.approx((3.5, 1.0, 7.65))
    assert spread([2.0, math.nan, None]) == (2.0, 2.0, 2.0)
    assert spread([]) is None


def test_seed_statistics_group_by_point_and_method():
    rows = []
    for point, offset in (("p1", 0.0), ("p2", 100.0)):
        for seed in range(5):
            for method, scale in (("ik-han", 1.0), ("rbf-nn", 2.0)):
                rows.append(
                    {
                        "point": point,
                        "base": "b",
                        "label": "",
                        "options.x": point,
                        "seed": str(seed),
                        "run": f"{point}{seed}",
                        "method": method,
                        "status": "done",
                        "pos_err_max_mm": str(offset + scale * seed),
                        "fitness_gap": "" if method == "rbf-nn" else str(seed / 10),
                    }
                )
    rows.append({**rows[0], "status": "failed", "pos_err_max_mm": "1e9", "seed": "9"})
    table = seed_statistics(rows, metrics=("pos_err_max_mm", "fitness_gap"))
    assert [(t["point"], t["method"]) for t in table] == [
        ("p1", "ik-han"),
        ("p1", "rbf-nn"),
        ("p2", "ik-han"),
        ("p2", "rbf-nn"),
    ]
    # p2 / rbf-nn: 100 + 2 * (0..4) = 100, 102, 104, 106, 108: median 104, p5 at rank 0.2
    # (100.4), p95 at rank 3.8 (107.6). The failed row is left out.
    last = table[3]
    assert last["n_seeds"] == 5 and last["options.x"] == "p2"
    assert (last["pos_err_max_mm_median"], last["pos_err_max_mm_p5"]) == pytest.approx(
        (104.0, 100.4)
    )
    assert last["pos_err_max_mm_p95"] == pytest.approx(107.6)
    assert last["fitness_gap_median"] is None
    assert table[0]["fitness_gap_median"] == pytest.approx(0.2)


def test_fitness_columns_against_a_hand_computation(tmp_path):
    columns = ["step", "extra_fitness"]
    write_csv(tmp_path / "steps" / "ik-han.csv", columns, enumerate([1.0, 2.0, None, 4.0]))
    write_csv(tmp_path / "steps" / "ik-han-grid.csv", columns, enumerate([0.5, 1.0, 1.0, 2.0]))
    write_csv(tmp_path / "steps" / "dls.csv", ["step"], [[0], [1], [2], [3]])
    got = fitness_columns(tmp_path, ["ik-han", "ik-han-grid", "dls"])
    # Mean of 1, 2, 4; gap over the steps both found: (0.5 + 1 + 2) / 3.
    assert got["ik-han"]["fitness_mean"] == pytest.approx(7.0 / 3.0)
    assert got["ik-han"]["fitness_gap"] == pytest.approx(3.5 / 3.0)
    assert got["ik-han-grid"] == {"fitness_mean": pytest.approx(1.125), "fitness_gap": 0.0}
    assert got["dls"] == {"fitness_mean": None, "fitness_gap": None}
    assert np.isfinite(got["ik-han"]["fitness_gap"])


def test_sweep_without_out_writes_runs_sweeps_name_and_prints_a_line_per_run(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    spec = write_spec(
        tmp_path / "tiny.toml",
        '[sweep]\nbase = "smoke"\nmethods = ["dls"]\nseeds = 2\n',
    )
    assert main(["sweep", str(spec)]) == 0
    captured = capsys.readouterr()
    assert (tmp_path / "runs" / "sweeps" / "tiny" / "sweep.csv").is_file()
    assert f"sweep directory: {Path('runs') / 'sweeps' / 'tiny'}" in captured.out
    lines = [line for line in captured.err.splitlines() if line.startswith("sweep tiny: ")]
    assert len(lines) == 2 and "(1/2 runs)" in lines[0] and "(2/2 runs)" in lines[1]
    assert all(" done " in line and "elapsed" in line for line in lines)
