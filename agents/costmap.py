"""A two-layer costmap for the planner agents: the static inflated map plus a short-lived dynamic layer.

The paper's Fig. 11 experiment (people walking across the robot's route) needs the robot to see
obstacles that the map does not hold. :class:`DynamicCostmap` does what a Nav2 obstacle layer
does, with only what a real robot has -- the static map, its localized pose and its lidar:

* **Static layer** -- the map inflated by ``robot_radius + safety_margin`` (the planning grid
  of the planner agents) and the map's distance field, both computed once per map.
* **Explained or not** -- a lidar hit whose point lies farther than ``static_match_dist``
  (default 1.5 cells, plus three noise standard deviations) from every static obstacle is not
  explained by the map: it is a person (or some other unmapped obstacle). A hit on a mapped
  wall lands in an occupied cell or its 8-neighbour, at most sqrt(2) cells from an occupied
  cell centre.
* **Dynamic layer** -- every unexplained hit is stamped with the current time into the cells
  within ``robot_radius + safety_margin`` of it (the configuration-space obstacle of the
  surface actually seen). The unexplained beams are also grouped into clusters (runs of
  neighbouring beams without a range jump); the nearest hit of a round person lies on the
  line from the sensor to its centre, so each cluster's person centre is estimated as its
  nearest hit pushed ``person_radius`` farther along the beam, and the cells within
  ``person_radius + robot_radius + safety_margin`` of it are stamped too. A cell counts as
  occupied while its stamp is younger than ``decay_time`` seconds, so walking people leave a
  short trail that fades (Nav2's obstacle layer with a decay). Keep it short (the planner
  agents use 0.4 s): a person walking at 1.2 m/s marked for 1.5 s leaves a trail 1.7 m long
  that closes doors; what stays put is remembered by the standing-obstacle tracker instead.
  Stamping is a compiled loop over the hits; the beam processing is vectorised numpy. Hits beyond
  ``max_obstacle_range`` are ignored (Nav2's ``obstacle_max_range``).
* **Standing obstacles** -- cluster centres are tracked from scan to scan; one that stays put
  for ``static_time`` seconds is remembered (re-stamped every scan) for ``static_memory``
  seconds after it was last seen, or until a beam toward it reads beyond it. A robot that
  detours around one standing person thus does not forget it and detour back when a second
  one blocks the detour.

Times are simulation seconds (``info["time"]``), never wall-clock time.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..planners.checks import check_number
from ..planners.grid import OccupancyGrid

__all__ = ["DynamicCostmap", "disc_mask", "nearest_free", "path_blocked"]


@njit(cache=True)
def _stamp_discs(stamp, cr, cc, radius_cells, t):
    """Stamp time t into every cell whose centre is within radius_cells of a centre (cr[k], cc[k]).

    Centres are in continuous cell units (row + 0.5 is the centre of row `row`).
    """
    h, w = stamp.shape
    r2 = radius_cells * radius_cells
    for k in range(cr.shape[0]):
        y = cr[k]
        x = cc[k]
        r0 = max(0, int(math.floor(y - radius_cells - 0.5)))
        r1 = min(h - 1, int(math.ceil(y + radius_cells - 0.5)))
        c0 = max(0, int(math.floor(x - radius_cells - 0.5)))
        c1 = min(w - 1, int(math.ceil(x + radius_cells - 0.5)))
        for r in range(r0, r1 + 1):
            dy = r + 0.5 - y
            dy2 = dy * dy
            if dy2 > r2:
                continue
            for c in range(c0, c1 + 1):
                dx = c + 0.5 - x
                if dx * dx + dy2 <= r2:
                    stamp[r, c] = t


@njit(cache=True)
def _classify(ranges, angles, x, y, th, range_max, range_min, max_range, dist, ox, oy, res, match):
    """Hit points of one scan and whether the static map explains each (one compiled pass).

    Returns (px, py, unexplained): world coordinates of every beam's end point and a mask of
    the beams that hit something (range < range_max, >= range_min, <= max_range) inside the
    map whose cell lies farther than `match` from every static obstacle (`dist` = the map's
    distance field).
    """
    n = ranges.shape[0]
    h, w = dist.shape
    px = np.empty(n)
    py = np.empty(n)
    out = np.zeros(n, dtype=np.bool_)
    lim = range_max * (1.0 - 1e-6)
    for i in range(n):
        r = ranges[i]
        a = th + angles[i]
        qx = x + r * math.cos(a)
        qy = y + r * math.sin(a)
        px[i] = qx
        py[i] = qy
        if r >= lim or r < range_min - 1e-9 or r > max_range:
            continue
        c = int(math.floor((qx - ox) / res))
        rr = int(math.floor((qy - oy) / res))
        if 0 <= rr < h and 0 <= c < w and dist[rr, c] > match:
            out[i] = True
    return px, py, out


@njit(cache=True)
def _cluster_centres(ranges, mask, angles, x, y, th, jump, person_radius):
    """Centres of the clusters of unexplained beams (see DynamicCostmap.clusters), in beam order."""
    n = ranges.shape[0]
    out = np.empty((n, 2))
    m = 0
    best = -1
    prev = -2
    for i in range(n):
        if not mask[i]:
            continue
        if best >= 0 and (i != prev + 1 or abs(ranges[i] - ranges[prev]) > jump):
            d = ranges[best] + person_radius
            a = th + angles[best]
            out[m, 0] = x + d * math.cos(a)
            out[m, 1] = y + d * math.sin(a)
            m += 1
            best = -1
        if best < 0 or ranges[i] < ranges[best]:
            best = i
        prev = i
    if best >= 0:
        d = ranges[best] + person_radius
        a = th + angles[best]
        out[m, 0] = x + d * math.cos(a)
        out[m, 1] = y + d * math.sin(a)
        m += 1
    return out[:m]


@njit(cache=True)
def _track_step(tr, centres, t, match, static_time, static_memory, decay_time, x, y, th, ranges, angle0,
                max_range):
    """One scan of the standing-obstacle tracker (see DynamicCostmap.update); returns the new tracks.

    Track rows: x, y, anchor_x, anchor_y, t_anchor, t_last.
    """
    nt = tr.shape[0]
    nc = centres.shape[0]
    out = np.empty((nt + nc, 6))
    out[:nt] = tr
    k = nt
    for c in range(nc):
        cx = centres[c, 0]
        cy = centres[c, 1]
        best = -1
        bd = match
        for j in range(nt):
            d = math.hypot(cx - tr[j, 0], cy - tr[j, 1])
            if d < bd:
                bd = d
                best = j
        if best >= 0:
            out[best, 0] = cx
            out[best, 1] = cy
            out[best, 5] = t
            if math.hypot(cx - out[best, 2], cy - out[best, 3]) > match:
                out[best, 2] = cx
                out[best, 3] = cy
                out[best, 4] = t
        else:
            out[k, 0] = cx
            out[k, 1] = cy
            out[k, 2] = cx
            out[k, 3] = cy
            out[k, 4] = t
            out[k, 5] = t
            k += 1
    n = ranges.shape[0]
    keep = np.zeros(k, dtype=np.bool_)
    for j in range(k):
        standing = out[j, 5] - out[j, 4] >= static_time
        age = t - out[j, 5]
        alive = age <= static_memory if standing else age <= decay_time
        if alive and out[j, 5] < t:
            # seen through: the beam toward a remembered centre reads beyond it
            dx = out[j, 0] - x
            dy = out[j, 1] - y
            dist = math.hypot(dx, dy)
            if dist < max_range:
                b = (math.atan2(dy, dx) - th - angle0) % (2.0 * math.pi)
                i = int(math.floor(b / (2.0 * math.pi) * n + 0.5)) % n
                if ranges[i] > dist + 0.05:
                    alive = False
        keep[j] = alive
    return out[:k][keep]


@njit(cache=True)
def path_blocked(path, cum, s0, s1, stamp, t_min, static_occ, ox, oy, res):
    """Arc length of the first sample of the polyline within [s0, s1] that is occupied, or -1.

    A sample is occupied when its cell's stamp is >= t_min (dynamic layer) or, when
    static_occ is not empty, the cell is set in static_occ. Samples every half cell.
    """
    n = path.shape[0]
    h, w = stamp.shape
    use_static = static_occ.shape[0] == h and static_occ.shape[1] == w
    step = 0.5 * res
    if n == 0:
        return -1.0
    if cum[n - 1] < s1:
        s1 = cum[n - 1]
    s = s0
    i = 0
    while i < n - 2 and cum[i + 1] < s:
        i += 1
    while s <= s1 + 1e-12:
        while i < n - 2 and cum[i + 1] < s:
            i += 1
        if n == 1:
            px = path[0, 0]
            py = path[0, 1]
        else:
            seg = cum[i + 1] - cum[i]
            tt = 0.0 if seg <= 0.0 else (s - cum[i]) / seg
            if tt < 0.0:
                tt = 0.0
            elif tt > 1.0:
                tt = 1.0
            px = path[i, 0] + tt * (path[i + 1, 0] - path[i, 0])
            py = path[i, 1] + tt * (path[i + 1, 1] - path[i, 1])
        c = int(math.floor((px - ox) / res))
        r = int(math.floor((py - oy) / res))
        if 0 <= r < h and 0 <= c < w:
            if stamp[r, c] >= t_min:
                return s
            if use_static and static_occ[r, c]:
                return s
        s += step
    return -1.0


def disc_mask(shape, rows, cols, radius_cells: float) -> np.ndarray:
    """Boolean mask of the cells whose centre lies within ``radius_cells`` of a centre
    ``(rows[k], cols[k])`` (continuous cell units: row + 0.5 is the centre of row ``row``), by the
    dynamic layer's compiled disc stamp."""
    mask = np.full(shape, -np.inf)
    _stamp_discs(mask, np.asarray(rows, dtype=np.float64), np.asarray(cols, dtype=np.float64),
                 float(radius_cells), 0.0)  # fmt: skip
    return mask >= 0.0


