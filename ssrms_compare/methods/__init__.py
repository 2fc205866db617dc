"""IK methods, one module each, all behind :class:`~ssrms_compare.methods.base.IKMethod`.

* :mod:`~.base`: the interface, :class:`StepResult`, :func:`~.base.build_options` and the
  registry (every public module here registers its methods on the first lookup);
* ``han`` (ik-han, the paper's), ``ik_locked``, ``jpi``, ``qp``, ``clo`` (ik-clo), ``rbf_nn``,
  ``dls``, ``pink_peer`` (pink), ``rtb_peer`` (rtb-lm, rtb-gn, rtb-nr), ``ikpy_peer`` (ikpy): the
  methods, each with its options dataclass;
* ``_differential``, ``_iterate``, ``_qp_backends``, ``_qp_osqp``, ``_linalg_kernel``, ``_guard``,
  ``_locked_kernel``, ``_peer_common``: shared parts.
"""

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
