"""The one place the envs touch pymunk's private API (an adapter for :mod:`astarlab.envs.world`).

Checked against pymunk 7.4.0 (Chipmunk 2.4.1). Supported range: ``pymunk >= 7.0, < 8``
(:data:`SUPPORTED`): the world uses ``Space.on_collision``, new in pymunk 7.0, and a new
major version may reorganise the private cffi layer used here. Importing this module
checks the installed version and the presence of every private symbol below and raises
:class:`ImportError` naming the installed version and the supported range otherwise
(:func:`check_pymunk`), so an incompatible pymunk fails at import with a clear message
instead of deep inside a step.

The private calls, and why each is needed:

* ``pymunk._chipmunk_cffi.lib`` -- pymunk's cffi handle on the Chipmunk C library.
  Its ``cpBodySetVelocity``, ``cpBodyGetVelocity`` and ``cpBodyGetAngle`` are exactly
  what the public ``Body.velocity`` / ``Body.angle`` properties call, minus the Python
  property, the ``assert len(v) == 2`` and the :class:`~pymunk.Vec2d` built on every
  read. The world sets the robot's velocity inside pymunk's velocity callback (every
  physics substep near a contact) and each person's velocity every control step, so
  the direct calls are a measurable part of the env's step time; the values written
  and read are the same, so episodes are identical either way.
* ``Body._body`` -- the ``cpBody*`` pointer those C functions take (the public
  ``Body`` object wraps it; there is no public accessor).

Only :func:`set_velocity`, :func:`get_velocity` and :func:`get_angle` are exported; the
world imports nothing private from pymunk itself.
"""

from __future__ import annotations

import pymunk

__all__ = ["SUPPORTED", "check_pymunk", "get_angle", "get_velocity", "set_velocity"]

#: Supported pymunk versions, ``(lowest, first unsupported)`` as ``(major, minor)``.
SUPPORTED = ((7, 0), (8, 0))
SUPPORTED_TEXT = "pymunk >= 7.0, < 8"
#: Names of ``pymunk._chipmunk_cffi.lib`` functions used here.
LIB_FUNCTIONS = ("cpBodySetVelocity", "cpBodyGetVelocity", "cpBodyGetAngle")


def _parse(version: str) -> tuple[int, int]:
    parts = []
    for p in str(version).split(".")[:2]:
        digits = ""
        for ch in p:
            if not ch.isdigit():
                break
            digits += ch
        parts.append(int(digits) if digits else 0)
    while len(parts) < 2:
        parts.append(0)
    return parts[0], parts[1]


def check_pymunk(module=pymunk):
    """Check ``module`` (pymunk) against :data:`SUPPORTED` and for the private symbols used
    here; return its cffi ``lib``. Raises :class:`ImportError` naming the installed
    version and the supported range."""
    version = getattr(module, "version", "unknown")
    try:
        ok = SUPPORTED[0] <= _parse(version) < SUPPORTED[1]
    except ValueError:
        ok = False
    if not ok:
        raise ImportError(
            f"astarlab.envs needs {SUPPORTED_TEXT}; installed pymunk is {version} "
            f"(astarlab.envs.physics was checked against pymunk 7.4.0)"
        )
    missing = []
    try:
        from importlib import import_module

        lib = import_module(f"{module.__name__}._chipmunk_cffi").lib
    except (ImportError, AttributeError):
        lib = None
        missing.append("pymunk._chipmunk_cffi.lib")
    if lib is not None:
        missing += [f"lib.{n}" for n in LIB_FUNCTIONS if not hasattr(lib, n)]
    body_cls = getattr(module, "Body", None)
    if body_cls is None or not hasattr(body_cls(body_type=body_cls.KINEMATIC), "_body"):
        missing.append("Body._body")
    if missing:
        raise ImportError(
            f"astarlab.envs needs {SUPPORTED_TEXT} with its private cffi layer; installed "
            f"pymunk {version} lacks {', '.join(missing)} (astarlab.envs.physics was checked "
            f"against pymunk 7.4.0)"
        )
    return lib


_lib = check_pymunk()
_set_velocity = _lib.cpBodySetVelocity
_get_velocity = _lib.cpBodyGetVelocity
_get_angle = _lib.cpBodyGetAngle


def set_velocity(body, v) -> None:
    """``body.velocity = v`` (``v`` an ``(x, y)`` pair) without the property's overhead."""
    _set_velocity(body._body, v)


def get_velocity(body):
    """``body.velocity`` as Chipmunk's ``cpVect`` (``.x``, ``.y``), without building a Vec2d."""
    return _get_velocity(body._body)


def get_angle(body) -> float:
    """``body.angle``."""
    return _get_angle(body._body)
