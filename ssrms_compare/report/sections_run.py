"""The section of one run: its description, its per-case table and its figures."""

from __future__ import annotations

import math

from ssrms_compare.report.document import Document
from ssrms_compare.report.sections_figures import (
    comparison_figures,
    configuration_figures,
    ik_han_figures,
    time_series_figures,
)
from ssrms_compare.report.sections_media import GIF_FRAMES, media_section
from ssrms_compare.report.sections_settings import settings_section
from ssrms_compare.report.sections_sweep import seed_table_of
from ssrms_compare.report.sweep_tables import SweepData
from ssrms_compare.report.tables import run_table
from ssrms_compare.rundir.read import RunData


def _describe_run(w: Document, run: RunData) -> None:
    """Mode, robot, seed, steps, skipped methods and obstacles of a run."""
    n_steps = {row["method"]: row.get("n_steps", "") for row in run.summary}
    counts = sorted(set(n_steps.values()))
    dt = run.manifest.get("dt_s")
    bits = [f"mode `{run.mode}`", f"robot `{run.robot}`", f"seed {run.manifest.get('seed')}"]
    if counts:
        bits.append(f"{'/'.join(counts)} {'poses' if run.mode == 'solve' else 'steps'}")
    if dt and run.mode == "track":
        bits.append(f"dt = {dt:g} s")
    w.add(f"Run directory `{run.path.name}`: " + ", ".join(bits) + ".", "")
    for skipped in run.manifest.get("skipped_methods") or []:
        w.add(f"*Not run: `{skipped.get('method')}`: {skipped.get('reason')}.*", "")
    obstacles = run.manifest.get("obstacles") or []
    if obstacles:
        safety = run.manifest.get("safety") or {}
        desc = "; ".join(
            f"{o.get('name', 'obstacle')} at [{', '.join(f'{c:.4g}' for c in o['center_m'])}] m, "
            f"radius {o['radius_m']:.4g} m"
            for o in obstacles
        )
        extra = ""
        if safety:
            extra = (
                f" Collision distance xi_0 = {safety.get('collision_distance_m', math.nan):g}"
                f" m (the capsule radius: clearance 0 = the paper's d = xi_0), safety "
                f"margin xi = {safety.get('safety_margin_m', math.nan):g} m."
            )
        w.add(f"Obstacles: {desc}.{extra}", "")


def run_section(
    w: Document,
    run: RunData,
    label: str,
    seeds: SweepData | None = None,
    gif_frames: int = GIF_FRAMES,
) -> None:
    """The section of one run: what ran, its per-case table (:func:`run_table`), figures.

    :func:`run_head`, the paper cases' GIF and viewer (:func:`media_section`), then
    :func:`run_figures`.

    Args:
        w: The report.
        run: The run.
        label: Its label.
        seeds: A sweep over seeds; when it has this case as a base, the case's table over
            its seeds (median and [5 %, 95 %]) follows the run's own table.
        gif_frames: Frames of a paper case's GIF.
    """
    run_head(w, run, label, seeds)
    media_section(w, run, label, gif_frames)  # the paper cases' GIF and HTML viewer
    run_figures(w, run, label)


def run_head(w: Document, run: RunData, label: str, seeds: SweepData | None = None) -> None:
    """The start of a run's section: what ran, its tables and its settings."""
    w.add(f"## Case `{label}`", "")
    _describe_run(w, run)
    w.table(run_table(run, label))
    settings_section(w, run, label)
    if seeds is not None:
        table = seed_table_of(
            seeds, run.experiment, f"{label}_seeds", f"{label} over the seeds of sweep {seeds.name}"
        )
        if table is not None:
            w.table(table)


def run_figures(w: Document, run: RunData, label: str) -> None:
    """The end of a run's section: its figures."""
    w.add("### Figures", "")
    if run.mode == "track":
        configuration_figures(w, run, label)
        time_series_figures(w, run, label)
        ik_han_figures(w, run, label)
    comparison_figures(w, run, label)