def nearest_free(free: np.ndarray, cell, radius_cells: int):
    """Nearest cell (Euclidean) of ``free`` to ``cell`` within ``radius_cells``, or None."""
    r, c = int(cell[0]), int(cell[1])
    h, w = free.shape
    if 0 <= r < h and 0 <= c < w and free[r, c]:
        return r, c
    r0, r1 = max(0, r - radius_cells), min(h, r + radius_cells + 1)
    c0, c1 = max(0, c - radius_cells), min(w, c + radius_cells + 1)
    if r0 >= r1 or c0 >= c1:
        return None
    win = free[r0:r1, c0:c1]
    rr, cc = np.nonzero(win)
    if len(rr) == 0:
        return None
    d2 = (rr + r0 - r) ** 2 + (cc + c0 - c) ** 2
    k = int(np.argmin(d2))
    if d2[k] > radius_cells * radius_cells:
        return None
    return int(rr[k] + r0), int(cc[k] + c0)


class DynamicCostmap:
    """Static inflated grid plus a decaying layer of unexplained lidar hits.

    Args:
        static_map: the un-inflated :class:`~astarlab.planners.OccupancyGrid`.
        robot_radius: metres.
        safety_margin: extra inflation (metres) of both layers.
        person_radius: the radius assumed for whatever an unexplained hit belongs to.
        decay_time: seconds a stamped cell stays occupied.
        static_match_dist: a hit this close (metres) to a static obstacle centre is explained
            by the map; ``None`` = 1.5 cells + 3 * ``lidar_noise``.
        max_obstacle_range: hits farther from the robot are not marked.
        lidar_noise: the lidar's range noise standard deviation (metres).
        cluster_jump: range jump (m) between neighbouring beams that separates two clusters.
        static_time: seconds a cluster centre must stay within ``track_match_dist`` to count
            as a standing obstacle.
        static_memory: seconds a standing obstacle is remembered after it was last seen.
        track_match_dist: metres within which a new cluster centre continues a track.
    """

    def __init__(
        self,
        static_map: OccupancyGrid,
        robot_radius: float = 0.2,
        safety_margin: float = 0.1,
        person_radius: float = 0.25,
        decay_time: float = 1.5,
        static_match_dist: float | None = None,
        max_obstacle_range: float = 3.0,
        lidar_noise: float = 0.0,
        cluster_jump: float = 0.3,
        static_time: float = 1.0,
        static_memory: float = 30.0,
        track_match_dist: float = 0.15,
    ):
        if not isinstance(static_map, OccupancyGrid):
            raise TypeError(f"static_map must be an OccupancyGrid, got {type(static_map).__name__}")
        for name, val in (("robot_radius", robot_radius), ("safety_margin", safety_margin),
                          ("person_radius", person_radius), ("decay_time", decay_time),
                          ("max_obstacle_range", max_obstacle_range), ("lidar_noise", lidar_noise),
                          ("cluster_jump", cluster_jump), ("static_time", static_time),
                          ("static_memory", static_memory), ("track_match_dist", track_match_dist)):
            check_number(f"costmap {name}", val, minimum=0)
        if static_match_dist is not None:
            check_number("costmap static_match_dist", static_match_dist, minimum=0)
        self.grid = static_map
        self.res = float(static_map.resolution)
        self.origin = (float(static_map.origin[0]), float(static_map.origin[1]))
        self.robot_radius = float(robot_radius)
        self.safety_margin = float(safety_margin)
        self.person_radius = float(person_radius)
        self.decay_time = float(decay_time)
        self.max_obstacle_range = float(max_obstacle_range)
        if static_match_dist is None:
            static_match_dist = 1.5 * self.res + 3.0 * float(lidar_noise)
        self.static_match_dist = float(static_match_dist)
        self.static_dist = static_map.distance_field()
        self.static_inflated = static_map.inflate(
            self.robot_radius + self.safety_margin, distance=self.static_dist
        ).occupied
        self.inflation_radius = self.person_radius + self.robot_radius + self.safety_margin
        self.cluster_jump = float(cluster_jump)
        self.static_time = float(static_time)
        self.static_memory = float(static_memory)
        self.track_match_dist = float(track_match_dist)
        self.stamp = np.full(static_map.shape, -np.inf)
        self.clear()

    def clear(self) -> None:
        """Forget every dynamic obstacle (called at each episode's reset)."""
        self.stamp.fill(-np.inf)
        self.last_points = np.zeros((0, 2))
        self.last_centres = np.zeros((0, 2))
        self._tracks = np.zeros((0, 6))

    def unexplained(self, pose, ranges, angles, range_max: float, range_min: float = 0.0):
        """World points of the lidar hits that the static map does not explain.

        Returns ``(points (K, 2), beam_mask (beams,))``. A hit is a range strictly inside
        ``(range_min, range_max)``; hits outside the map count as explained.
        """
        ranges = np.ascontiguousarray(ranges, dtype=np.float64)
        angles = np.ascontiguousarray(angles, dtype=np.float64)
        px, py, far = _classify(ranges, angles, float(pose[0]), float(pose[1]), float(pose[2]),
                                float(range_max), float(range_min), self.max_obstacle_range, self.static_dist,
                                self.origin[0], self.origin[1], self.res, self.static_match_dist)
        return np.stack([px[far], py[far]], axis=1), far

    def clusters(self, pose, ranges, angles, mask):
        """Group the unexplained beams into clusters and estimate a person's centre for each.

        Consecutive unexplained beams whose ranges differ by less than ``cluster_jump`` form a
        cluster. The nearest hit of a circle lies on the line from the sensor to its centre,
        so the centre is estimated as that hit pushed ``person_radius`` farther along its beam
        (exact for a round person). Returns the ``(C, 2)`` centres.
        """
        return _cluster_centres(np.ascontiguousarray(ranges, dtype=np.float64), mask,
                                np.ascontiguousarray(angles, dtype=np.float64), float(pose[0]),
                                float(pose[1]), float(pose[2]), self.cluster_jump, self.person_radius)

    def update(self, pose, ranges, angles, range_max: float, t: float, range_min: float = 0.0) -> int:
        """Mark one scan at time ``t``; returns how many unexplained hits it held.

        Every unexplained hit is stamped with radius ``robot_radius + safety_margin`` (the
        configuration-space obstacle of the surface actually seen) and every cluster's
        estimated person centre with ``person_radius + robot_radius + safety_margin``.
        Cluster centres that stay put for ``static_time`` seconds become *standing
        obstacles*: they are re-stamped every scan for up to ``static_memory`` seconds after
        they were last seen, until the lidar sees through their place (a beam toward the
        centre reads farther than the centre). Without this memory a robot that detours
        around one standing person forgets it and detours back when it meets a second one.
        """
        pts, mask = self.unexplained(pose, ranges, angles, range_max, range_min)
        self.last_points = pts
        t = float(t)
        inv = 1.0 / self.res
        ox, oy = self.origin
        centres = self.clusters(pose, ranges, angles, mask)
        self.last_centres = centres
        if len(pts):
            _stamp_discs(self.stamp, (pts[:, 1] - oy) * inv, (pts[:, 0] - ox) * inv,
                         (self.robot_radius + self.safety_margin) * inv, t)
            _stamp_discs(self.stamp, (centres[:, 1] - oy) * inv, (centres[:, 0] - ox) * inv,
                         self.inflation_radius * inv, t)
        self._update_tracks(pose, ranges, angles, centres, t)
        st = self.standing
        if len(st):
            _stamp_discs(self.stamp, (st[:, 1] - oy) * inv, (st[:, 0] - ox) * inv,
                         self.inflation_radius * inv, t)
        return len(pts)

    def _update_tracks(self, pose, ranges, angles, centres, t: float) -> None:
        if len(self._tracks) == 0 and len(centres) == 0:
            return
        self._tracks = _track_step(self._tracks, np.ascontiguousarray(centres, dtype=np.float64), float(t),
                                   self.track_match_dist, self.static_time, self.static_memory,
                                   self.decay_time, float(pose[0]), float(pose[1]), float(pose[2]),
                                   np.ascontiguousarray(ranges, dtype=np.float64), float(angles[0]),
                                   self.max_obstacle_range)

    @property
    def standing(self) -> np.ndarray:
        """``(S, 2)`` centres of the remembered standing obstacles."""
        tr = self._tracks
        if len(tr) == 0:
            return np.zeros((0, 2))
        return tr[tr[:, 5] - tr[:, 4] >= self.static_time, 0:2]

    def near_standing(self, x: float, y: float) -> bool:
        """Whether the point lies within the stamped disc of a remembered standing obstacle."""
        st = self.standing
        if len(st) == 0:
            return False
        r = self.inflation_radius + self.res
        return bool((np.hypot(st[:, 0] - x, st[:, 1] - y) <= r).any())

    def standing_layer(self) -> np.ndarray:
        """Boolean mask of the remembered standing obstacles alone: the disc of radius
        ``person_radius + robot_radius + safety_margin`` round each centre, as the dynamic layer
        stamps them (the planner agents' global routes plan on it, see their ``global_obstacles``)."""
        st = self.standing
        inv = 1.0 / self.res
        ox, oy = self.origin
        rows, cols = (st[:, 1] - oy) * inv, (st[:, 0] - ox) * inv
        return disc_mask(self.stamp.shape, rows, cols, self.inflation_radius * inv)

    def dynamic(self, t: float) -> np.ndarray:
        """Boolean mask of the dynamic layer at time ``t``."""
        return self.stamp >= t - self.decay_time

    def combined(self, t: float) -> np.ndarray:
        """Static inflated grid OR dynamic layer at time ``t``."""
        return self.static_inflated | self.dynamic(t)

    def blocked(self, path, cum, s0: float, s1: float, t: float, with_static: bool = False) -> float:
        """Arc length of the first blocked sample of the path between arcs s0 and s1, or -1."""
        static = self.static_inflated if with_static else np.zeros((0, 0), dtype=np.bool_)
        return float(
            path_blocked(path, cum, float(s0), float(s1), self.stamp, float(t) - self.decay_time, static,
                         self.origin[0], self.origin[1], self.res)
        )
