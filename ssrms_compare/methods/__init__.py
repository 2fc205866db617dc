"""IK methods, one module each, all behind :class:`~ssrms_compare.methods.base.IKMethod`.

* :mod:`~.base`: the interface, :class:`StepResult`, the option checks and the registry
  (every public module here registers its methods on the first lookup);
* ``ik_han`` (the paper's method), ``jpi``, ``qp``, ``clo`` (ik-clo), ``rbf_nn``, ``dls``,
  ``pink_peer`` (pink), ``rtb_peer`` (rtb-lm, rtb-gn, rtb-nr), ``ikpy_peer`` (ikpy): one module
  per method family;
* ``_differential`` (the shared differential-IK step), ``_iterate`` (the one
  iterate-to-tolerance loop of ``solve``), ``_qp_backends`` (qpsolvers settings),
  ``_peer_common`` (the URDF, FK check and found-rule of the URDF-reading peers).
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
