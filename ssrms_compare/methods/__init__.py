"""IK methods, one module each, all behind :class:`~ssrms_compare.methods.method.IKMethod`."""

from ssrms_compare.methods.method import (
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
