"""Shared set-up of the baseline tests: the paper's free-motion segment and a start on it.

Not a test module: ``tests/test_jpi.py``, ``test_qp.py``... import it.
"""

from __future__ import annotations

import functools
import importlib.util

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import make_method, pose_from_paper
from ssrms_compare.methods._differential import pose_error_norms
from ssrms_compare.model import paper

#: Section V: the start pose, its printed configuration and the free-motion target.
X_INI = list(paper.X_INI)
X_TARGET = [0.625, 0.255, -3.422, 0, 0.5299, -0.848, 0]
THETA_INI = np.array(paper.THETA_INI)
#: The two obstacles of the paper's static-obstacle case (radius chosen by the toolkit).
OBSTACLE_CENTRES = ((-1.2297, 0.1267, -1.205), (-1.5297, 0.1067, -1.505))

DT_S = 0.1

_SOLVER_MODULES = {"osqp": "osqp", "daqp": "daqp", "proxqp": "proxsuite"}


def solver_installed(solver: str) -> bool:
    return importlib.util.find_spec(_SOLVER_MODULES[solver]) is not None


def requires_solver(solver: str):
    """Skip mark for a test that needs the optional QP back end ``solver``."""
    return pytest.mark.skipif(
        not solver_installed(solver),
        reason=f"QP solver {solver!r} is not installed: pip install 'ssrms_compare[{solver}]'",
    )


#: The three QP back ends as test parameters, each skipped when it is not installed.
QP_SOLVERS = [pytest.param(name, marks=requires_solver(name)) for name in _SOLVER_MODULES]


def interpolate(start: pin.SE3, end: pin.SE3, fraction: float) -> pin.SE3:
    """Linear in position, geodesic (slerp) in orientation."""
    rotation = start.rotation @ pin.exp3(fraction * pin.log3(start.rotation.T @ end.rotation))
    return pin.SE3(rotation, (1 - fraction) * start.translation + fraction * end.translation)


def straight_segment(start: pin.SE3, end: pin.SE3, length_fraction: float, n_steps: int):
    """Waypoints 1..n_steps of the first ``length_fraction`` of the straight path start->end."""
    return [interpolate(start, end, length_fraction * k / n_steps) for k in range(1, n_steps + 1)]


def free_motion_poses():
    return (
        pose_from_paper(X_INI, "x_ini", normalize=True),
        pose_from_paper(X_TARGET, "x_t", normalize=True),
    )


@functools.cache
def _start_configuration_tuple(robot_name: str) -> tuple[float, ...]:
    from ssrms_compare import load_ssrms

    robot = load_ssrms()
    assert robot_name == robot.name
    x_ini, _ = free_motion_poses()
    result = make_method("dls", robot).solve(x_ini, THETA_INI)
    assert result.found
    # dls lands on q1 = -4.23 and q4 = -3.60 rad; the same pose with every angle wrapped to
    # (-pi, pi] keeps joint 4 away from its -270 deg limit along the free-motion path.
    wrapped = np.mod(result.q + np.pi, 2 * np.pi) - np.pi
    return tuple(wrapped)


def start_configuration(robot) -> np.ndarray:
    """A configuration at x_ini: ``dls`` solved from the paper's theta_ini (FK(theta_ini) is
    2.81 m away from x_ini under Table 1, see docs/model.md), angles wrapped to (-pi, pi]."""
    return np.array(_start_configuration_tuple(robot.name))


def paper_segment(n_steps: int = 20, length_fraction: float = 0.05):
    """The first 5 % (8.7 cm) of the free-motion path in 20 waypoints of dt = 0.1 s.

    The paper covers the 1.73 m in 35 s, 4.9 mm per 0.1 s; this segment moves 4.3 mm per step.
    """
    x_ini, x_t = free_motion_poses()
    return straight_segment(x_ini, x_t, length_fraction, n_steps)


def track(method, q0, waypoints, dt=DT_S):
    """Run ``method`` along ``waypoints``; return configurations, position and rotation errors."""
    robot = method.robot
    method.reset(q0)
    qs, position_errors, rotation_errors, results = [], [], [], []
    for target in waypoints:
        result = method.step(target, dt)
        position, rotation = pose_error_norms(robot.fk(result.q), target)
        qs.append(result.q)
        position_errors.append(position)
        rotation_errors.append(rotation)
        results.append(result)
    return np.array(qs), np.array(position_errors), np.array(rotation_errors), results
