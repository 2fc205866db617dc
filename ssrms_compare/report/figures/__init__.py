"""The figures of the report: the paper's Section V figures and the comparisons it lacks.

Every function takes its data as arrays (no run directory, no file reading) and an ``ax`` (or a
sequence of axes) to draw on; without one it creates a figure. It returns the figure. No
function touches pyplot's global state: figures are :class:`matplotlib.figure.Figure` objects
with an Agg canvas, saved with :func:`save_figure`. Layout is matplotlib's constrained layout,
so labels are not clipped. Units are in every axis label; errors are drawn in mm and deg,
times in us or ms.

One module per kind: ``base`` (plumbing), ``configurations`` (3-D arm), ``time_series``,
``convergence``, ``comparisons`` (every method of a run), ``complexity`` and ``sensitivity``
(a metric of a sweep against a parameter, with the spread over seeds).
"""

from ssrms_compare.report.figures.base import (
    LOG_FLOOR,
    OBSTACLE_COLOR,
    method_colors,
    new_figure,
    readable_log_axis,
    save_figure,
)
from ssrms_compare.report.figures.comparisons import (
    clearance_figure,
    distributions_figure,
    errors_time_all_figure,
)
from ssrms_compare.report.figures.complexity import (
    dof_scaling_figure,
    step_split_figure,
    swarm_scaling_figure,
)
from ssrms_compare.report.figures.configurations import (
    CONFIGURATION_VIEWS,
    configurations_figure,
    plot_configurations,
)
from ssrms_compare.report.figures.convergence import convergence_figure
from ssrms_compare.report.figures.sensitivity import Spread, sensitivity_plot
from ssrms_compare.report.figures.time_series import (
    eo_joints_figure,
    error_histograms_figure,
    errors_time_figure,
    manipulability_tasks_figure,
    pearson_correlation,
    x2_active_figure,
)

__all__ = [
    "CONFIGURATION_VIEWS",
    "LOG_FLOOR",
    "OBSTACLE_COLOR",
    "Spread",
    "clearance_figure",
    "configurations_figure",
    "convergence_figure",
    "distributions_figure",
    "dof_scaling_figure",
    "eo_joints_figure",
    "error_histograms_figure",
    "errors_time_all_figure",
    "errors_time_figure",
    "manipulability_tasks_figure",
    "method_colors",
    "new_figure",
    "pearson_correlation",
    "plot_configurations",
    "readable_log_axis",
    "save_figure",
    "sensitivity_plot",
    "step_split_figure",
    "swarm_scaling_figure",
    "x2_active_figure",
]
