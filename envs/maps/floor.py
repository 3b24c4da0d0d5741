"""The procedural floor of the ``"random"`` scenario (:func:`random_map`): a corridor across the
map, rooms on both sides with doors to it (and sometimes to their neighbour), and clutter kept
only where every door stays reachable.

The steps, in the order they draw from the generator: :func:`_outline` (size and outer walls),
:func:`_corridor_and_rooms` (corridor, dividing walls, doors), then per room and the corridor
:func:`_add_clutter` (desks, shelves, pillars), each item kept only if
:meth:`_Reachability.try_add` finds the doors still connected after inflation.

Importing this module is cheap (numpy only); scipy and the planners load on first use.
"""

from __future__ import annotations

import numpy as np

__all__ = ["random_map"]

RESOLUTION = 0.05  # m per cell
_T = 2  # wall thickness, cells (0.1 m)


def _m2c(v: float) -> int:
    return int(round(v / RESOLUTION))


def random_map(rng, robot_radius: float = 0.2, safety_margin: float = 0.1):
    """A procedural floor: a corridor across the map, rooms on both sides with doors to it
    (and sometimes to their neighbour), clutter kept only if every door stays reachable
    after inflation by ``robot_radius + safety_margin``."""
    from astarlab.planners import OccupancyGrid

    occ, width, height = _outline(rng)
    c_lo, c_hi, rooms, anchors = _corridor_and_rooms(rng, occ, width, height)
    reach = _Reachability(occ, anchors, robot_radius + safety_margin)
    corridor = (c_lo, c_hi, _T, occ.shape[1] - _T)
    for room in [*rooms, corridor]:
        _add_clutter(rng, reach, room, room == corridor)
    return OccupancyGrid.from_array(occ, RESOLUTION, (0.0, 0.0))


def _outline(rng):
    """``(occ, width, height)``: an empty floor of random size with its outer walls."""
    width = float(rng.uniform(8.0, 12.0))
    height = float(rng.uniform(6.0, 9.0))
    H, W = int(round(height / RESOLUTION)), int(round(width / RESOLUTION))
    occ = np.zeros((H, W), dtype=bool)
    t = _T
    occ[:t, :] = occ[-t:, :] = True
    occ[:, :t] = occ[:, -t:] = True
    return occ, width, height


