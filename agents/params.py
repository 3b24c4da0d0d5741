"""Parameter rules of the agents: every parameter an agent declares in ``PARAMS`` has a rule in its
``RULES``, checked when the agent is built (so a bad value fails at construction, naming the
parameter and what was expected, not at the first step of an episode).

* :class:`Number` -- a finite number within bounds (:func:`~astarlab.planners.checks.check_number`),
  optionally ``None``.
* :class:`Flag` -- a ``bool``.
* :class:`Choice` -- one of a few names.
* :class:`Kind` -- an instance of some types (e.g. a dict, a path), optionally ``None``.
* :func:`check_params` -- apply the rules to a parameter dict.

Messages read ``"parameter <name> must be <expected>, got <value!r>"``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..planners.checks import check_bool, check_choice, check_number, expectation

__all__ = ["Choice", "Flag", "Kind", "Number", "PathArg", "Seed", "check_params"]


@dataclass(frozen=True)
class Number:
    """A finite number (``check_number``'s bounds); ``None`` too with ``optional``."""

    minimum: float | None = None
    maximum: float | None = None
    strict: bool = False
    integer: bool = False
    optional: bool = False

    def check(self, name: str, value):
        if value is None and self.optional:
            return value
        try:
            check_number(name, value, minimum=self.minimum, maximum=self.maximum, strict=self.strict,
                         integer=self.integer)
        except ValueError:
            if not self.optional:
                raise
            what = expectation(minimum=self.minimum, maximum=self.maximum, strict=self.strict,
                               integer=self.integer)
            raise ValueError(f"{name} must be None or {what}, got {value!r}") from None
        return value


@dataclass(frozen=True)
class Flag:
    """A ``bool`` (``True`` / ``False``; ``0``, ``1`` and strings are not flags)."""

    def check(self, name: str, value):
        check_bool(name, value)
        return value


@dataclass(frozen=True)
class Choice:
    """One of ``choices`` (``what`` names them in the message, e.g. ``"trackers"``)."""

    choices: tuple
    what: str = "values"

    def check(self, name: str, value):
        return check_choice(name, value, self.choices, what=self.what)


@dataclass(frozen=True)
class Kind:
    """An instance of ``types`` (described as ``what``); ``None`` too with ``optional``."""

    types: tuple
    what: str
    optional: bool = False

    def check(self, name: str, value):
        if value is None and self.optional:
            return value
        if not isinstance(value, self.types) or isinstance(value, bool) and bool not in self.types:
            none = "None or " if self.optional else ""
            raise ValueError(f"{name} must be {none}{self.what}, got {value!r}")
        return value


# A seed as numpy's default_rng and gymnasium take it: None or a non-negative integer.
Seed = Number(minimum=0, integer=True, optional=True)
# A file path (None: the default).
PathArg = Kind((str, os.PathLike), "a path (a string)", optional=True)


def check_params(params: dict, rules: dict) -> None:
    """``ValueError("parameter <key> must be ...")`` for the first value its rule rejects (keys
    without a rule are not checked)."""
    for key, value in params.items():
        rule = rules.get(key)
        if rule is not None:
            rule.check(f"parameter {key}", value)
