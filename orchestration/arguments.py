"""Checks of the public API's arguments at the door: a wrong type is a TypeError, a value out of its range a
ValueError, each naming the argument and the value it got (instead of an AttributeError or a ZeroDivisionError
from deep inside a run)."""

from __future__ import annotations

import numbers
import os
from typing import Any


#: How much of a wrong value's repr a message shows.
SHOWN = 80


def _got(value: Any) -> str:
    shown = repr(value)
    return f"{type(value).__name__} {shown if len(shown) <= SHOWN else shown[:SHOWN] + '...'}"


def whole(name: str, value: Any, least: int = 1) -> int:
    """``value`` as an int, at least ``least``; a bool is no number here (``processes=True`` is a mistake)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be a whole number, not {_got(value)}")
    if value < least:
        raise ValueError(f"{name} = {value!r} is invalid: must be at least {least}")
    return int(value)


def positive(name: str, value: Any) -> float:
    """``value`` as a finite positive float."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number, not {_got(value)}")
    if not (value > 0 and value < float("inf")):
        raise ValueError(f"{name} = {value!r} is invalid: must be a finite positive number")
    return float(value)


def text(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, not {_got(value)}")
    return value


def flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"{name} must be True or False, not {_got(value)}")
    return value


def path(name: str, value: Any, optional: bool = True):
    """A str or os.PathLike (or None when ``optional``)."""
    if value is None and optional:
        return None
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name} must be a path (str or pathlib.Path){' or None' if optional else ''}, not "
                        f"{_got(value)}")
    return value


def instance(name: str, value: Any, cls: type, hint: str = "") -> Any:
    if not isinstance(value, cls):
        raise TypeError(f"{name} must be a {cls.__name__}{hint}, not {_got(value)}")
    return value