def _corridor_and_rooms(rng, occ, width: float, height: float):
    """Draw the corridor and the rooms on both sides of it into ``occ``.

    Returns ``(c_lo, c_hi, rooms, anchors)``: the corridor's first and past-the-end rows, the
    rooms' interiors ``(r0, r1, c0, c1)`` and the cells that must stay connected (the corridor's
    ends and a cell inside each door).
    """
    H, W = occ.shape
    t = _T
    cw = float(rng.uniform(1.2, 1.8))
    yc = float(rng.uniform(0.42, 0.58)) * height
    c_lo, c_hi = _m2c(yc - cw / 2), _m2c(yc + cw / 2)
    occ[c_lo - t : c_lo, :] = True  # corridor walls
    occ[c_hi : c_hi + t, :] = True
    anchors = [((c_lo + c_hi) // 2, t + 9), ((c_lo + c_hi) // 2, W - t - 10)]
    rooms = []  # (r0, r1, c0, c1) interiors
    for side in ("below", "above"):
        r0, r1 = (t, c_lo - t) if side == "below" else (c_hi + t, H - t)
        walls_x = _room_walls(rng, width)
        for k in range(len(walls_x) - 1):
            c0 = max(_m2c(walls_x[k]), t) if k == 0 else _m2c(walls_x[k])
            c1 = min(_m2c(walls_x[k + 1]), W - t)
            if k > 0:
                occ[r0:r1, c0 : c0 + t] = True  # dividing wall
                c0 += t
            rooms.append((r0, r1, c0, c1))
            # door to the corridor
            dw = _m2c(float(rng.uniform(0.8, 1.1)))
            lo_c, hi_c = c0 + _m2c(0.2), c1 - _m2c(0.2) - dw
            dc = int(rng.integers(lo_c, max(lo_c + 1, hi_c)))
            wall_rows = slice(c_lo - t, c_lo) if side == "below" else slice(c_hi, c_hi + t)
            occ[wall_rows, dc : dc + dw] = False
            mid = dc + dw // 2
            inside = (c_lo - t - 9) if side == "below" else (c_hi + t + 9)
            anchors.append((int(inside), int(mid)))
            # door to the previous room, sometimes
            if k > 0 and rng.random() < 0.5:
                dh = _m2c(float(rng.uniform(0.8, 1.0)))
                lo_r, hi_r = r0 + _m2c(0.2), r1 - _m2c(0.2) - dh
                if hi_r > lo_r:
                    dr = int(rng.integers(lo_r, hi_r))
                    occ[dr : dr + dh, c0 - t : c0] = False
    return c_lo, c_hi, rooms, anchors


def _room_walls(rng, width: float) -> list[float]:
    """The x positions (m) of one side's room walls, ``0`` to ``width``, rooms 2-3.5 m wide."""
    x = 0.0
    walls_x = [0.0]
    while x < width - 2.0:
        x += float(rng.uniform(2.0, 3.5))
        if x > width - 1.8:
            x = width
        walls_x.append(min(x, width))
    walls_x[-1] = width
    return walls_x


class _Reachability:
    """Adds clutter to ``occ`` only while the anchors stay connected on the inflated map.

    Clutter is tested incrementally: inflation distributes over unions, so the map inflated
    with an item is the inflated map OR the item dilated by the same disc (cells whose centre
    is within ``radius`` of an item cell's centre, as ``OccupancyGrid.inflate``).
    """

    def __init__(self, occ, anchors, radius: float):
        from astarlab.planners import OccupancyGrid

        self.occ = occ
        self.anchors = np.array(anchors)
        self.rc = rc = int(radius / RESOLUTION + 1e-9)
        off = np.arange(-rc, rc + 1)
        self.disc = np.sqrt(off[:, None] ** 2 + off[None, :] ** 2) * RESOLUTION <= radius + 1e-9 * max(
            1.0, radius
        )
        self.infl = OccupancyGrid.from_array(occ, RESOLUTION, (0.0, 0.0)).inflate(radius).occupied
        if not self.connected(self.infl):  # doors too close to something; should not happen
            raise RuntimeError("random_map: the room layout is not connected")

    def connected(self, inflated_occ) -> bool:
        """Whether every anchor is free in ``inflated_occ`` and all lie in one component."""
        from scipy import ndimage

        a = self.anchors
        free = ~inflated_occ
        if not free[a[:, 0], a[:, 1]].all():
            return False
        labels, _ = ndimage.label(free)
        return len(np.unique(labels[a[:, 0], a[:, 1]])) == 1

    def try_add(self, r0: int, c0: int, mask) -> None:
        """OR ``mask`` into ``occ`` at ``(r0, c0)`` unless that disconnects the anchors."""
        from scipy import ndimage

        H, W = self.occ.shape
        rc = self.rc
        r1, c1 = r0 + mask.shape[0], c0 + mask.shape[1]
        R0, R1, C0, C1 = max(0, r0 - rc), min(H, r1 + rc), max(0, c0 - rc), min(W, c1 + rc)
        big = np.zeros((R1 - R0, C1 - C0), dtype=bool)
        big[r0 - R0 : r1 - R0, c0 - C0 : c1 - C0] = mask
        trial = self.infl.copy()
        trial[R0:R1, C0:C1] |= ndimage.binary_dilation(big, structure=self.disc)
        if self.connected(trial):
            self.occ[r0:r1, c0:c1] |= mask
            self.infl = trial


def _add_clutter(rng, reach: _Reachability, room, is_corridor: bool) -> None:
    """Desks, shelves (against a wall) and pillars in one room; only pillars in the corridor."""
    r0, r1, c0, c1 = room
    n_items = int(rng.integers(1, 3)) if is_corridor else int(rng.integers(2, 5))
    for _ in range(n_items):
        kind = "pillar" if is_corridor else str(rng.choice(["desk", "shelf", "pillar"], p=[0.5, 0.25, 0.25]))
        if kind == "pillar":
            _add_pillar(rng, reach, room)
            continue
        if kind == "desk":
            a, b = _m2c(float(rng.uniform(0.6, 1.4))), _m2c(float(rng.uniform(0.4, 0.8)))
        else:
            a, b = _m2c(float(rng.uniform(0.8, 1.6))), _m2c(0.4)
        if rng.random() < 0.5:
            a, b = b, a
        if r1 - r0 <= b + 1 or c1 - c0 <= a + 1:
            continue
        if kind == "shelf":  # against a wall
            if a > b:
                rr = r0 if rng.random() < 0.5 else r1 - b
                cc = int(rng.integers(c0, c1 - a))
            else:
                cc = c0 if rng.random() < 0.5 else c1 - a
                rr = int(rng.integers(r0, r1 - b))
        else:
            rr = int(rng.integers(r0, r1 - b))
            cc = int(rng.integers(c0, c1 - a))
        reach.try_add(rr, cc, np.ones((b, a), dtype=bool))


def _add_pillar(rng, reach: _Reachability, room) -> None:
    """A round pillar of radius 0.1-0.2 m somewhere in ``room``."""
    r0, r1, c0, c1 = room
    H, W = reach.occ.shape
    res = RESOLUTION
    rad = float(rng.uniform(0.1, 0.2))
    cy = float(rng.uniform(r0, r1)) * res
    cx = float(rng.uniform(c0, c1)) * res
    pr0, pc0 = max(0, int(cy / res - rad / res) - 1), max(0, int(cx / res - rad / res) - 1)
    pr1, pc1 = min(H, int(cy / res + rad / res) + 2), min(W, int(cx / res + rad / res) + 2)
    yy = (np.arange(pr0, pr1)[:, None] + 0.5) * res - cy
    xx = (np.arange(pc0, pc1)[None, :] + 0.5) * res - cx
    reach.try_add(pr0, pc0, yy**2 + xx**2 <= rad * rad)
