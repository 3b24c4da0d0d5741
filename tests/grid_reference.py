"""Brute-force references on grids shared by the tests: the 8-connected, corner-safe graph of a free mask
(the rule of :func:`astarlab.planners.walk_distance` and the planners' searches) and Dijkstra over it."""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

SQRT2 = math.sqrt(2.0)
STEPS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def grid_edges(free):
    """Directed edges ``(u, v, length)`` of the 8-connected graph without corner cutting (cells numbered
    row-major)."""
    H, W = free.shape
    out = []
    for r in range(H):
        for c in range(W):
            if not free[r, c]:
                continue
            for dr, dc in STEPS:
                vr, vc = r + dr, c + dc
                if not (0 <= vr < H and 0 <= vc < W and free[vr, vc]):
                    continue
                diag = dr != 0 and dc != 0
                if diag and not (free[r, vc] and free[vr, c]):
                    continue
                out.append((r * W + c, vr * W + vc, SQRT2 if diag else 1.0))
    return out


def walking_distance(free, start) -> np.ndarray:
    """scipy Dijkstra over :func:`grid_edges`: the walking distance (cells) from ``start`` to every cell,
    ``inf`` where unreachable or not free."""
    H, W = free.shape
    e = grid_edges(free)
    u = np.array([a for a, _, _ in e], dtype=np.int64)
    v = np.array([b for _, b, _ in e], dtype=np.int64)
    length = np.array([d for _, _, d in e])
    n = H * W
    d = dijkstra(csr_matrix((length, (u, v)), shape=(n, n)), indices=start[0] * W + start[1])
    d[~np.asarray(free, dtype=bool).ravel()] = np.inf
    return d.reshape(H, W)
