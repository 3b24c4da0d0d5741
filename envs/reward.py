"""The reward of ``AStarLab-v0``: the geodesic progress potential and the per-step terms.

* :func:`geodesic_field` -- the geodesic distance field to the goal on the map inflated
  by the robot radius and coarsened to ``distance_field_cell`` (cached per grid, radius,
  cell and goal cell in :func:`astarlab.envs.maps.grid_cache`);
* :class:`GeodesicPotential` -- its bilinear lookup at the robot's centre (the potential
  ``d`` of the progress term);
* :class:`Reward` -- the weights of one episode and the step's terms (``progress``,
  ``success``, ``collision``, ``time``, ``intrusion``) and their sum;
* :func:`min_gap` -- robot surface to the nearest person's surface (the intrusion term's
  distance).

See the ``## Rewards`` section of :class:`~astarlab.envs.env.AStarLabEnv` for the terms.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .maps import grid_cache, inflated

__all__ = ["GeodesicPotential", "Reward", "geodesic_field", "min_gap"]


@njit(cache=True)
def min_gap(pos, x, y, r_sum):
    """Smallest distance from ``(x, y)`` to the rows of ``pos`` ``(H, 2)``, minus ``r_sum``."""
    best = math.inf
    for i in range(pos.shape[0]):
        d = math.sqrt((pos[i, 0] - x) ** 2 + (pos[i, 1] - y) ** 2)
        if d < best:
            best = d
    return best - r_sum


def geodesic_field(grid, goal, radius, cell):
    """Geodesic distance field to ``goal`` on ``grid`` inflated by ``radius``, coarsened
    so that a field cell is about ``cell`` metres (a coarse cell is free when any of its
    cells is free; occupied and unreachable cells are ``inf``). Cached per (grid,
    radius, cell, goal cell). Returns ``(field grid, (field, cap))``, ``cap`` the largest
    finite value plus one cell."""
    from astarlab.planners import OccupancyGrid, geodesic_distance

    c = grid_cache(grid)
    k = max(1, int(round(cell / grid.resolution))) if cell > 0 else 1
    fine = inflated(grid, radius)
    if k > 1:
        ckey = ("field_grid", round(radius, 9), k)
        cg = c.get(ckey)
        if cg is None:
            H, W = fine.shape
            Hc, Wc = -(-H // k), -(-W // k)
            pad = np.ones((Hc * k, Wc * k), dtype=bool)
            pad[:H, :W] = fine.occupied
            occ = pad.reshape(Hc, k, Wc, k).all(axis=(1, 3))
            cg = c[ckey] = OccupancyGrid.from_array(occ, grid.resolution * k, grid.origin)
    else:
        cg = fine
    gcell = tuple(int(v) for v in cg.world_to_cell(goal))
    fkey = ("field", round(radius, 9), k, gcell)
    hit = c.get(fkey)
    if hit is not None:
        return cg, hit
    if not cg.in_bounds(gcell) or cg.occupied[gcell]:
        raise ValueError(f"goal {goal} is not reachable: its cell is blocked after inflation by {radius} m")
    d = geodesic_distance(cg, gcell)
    d.flags.writeable = False
    cap = float(d[np.isfinite(d)].max()) + cg.resolution
    # keep a handful of goals per grid (repeated evaluation goals, the crossing room)
    old = [key for key in c if isinstance(key, tuple) and key[0] == "field"]
    if len(old) >= 8:
        for key in old[:4]:
            del c[key]
    c[fkey] = (d, cap)
    return cg, (d, cap)


class GeodesicPotential:
    """The geodesic distance to the goal at any point, from a field of :func:`geodesic_field`.

    Args:
        grid: the field's (coarsened) grid.
        field: the field (``inf`` where the robot's centre cannot be).
        cap: the clip value (the field's maximum plus a cell).
    """

    def __init__(self, grid, field: np.ndarray, cap: float):
        self.grid = grid
        self.field = field
        self.cap = cap
        self._lookup = (
            float(grid.origin[0]),
            float(grid.origin[1]),
            1.0 / grid.resolution,
            grid.height - 1,
            grid.width - 1,
            field,
        )

    def __call__(self, x: float, y: float) -> float:
        """Bilinear lookup of the distance field at ``(x, y)``; cells the robot's centre
        cannot occupy (inflated walls, unreachable pockets) are skipped, and when all four
        are such, the nearest reachable cell within 0.5 m gives its value plus the
        distance to it (else the field's maximum: the potential is clipped)."""
        ox, oy, inv, H1, W1, F = self._lookup
        fx = (x - ox) * inv - 0.5
        fy = (y - oy) * inv - 0.5
        c0 = math.floor(fx)
        r0 = math.floor(fy)
        tx = fx - c0
        ty = fy - r0
        c1 = c0 + 1
        r1 = r0 + 1
        if c0 < 0:
            c0 = c1 = 0
        elif c1 > W1:
            c0 = c1 = W1
        if r0 < 0:
            r0 = r1 = 0
        elif r1 > H1:
            r0 = r1 = H1
        item = F.item
        a = item(r0, c0)
        b = item(r0, c1)
        c = item(r1, c0)
        d = item(r1, c1)
        if a + b + c + d < math.inf:
            return (1.0 - ty) * ((1.0 - tx) * a + tx * b) + ty * ((1.0 - tx) * c + tx * d)
        wsum = vsum = 0.0
        for v, wgt in ((a, (1 - tx) * (1 - ty)), (b, tx * (1 - ty)), (c, (1 - tx) * ty), (d, tx * ty)):
            if v < math.inf:
                wsum += wgt
                vsum += wgt * v
        if wsum > 1e-9:
            return vsum / wsum
        return self._far(x, y)

    def _far(self, x: float, y: float) -> float:
        ox, oy, inv, H1, W1, F = self._lookup
        res = 1.0 / inv
        n = max(1, int(math.ceil(0.5 * inv)))
        r = min(max(int((y - oy) * inv), 0), H1)
        c = min(max(int((x - ox) * inv), 0), W1)
        r0, r1, c0, c1 = max(0, r - n), min(H1, r + n) + 1, max(0, c - n), min(W1, c + n) + 1
        win = F[r0:r1, c0:c1]
        yy = oy + (np.arange(r0, r1)[:, None] + 0.5) * res - y
        xx = ox + (np.arange(c0, c1)[None, :] + 0.5) * res - x
        best = float((win + np.hypot(xx, yy)).min())
        return best if best < self.cap else self.cap


class Reward:
    """One episode's reward weights (from the env config) and the step's terms."""

    def __init__(self, cfg: dict):
        dt = float(cfg["dt"])
        self.w_progress = float(cfg["reward_progress"])
        self.w_success = float(cfg["reward_success"])
        self.w_collision = float(cfg["reward_collision"])
        self.r_time = float(cfg["reward_time"]) * dt
        self.w_intrusion = float(cfg["reward_intrusion"])
        self.d_intrusion = float(cfg["intrusion_distance"])

    def step(self, phi_prev: float, phi: float, human_gap: float, outcome: str) -> tuple[float, dict]:
        """``(reward, terms)`` of a step that moved the potential from ``phi_prev`` to ``phi``,
        ended ``human_gap`` m from the nearest person and has ``outcome``."""
        progress = self.w_progress * (phi_prev - phi)
        intrusion = 0.0
        if human_gap < self.d_intrusion:
            intrusion = self.w_intrusion * (1.0 - max(human_gap, 0.0) / self.d_intrusion)
        r_success = self.w_success if outcome == "success" else 0.0
        r_coll = self.w_collision if outcome.startswith("collision") else 0.0
        terms = {
            "progress": progress,
            "success": r_success,
            "collision": r_coll,
            "time": self.r_time,
            "intrusion": intrusion,
        }
        return progress + r_success + r_coll + self.r_time + intrusion, terms
