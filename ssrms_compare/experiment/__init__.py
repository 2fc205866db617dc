"""Experiments: what runs, on what, and how it is measured.

* :mod:`~.schema` (the config dataclasses) and :mod:`~.parsing` (TOML to schema, every check);
* :mod:`~.values`, the value checks shared by configs, method options and the command line;
* :mod:`~.trajectories` (waypoints of the paper's paths, random poses);
* :mod:`~.plan` (phase 1: validate, resolve start and methods, write nothing) and
  :mod:`~.execute` (phase 2: run every method, measure, write the run directory);
* :mod:`~.metrics` (the one measuring function, summaries), :mod:`~.machine` (the manifest's
  machine record) and :mod:`~.catalog` (where the shipped configs are).

The names below are imported on first use, so ``ssrms_compare.model.values`` (which the
methods import) does not pull in the runner.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ssrms_compare.experiment.execute import execute_plan, run_experiment
    from ssrms_compare.experiment.parsing import load_config, parse_config
    from ssrms_compare.experiment.plan import ExperimentPlan, load_robot, plan_experiment
    from ssrms_compare.experiment.schema import ExperimentConfig

__all__ = [
    "ExperimentConfig",
    "ExperimentPlan",
    "execute_plan",
    "load_config",
    "load_robot",
    "parse_config",
    "plan_experiment",
    "run_experiment",
]

_WHERE = {
    "ExperimentConfig": "schema",
    "ExperimentPlan": "plan",
    "execute_plan": "execute",
    "load_config": "parsing",
    "load_robot": "plan",
    "parse_config": "parsing",
    "plan_experiment": "plan",
    "run_experiment": "execute",
}


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
