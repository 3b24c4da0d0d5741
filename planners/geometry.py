"""Small geometry helpers shared by every layer (``planners`` is the bottom one, so ``envs``,
``agents`` and ``evaluation`` may all import it).

* :func:`wrap_angle` -- the one angle-wrapping rule of the project, ``[-pi, pi)``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle"]


def wrap_angle(a):
    """Angle(s) in radians wrapped to ``[-pi, pi)``: ``(a + pi) mod 2 pi - pi``.

    A Python or NumPy float (or int) gives a float computed with scalar arithmetic; anything else
    (arrays, lists) a float64 ``ndarray`` computed element-wise with NumPy. Both use the same
    expression, so a value and an array holding it wrap alike.
    """
    if isinstance(a, (int, float)) and not isinstance(a, bool):
        return (a + math.pi) % (2.0 * math.pi) - math.pi
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
