"""Tracking people from the lidar: positions and velocities of the person-centre estimates.

A robot does not see the simulator's people; it sees lidar hits. :class:`PeopleTracker` turns the
per-scan person-centre estimates (:meth:`DynamicCostmap.clusters
<astarlab.agents.costmap.DynamicCostmap.clusters>` of the hits the static map does not explain)
into tracks with a velocity, what ORCA needs of its neighbours:

* **Association** -- each track is predicted to ``p + v (t - t_seen)``; detections and tracks are
  matched greedily by increasing distance (global nearest neighbour, compiled), a pair only
  within ``gate`` (m). An unmatched detection starts a track at rest.
* **Velocity** -- by finite differences between the matched detection and the track's last
  position over the time between them, smoothed exponentially (weight ``smoothing`` on the new
  difference) and clipped to ``max_speed``; a track's velocity is reported once it has been seen
  twice (``confirmed``).
* **Timeout** -- a track not seen for ``timeout`` seconds is dropped (occluded or gone).

Times are the simulation clock (``info["time"]``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..planners.checks import check_number

__all__ = ["PeopleTracker"]


@njit(cache=True)
def greedy_match(pred, det, gate):
    """Global nearest-neighbour association: ``match[d]`` = the track of detection ``d`` or -1.

    Pairs are taken by increasing distance, each track and detection at most once, only pairs
    closer than ``gate``."""
    nt, nd = pred.shape[0], det.shape[0]
    match = np.full(nd, -1, dtype=np.int64)
    if nt == 0 or nd == 0:
        return match
    dist = np.empty(nt * nd)
    for i in range(nt):
        for j in range(nd):
            dist[i * nd + j] = math.hypot(pred[i, 0] - det[j, 0], pred[i, 1] - det[j, 1])
    order = np.argsort(dist, kind="mergesort")
    used = np.zeros(nt, dtype=np.bool_)
    for q in order:
        if dist[q] >= gate:
            break
        i, j = q // nd, q % nd
        if used[i] or match[j] >= 0:
            continue
        used[i] = True
        match[j] = i
    return match


class PeopleTracker:
    """Tracks of person-centre detections (see the module docstring).

    Args:
        gate: largest distance (m) between a track's prediction and its new detection.
        smoothing: weight of the newest finite difference in the velocity (0..1; 1 = none).
        timeout: seconds a track survives unseen.
        max_speed: velocity estimates are clipped to this speed (m/s).

    Attributes after :meth:`update`: ``positions`` ``(K, 2)``, ``velocities`` ``(K, 2)`` (zero
    until confirmed), ``last_seen`` ``(K,)``, ``seen`` ``(K,)`` (detections per track), ``ids``.
    """

    def __init__(self, gate: float = 0.6, smoothing: float = 0.5, timeout: float = 0.5,
                 max_speed: float = 2.5):
        check_number("tracker gate", gate, minimum=0, strict=True)
        check_number("tracker smoothing", smoothing, minimum=0, maximum=1, strict=True)
        check_number("tracker timeout", timeout, minimum=0)
        check_number("tracker max_speed", max_speed, minimum=0, strict=True)
        self.gate = float(gate)
        self.smoothing = float(smoothing)
        self.timeout = float(timeout)
        self.max_speed = float(max_speed)
        self.clear()

    def clear(self) -> None:
        """Forget every track (an episode's start)."""
        self.positions = np.zeros((0, 2))
        self.velocities = np.zeros((0, 2))
        self.last_seen = np.zeros(0)
        self.seen = np.zeros(0, dtype=np.int64)
        self.ids = np.zeros(0, dtype=np.int64)
        self._next_id = 0

    def predicted(self, t: float) -> np.ndarray:
        """Track positions extrapolated to time ``t``."""
        return self.positions + self.velocities * (t - self.last_seen)[:, None]

    def update(self, detections, t: float) -> None:
        """Fold in the detections ``(C, 2)`` of the scan at time ``t``."""
        det = np.asarray(detections, dtype=np.float64).reshape(-1, 2)
        if not np.isfinite(det).all():
            raise ValueError("detections must be finite (x, y) rows")
        t = float(t)
        match = greedy_match(self.predicted(t), det, self.gate)
        hit = match >= 0
        ti = match[hit]
        dt = np.maximum(t - self.last_seen[ti], 1e-6)
        fd = (det[hit] - self.positions[ti]) / dt[:, None]
        a = np.where(self.seen[ti] >= 2, self.smoothing, 1.0)[:, None]  # the first difference as is
        vel = a * fd + (1.0 - a) * self.velocities[ti]
        sp = np.hypot(vel[:, 0], vel[:, 1])
        vel *= np.minimum(1.0, self.max_speed / np.maximum(sp, 1e-12))[:, None]
        self.velocities[ti] = vel
        self.positions[ti] = det[hit]
        self.last_seen[ti] = t
        self.seen[ti] += 1
        new = det[~hit]
        n = len(new)
        self.positions = np.concatenate([self.positions, new])
        self.velocities = np.concatenate([self.velocities, np.zeros((n, 2))])
        self.last_seen = np.concatenate([self.last_seen, np.full(n, t)])
        self.seen = np.concatenate([self.seen, np.ones(n, dtype=np.int64)])
        self.ids = np.concatenate([self.ids, self._next_id + np.arange(n, dtype=np.int64)])
        self._next_id += n
        keep = t - self.last_seen <= self.timeout
        for name in ("positions", "velocities", "last_seen", "seen", "ids"):
            setattr(self, name, getattr(self, name)[keep])

    @property
    def confirmed(self) -> np.ndarray:
        """Mask of the tracks seen at least twice (their velocity is an estimate)."""
        return self.seen >= 2
