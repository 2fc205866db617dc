"""The counted reference implementations of study/opcount.py against the compiled kernels.

A counted reference must give the kernel's result (so its list of operations is the code path
that runs) and its count must be :func:`step_flops` (so the report's counts are those).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssrms_compare.methods import _linalg_kernel as kernel
from ssrms_compare.study.opcount import (
    Counter,
    counted_clo_control,
    counted_dls_velocity,
    counted_jpi_velocity,
    step_flops,
)


@pytest.mark.parametrize("n", [7, 50, 400])
def test_counted_references_are_the_kernels_and_their_counts(n):
    rng = np.random.default_rng(n)
    jacobian, twist = rng.normal(size=(6, n)), rng.normal(size=6)
    lower, upper = np.full(n, -4.7), np.full(n, 4.7)
    q = rng.uniform(-1, 1, n)
    counter = Counter()
    np.testing.assert_allclose(
        counted_jpi_velocity(jacobian, twist, q, lower, upper, 1e-10, 0.1, counter),
        kernel.jpi_velocity(jacobian, twist, q, lower, upper, 1e-10, 0.1, 2.0),
        rtol=1e-10,
        atol=1e-12,
    )
    assert counter.total == pytest.approx(step_flops("jpi", n))
    jlog = np.eye(6) + 0.1 * rng.normal(size=(6, 6))
    counter = Counter()
    np.testing.assert_allclose(
        counted_dls_velocity(jlog, jacobian, twist, 1e-10, counter),
        kernel.dls_velocity(jlog, jacobian, twist, 1e-10, np.eye(6)),
        rtol=1e-10,
        atol=1e-12,
    )
    assert counter.total == pytest.approx(step_flops("dls", n))
    sqrt_q = np.sqrt(rng.uniform(0.5, 2.0, 6))[:, None]
    scale_rows = sqrt_q / math.sqrt(1e-4)
    counter = Counter()
    np.testing.assert_allclose(
        counted_clo_control(jacobian, twist, scale_rows, sqrt_q, 1e-12, 1e-4, counter),
        kernel.clo_control(jacobian, twist, scale_rows, sqrt_q, 1e-12, 1e-4),
        rtol=1e-9,
        atol=1e-12,
    )
    assert counter.total == pytest.approx(step_flops("ik-clo", n))


def test_counts_are_linear_in_n_where_eqs_60_61_are_not():
    """Our jpi and ik-clo never form an n x n matrix: their counts grow as n; qp's as n^3."""
    small, large = 200, 400
    for method in ("jpi", "ik-clo", "dls"):
        ratio = step_flops(method, large) / step_flops(method, small)
        assert 1.5 < ratio < 2.05
    assert step_flops("qp", large) / step_flops("qp", small) > 7.0


def test_counting_floats_count_each_operation_once():
    """The counting float on a known expression: 2 multiplications, 1 addition, 1 division."""
    from ssrms_compare.study import opcount

    tally = opcount._Tally()
    opcount._TALLY = tally
    try:
        x, y = opcount._Counted(3.0), opcount._Counted(4.0)
        value = (x * y + 2.0 * x) / y - abs(-x)
        root = opcount._CountedMath.sqrt(x * x)
    finally:
        opcount._TALLY = None
    assert value == (3.0 * 4.0 + 6.0) / 4.0 - 3.0 and root == 3.0
    assert tally.counts == {
        ("search", "mul"): 3,
        ("search", "add"): 2,
        ("search", "div"): 1,
        ("search", "sqrt"): 1,
    }


def test_han_count_runs_the_kernels_path_and_scales_with_the_swarm():
    """The counted IK-HAN step gives the compiled step's joints; its evaluations are the swarm's.

    A PSO step evaluates particles x (1 + generations) candidates (the kernel's own counter),
    plus the result's report evaluations; the cost of one evaluation does not depend on the
    swarm, so the fitness work grows with the swarm exactly as the evaluations do.
    """
    from ssrms_compare.ik_han import closed_form, fitness
    from ssrms_compare.study.opcount import han_step_count

    small = han_step_count(particles=8, iterations=4)
    large = han_step_count(particles=16, iterations=4)
    # The compiled functions and the modules' math are back after the counted call.
    assert hasattr(fitness.candidate, "py_func") and closed_form.math is math
    for count, particles in ((small, 8), (large, 16)):
        assert count["max_joint_difference_rad"] < 1e-12
        assert count["evaluations"] == particles * (1 + 4)
        extra = count["evaluations_counted"] - count["evaluations"]
        assert 1 <= extra <= 3  # the report evaluations of the result
        parts = count["closed_form_per_evaluation"] + count["fitness_per_evaluation"]
        assert parts == pytest.approx(count["ops_per_evaluation"])
        assert 100 < count["ops_per_evaluation"] < 1000
    # The result's report evaluations (every task, every angle) cost more than a search's:
    # a tenth of the mean at this swarm size.
    assert large["ops_per_evaluation"] == pytest.approx(small["ops_per_evaluation"], rel=0.1)
    evaluated = [c["step_ops"] - c["search_ops"] for c in (small, large)]
    assert evaluated[1] / evaluated[0] == pytest.approx(
        large["evaluations_counted"] / small["evaluations_counted"], rel=0.1
    )


def test_the_documented_ik_han_counts_are_the_counted_ones():
    """docs/baselines.md's table of IK-HAN's operations is what han_step_count counts."""
    from conftest import REPO

    from ssrms_compare.study.formulas import flops_eq59
    from ssrms_compare.study.opcount import han_step_count, han_swarm_ops

    text = (REPO / "docs" / "baselines.md").read_text(encoding="utf-8")
    for particles, iterations in ((15, 15), (5, 9)):
        c = han_swarm_ops(particles, iterations)
        row = (
            f"| {particles} x {iterations} | {c['evaluations']:.0f} | "
            f"{c['evaluations_counted']:.0f} | {c['closed_form_per_evaluation']:.1f} | "
            f"{c['fitness_per_evaluation']:.1f} | {c['step_ops']:,.0f} | "
            f"{float(flops_eq59(particles, iterations)):.1f} |"
        )
        assert row in text
    with_x2 = han_step_count(15, 15, obstacles=True)
    assert (
        f"| 15 x 15, X2 exact (two spheres) | {with_x2['evaluations']:.0f} | "
        f"{with_x2['evaluations_counted']:.0f} | {with_x2['closed_form_per_evaluation']:.1f} | "
        f"{with_x2['fitness_per_evaluation']:.1f} | {with_x2['step_ops']:,.0f} |"
    ) in text
