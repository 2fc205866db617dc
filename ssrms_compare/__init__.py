"""ssrms_compare: IK-HAN and baseline inverse kinematics for SSRMS-type 7-DOF arms.

The public names, what a script needs::

    from ssrms_compare import load_ssrms, make_method, pose_from_paper      # one solve
    from ssrms_compare import load_config, run_experiment, write_report     # experiments
    from ssrms_compare import reproduce                                     # the paper

The subpackages: ``model`` (the arm), ``ik_han`` (the paper's method), ``methods`` (every
method behind one interface), ``experiment`` (configs, runs, measurements), ``rundir`` (the
run-directory format), ``study`` (complexity) and ``report`` (tables, figures, reproduce).
``load_config``, ``run_experiment``, ``write_report`` and ``reproduce`` are imported on first
use (the report pulls in matplotlib), so ``import ssrms_compare`` stays light.
"""

from __future__ import annotations

import importlib
from importlib import metadata as _metadata
from typing import TYPE_CHECKING, Any

from ssrms_compare.errors import (
    ConfigError,
    InvalidInputError,
    MethodNotApplicableError,
    ModelError,
    PublishConflictError,
    SolverError,
    SolverNotInstalledError,
    SsrmsCompareError,
    UnknownMethodError,
    UnknownOptionError,
    UnreachableTargetError,
    WorkerDiedError,
)
from ssrms_compare.methods import (
    IKMethod,
    StepResult,
    make_method,
    method_descriptions,
    method_names,
)
from ssrms_compare.model.collision import Clearance, ClearanceQuery, SphereObstacle
from ssrms_compare.model.poses import (
    orientation_error,
    pose_from_paper,
    pose_to_paper,
    position_error,
)
from ssrms_compare.model.robot import Robot, load_example_robot, load_panda, load_ssrms, load_urdf

if TYPE_CHECKING:
    from ssrms_compare.experiment.execute import run_experiment
    from ssrms_compare.experiment.parsing import load_config
    from ssrms_compare.report.reproduce import reproduce
    from ssrms_compare.report.write import write_report

__version__ = _metadata.version("ssrms_compare")

#: The names imported on first use, and their modules.
_LAZY = {
    "load_config": "ssrms_compare.experiment.parsing",
    "run_experiment": "ssrms_compare.experiment.execute",
    "write_report": "ssrms_compare.report.write",
    "reproduce": "ssrms_compare.report.reproduce",
}

__all__ = [
    "Clearance",
    "ClearanceQuery",
    "ConfigError",
    "IKMethod",
    "InvalidInputError",
    "MethodNotApplicableError",
    "ModelError",
    "PublishConflictError",
    "Robot",
    "SolverError",
    "SolverNotInstalledError",
    "SphereObstacle",
    "SsrmsCompareError",
    "StepResult",
    "UnknownMethodError",
    "UnknownOptionError",
    "UnreachableTargetError",
    "WorkerDiedError",
    "__version__",
    "load_config",
    "load_example_robot",
    "load_panda",
    "load_ssrms",
    "load_urdf",
    "make_method",
    "method_descriptions",
    "method_names",
    "orientation_error",
    "pose_from_paper",
    "pose_to_paper",
    "position_error",
    "reproduce",
    "run_experiment",
    "write_report",
]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
