"""The figure sections of one run: configurations, time series, IK-HAN's, comparisons.

Each function draws what the run's files allow and records a skipped figure, with the
reason, when a column it needs is absent (a method did not run, no obstacles...).
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.report import figures
from ssrms_compare.report.analysis import convergence_index, signed_extreme
from ssrms_compare.report.document import (
    N_SNAPSHOTS,
    PAPER_CASE_NUMBERS,
    PAPER_SNAPSHOT_TIMES_S,
    PREFERRED_METHODS,
    Document,
    fmt,
    method_title,
    paper_figure,
    paper_tag,
    pick_method,
)
from ssrms_compare.report.sections_paper import fig21_phase_text
from ssrms_compare.rundir.read import RunData


def _load_robot(name: str, run_dir=None):
    from ssrms_compare.experiment.robot_table import robot_of_run

    return robot_of_run(run_dir, name)


def _snapshot_indices(run: RunData, t: np.ndarray) -> list[int]:
    wanted = list(np.linspace(t[0], t[-1], N_SNAPSHOTS))
    wanted += [s for s in PAPER_SNAPSHOT_TIMES_S.get(run.experiment, ()) if t[0] <= s <= t[-1]]
    indices = sorted({int(np.argmin(np.abs(t - s))) for s in wanted})
    return indices


def configuration_figures(w: Document, run: RunData, label: str) -> None:
    """The arm at a few times in two views (Figs. 14a-b, 17a-d)."""
    what = f"configurations{paper_tag(run, 'configurations')}"
    robot = _load_robot(run.robot, run.path)
    if robot is None:
        w.skip_case(label, what, f"no model for robot {run.robot!r} (ssrms and panda are known)")
        return
    method = pick_method(run, ("t", *(f"q{i + 1}" for i in range(robot.nq))))
    if method is None:
        w.skip_case(label, what, f"no method has the {robot.nq} joint columns q1..q{robot.nq}")
        return
    steps = run.steps[method]
    q = np.column_stack([steps[f"q{i + 1}"] for i in range(robot.nq)])
    t = steps["t"]
    indices = _snapshot_indices(run, t)
    points = []
    for k in indices:
        frames = robot.joint_frames(q[k])
        points.append(np.vstack([np.zeros(3), *(f.translation for f in frames)]))
    obstacles = [
        SphereObstacle(tuple(o["center_m"]), float(o["radius_m"]), o.get("name", "obstacle"))
        for o in run.manifest.get("obstacles") or []
    ]
    path = None
    if {"x", "y", "z"} <= set(run.waypoints):
        path = np.column_stack([run.waypoints[c] for c in "xyz"])
    safety = run.manifest.get("safety") or {}
    fig = figures.configurations_figure(
        points,
        t[indices],
        obstacles,
        target_path_m=path,
        method=method_title(run, method),
        collision_distance_m=float(safety.get("collision_distance_m") or 0.0),
        safety_margin_m=float(safety.get("safety_margin_m") or 0.0),
    )
    paper_figure(
        w,
        run,
        "configurations",
        fig,
        f"{label}, {method_title(run, method)}: the arm at {len(indices)} times in two views "
        f"(links as lines through the joint origins, obstacles as red dots at their centre "
        f"and spheres of their radius, the translucent sphere r + xi_0 where a link axis is "
        f"in collision and the wire sphere r + xi_0 + xi of the safety margin, desired tool "
        f"path dashed){paper_tag(run, 'configurations')}.",
    )


def time_series_figures(w: Document, run: RunData, label: str) -> None:
    """e_o and joints (Figs. 14c-d, 17e), errors over time (16, 19) and their histograms (20)."""
    # e_o and joints (14c-d, 17e)
    method = pick_method(run, ("t", "q1"))
    if method is None:
        w.skip_case(label, "e_o and joint trajectories", "no joint data")
    else:
        steps = run.steps[method]
        nq = sum(1 for c in steps if c.startswith("q") and c[1:].isdigit())
        q = np.column_stack([steps[f"q{i + 1}"] for i in range(nq)])
        eo = np.column_stack([steps[f"eo_{a}"] for a in "xyz"]) if run.has(method, "eo_x") else None
        fig = figures.eo_joints_figure(steps["t"], eo, q, method=method_title(run, method))
        paper_figure(
            w,
            run,
            "eo_joints",
            fig,
            f"{label}, {method_title(run, method)}: "
            + ("elbow orientation e_o and " if eo is not None else "")
            + f"joint trajectories{paper_tag(run, 'eo_joints')}."
            + ("" if eo is not None else " (e_o exists only on the SSRMS arm.)"),
        )
    # errors over time (16, 19) and histograms (20)
    method = pick_method(run, ("pos_err_x_m", "rot_err_rad"))
    if method is None:
        w.skip_case(label, "errors over time", "no error columns")
        return
    steps = run.steps[method]
    err = np.column_stack([steps[f"pos_err_{a}_m"] for a in "xyz"])
    fig = figures.errors_time_figure(
        steps["t"], err, steps["rot_err_rad"], method=method_title(run, method)
    )
    extremes = [signed_extreme(1e3 * err[:, i]) for i in range(3)]
    e_p = 1e3 * float(np.nanmax(np.linalg.norm(err, axis=1)))
    e_rot = math.degrees(float(np.nanmax(steps["rot_err_rad"])))
    caption = (
        f"{label}, {method_title(run, method)}: position error components and orientation "
        f"error over time{paper_tag(run, 'errors_time')}. Signed extremes "
        f"e_px = {fmt(extremes[0])} mm, e_py = {fmt(extremes[1])} mm, "
        f"e_pz = {fmt(extremes[2])} mm, max |e_p| = {fmt(e_p)} mm, max orientation "
        f"error {fmt(e_rot)} deg (half angle, eq. 54 as printed: {fmt(e_rot / 2)} deg)."
    )
    paper = PAPER_CASE_NUMBERS.get(run.experiment)
    if paper:
        caption += (
            f" Paper: e_px = {paper['e_px_mm']:g}, e_py = {paper['e_py_mm']:g}, "
            f"e_pz = {paper['e_pz_mm']:g}, |e_p| = {paper['e_p_mm']:g} mm, "
            f"{paper['e_rot_deg']:g} deg."
        )
    paper_figure(w, run, "errors_time", fig, caption)
    fig = figures.error_histograms_figure(
        err, steps["rot_err_rad"], method=method_title(run, method)
    )
    mean_mm = 1e3 * float(np.nanmean(np.linalg.norm(err, axis=1)))
    paper_figure(
        w,
        run,
        "error_histograms",
        fig,
        f"{label}, {method_title(run, method)}: distributions of the position error components "
        f"and the orientation error{paper_tag(run, 'error_histograms')}. Mean |e_p| = "
        f"{fmt(mean_mm)} mm, mean orientation error "
        f"{fmt(math.degrees(float(np.nanmean(steps['rot_err_rad']))))} deg"
        + (
            " (paper: 0.1315 mm and -0.011 deg, a signed mean of an angle that cannot be negative)."
            if run.experiment == "dynamic_obstacles"
            else "."
        ),
    )


def ik_han_figures(w: Document, run: RunData, label: str) -> None:
    """IK-HAN's own: convergence index (Figs. 15, 18b), X2 activity (18a), X3/X4 (21)."""
    method: str | None
    # convergence index (15, 18b)
    what = f"convergence index (52){paper_tag(run, 'convergence')}"
    traced = [m for m in run.methods if m in run.traces]
    if not traced:
        w.skip_case(
            label, what, "no method wrote a PSO trace (traces/<method>.csv; IK-HAN did not run)"
        )
    else:
        method = next((m for m in PREFERRED_METHODS if m in traced), traced[0])
        ci = convergence_index(run.traces[method])
        groups: dict[str, np.ndarray] = {}
        split = ""
        # c_oa: the steps where X2 shaped the solution: x2_binding when recorded (the X2-free
        # optimum is inside d_s), else x2_active (which rarely fires: docs/ik_han.md)
        flag = next((c for c in ("x2_binding", "x2_active") if run.has(method, f"extra_{c}")), "")
        if flag:
            steps = run.steps[method]
            active_by_step = dict(
                zip(steps["step"].astype(int), steps[f"extra_{flag}"], strict=True)
            )
            active = np.array([active_by_step.get(int(s), np.nan) == 1 for s in ci.steps])
            if active.any() and (~active).any():
                groups = {
                    "c_fm (free motion)": ci.index[~active],
                    f"c_oa (avoiding obstacles: {flag})": ci.index[active],
                }
                split = f" split by {flag} (c_oa) or not (c_fm)"
        if not groups:
            groups = {"every step": ci.index}
        fig = figures.convergence_figure(groups, method=method_title(run, method))
        defined = ci.index[np.all(np.isfinite(ci.index), axis=1)]
        caption = (
            f"{label}, {method_title(run, method)}: convergence index c_g = (F_g - F_last) / "
            f"(F_0 - F_last) per step over the PSO generations{split}: median and "
            f"25-75 % / 5-95 % bands{paper_tag(run, 'convergence')}. "
            f"{defined.shape[0]} steps; {ci.undefined} steps whose best fitness did not "
            f"change (F_0 = F_last, c undefined) are left out."
        )
        if defined.shape[1] > 12 and defined.shape[0]:
            c12 = defined[:, 12]
            caption += (
                f" At generation 12: median c = {fmt(float(np.median(c12)))}, "
                f"95th percentile {fmt(float(np.percentile(c12, 95)))}; "
                f"{fmt(float(np.mean(c12 <= 0.002)), 'pct')} of the steps are within "
                f"0.2 % (the paper: within 0.2 % after the 12th generation)."
            )
        paper_figure(w, run, "convergence", fig, caption)
    # X2 active (18a)
    what = f"X2 activity{paper_tag(run, 'x2_active')}"
    method = pick_method(run, ("extra_x2_active",))
    if method is None:
        w.skip_case(label, what, "no method recorded extra_x2_active (IK-HAN did not run)")
    else:
        steps = run.steps[method]
        active = steps["extra_x2_active"]
        binding = steps["extra_x2_binding"] if run.has(method, "extra_x2_binding") else None
        fig = figures.x2_active_figure(
            steps["t"], active, binding=binding, method=method_title(run, method)
        )
        caption = (
            f"{label}, {method_title(run, method)}: steps in which the obstacle task X2 was "
            f"active (x2_active: the arm keeping its elbow orientation, or the solution, is "
            f"inside d_s): {int(np.nansum(active))} of {len(active)}"
            f"{paper_tag(run, 'x2_active')}."
        )
        if binding is not None:
            caption += (
                f" X2 binding (x2_binding: the same step without X2 would end inside d_s, "
                f"so X2 changed the solution): {int(np.nansum(binding))} of {len(binding)}."
            )
        paper = PAPER_CASE_NUMBERS.get(run.experiment, {})
        if "x2_active_steps" in paper:
            caption += (
                f" Paper: {paper['x2_active_steps']:g} of {paper['steps']:g} (its Fig. "
                "18a codes 0 = avoidance, 1 = free motion; here 1 = X2 active)."
            )
        paper_figure(w, run, "x2_active", fig, caption)
    # manipulability, X3, X4 (21)
    what = f"manipulability with X3 and X4{paper_tag(run, 'manipulability_tasks')}"
    method = pick_method(run, ("manipulability", "extra_X3", "extra_X4"))
    if method is None:
        w.skip_case(label, what, "no method recorded extra_X3 and extra_X4 (IK-HAN did not run)")
    else:
        steps = run.steps[method]
        fig = figures.manipulability_tasks_figure(
            steps["t"],
            steps["manipulability"],
            steps["extra_X3"],
            steps["extra_X4"],
            method=method_title(run, method),
        )
        r3 = figures.pearson_correlation(steps["manipulability"], steps["extra_X3"])
        r4 = figures.pearson_correlation(steps["manipulability"], steps["extra_X4"])
        by_phase = fig21_phase_text(run, steps)
        paper_figure(
            w,
            run,
            "manipulability_tasks",
            fig,
            f"{label}, {method_title(run, method)}: manipulability sqrt(det(J J^T)) and the task "
            f"values X3 (eq. 49) and X4 (eq. 50){paper_tag(run, 'manipulability_tasks')}. "
            f"Pearson correlation with manipulability over the whole run: X3 r = {r3:.2f}, "
            f"X4 r = {r4:.2f} (the paper: positive with X3, negative with X4){by_phase}",
        )


