"""Options of a method: a frozen dataclass whose fields declare their type and range.

A method declares ``@dataclass(frozen=True) class XOptions(MethodOptions)`` with fields
``name: float = option(1.0, above(0), unit="1/s")``; building one (from a config table, from
``make_method(name, robot, **options)`` or in code) checks every field once, by
:func:`check_fields`: the type hint (:func:`ssrms_compare.model.values.by_annotation`), finite
where a number is expected, then the declared :class:`Range` (element-wise for a tuple), then
the method's own :meth:`MethodOptions.check` across fields. A failed field raises an error
whose ``option`` attribute names it (the config parser turns that into ``file: key
'options.<method>.<option>' ...``).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any

from ssrms_compare.errors import InvalidInputError, UnknownOptionError
from ssrms_compare.model import values

__all__ = [
    "MethodOptions",
    "Range",
    "above",
    "at_least",
    "check_fields",
    "option",
    "within",
]


@dataclass(frozen=True)
class Range:
    """An interval a number option must lie in (``None``: unbounded on that side).

    Attributes:
        low: Lower bound.
        high: Upper bound.
        low_open: The lower bound is excluded.
        high_open: The upper bound is excluded.
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def __contains__(self, value: float) -> bool:
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        return not (
            self.high is not None and (value >= self.high if self.high_open else value > self.high)
        )

    def __str__(self) -> str:
        if self.high is None:
            return "" if self.low is None else f"{'>' if self.low_open else '>='} {self.low:g}"
        if self.low is None:
            return f"{'<' if self.high_open else '<='} {self.high:g}"
        left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
        return f"in {left}{self.low:g}, {self.high:g}{right}"


def at_least(low: float) -> Range:
    """The range ``>= low``."""
    return Range(low)


def above(low: float) -> Range:
    """The range ``> low``."""
    return Range(low, low_open=True)


def within(low: float, high: float, interval: str = "[]") -> Range:
    """The range from ``low`` to ``high``; ``interval``: ``"[]"``, ``"(]"``, ``"[)"``, ``"()"``."""
    return Range(low, high, interval[0] == "(", interval[1] == ")")


def option(default: Any, valid: Range | None = None, *, unit: str = "", length: int = 0) -> Any:
    """A field of an options dataclass with its default, range, unit and tuple length.

    Args:
        default: The default value (a tuple for a list option).
        valid: The range of a number (of every element of a tuple of numbers).
        unit: The unit, shown in errors (``"1/s"``, ``"m"``).
        length: The length a tuple must have (0: any).
    """
    return field(default=default, metadata={"valid": valid, "unit": unit, "length": length})


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(options_cls: type) -> dict[str, Any]:
    if options_cls not in _HINTS:
        _HINTS[options_cls] = typing.get_type_hints(options_cls)
    return _HINTS[options_cls]


def _good(value: float, valid: Range | None) -> bool:
    return math.isfinite(value) and (valid is None or value in valid)


def _failed(error: type[Exception], name: str, what: str, value: Any) -> Exception:
    problem = f"must be {what}, got {values.shown(value)}"
    exc = error(f"option {name!r} {problem}")
    exc.option = name  # type: ignore[attr-defined]
    exc.problem = problem  # type: ignore[attr-defined]
    return exc


def check_fields(instance: Any) -> None:
    """Check (and mildly coerce: int to float, list to tuple) every field of ``instance``.

    Raises:
        UnknownOptionError: a value of the wrong type.
        InvalidInputError: a number that is not finite or out of its declared range, or a
            tuple of the wrong length.
    """
    hints = _hints(type(instance))
    for f in dataclasses.fields(instance):
        value = getattr(instance, f.name)
        hint = hints.get(f.name, Any)
        try:
            checked = values.by_annotation(value, hint)
        except values.ValueCheckError as exc:
            what = exc.what or f"of type {hint}"
            if exc.value is not value:  # an element of a list
                what = f"a list, each {what}"
            raise _failed(UnknownOptionError, f.name, what, value) from None
        valid: Range | None = f.metadata.get("valid")
        bounds = f" {valid}" if valid is not None and str(valid) else ""
        unit = f" [{f.metadata['unit']}]" if f.metadata.get("unit") else ""
        length = f.metadata.get("length", 0)
        if isinstance(checked, tuple):
            count = f"{length} " if length else ""
            what = f"a list of {count}finite numbers{bounds}{unit}"
            numbers = [v for v in checked if isinstance(v, float)]
            if (length and len(checked) != length) or not all(_good(v, valid) for v in numbers):
                raise _failed(InvalidInputError, f.name, what, value)
        elif isinstance(checked, float) and not _good(checked, valid):
            raise _failed(InvalidInputError, f.name, f"a finite number{bounds}{unit}", value)
        elif isinstance(checked, int) and valid is not None and checked not in valid:
            raise _failed(InvalidInputError, f.name, f"an integer{bounds}{unit}", value)
        if checked is not value:
            object.__setattr__(instance, f.name, checked)


@dataclass(frozen=True)
class MethodOptions:
    """Base of every method's options: building one checks every field (:func:`check_fields`).

    Subclasses declare fields with :func:`option` and override :meth:`check` for rules
    between fields.
    """

    def __post_init__(self) -> None:
        check_fields(self)
        try:
            self.check()
        except ValueError as exc:
            if isinstance(exc, InvalidInputError):
                raise
            raise InvalidInputError(str(exc)) from None

    def check(self) -> None:
        """Rules between fields (raise ``ValueError``); the fields are checked already."""
