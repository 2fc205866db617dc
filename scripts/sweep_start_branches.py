"""Print the 8 start configurations of experiments/sweeps/start_branches.toml.

The closed-form IK-HAN solution of every branch at x_ini, all with the elbow orientation of
the default start of the paper cases (the solution nearest theta_ini, wrapped into [-pi, pi)),
every joint wrapped into [-pi, pi); checks FK and the joint limits.

Usage: python scripts/sweep_start_branches.py
"""

from __future__ import annotations

import numpy as np

from ssrms_compare.cli import find_experiment
from ssrms_compare.experiment.runner import load_robot, plan_experiment
from ssrms_compare.ik_han.closed_form import branch_of, solve_all_branches
from ssrms_compare.model.poses import orientation_error, pose_from_paper

X_INI = (0.5969, 0.4214, -1.7, 0.0, 0.53, -0.848, 0.0)


def main() -> None:
    """Print the ``start.q0`` rows of the spec."""
    robot = load_robot("ssrms")
    plan = plan_experiment(find_experiment("quick/free_motion"), methods=["ik-han"])
    q_default = plan.tasks[0].q_start
    x_ini = pose_from_paper(X_INI, normalize=True)
    e_o = robot.elbow_orientation(q_default)
    print(f"# default start: branch {branch_of(robot, q_default)}")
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