def comparison_figures(w: Document, run: RunData, label: str) -> None:
    """Every method side by side: distributions, errors over time, clearance."""
    methods = [m for m in run.methods if run.has(m, "pos_err_m") and run.has(m, "step_time_s")]
    if not methods:
        w.skip_case(label, "per-method distributions", "no steps files with errors and times")
        return
    colors = figures.method_colors(methods)
    labels = {m: method_title(run, m) for m in methods}
    colors = {labels[m]: c for m, c in colors.items()}
    pos = {labels[m]: 1e3 * run.steps[m]["pos_err_m"] for m in methods}
    rot = {labels[m]: np.degrees(run.steps[m]["rot_err_rad"]) for m in methods}
    time_ms = {labels[m]: 1e3 * run.steps[m]["step_time_s"] for m in methods}
    per = "solve" if run.mode == "solve" else "step"
    fig = figures.distributions_figure(
        pos, rot, time_ms, colors=colors, time_label=f"time per {per} [ms]"
    )
    paper_figure(
        w,
        run,
        "distributions",
        fig,
        f"{label}: position error, orientation error and time per {per} of every method "
        "(box 25-75 %, whiskers 5-95 %, line at the median; log scales).",
    )
    if run.mode != "track":
        return
    t = {labels[m]: run.steps[m]["t"] for m in methods}
    fig = figures.errors_time_all_figure(t, pos, rot, colors=colors)
    paper_figure(
        w,
        run,
        "errors_time_all",
        fig,
        f"{label}: position and orientation error of every method over time (log scale).",
    )
    with_clearance = [m for m in methods if run.has(m, "min_clearance_m")]
    if not run.manifest.get("obstacles") or not with_clearance:
        w.skip_case(label, "minimum clearance over time", "the run has no obstacles")
        return
    safety = (run.manifest.get("safety") or {}).get("safety_margin_m")
    fig = figures.clearance_figure(
        {labels[m]: run.steps[m]["t"] for m in with_clearance},
        {labels[m]: run.steps[m]["min_clearance_m"] for m in with_clearance},
        safety_margin_m=safety,
        colors=colors,
    )
    minima = ", ".join(
        f"{labels[m]} {fmt(1e3 * float(np.nanmin(run.steps[m]['min_clearance_m'])))} mm"
        for m in with_clearance
    )
    paper_figure(
        w,
        run,
        "clearance",
        fig,
        f"{label}: minimum link-obstacle clearance of every method (coal distance between "
        f"the link capsules and the obstacle spheres; 0 = collision). Minima: {minima}.",
    )
