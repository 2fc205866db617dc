"""The method interface, the registry and the contract every registered method keeps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import (
    InvalidInputError,
    MethodNotApplicableError,
    SolverNotInstalledError,
    UnknownMethodError,
    UnknownOptionError,
    make_method,
    method_descriptions,
    method_names,
    position_error,
)


def test_registry_lists_dls_with_a_description():
    assert "dls" in method_names()
    assert all(method_descriptions()[name] for name in method_names())


def test_unknown_method_names_the_known_ones(ssrms):
    with pytest.raises(UnknownMethodError, match="unknown method 'nope'; known methods: .*dls"):
        make_method("nope", ssrms)


def test_unknown_and_badly_typed_options(ssrms):
    with pytest.raises(UnknownOptionError, match=r"unknown option\(s\) \['dampng'\]"):
        make_method("dls", ssrms, dampng=1e-3)
    with pytest.raises(UnknownOptionError, match='max_iterations. must be an integer, got "ten"'):
        make_method("dls", ssrms, max_iterations="ten")


def _build(name, robot):
    try:
        return make_method(name, robot)
    except (MethodNotApplicableError, SolverNotInstalledError) as exc:
        pytest.skip(str(exc))


@pytest.mark.parametrize("name", method_names())
def test_every_method_rejects_non_finite_targets(name, ssrms):
    method = _build(name, ssrms)
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    method.reset(q0)
    bad = pin.SE3(np.eye(3), np.array([np.nan, 0, 0]))
    with pytest.raises(InvalidInputError, match="non-finite"):
        method.step(bad, 0.1)
    with pytest.raises(InvalidInputError, match="non-finite"):
        method.solve(bad, q0)


#: The methods that solve the pose exactly in one step (closed form, or iterated to convergence).
_POSITION_LEVEL = {"dls", "ik-han", "ik-han-grid", "ik-locked", "ik-locked-grid"}


@pytest.mark.parametrize("name", method_names())
def test_every_method_follows_a_small_motion(name, ssrms):
    """One step to a target 1 mm away: the method moves the tool there (to rounding for the
    position-level methods; within 10 % of the 1 mm for the differential ones, whose one step
    lags: measured 2e-7 m, rbf-nn 4e-5 m), time measured, q valid."""
    method = _build(name, ssrms)
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    method.reset(q0)
    target = ssrms.fk(q0)
    target = pin.SE3(target.rotation, target.translation + np.array([1e-3, 0, 0]))
    result = method.step(target, 0.1)
    assert result.solve_time_s > 0
    assert result.q.shape == (7,)
    assert np.all(np.isfinite(result.q))
    np.testing.assert_array_equal(method.q, result.q)
    reached = ssrms.fk(result.q)
    err = np.linalg.norm(position_error(target, reached))
    assert result.found
    assert err < (1e-9 if name in _POSITION_LEVEL else 1e-4)  # a method that stays: 1e-3
    assert np.linalg.norm(pin.log3(target.rotation @ reached.rotation.T)) < 1e-3


def test_step_before_reset_is_a_clear_error(ssrms):
    method = make_method("dls", ssrms)
    with pytest.raises(InvalidInputError, match=r"call reset\(q0\) before step"):
        method.step(ssrms.fk(np.zeros(7)), 0.1)


def test_dls_reaches_random_targets_from_a_nearby_seed(ssrms, rng):
    method = make_method("dls", ssrms)
    for _ in range(100):
        q = rng.uniform(ssrms.lower_rad + 0.3, ssrms.upper_rad - 0.3)
        target = ssrms.fk(q)
        result = method.solve(target, q + rng.normal(0, 0.05, 7))
        reached = ssrms.fk(result.q)
        assert result.found
        assert np.linalg.norm(position_error(target, reached)) < 1e-6
        assert np.linalg.norm(pin.log3(target.rotation @ reached.rotation.T)) < 1e-6


def test_method_discovery_is_thread_safe():
    """Threads that look a method up at once all find it (reproduce runs cases in threads)."""
    import subprocess
    import sys

    code = (
        "import concurrent.futures as f\n"
        "from ssrms_compare.methods import base\n"
        "with f.ThreadPoolExecutor(8) as t:\n"
        "    found = list(t.map(lambda _: base.get_method_class('dls').name, range(8)))\n"
        "assert found == ['dls'] * 8, found\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
