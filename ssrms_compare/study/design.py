"""The offsets design study (``experiments/sweeps/offsets.toml``): IK-HAN against arm geometry.

The sweep scales the shoulder, elbow and wrist offsets (c1, c2, c4, c6, c7) of the paper's arm
by ``robot.offset_scale`` on two bases, the free-motion path and random poses. :func:`study_rows`
reads the sweep directory into one row per scale and method:

* ``reach_fraction``: the reachable fraction of the elbow-orientation circle, the share of 180
  azimuths at which some of the 8 closed-form branches is feasible, averaged over the
  free-motion waypoints (every 5th); ``reach_fraction_reachable`` the same over the waypoints
  with any feasible azimuth. Computed on the run's own arm (``robot.urdf``) by the closed
  form; the joint limits (+-270 deg) never bind (every angle has a turn within them);
* ``found_random``: the found rate on the random poses (``summary.csv``);
* ``found_path``, ``step_time_median_us`` (over the found steps), ``joint_jump_median_rad``,
  ``joint_jump_p95_rad``, ``joint_jump_max_rad``: on the free-motion path
  (``steps/<method>.csv``).

:func:`plot_design_study` draws the four panels.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.experiment.robot_table import run_robot
from ssrms_compare.rundir.read import read_csv

__all__ = ["AZIMUTHS", "SCALE_KEY", "plot_design_study", "reach_fractions", "study_rows"]

#: The sweep key of the study.
SCALE_KEY = "robot.offset_scale"
#: Azimuth samples of the reachable fraction.
AZIMUTHS = 180


def reach_fractions(robot: Any, poses: np.ndarray, azimuths: int = AZIMUTHS) -> np.ndarray:
    """Per pose ``[x, y, z, qw, qx, qy, qz]``, the share of azimuths with a feasible branch.

    Feasible is the closed form's geometric status (:func:`~ssrms_compare.ik_han.closed_form.
    branch_reach`: no shoulder or wrist singularity, the elbow triangle closes); joint limits
    are not applied (with +-270 deg every angle has a turn within them).
    """
    from ssrms_compare.ik_han.closed_form import (
        STATUS_FEASIBLE,
        branch_reach,
        orientation_on_circle,
        paper_basis,
        target_circle,
    )
    from ssrms_compare.ik_han.geometry import kinematic_constants
    from ssrms_compare.model.poses import pose_from_paper

    constants = kinematic_constants(robot)
    c = constants.c
    circle, basis, e_o, arm = np.empty(6), np.empty(6), np.empty(3), np.empty(9)
    shares = []
    for row in poses:
        H = constants.to_frame0(pose_from_paper(row, "waypoint", normalize=True).homogeneous)
        if not target_circle(H, c, circle):
            shares.append(0.0)
            continue
        paper_basis(circle, basis)
        o6 = np.ascontiguousarray(H[:3, 3] - c[8] * H[:3, 2])
        hits = 0
        for k in range(azimuths):
            orientation_on_circle(circle, basis, 2.0 * math.pi * k / azimuths, e_o)
            hits += any(branch_reach(e_o, b, H, c, o6, arm) == STATUS_FEASIBLE for b in range(8))
        shares.append(hits / azimuths)
    return np.array(shares, dtype=float)


def _float(text: Any) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def study_rows(sweep_dir: str | Path, every: int = 5) -> list[dict[str, Any]]:
    """One row per (scale, method) of an offsets sweep directory (see the module docstring)."""
    sweep_dir = Path(sweep_dir)
    rows = read_csv(sweep_dir / "sweep.csv")
    out: dict[tuple[float, str], dict[str, Any]] = {}
    reach: dict[float, tuple[float, float]] = {}
    for row in rows:
        if row.get("status") != "done":
            continue
        scale = _float(row.get(SCALE_KEY))
        method = str(row["method"])
        entry = out.setdefault((scale, method), {"offset_scale": scale, "method": method})
        run_dir = sweep_dir / "points" / str(row["run"])
        manifest = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
        if manifest.get("mode") == "solve":
            entry["found_random"] = _float(row.get("success_rate", row.get("found_rate")))
            continue
        steps = read_csv(run_dir / "steps" / f"{method}.csv")
        jumps = np.array([_float(s["joint_jump_rad"]) for s in steps])
        times = np.array([_float(s["step_time_s"]) for s in steps])
        found = np.array([str(s["found"]).lower() in ("1", "true") for s in steps])
        entry["found_path"] = float(np.mean(found))
        entry["step_time_median_us"] = (
            float(np.median(times[found]) * 1e6) if np.any(found) else math.nan
        )
        entry["joint_jump_median_rad"] = float(np.nanmedian(jumps))
        entry["joint_jump_p95_rad"] = float(np.nanpercentile(jumps, 95))
        entry["joint_jump_max_rad"] = float(np.nanmax(jumps))
        if scale not in reach:
            robot = run_robot(run_dir)
            waypoints = read_csv(run_dir / "waypoints.csv")
            poses = np.array(
                [[_float(w[k]) for k in ("x", "y", "z", "qw", "qx", "qy", "qz")] for w in waypoints]
            )[::every]
            shares = reach_fractions(robot, poses) if robot is not None else np.array([])
            inside = shares[shares > 0.0]
            reach[scale] = (
                float(np.mean(shares)) if shares.size else math.nan,
                float(np.mean(inside)) if inside.size else math.nan,
            )
    for (scale, _), entry in out.items():
        entry["reach_fraction"], entry["reach_fraction_reachable"] = reach.get(
            scale, (math.nan, math.nan)
        )
    return [out[key] for key in sorted(out)]


def plot_design_study(rows: Sequence[dict[str, Any]], axes: Sequence[Any] | None = None) -> Any:
    """Four panels against the offset scale: reach fraction, found rates, step time, jumps.

    Args:
        rows: From :func:`study_rows`.
        axes: Four matplotlib axes to draw in; ``None``: a new 2x2 figure.

    Returns:
        The figure.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        fig, grid = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
        axes = list(grid.ravel())
    fig = axes[0].figure
    methods = sorted({str(r["method"]) for r in rows})
    colors = dict(zip(methods, ("tab:blue", "tab:orange", "tab:green", "tab:red"), strict=False))

    def series(method: str, key: str) -> tuple[np.ndarray, np.ndarray]:
        mine = [r for r in rows if r["method"] == method]
        return (
            np.array([r["offset_scale"] for r in mine]),
            np.array([r.get(key, math.nan) for r in mine]),
        )

    axes[0].plot(*series(methods[0], "reach_fraction"), "o-", color="black", label="path")
    axes[0].plot(
        *series(methods[0], "reach_fraction_reachable"),
        "s--",
        color="gray",
        label="path, reachable waypoints",
    )
    axes[0].set_ylabel("reachable fraction of the e_o circle")
    axes[0].set_ylim(0.0, 1.02)
    for method in methods:
        c = colors[method]
        axes[1].plot(*series(method, "found_random"), "o-", color=c, label=f"{method}, random")
        axes[1].plot(*series(method, "found_path"), "s--", color=c, label=f"{method}, free motion")
        axes[2].plot(*series(method, "step_time_median_us"), "o-", color=c, label=method)
        axes[3].plot(*series(method, "joint_jump_p95_rad"), "o-", color=c, label=f"{method} p95")
        axes[3].plot(*series(method, "joint_jump_max_rad"), "^:", color=c, label=f"{method} max")
    axes[1].set_ylabel("found rate")
    axes[1].set_ylim(0.0, 1.05)
    axes[2].set_ylabel("step time, median of found steps [us]")
    axes[2].set_ylim(bottom=0.0)
    axes[3].set_ylabel("joint jump per step [rad] (free motion)")
    axes[3].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("offset scale (x the paper's c1, c2, c4, c6, c7)")
        ax.grid(True, alpha=0.3)
    for ax in axes:
        ax.legend(fontsize=8)
    fig.suptitle(
        "IK-HAN as the shoulder/elbow/wrist offsets scale (0: spherical shoulder and wrist)"
    )
    return fig
