"""Sections of sweeps: the statistics over seeds beside the cases, and the sensitivity figures.

* :func:`seed_table_of` is the table of one case over the seeds of a sweep (the rows of the
  sweep whose base is that case): shown under Table 2 and under each case's own table.
* :func:`sensitivity_section` is the section of the sweeps: per sweep its statistics table
  (:func:`~ssrms_compare.report.sweep_tables.sweep_table`) and one figure per base, a metric
  against the swept parameter with the [5 %, 95 %] range over seeds as error bars, one line
  per method (and per value of a second swept parameter, e.g. the generations of a
  particles x generations grid).

The swept parameter (the x axis) is the sweep's ``label`` column when it has one (a zip group:
the weights, the start branches), else its first varying override; a sweep that varies only
its base (the seeds) draws the bases as categories.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ssrms_compare.report.document import Document
from ssrms_compare.report.figures.base import method_colors, new_figure
from ssrms_compare.report.figures.sensitivity import Spread, sensitivity_plot
from ssrms_compare.report.sections_design import design_section, is_design_sweep
from ssrms_compare.report.sweep_tables import (
    SWEEP_METRICS,
    SweepData,
    sweep_table,
    varying_keys,
)
from ssrms_compare.report.tables import Column, Table, case_label
from ssrms_compare.study.sweep_stats import seed_statistics

__all__ = ["base_case", "seed_table_of", "sensitivity_section"]

#: What each shipped sweep studies (its heading in the report); others use their directory name.
SWEEP_TITLES: dict[str, str] = {
    "seeds": "Spread over seeds",
    "pso_size": "PSO size: particles x generations",
    "weights": "Weights lambda2, lambda3, lambda4",
    "start_branches": "Start branch",
}

#: The metrics drawn in the sensitivity figures (the error on a log axis).
_PANELS: tuple[tuple[str, bool], ...] = (
    ("pos_err_max_mm", True),
    ("step_time_median_us", False),
    ("min_clearance_m", False),
    ("fitness_gap", False),
)


#: Metrics whose values below this are exact to rounding [the metric's printed unit]: a panel
#: whose every value is below it says so instead of drawing noise as a trend.
ROUNDING_FLOOR: dict[str, float] = {"pos_err_max_mm": 1e-6, "rot_err_max_deg": 1e-6}


def _override_label(key: str, value: str) -> str:
    """``generations 5`` for ``options.ik-han.iterations = 4``, the paper's word.

    Generation 0 is the initial swarm, so a search of ``iterations`` has ``iterations + 1``.
    """
    if key.endswith(".iterations"):
        try:
            return f"generations {int(float(value)) + 1}"
        except ValueError:
            pass
    return f"{_short(key)} {value}"


def _rounding_panel(ax, metric: Column, lines: Mapping[str, Spread], xlabel: str) -> bool:
    """Say "within rounding" on ``ax`` when every value of the panel is below its floor."""
    floor = ROUNDING_FLOOR.get(metric.key)
    values = [
        v
        for spread in lines.values()
        for seq in (spread.median, spread.p5, spread.p95)
        for v in seq
        if math.isfinite(v)
    ]
    if floor is None or not values or max(abs(v) for v in values) >= floor:
        return False
    unit = metric.title.rsplit("[", 1)[-1].rstrip("]") if "[" in metric.title else ""
    ax.text(
        0.5,
        0.5,
        f"every value within rounding:\n{min(values):.2g} to {max(values):.2g} {unit}\n"
        f"(all < {floor:g} {unit}: exact; no trend to show)",
        ha="center",
        va="center",
        transform=ax.transAxes,
        fontsize=8,
    )
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(metric.title)
    return True


def base_case(base: str) -> str:
    """The case a sweep's ``base`` names (``quick/free_motion`` -> ``free_motion``)."""
    return Path(base).stem


def seed_table_of(sweep: SweepData, experiment: str, name: str, title: str) -> Table | None:
    """The statistics table of the rows of ``sweep`` on the case ``experiment`` (``None``: none)."""
    rows = [r for r in sweep.rows if base_case(r.get("base", "")) == experiment]
    if not rows:
        return None
    return sweep_table(
        name,
        title,
        rows,
        notes=(
            f"From sweep `{sweep.name}`: the same case run once per seed; median and [5 %, "
            "95 %] (numpy's linear interpolation between order statistics) over the seeds.",
        ),
    )


