"""Checks of single values, the one set shared by configs, method options and the command line.

Each check takes a value, returns it (mildly coerced: an int to float, a list to a tuple) and
raises :class:`ValueCheckError` when it is not acceptable. The caller adds the context, so every
front end words the same check its own way, always naming the key and the value:

* a config (:mod:`ssrms_compare.experiment.parsing`):
  ``x.toml: key 'trajectory.dt_s' must be a number > 0 [s], got -0.1``;
* a method option (:func:`ssrms_compare.methods.base.build_options`, by the option's type
  hint through :func:`by_annotation`): ``dls: option 'max_iterations' must be an integer,
  got 'ten'``;
* a command-line argument (:mod:`ssrms_compare.cli`): ``--jobs: must be an integer >= 1,
  got '0'``.

This module imports only :mod:`ssrms_compare.errors`, so methods, experiments and the command
line can all use it.
"""

from __future__ import annotations

import json
import math
import types
import typing
from collections.abc import Callable
from typing import Any

from ssrms_compare.errors import InvalidInputError

__all__ = [
    "ValueCheckError",
    "at_most",
    "boolean",
    "by_annotation",
    "choice",
    "integer",
    "non_negative",
    "number",
    "positive",
    "shown",
    "string",
    "vector",
]

Check = Callable[[Any], Any]


class ValueCheckError(InvalidInputError):
    """A value failed a check; the message is an optional detail (often empty).

    Callers catch it and raise their own error naming the key (it never reaches a user).

    Attributes:
        what: What the value must be (set by :func:`by_annotation`).
        value: The value that failed (set by :func:`by_annotation`).
    """

    what: str = ""
    value: Any = None


def shown(value: Any) -> str:
    """A value as TOML writes it (``true``, ``"fast"``, ``[0.3, 1.0]``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(shown(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {shown(v)}" for k, v in value.items()) + "}"
    return repr(value)


def number(value: Any, finite: bool = True) -> float:
    """An int or float (not a bool) as a float; finite unless ``finite=False``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueCheckError("")
    if finite and not math.isfinite(value):
        raise ValueCheckError("")
    return float(value)


def positive(value: Any) -> float:
    """A finite number > 0."""
    result = number(value)
    if result <= 0:
        raise ValueCheckError("")
    return result


def non_negative(value: Any) -> float:
    """A finite number >= 0."""
    result = number(value)
    if result < 0:
        raise ValueCheckError("")
    return result


def integer(minimum: int | None = None) -> Check:
    """A check for an int (not a bool), >= ``minimum`` when one is given."""

    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueCheckError("")
        if minimum is not None and value < minimum:
            raise ValueCheckError("")
        return value

    return check


def boolean(value: Any) -> bool:
    """``True`` or ``False``."""
    if not isinstance(value, bool):
        raise ValueCheckError("")
    return value


def string(value: Any) -> str:
    """A string."""
    if not isinstance(value, str):
        raise ValueCheckError("")
    return value


def choice(*options: Any) -> Check:
    """A check for one of ``options``."""

    def check(value: Any) -> Any:
        if value not in options:
            raise ValueCheckError("")
        return value

    return check


def vector(length: int) -> Check:
    """A check for a list of ``length`` finite numbers, returned as a tuple of floats."""

    def check(value: Any) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != length:
            raise ValueCheckError("")
        return tuple(number(v) for v in value)

    return check


def at_most(check: Check, limit: float) -> Check:
    """``check``, then every number of the value (a number or a tuple) within +-``limit``."""

    def bounded(value: Any) -> Any:
        result = check(value)
        numbers = result if isinstance(result, tuple) else (result,)
        if any(isinstance(v, float) and abs(v) > limit for v in numbers):
            raise ValueCheckError(f"magnitude above {limit:g}")
        return result

    return bounded


def by_annotation(value: Any, expected: Any) -> Any:
    """Check ``value`` against a type hint of an options dataclass.

    ``float`` takes any int or float (not a bool; non-finite too: the dataclass's own checks
    decide), ``int``, ``bool`` and ``str`` their type, ``Literal[...]`` its values,
    ``tuple[X, ...]`` a list or tuple of X, ``X | None`` None or X; anything else passes.

    Returns:
        The checked value.

    Raises:
        ValueCheckError: with ``what`` (what the value must be: ``"a number"``,
            ``"one of ['a', 'b']"``; ``""`` for a union none of whose members matches) and
            ``value`` (the value that failed: an element of a list for ``tuple[X, ...]``).
    """
    origin = typing.get_origin(expected)
    args = typing.get_args(expected)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return by_annotation(value, arg)
            except ValueCheckError:
                continue
        raise _rejected("", value)
    if origin is typing.Literal:
        if value not in args:
            raise _rejected(f"one of {list(args)}", value)
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise _rejected("a list", value)
        inner = args[0] if args else Any
        return tuple(by_annotation(item, inner) for item in value)
    simple: dict[Any, tuple[Check, str]] = {
        float: (lambda v: number(v, finite=False), "a number"),
        int: (integer(), "an integer"),
        bool: (boolean, "true or false"),
        str: (string, "a string"),
    }
    if expected in simple:
        check, what = simple[expected]
        try:
            return check(value)
        except ValueCheckError:
            raise _rejected(what, value) from None
    return value


def _rejected(what: str, value: Any) -> ValueCheckError:
    error = ValueCheckError(what)
    error.what = what
    error.value = value
    return error
