"""ssrms_compare: IK-HAN and baseline inverse kinematics for SSRMS-type 7-DOF arms.

The public names::

    from ssrms_compare import load_ssrms, make_method, pose_from_paper
"""

from ssrms_compare.errors import (
    ConfigError,
    InvalidInputError,
    MethodNotApplicableError,
    ModelError,
    SolverNotInstalledError,
    SsrmsCompareError,
    UnknownMethodError,
    UnknownOptionError,
    UnreachableTargetError,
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

__version__ = "0.1.0"

__all__ = [
    "Clearance",
    "ClearanceQuery",
    "ConfigError",
    "IKMethod",
    "InvalidInputError",
    "MethodNotApplicableError",
    "ModelError",
    "Robot",
    "SolverNotInstalledError",
    "SphereObstacle",
    "SsrmsCompareError",
    "StepResult",
    "UnknownMethodError",
    "UnknownOptionError",
    "UnreachableTargetError",
    "__version__",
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
]
