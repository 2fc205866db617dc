"""Print the 8 start configurations of experiments/sweeps/start_branches.toml.

The closed-form IK-HAN solution of every branch at x_ini, all with the elbow orientation of
the exact x_ini solution nearest theta_ini (the paper cases start at theta_ini itself, which
is x_ini to its 2-decimal rounding), every joint wrapped into [-pi, pi); checks FK and the
joint limits.

Usage: python scripts/sweep_start_branches.py
"""

from __future__ import annotations

import numpy as np

from ssrms_compare.experiment.plan import load_robot
from ssrms_compare.ik_han.queries import all_branch_solutions as solve_all_branches
from ssrms_compare.ik_han.queries import branch_of, nearest_configuration
from ssrms_compare.model.paper import THETA_INI, X_INI
from ssrms_compare.model.poses import orientation_error, pose_from_paper


def main() -> None:
    """Print the ``start.q0`` rows of the spec."""
    robot = load_robot("ssrms")
    x_ini = pose_from_paper(X_INI, normalize=True)
    q_default = nearest_configuration(robot, x_ini, np.array(THETA_INI))
    e_o = robot.elbow_orientation(q_default)
    print(f"# theta_ini's branch: {branch_of(robot, q_default)}")
    for branch, (q, status) in enumerate(solve_all_branches(robot, x_ini, e_o)):
        if q is None:
            print(f"# branch {branch}: infeasible (status {status})")
            continue
        q = np.remainder(q + np.pi, 2.0 * np.pi) - np.pi
        reached = robot.fk(q)
        gap_m = float(np.linalg.norm(reached.translation - x_ini.translation))
        assert gap_m < 1e-12 and orientation_error(x_ini, reached) < 1e-12
        assert robot.within_limits(q) and branch_of(robot, q) == branch
        print("    [" + ", ".join(f"{v:.12f}" for v in q) + f"],  # branch {branch}")


if __name__ == "__main__":
    main()
