"""Reliability, round three (issue 20): counted sweeps, validated readers, one-line errors."""

from __future__ import annotations

import time
import tracemalloc

import pytest

from ssrms_compare.errors import InvalidInputError


# ---------------------------------------------------------------------- count before validate
def _huge_spec(tmp_path, values_per_axis: int = 100):
    values = ", ".join(str(0.001 * (i + 1)) for i in range(values_per_axis))
    counts = ", ".join(str(i + 1) for i in range(values_per_axis))
    spec = tmp_path / "huge.toml"
    spec.write_text(
        '[sweep]\nbase = "smoke"\nmethods = ["dls"]\nseeds = 1\n[grid]\n'
        f'"options.dls.damping" = [{values}]\n'
        f'"options.dls.max_iterations" = [{counts}]\n'
        f'"options.dls.step_iterations" = [{counts}]\n'
    )
    return spec


def test_a_million_point_sweep_is_refused_at_once_with_flat_memory(tmp_path):
    from ssrms_compare.study.sweep import run_sweep

    spec = _huge_spec(tmp_path)
    tracemalloc.start()
    clock = time.perf_counter()
    with pytest.raises(InvalidInputError, match=r"has 1000000 runs \(1000000 points x 1 seeds\)"):
        run_sweep(spec, tmp_path / "out")
    elapsed = time.perf_counter() - clock
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert elapsed < 1.0
    assert peak < 5e6  # bytes: the grid is counted, never expanded
    assert not (tmp_path / "out").exists()


def test_count_runs_is_the_number_of_expanded_points(tmp_path):
    from ssrms_compare.study.sweep_spec import expand_points, load_spec

    spec = load_spec(_huge_spec(tmp_path, 3))
    assert spec.n_runs == len(expand_points(spec)) * len(spec.seeds) == 27
