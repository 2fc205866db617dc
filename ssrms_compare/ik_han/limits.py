"""The joint-limit rule, compiled: which turn ``angle + 2 pi k`` of a joint angle is taken.

The closed form gives every angle in (-pi, pi]; the limits of the SSRMS (+-270 deg) allow more
than one turn. Tracking keeps each joint within pi of its previous value (a 2 pi jump at a
limit is infeasible); a position-level solve takes the turn within the limits nearest the seed.
"""

from __future__ import annotations

import math

from ssrms_compare.ik_han._jit import jit

__all__ = ["nearest_representation", "representation"]


@jit
def representation(angle, reference, lower, upper, continuous):
    """The value ``angle + 2 pi k`` a joint takes, or nan when none is allowed [rad].

    Args:
        angle: The angle (any value) [rad].
        reference: The previous (or seed) value of the joint [rad].
        lower: Lower joint limit [rad].
        upper: Upper joint limit [rad].
        continuous: Tracking: the value must be the representation nearest ``reference``
            (a smooth continuation, within pi of it); it is not allowed when outside the
            limits (the joint would have to jump by 2 pi). Otherwise: the representation
            within the limits nearest ``reference``.
    """
    two_pi = 2.0 * math.pi
    k = math.floor((reference - angle) / two_pi + 0.5)
    nearest = angle + k * two_pi
    if continuous:
        if lower <= nearest <= upper:
            return nearest
        return math.nan
    best = math.inf
    value = math.nan
    # The limits span a few turns at most; search the turns around the nearest one.
    for dk in range(-4, 5):
        candidate = nearest + dk * two_pi
        if lower <= candidate <= upper:
            gap = abs(candidate - reference)
            if gap < best:
                best = gap
                value = candidate
    return value


@jit
def nearest_representation(q_raw, q_ref, lower, upper, continuous, q_out):
    """:func:`representation` of every joint.

    Returns:
        False when some joint has no allowed value.
    """
    for i in range(q_raw.shape[0]):
        value = representation(q_raw[i], q_ref[i], lower[i], upper[i], continuous)
        if value != value:  # nan
            return False
        q_out[i] = value
    return True
