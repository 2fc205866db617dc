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
