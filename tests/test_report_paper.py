"""The statistics behind the report's "Where the paper's results come from" (synthetic data)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssrms_compare.report.analysis import (
    error_stats,
    fig21_sentence,
    joint_step_stats,
    phase_correlations,
    phase_masks,
    sign_verdict,
)


def test_phase_masks_split_at_t_s():
    t = np.array([0.1, 0.2, 0.3, 0.4])
    masks = phase_masks(t, 0.2)
    assert masks["approach"].tolist() == [True, True, False, False]
    assert masks["after t_s"].tolist() == [False, False, True, True]
    assert masks["changes"].tolist() == [False, True, True, True]


def test_phase_correlations_see_opposite_signs_per_window():
    """m rises with X3 before t_s and falls with it after: the windows say so, the whole less."""
    t = np.arange(1, 201) * 0.1
    x3 = np.sin(t)
    m = np.where(t <= 10.0, x3, -x3) + 0.01 * t
    x4 = -m
    r = phase_correlations(t, m, x3, x4, 10.0)
    assert r["approach"][0] > 0.99 and r["approach"][1] < -0.99
    assert r["after t_s"][0] < -0.99
    assert r["whole"][1] == pytest.approx(-1.0)
    np.testing.assert_allclose(r["changes"][1], -1.0)


def test_sign_verdict_and_sentence():
    assert sign_verdict([0.2, 0.3], 1.0) == "all 2"
    assert sign_verdict([0.2, -0.3], 1.0) == "1 of 2"
    assert sign_verdict([-0.2, -0.3], 1.0) == "none"
    assert sign_verdict([math.nan], 1.0) == "undefined"
    text = fig21_sentence(
        "dyn",
        {
            "whole": [(-0.3, 0.4), (-0.1, 0.2)],
            "approach": [(-0.5, 0.6), (-0.4, 0.5)],
            "after t_s": [(0.3, -0.4), (0.2, -0.3)],
            "changes": [(0.7, -0.8), (-0.1, -0.8)],
        },
    )
    assert "the paper's signs on every seed over after t_s" in text
    assert "the opposite signs on every seed over whole, approach" in text
    assert "mixed over changes (X3 1 of 2, X4 all 2" in text


def test_joint_step_stats_per_phase():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    q = np.zeros((5, 7))
    q[1, 0] = 0.1  # approach step of 0.1 rad
    q[2:, 0] = 0.1
    q[4, 3] = 0.02  # a hold step of 0.02 rad
    stats = joint_step_stats(t, q, 2.0)
    assert stats["approach"] == {"max_rad": 0.1, "above": 1.0, "travel_rad": 0.1, "moving": 1.0}
    assert stats["after t_s"]["max_rad"] == pytest.approx(0.02)
    assert stats["after t_s"]["above"] == 0.0
    assert stats["after t_s"]["moving"] == 1.0


def test_error_stats_components_in_millimetres():
    t = np.array([1.0, 2.0, 3.0])
    e = np.array([[1e-3, 0.0, 0.0], [0.0, -2e-3, 0.0], [0.0, 0.0, 1e-12]])
    stats = error_stats(t, e, np.radians([1.0, 0.5, 0.0]), 2.0)
    assert stats["approach"]["max_mm"] == pytest.approx(2.0)
    assert stats["approach"]["y_mm"] == pytest.approx(2.0)
    assert stats["after t_s"]["z_mm"] == pytest.approx(1e-9)
    assert stats["whole"]["rot_deg"] == pytest.approx(1.0)


def test_table_files_carry_title_and_notes(tmp_path):
    """A table's .md file (and `table --format md`) is readable alone: title, table, notes."""
    from ssrms_compare.report.table2 import MeasuredMethod, table2

    m = MeasuredMethod("ik-han", "ik-han", 1e-12, 1e-13, 0.05, 0.04)
    table = table2([m], "dyn", ["a note"], "case dynamic_obstacles, seed 0, cpu, 2 cores")
    paths = table.write(tmp_path)
    md = paths["md"].read_text()
    assert md.startswith("**Table 2 of the paper") and "- a note" in md
    assert "% a note" in paths["tex"].read_text()
    header = paths["csv"].read_text().splitlines()[0]
    assert header.endswith("measured on")
    assert "case dynamic_obstacles, seed 0, cpu, 2 cores" in paths["csv"].read_text()
