"""The solve-mode success criterion of the runner."""

from __future__ import annotations

import numpy as np

from ssrms_compare.experiment.metrics import solve_success


def test_a_solution_outside_the_limits_is_not_a_success():
    columns = {
        "pos_err_m": np.array([1e-7, 1e-7, 2e-6, 1e-7]),
        "rot_err_rad": np.array([1e-7, 1e-7, 1e-7, 3e-6]),
        "limit_margin_rad": np.array([0.3, -0.01, 0.3, 0.3]),
    }
    np.testing.assert_array_equal(solve_success(columns, (1e-6, 1e-6)), [True, False, False, False])