def _x_value(text: str) -> float | str:
    try:
        value = float(text)
    except ValueError:
        return text
    return value if math.isfinite(value) else text


def _axes_of(rows: Sequence[Mapping[str, Any]]) -> tuple[str, list[str]]:
    """The x column and the columns that split lines (vary at a fixed x)."""
    keys = [k for k in varying_keys(rows) if k != "base"]
    if not keys:
        return "base", []
    x_key = "label" if "label" in keys else keys[0]
    split = []
    for key in keys:
        if key == x_key:
            continue
        per_x: dict[str, set[str]] = {}
        for row in rows:
            per_x.setdefault(str(row.get(x_key)), set()).add(str(row.get(key)))
        if any(len(values) > 1 for values in per_x.values()):
            split.append(key)
    return x_key, split


#: A split value that does not apply to a method (see :func:`_applies`).
ANY = "*"


def _applies(key: str, method: str) -> bool:
    """Whether an override key can change a method (another method's option cannot)."""
    return not key.startswith("options.") or key.startswith(f"options.{method}.")


def _short(key: str) -> str:
    return key.rsplit(".", 1)[-1]


def _metric(key: str) -> Column:
    return next(m for m in SWEEP_METRICS if m.key == key)


def _figure(w: Document, sweep: SweepData, rows: list[dict[str, str]], tag: str) -> None:
    """One figure of panels (error, time, clearance, fitness gap) for the rows of one base."""
    x_key, split = _axes_of(rows)
    stats = seed_statistics(rows)
    xs: list[str] = []
    for stat in stats:
        if str(stat[x_key]) not in xs:
            xs.append(str(stat[x_key]))
    numbers = [_x_value(x) for x in xs]
    values: list[float] | list[str]
    if any(isinstance(v, str) for v in numbers):
        values = list(xs)  # categories in sweep order
    else:
        order = sorted(range(len(xs)), key=lambda i: float(numbers[i]))
        xs, values = [xs[i] for i in order], [float(numbers[i]) for i in order]
    methods = list(dict.fromkeys(s["method"] for s in stats))
    # A split key that is another method's option does not split this method's line: its
    # runs at the split's values are the same config (ik-han-grid in a grid of ik-han's
    # particles x iterations); the first one is drawn.
    line_keys = list(
        dict.fromkeys(
            (s["method"], tuple(str(s[k]) if _applies(k, s["method"]) else ANY for k in split))
            for s in stats
        )
    )

    def line_label(method: str, rest: tuple[str, ...]) -> str:
        return ", ".join(
            [method, *(_override_label(k, v) for k, v in zip(split, rest, strict=True) if v != ANY)]
        )

    panels = []
    for key, log_y in _PANELS:
        metric = _metric(key)
        if any(s[f"{key}_median"] is not None for s in stats):
            panels.append((metric, log_y))
    if not panels:
        w.skip(f"sensitivity figure of sweep `{sweep.name}` ({tag})", "no metric has a value")
        return
    fig = new_figure(3.8 * len(panels) + 1.6, 3.6)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    base_colors = method_colors(methods)
    labels = [line_label(m, rest) for m, rest in line_keys]
    colors = base_colors if not split else method_colors(labels)
    rounded: list[str] = []
    for ax, (metric, log_y) in zip(axes, panels, strict=True):
        lines: dict[str, Spread] = {}
        for (method, rest), label in zip(line_keys, labels, strict=True):
            med: list[float] = []
            lo: list[float] = []
            hi: list[float] = []
            for x in xs:
                match = [
                    s
                    for s in stats
                    if s["method"] == method
                    and str(s[x_key]) == x
                    and all(v in (ANY, str(s[k])) for k, v in zip(split, rest, strict=True))
                ]
                found = match[0] if match else None
                for out, suffix in ((med, "median"), (lo, "p5"), (hi, "p95")):
                    v = found[f"{metric.key}_{suffix}"] if found else None
                    out.append(math.nan if v is None else float(v) * metric.scale)
            if any(math.isfinite(v) for v in med):
                lines[label] = Spread(med, lo, hi)
        xlabel = "setting" if x_key == "label" else _short(x_key)
        if x_key.endswith(".iterations"):
            xlabel = "iterations (generations - 1)"
        if _rounding_panel(ax, metric, lines, xlabel):
            rounded.append(metric.title)
            continue
        sensitivity_plot(
            values,
            lines,
            xlabel=xlabel,
            ylabel=metric.title,
            log_y=log_y,
            colors=colors,
            legend=False,
            ax=ax,
        )
    handles, names = next(
        (h for h in (ax.get_legend_handles_labels() for ax in axes) if h[0]), ([], [])
    )
    fig.legend(handles, names, loc="outside right upper", fontsize=7)
    n_seeds = sorted({int(s["n_seeds"]) for s in stats})
    caption = (
        f"Sweep `{sweep.name}` ({tag}): {', '.join(m.title for m, _ in panels)} against "
        f"`{x_key}`; points: median over {'/'.join(map(str, n_seeds))} seed(s), error bars: "
        "[5 %, 95 %] over the seeds; one line per method"
        + (
            " and "
            + ", ".join("generations" if k.endswith(".iterations") else _short(k) for k in split)
            if split
            else ""
        )
        + "."
        + (
            f" {', '.join(rounded)}: every value is exact to rounding, so no trend is drawn."
            if rounded
            else ""
        )
    )
    w.figure(fig, f"sweep_{case_label(sweep.name)}_{case_label(tag)}", caption)


