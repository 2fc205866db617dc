"""IK methods, one module each, all behind :class:`~ssrms_compare.methods.base.IKMethod`."""

from ssrms_compare.methods.base import (
    IKMethod,
    StepResult,
    get_method_class,
    make_method,
    method_descriptions,
    method_names,
    register,
)

__all__ = [
    "IKMethod",
    "StepResult",
    "get_method_class",
    "make_method",
    "method_descriptions",
    "method_names",
    "register",
]
