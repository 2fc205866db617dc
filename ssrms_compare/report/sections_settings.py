"""The settings of a case: every method's effective options, read from the run's manifest.

The manifest's ``method_options`` holds each method's options after defaults and the config
were applied (what the method ran with); :func:`settings_table` groups them (swarm, tasks,
weights, solver, tolerances, safety, seed, other) so that a reader finds e.g. ``particles``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from ssrms_compare.report.document import Document, method_title
from ssrms_compare.report.tables import Cell, Table
from ssrms_compare.rundir.read import RunData

__all__ = ["OPTION_GROUPS", "format_option", "option_group", "settings_section", "settings_table"]

#: Groups of options, in the order the table prints them; an option goes to the first group
#: whose test it passes (a name in the tuple, or a name part of it for the ``*`` entries).
OPTION_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "swarm",
        ("particles", "iterations", "inertia", "cognitive", "social", "grid_points"),
    ),
    ("tasks", ("tasks", "x3", "x2_counterfactual", "obstacle_model", "locked_joint")),
    ("weights", ("weights", "*weight", "*_cost", "*gain", "kp_per_s", "regularization")),
    (
        "solver",
        (
            "solver",
            "dare_solver",
            "max_iterations",
            "step_iterations",
            "step_size",
            "solve_time_step_s",
            "damping",
            "lm_damping",
        ),
    ),
    ("tolerances", ("*tolerance", "rcond", "singular_floor", "null_space_fade_error")),
    (
        "safety",
        ("collision_distance_m", "safety_margin_m", "influence_distance_m", "barrier_pairs"),
    ),
    ("seed", ("seed",)),
)


def option_group(name: str) -> str:
    """The group an option belongs to (``other`` when no group claims it)."""
    for group, names in OPTION_GROUPS:
        for entry in names:
            if name == entry or (entry.startswith("*") and entry[1:] in name):
                return group
    return "other"


def format_option(value: object) -> str:
    """An option's value as the table prints it (TOML-like: ``true``, ``[X1, X2]``, ``0.79``)."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.6g}"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, Sequence) and not isinstance(value, str):
        return "[" + ", ".join(format_option(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {format_option(v)}" for k, v in value.items()) + "}"
    return str(value)


def settings_table(run: RunData, label: str) -> Table:
    """``<label>_settings``: one row per method and option group, every effective option.

    Args:
        run: The run (its manifest's ``method_options``).
        label: The run's label in the report.
    """
    options_of: Mapping[str, Mapping[str, object]] = run.manifest.get("method_options") or {}
    order = [g for g, _ in OPTION_GROUPS] + ["other"]
    rows: list[tuple[Cell, ...]] = []
    for method in run.methods:
        options = options_of.get(method) or {}
        grouped: dict[str, list[str]] = {}
        for key, value in options.items():
            grouped.setdefault(option_group(key), []).append(f"{key} = {format_option(value)}")
        if not grouped:
            rows.append(
                (Cell(method_title(run, method)), Cell(""), Cell("defaults (none recorded)"))
            )
        for group in order:
            if group in grouped:
                rows.append(
                    (Cell(method_title(run, method)), Cell(group), Cell("; ".join(grouped[group])))
                )
    run_bits = [f"seed {run.manifest.get('seed', '?')}"]
    if run.manifest.get("dt_s") and run.mode == "track":
        run_bits.append(f"dt = {run.manifest['dt_s']:g} s")
    start = run.manifest.get("q0")
    if start:
        run_bits.append("q0 = " + format_option([round(float(v), 6) for v in start]) + " rad")
    return Table(
        name=f"{label}_settings",
        title=f"{label}: the options every method ran with (manifest.json, method_options)",
        header=("method", "group", "options"),
        rows=tuple(rows),
        notes=(
            "The effective options: the method's defaults with the config's "
            "[methods.<name>] tables applied, as the run recorded them; run: "
            + ", ".join(run_bits)
            + ".",
        ),
    )


def settings_section(w: Document, run: RunData, label: str) -> None:
    """The case's settings table, under a ``### Settings`` heading."""
    w.add("### Settings", "")
    w.table(settings_table(run, label))
