"""Small geometry helpers shared by every layer (``planners`` is the bottom one, so ``envs``,
``agents`` and ``evaluation`` may all import it).

* :func:`wrap_angle` -- the one angle-wrapping rule of the project, ``[-pi, pi)``.
* :func:`arc_into_disc` -- where a polyline first enters a disc (the planner agents' goal region).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["arc_into_disc", "wrap_angle"]


def wrap_angle(a):
    """Angle(s) in radians wrapped to ``[-pi, pi)``: ``(a + pi) mod 2 pi - pi``.

    A Python or NumPy float (or int) gives a float computed with scalar arithmetic; anything else
    (arrays, lists) a float64 ``ndarray`` computed element-wise with NumPy. Both use the same
    expression, so a value and an array holding it wrap alike.
    """
    if isinstance(a, (int, float)) and not isinstance(a, bool):
        return (a + math.pi) % (2.0 * math.pi) - math.pi
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def arc_into_disc(path, cum, centre, radius: float) -> float:
    """Smallest arc length ``s`` at which the polyline ``path`` (``(N, 2)``, arc lengths ``cum``) is within
    ``radius`` of ``centre``; ``cum[-1]`` if it never is. Per segment ``p + u (q - p)``, ``u`` in
    ``[0, 1]``: the smaller root of ``|p + u d - c|^2 = radius^2`` (0 if ``p`` is already inside)."""
    pts = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    cum = np.asarray(cum, dtype=np.float64)
    c = np.asarray(centre, dtype=np.float64)[:2]
    if len(pts) == 0:
        return 0.0
    if len(pts) == 1:
        return 0.0 if math.hypot(*(pts[0] - c)) <= radius else float(cum[-1])
    p, d = pts[:-1], np.diff(pts, axis=0)
    f = p - c
    a = np.sum(d * d, axis=1)
    b = np.sum(f * d, axis=1)
    c0 = np.sum(f * f, axis=1) - radius * radius
    disc = b * b - a * c0
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(c0 <= 0, 0.0, (-b - np.sqrt(np.maximum(disc, 0.0))) / a)
    hit = (c0 <= 0) | ((a > 0) & (disc >= 0) & (u >= 0) & (u <= 1))
    if not hit.any():
        return float(cum[-1])
    i = int(np.argmax(hit))
    return float(cum[i] + u[i] * (cum[i + 1] - cum[i]))