def sweep_subsection(w: Document, sweep: SweepData, level: str = "###") -> None:
    """A sweep's heading, what it is, its statistics table and its figures."""
    title = SWEEP_TITLES.get(sweep.name, f"Sweep `{sweep.name}`")
    w.add(f"{level} {title}", "")
    spec = sweep.manifest.get("spec") or {}
    description = (spec.get("sweep") or {}).get("description") if isinstance(spec, dict) else None
    failed = sweep.manifest.get("failed") or []
    machine = sweep.manifest.get("machine") or {}
    w.add(
        f"Sweep directory `{sweep.name}`"
        + (f": {description}" if description else "")
        + f"; {sweep.manifest.get('n_points', '?')} points, {sweep.manifest.get('n_runs', '?')} "
        f"runs, status `{sweep.manifest.get('status', '?')}`"
        + (f", {len(failed)} failed" if failed else "")
        + f"; executor `{sweep.manifest.get('executor', '?')}` with "
        f"{sweep.manifest.get('workers', '?')} worker(s) on {machine.get('cpu', '?')} "
        f"({machine.get('cores', '?')} cores).",
        "",
    )
    w.table(sweep_table(f"sweep_{case_label(sweep.name)}", f"sweep {sweep.name}", sweep.rows))
    if is_design_sweep(list(sweep.rows)):  # the offsets study (report/sections_design.py)
        design_section(w, sweep.path, case_label(sweep.name))
    x_key, _ = _axes_of(sweep.rows)
    if x_key == "base":
        _figure(w, sweep, list(sweep.rows), "all bases")
        return
    bases = list(dict.fromkeys(r.get("base", "") for r in sweep.rows))
    for base in bases:
        rows = [r for r in sweep.rows if r.get("base", "") == base]
        _figure(w, sweep, rows, base_case(base))


def sensitivity_section(w: Document, sweeps: Sequence[SweepData]) -> None:
    """The section of the sweeps: statistics tables and sensitivity figures."""
    if not sweeps:
        return
    w.add(
        "## Sensitivity: seeds, PSO size, weights, start branch",
        "",
        "Each sweep runs the cases many times (over seeds, over values of config keys); "
        "every run is an ordinary run directory under the sweep's `points/`. The tables give, "
        "per point and method, the median and the [5 %, 95 %] range over the seeds; the "
        "times per step were measured with the other worker of the pool running beside "
        "(see docs/sweeps.md, 'Timings').",
        "",
    )
    for sweep in sweeps:
        sweep_subsection(w, sweep)
