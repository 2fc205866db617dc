"""Sweep statistics in ``table`` and ``report``: a tiny sweep directory written by hand.

The sweep directory (``manifest.json`` with ``kind = "sweep"`` and ``sweep.csv``) is written
here with known values, so the medians and the [5 %, 95 %] ranges are checked against a hand
computation of the linear interpolation between order statistics; no run is made.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from ssrms_compare.cli import main
from ssrms_compare.report import write_report
from ssrms_compare.report.figures.sensitivity import Spread, sensitivity_plot
from ssrms_compare.report.sweep_tables import load_sweep, sweep_table

COLUMNS = [
    "point",
    "base",
    "label",
    "options.ik-han.particles",
    "seed",
    "run",
    "method",
    "status",
    "reason",
    "pos_err_max_mm",
    "rot_err_max_deg",
    "step_time_median_us",
    "min_clearance_m",
    "fitness_gap",
]

# Errors of ik-han at particles 5 over seeds 0, 1, 2: [4, 1, 2] mm (sorted 1, 2, 4).
# By hand: median 2; p5 at rank 0.05 * 2 = 0.1: 1 + 0.1 * (2 - 1) = 1.1;
# p95 at rank 1.9: 2 + 0.9 * (4 - 2) = 3.8.
VALUES = {
    ("a", "ik-han"): [(4.0, 0.4, 30.0, 0.050, 0.02), (1.0, 0.1, 10.0, 0.070, 0.01),
                      (2.0, 0.2, 20.0, 0.060, 0.03)],
    ("a", "ik-han-grid"): [(1.0, 0.1, 100.0, 0.060, 0.0)] * 3,
    ("b", "ik-han"): [(3.0, 0.3, 40.0, 0.055, 0.005), (5.0, 0.5, 60.0, 0.065, 0.001),
                      (9.0, 0.9, 50.0, 0.045, 0.002)],
    ("b", "ik-han-grid"): [(2.0, 0.1, 120.0, 0.060, 0.0)] * 3,
}  # fmt: skip


def _write_sweep(directory, failed_seed=None):
    directory.mkdir(parents=True)
    rows = []
    for (point, method), seeds in VALUES.items():
        particles = {"a": 5, "b": 25}[point]
        for seed, values in enumerate(seeds):
            status = "failed" if seed == failed_seed and point == "b" else "done"
            metrics = dict(zip(COLUMNS[9:], values, strict=True))
            if status == "failed":
                metrics = dict.fromkeys(metrics, "")
            rows.append(
                {
                    "point": point,
                    "base": "quick/dynamic_obstacles",
                    "label": "",
                    "options.ik-han.particles": particles,
                    "seed": seed,
                    "run": f"{point}{seed}",
                    "method": method,
                    "status": status,
                    "reason": "boom" if status == "failed" else "",
                    **metrics,
                }
            )
    with (directory / "sweep.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    manifest = {"kind": "sweep", "format": 1, "n_points": 2, "n_runs": 6, "status": "complete"}
    (directory / "manifest.json").write_text(json.dumps(manifest))
    return directory


def test_sweep_table_is_median_and_range_over_seeds_by_hand(tmp_path):
    sweep = load_sweep(_write_sweep(tmp_path / "pso"))
    table = sweep_table("t", "tiny", sweep.rows)
    assert table.header[:3] == ("ik-han.particles", "method", "seeds")
    assert table.column("ik-han.particles") == ["5", "5", "25", "25"]
    assert table.column("seeds") == ["3"] * 4
    assert table.column("pos. max [mm]")[0] == "2 [1.1, 3.8]"
    # A constant value over seeds: the range collapses onto it.
    assert table.column("pos. max [mm]")[1] == "1 [1, 1]"
    # Point b, ik-han: errors 3, 5, 9 -> median 5, p5 3 + 0.1 * 2 = 3.2, p95 5 + 0.9 * 4 = 8.6.
    assert table.column("pos. max [mm]")[2] == "5 [3.2, 8.6]"
    # Times 30, 10, 20 us: 20 [11.0, 29.0]; clearance in mm: 60 [51.0, 69.0].
    assert table.column("time median [us]")[0] == "20.0 [11.0, 29.0]"
    assert table.column("min. clearance [mm]")[0] == "60.0 [51.0, 69.0]"
    assert table.column("fitness gap to ik-han-grid")[0] == "0.02 [0.011, 0.029]"
    assert "over 3 seeds" in table.title


def test_a_failed_seed_is_left_out_of_the_statistics(tmp_path):
    sweep = load_sweep(_write_sweep(tmp_path / "pso", failed_seed=2))
    table = sweep_table("t", "tiny", sweep.rows)
    assert table.column("seeds") == ["3", "3", "2", "2"]
    # Point b, ik-han, seeds 0 and 1: errors 3, 5 -> median 4, p5 3.1, p95 4.9.
    assert table.column("pos. max [mm]")[2] == "4 [3.1, 4.9]"
    assert "over 2/3 seeds" in table.title


def test_cli_table_on_a_sweep_prints_the_statistics(tmp_path, capsys):
    directory = _write_sweep(tmp_path / "pso")
    assert main(["table", str(directory), "--format", "csv"]) == 0
    rows = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    assert [r["method"] for r in rows] == ["ik-han", "ik-han-grid"] * 2
    assert rows[2]["pos. max [mm]"] == "5 [3.2, 8.6]"
    assert main(["table", str(directory), "--format", "latex"]) == 0
    assert "\\begin{tabular}" in capsys.readouterr().out


@pytest.mark.slow
def test_report_on_a_sweep_draws_one_sensitivity_figure_per_base(tmp_path):
    directory = _write_sweep(tmp_path / "pso_size")
    report = write_report([directory], tmp_path / "report")
    text = report.read_text()
    assert "### PSO size: particles x generations" in text
    assert "## Table 2" not in text  # a report of sweeps only
    figure = report.parent / "sweep_pso_size_dynamic_obstacles.png"
    assert figure.stat().st_size > 10_000
    assert f"]({figure.name})" in text
    with (report.parent / "sweep_pso_size.csv").open(newline="") as handle:
        assert len(list(csv.DictReader(handle))) == 4
    index = json.loads((report.parent / "index.json").read_text())
    assert index["sweeps"] == [{"directory": "pso_size", "bases": ["dynamic_obstacles"]}]


def test_sensitivity_plot_draws_median_and_range_as_error_bars():
    fig = sensitivity_plot(
        [5, 25],
        {"ik-han": Spread([2.0, 5.0], [1.1, 3.2], [3.8, 8.6])},
        xlabel="particles",
        ylabel="pos. max [mm]",
    )
    ax = fig.axes[0]
    (container,) = ax.containers
    line, _, (bars,) = container
    np.testing.assert_allclose(line.get_xdata(), [5, 25])
    np.testing.assert_allclose(line.get_ydata(), [2.0, 5.0])
    segments = bars.get_segments()
    np.testing.assert_allclose([s[:, 1] for s in segments], [[1.1, 3.8], [3.2, 8.6]])
    assert ax.get_xlabel() == "particles"
    with pytest.raises(ValueError, match="2 values for 3 x positions"):
        sensitivity_plot(
            ["a", "b", "c"], {"m": Spread([1, 2], [1, 2], [1, 2])}, xlabel="x", ylabel="y"
        )
