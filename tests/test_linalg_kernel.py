"""The compiled linear algebra of jpi, dls, ik-clo and qp against the numpy code kept beside it.

Each method keeps its numpy path (``_compiled = False``); the compiled kernels of
``methods/_linalg_kernel.py`` must give the same numbers to rounding, along whole trajectories
(the SSRMS and a 20-joint synthetic chain) and on the edge cases (a rank-deficient Jacobian,
no null-space gain, a non-finite Jacobian that takes the numpy path).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from baselines_helpers import paper_segment, start_configuration

from ssrms_compare import make_method
from ssrms_compare.methods import _linalg_kernel as kernel
from ssrms_compare.study.chains import synthetic_chain

ROUNDING = {"rtol": 1e-12, "atol": 1e-14}


def _track(method, q0, waypoints, compiled: bool) -> np.ndarray:
    method._compiled = compiled
    method.reset(q0)
    return np.array([method.step(target, 0.1).q for target in waypoints])


@pytest.mark.parametrize("name", ["jpi", "dls", "ik-clo"])
def test_kernel_tracks_the_paper_segment_as_numpy(ssrms, name):
    method = make_method(name, ssrms)
    q0 = start_configuration(ssrms)
    waypoints = paper_segment()
    compiled = _track(method, q0, waypoints, True)
    reference = _track(method, q0, waypoints, False)
    np.testing.assert_allclose(compiled, reference, **ROUNDING)
    method._compiled = True
    solved = method.solve(waypoints[-1], q0)
    method._compiled = False
    np.testing.assert_allclose(solved.q, method.solve(waypoints[-1], q0).q, **ROUNDING)


@pytest.mark.parametrize("name", ["jpi", "dls", "ik-clo"])
def test_kernel_tracks_a_long_chain_as_numpy(name):
    chain = synthetic_chain(20)
    rng = np.random.default_rng(3)
    q0 = rng.uniform(-0.6, 0.6, chain.nq)
    start = chain.fk(q0)
    waypoints = [
        pin.SE3(start.rotation, start.translation + np.array([0.01 * k, 0.0, -0.005 * k]))
        for k in range(1, 11)
    ]
    method = make_method(name, chain)
    np.testing.assert_allclose(
        _track(method, q0, waypoints, True), _track(method, q0, waypoints, False), **ROUNDING
    )


@pytest.mark.parametrize("gain", [0.0, 0.1])
@pytest.mark.parametrize("rank", [0, 4, 6])
def test_jpi_kernel_on_rank_deficient_jacobians(ssrms, rng, gain, rank):
    method = make_method("jpi", ssrms, null_space_gain=0.1)
    jacobian = rng.normal(size=(6, rank)) @ rng.normal(size=(rank, 7)) if rank else np.zeros((6, 7))
    twist = rng.normal(size=6)
    q = rng.uniform(ssrms.lower_rad, ssrms.upper_rad)
    scale = gain / 0.1
    np.testing.assert_allclose(
        method._velocity(jacobian, twist, q, scale),
        method._velocity_numpy(jacobian, twist, q, scale),
        **ROUNDING,
    )


def _outcome(call):
    try:
        return call()
    except np.linalg.LinAlgError as exc:
        return type(exc)


def test_non_finite_jacobian_takes_the_numpy_path(ssrms):
    method = make_method("jpi", ssrms)
    jacobian = np.full((6, 7), np.nan)
    q = np.zeros(7)
    assert not kernel.all_finite(jacobian)
    compiled = _outcome(lambda: method._velocity(jacobian, np.ones(6), q, 1.0))
    reference = _outcome(lambda: method._velocity_numpy(jacobian, np.ones(6), q, 1.0))
    if isinstance(reference, np.ndarray):
        np.testing.assert_array_equal(compiled, reference)
    else:
        assert compiled is reference


def test_clo_kernel_matches_numpy_on_random_jacobians(ssrms, rng):
    method = make_method("ik-clo", ssrms, state_weights=(1.0, 2.0, 3.0, 0.5, 0.7, 1.1))
    for _ in range(20):
        jacobian, error = rng.normal(size=(6, 7)), rng.normal(size=6)
        np.testing.assert_allclose(
            method._control(jacobian, error), method._control_numpy(jacobian, error), **ROUNDING
        )


def test_qp_assemble_matches_the_numpy_expressions(ssrms, rng):
    n = ssrms.nq
    jacobian, twist = rng.normal(size=(6, n)), rng.normal(size=6)
    weights = rng.uniform(0.5, 2.0, 6)
    q, dt, regularization = rng.uniform(ssrms.lower_rad, ssrms.upper_rad), 0.1, 1e-4
    limits = np.vstack([ssrms.lower_rad, ssrms.upper_rad, np.full(n, 0.05)])
    hessian_upper, linear, lower, upper = (
        np.empty(n * (n + 1) // 2),
        np.empty(n),
        np.empty(n),
        np.empty(n),
    )
    kernel.qp_assemble(
        jacobian, weights, twist, q, dt, limits, regularization, hessian_upper, linear, lower, upper
    )
    weighted = jacobian.T * weights
    hessian = weighted @ jacobian + regularization * np.eye(n)
    rows, cols = np.triu_indices(n)
    order = np.lexsort((rows, cols))  # column-major upper triangle
    np.testing.assert_allclose(hessian_upper, hessian[rows[order], cols[order]], **ROUNDING)
    np.testing.assert_allclose(linear, -(weighted @ twist), **ROUNDING)
    np.testing.assert_array_equal(lower, np.maximum(-limits[2], (limits[0] - q) / dt))
    np.testing.assert_array_equal(upper, np.minimum(limits[2], (limits[1] - q) / dt))


@pytest.mark.parametrize(
    ("name", "module", "kernel_name"),
    [
        ("jpi", "jpi", "jpi_velocity"),
        ("dls", "dls", "dls_velocity"),
        ("ik-clo", "clo", "clo_control"),
    ],
)
def test_the_compiled_kernel_is_the_path_a_step_runs(monkeypatch, name, module, kernel_name):
    """A tracking step of jpi, dls and ik-clo goes through its compiled kernel, every step."""
    import importlib

    from ssrms_compare.methods import make_method
    from ssrms_compare.model.robot import load_ssrms

    owner = importlib.import_module(f"ssrms_compare.methods.{module}")
    real = getattr(owner, kernel_name)
    calls = []

    def counted(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(owner, kernel_name, counted)
    robot = load_ssrms()
    method = make_method(name, robot)
    q0 = np.array([0.1, -0.5, 0.3, 1.0, -0.4, 0.6, 0.2])
    method.reset(q0)
    start = robot.fk(q0)
    for k in range(1, 11):
        offset = np.array([0.002 * k, 0.0, 0.0])
        method.step(pin.SE3(start.rotation, start.translation + offset), 0.1)
    assert len(calls) >= 10
