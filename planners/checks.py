"""The one numeric parameter check of the project (``planners`` is the bottom layer, so
``envs``, ``agents`` and ``evaluation`` may all import it).

* :func:`check_number` -- type, finiteness and range of one number, or ``ValueError`` naming the
  parameter, what was expected and what was given.
* :func:`check_bool` and :func:`check_choice` -- the same for a flag and for one of a few names.

This module imports only the standard library and NumPy; ``import astarlab.planners.checks``
still runs ``planners/__init__`` (numba), so callers that must stay cheap to import
(``envs/config.py``) import it inside the function that needs it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_bool", "check_choice", "check_number", "expectation"]

_INTEGER_TYPES = (int, np.integer)
_NUMBER_TYPES = (int, float, np.integer, np.floating)


def expectation(*, minimum=None, maximum=None, strict=False, integer=False) -> str:
    """The words :func:`check_number` uses for what it expects, e.g. ``"a finite number >= 0"``."""
    words = "an integer" if integer else "a finite number"
    lo, hi = (">", "<") if strict else (">=", "<=")
    if minimum is not None and maximum is not None:
        return f"{words} in {'(' if strict else '['}{minimum}, {maximum}{')' if strict else ']'}"
    if minimum is not None:
        return f"{words} {lo} {minimum}"
    if maximum is not None:
        return f"{words} {hi} {maximum}"
    return words


def check_number(name: str, value, *, minimum=None, maximum=None, strict=False, integer=False):
    """``value`` as a ``float`` (an ``int`` with ``integer=True``) if it is a finite number within
    the bounds; else ``ValueError("<name> must be <expectation>, got <value!r>")``.

    * A number is a Python or NumPy int or float; ``bool`` (and ``numpy.bool_``) is not one, nor
      is a string, ``None`` or an array. With ``integer=True`` only ints are accepted (``2.0``
      is not an integer here).
    * NaN and +-inf are rejected.
    * ``minimum`` / ``maximum`` are inclusive bounds, exclusive with ``strict=True``.

    ``name`` is the whole subject of the message, e.g. ``"parameter safety_margin"`` or
    ``"config 'lidar_range'"``.
    """
    ok_types = _INTEGER_TYPES if integer else _NUMBER_TYPES
    ok = isinstance(value, ok_types) and not isinstance(value, (bool, np.bool_))
    if ok:
        number = int(value) if integer else float(value)
        ok = math.isfinite(number)
        if ok and minimum is not None:
            ok = number > minimum if strict else number >= minimum
        if ok and maximum is not None:
            ok = number < maximum if strict else number <= maximum
    if not ok:
        what = expectation(minimum=minimum, maximum=maximum, strict=strict, integer=integer)
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return number


def check_bool(name: str, value) -> bool:
    """``value`` if it is a ``bool`` (or ``numpy.bool_``); else
    ``ValueError("<name> must be a bool (true or false), got <value!r>")`` -- ``0``, ``1`` and
    strings such as ``"yes"`` are not bools here."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a bool (true or false), got {value!r}")
    return bool(value)


def check_choice(name: str, value, choices, *, what: str = "values"):
    """``value`` if it is one of ``choices`` (an instance of the choice's type and ``==`` to it); else
    ``ValueError("<name> must be one of the valid <what>: [...], got <value!r>")``."""
    choices = tuple(choices)
    if not any(isinstance(value, type(c)) and value == c for c in choices):
        raise ValueError(f"{name} must be one of the valid {what}: {list(choices)}, got {value!r}")
    return value
