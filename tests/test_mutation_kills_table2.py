"""Table 2's equal-effort sentence (``report/table2.equal_effort_sentence``), written out by hand.

Written for the mutants of ``report/table2.py`` that survived (scripts/mutation.py,
docs/testing.md): the sentence had no test. The expected text is spelled out here from the
step times given, with the ratios computed by hand.
"""

from __future__ import annotations

from ssrms_compare.report.table2 import equal_effort_sentence


class _Split:
    """A complexity result whose step split holds the rows given (``split_row`` as documented:
    the row of a method in a variant, ``None`` when there is none)."""

    def __init__(self, **times_s: float) -> None:
        self.rows = {tuple(key.split("__")): value for key, value in times_s.items()}

    def split_row(self, method: str, variant: str = "compiled") -> dict | None:
        time_s = self.rows.get((method.replace("-", "_"), variant))
        return None if time_s is None else {"method": method, "step_time_median_s": time_s}


_HEAD = (
    "At equal implementation effort (both compiled, Pinocchio's kinematics for IK-JPI), "
    "an IK-HAN step costs "
)
_PAPER = (
    "; the paper's Table 2 gives 2.917 : 3.6 ms = 0.81, IK-JPI quoted from its ref. [11] on "
    "another machine. IK-HAN is "
)
_TAIL = "; the ratio, unlike the milliseconds, does not depend on the machine's speed."


def test_equal_effort_sentence_cheaper_with_the_numpy_jpi():
    """IK-HAN 1234.4995 us, IK-JPI 1600.4995 us (compiled) and 4000 us (numpy): 0.77, 0.31.

    The microseconds sit 0.0005 below a rounding edge, so a factor off by 1 ppm shows."""
    split = _Split(ik_han__compiled=0.0012344995, jpi__compiled=0.0016004995, jpi__numpy=0.004)
    assert equal_effort_sentence(split) == (
        f"{_HEAD}0.77 of an IK-JPI step on the SSRMS (1234 : 1600 us) (against jpi's numpy "
        f"implementation: 0.31){_PAPER}cheaper than IK-JPI here, the same side of 1 as the "
        f"paper's{_TAIL}"
    )


def test_equal_effort_sentence_dearer_without_the_numpy_jpi():
    """IK-HAN 4500 us, IK-JPI 3000 us: 1.50, dearer, on the other side of 1 from 0.81; a ratio
    between 1 and 2 tells ``< 1`` from ``< 2``."""
    split = _Split(ik_han__compiled=0.0045, jpi__compiled=0.003)
    assert equal_effort_sentence(split) == (
        f"{_HEAD}1.50 of an IK-JPI step on the SSRMS (4500 : 3000 us){_PAPER}dearer than "
        f"IK-JPI here, the other side of 1 from the paper's{_TAIL}"
    )


def test_equal_effort_sentence_is_empty_without_either_compiled_method():
    """No sentence when the split lacks the compiled IK-HAN or the compiled IK-JPI (a numpy
    IK-JPI alone is not the equal-effort comparison)."""
    assert equal_effort_sentence(_Split(jpi__compiled=0.003)) == ""
    assert equal_effort_sentence(_Split(ik_han__compiled=0.003, jpi__numpy=0.004)) == ""
    assert equal_effort_sentence(_Split()) == ""
