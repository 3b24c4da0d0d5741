"""The exact any-angle shortest path on an occupancy grid: the yardstick for every planner.

:func:`any_angle_shortest_path` returns the Euclidean shortest path between the centres of
two free cells in the continuous plane, among the occupied cells taken as closed unit
squares (outside the grid counts as occupied), under the corner-safe rule of
:func:`~astarlab.planners.line_of_sight` (``mode="corner_safe"``): a path may not squeeze
between two diagonally touching occupied cells.

What "exact" means
------------------
The free space is the open complement of the occupied squares. A shortest path in it does
not exist in general (a path round a corner can always be pulled a little tighter), so the optimum is
the INFIMUM of the lengths of free paths from centre to centre that never cross a lattice
point where exactly two diagonally opposite occupied cells meet (such a point is the only
place where the closure of the free space connects two free regions that no free path
joins). That infimum is attained in the closure: by a polyline that may run along
obstacle edges with a free cell on the other side and graze corners, but never enters an
occupied cell's interior, never runs along an edge between two occupied cells and never
passes through such a "pinch" point. Its bends are at convex corners of the obstacle union
-- lattice points with exactly one occupied cell among their four (a pinch point is never
one: both path legs there would lie in the same free quadrant, so the bend could be cut).
So the optimum is the shortest path in the visibility graph whose vertices are the start,
the goal and these convex corners, with an edge where the segment satisfies the rules
above; this module computes exactly that (up to float rounding of the sums of square
roots; every geometric predicate is exact integer arithmetic).

Relation to the other planners
------------------------------
Every path :func:`~astarlab.planners.plan` returns (``"astar"``, ``"improved"``,
``"theta_star"``, with the default corner-safe line of sight and no corner cutting) is a
polyline of cell centres whose every segment is a limit of free paths without a pinch, so
it is feasible here: their lengths are >= this optimum, which is the lower bound to measure
them against. If :func:`~astarlab.planners.line_of_sight` (``mode="corner_safe"``) holds
between start and goal, the optimum is the straight-line distance.

Why 8-connected A* exceeds it
-----------------------------
A straight leg from ``(0, 0)`` to ``(dx, dy)`` (``0 <= dy <= dx``, angle ``theta``) costs at
least the octile distance ``dx + (sqrt(2) - 1) * dy`` on the 8-connected grid, i.e.
``cos(theta) + (sqrt(2) - 1) * sin(theta)`` times its Euclidean length. That ratio is 1 at 0
and 45 degrees and largest where ``tan(theta) = sqrt(2) - 1``, i.e. ``theta = 22.5``
degrees, where it is ``sqrt(1 + (sqrt(2) - 1)**2) = sqrt(4 - 2*sqrt(2)) = 1/cos(22.5 deg)
= 1.082392...``. So on open ground an optimal A* path is up to 8.24 % longer than the exact
path per straight leg; near obstacles it can be relatively longer still on short problems,
since grid paths run through cell centres (half a cell away from the corners the exact path
grazes) and cannot cut corners. The loop optimization and Theta* close most of the gap.

Performance: the convex corners are found with vectorised numpy and kept only on the
start's 4-connected free region (``scipy.ndimage.label``; a goal on another region means no
path); the search is a compiled A* over lazily evaluated visibility edges (see
:func:`._kernels_anyangle.visibility_astar`): only taut edges are queued and only edges whose
key is below the optimum's are ever checked. The lab map inflated by 0.2 m has ~480 convex
corners and a query takes a few milliseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from . import _kernels_anyangle as KA
from .cells import check_cell, check_grid, planning_cells
from .grid import OccupancyGrid
from .search import PlanResult

__all__ = ["AnyAngleResult", "any_angle_shortest_path", "any_angle_shortest_path_world"]


def _empty_vertices() -> np.ndarray:
    return np.empty((0, 2), np.float64)


@dataclass
class AnyAngleResult(PlanResult):
    """A :class:`~astarlab.planners.PlanResult` for the exact any-angle path.

    Attributes (beyond :class:`~astarlab.planners.PlanResult`'s):
        found: whether a path exists.
        cells: always an empty ``(0, 2)`` int64 array -- the interior vertices are cell
            CORNERS, not cells; use ``vertices``/``points``.
        points: ``N x 2`` world ``(x, y)`` of the polyline: the start cell's centre, the
            corners it bends at, the goal cell's centre (``(0, 2)`` when not found; one
            point when start == goal).
        vertices: the same ``N`` vertices in grid coordinates ``(row, col)`` (floats, in
            cells: corners are integers, e.g. ``(3.0, 4.0)`` is the lower-left corner of
            cell ``(3, 4)``; the start/goal centres end in ``.5``).
        length: the optimal length in world units (``inf`` when not found).
        expansions: visibility-graph vertices closed by the search (start and goal included).
        checks: segments tested for visibility.
        corners: convex corners the search considered (after the ellipse restriction).
        method: ``"any_angle"``; ``layers`` is ``[]``.
    """

    vertices: np.ndarray = field(default_factory=_empty_vertices)
    checks: int = 0
    corners: int = 0

    @property
    def nodes(self) -> int:
        """Number of polyline vertices (``cells`` is empty for this result)."""
        return int(self.points.shape[0])


def _convex_corners(padded: np.ndarray):
    """Lattice points with exactly one occupied cell among their four (``padded`` has the
    outside ring occupied): doubled coordinates ``X = 2j``, ``Y = 2i`` and the direction
    ``(qx, qy)`` of the occupied cell."""
    sw = padded[:-1, :-1]
    se = padded[:-1, 1:]
    nw = padded[1:, :-1]
    ne = padded[1:, 1:]
    count = sw.view(np.uint8) + se.view(np.uint8) + nw.view(np.uint8) + ne.view(np.uint8)
    i, j = np.nonzero(count == 1)
    qx = np.where(se[i, j] | ne[i, j], 1, -1).astype(np.int64)
    qy = np.where(nw[i, j] | ne[i, j], 1, -1).astype(np.int64)
    return 2 * j.astype(np.int64), 2 * i.astype(np.int64), qx, qy


def _result(found, grid, vertices, length, expansions, checks, corners) -> AnyAngleResult:
    ox, oy = grid.origin
    res = grid.resolution
    pts = np.empty((vertices.shape[0], 2), np.float64)
    pts[:, 0] = ox + vertices[:, 1] * res
    pts[:, 1] = oy + vertices[:, 0] * res
    return AnyAngleResult(found, np.empty((0, 2), np.int64), pts, length, expansions, [], "any_angle",
                          vertices, checks, corners)


def _solve(grid: OccupancyGrid, start, goal, components: bool = True) -> AnyAngleResult:
    """:func:`any_angle_shortest_path`. ``components=False`` (for tests) skips the connected
    component test and keeps every convex corner, so the search alone decides."""
    check_grid(grid)
    sr, sc = check_cell(grid, start, "start")
    gr, gc = check_cell(grid, goal, "goal")
    if (sr, sc) == (gr, gc):
        return _result(True, grid, np.array([[sr + 0.5, sc + 0.5]]), 0.0, 1, 0, 0)
    occ = np.ascontiguousarray(grid.occupied, dtype=bool)
    padded = np.pad(occ, 1, constant_values=True)
    cx, cy, qx, qy = _convex_corners(padded)
    if components:
        # Under the pinch rule the free space joins exactly the 4-connected free regions:
        # two free squares meet in an edge (joined) or only in a corner, where either a side
        # cell is free (joined through it) or both are occupied (a pinch: not joined).
        labels, _ = ndimage.label(~occ)
        lab = labels[sr, sc]
        if labels[gr, gc] != lab:
            return _result(False, grid, _empty_vertices(), math.inf, 0, 0, 0)
        # a corner is usable only on the start's region; its three free cells are 4-connected,
        # so test the one diagonally opposite its occupied cell
        i, j = cy // 2, cx // 2
        keep = labels[i - (qy > 0), j - (qx > 0)] == lab
        cx, cy, qx, qy = cx[keep], cy[keep], qx[keep], qy[keep]
    n = cx.shape[0]
    sX, sY, gX, gY = 2 * sc + 1, 2 * sr + 1, 2 * gc + 1, 2 * gr + 1
    X = np.concatenate([cx, np.array([sX, gX], np.int64)])
    Y = np.concatenate([cy, np.array([sY, gY], np.int64)])
    QX = np.concatenate([qx, np.zeros(2, np.int64)])
    QY = np.concatenate([qy, np.zeros(2, np.int64)])
    occp = padded.reshape(-1).view(np.uint8)
    status, g2, parent, expansions, checks = KA.visibility_astar(occp, grid.width + 2, X, Y, QX, QY, math.inf)
    if status != KA.STATUS_FOUND:
        return _result(False, grid, _empty_vertices(), math.inf, int(expansions), int(checks), n)
    chain = [n + 1]
    while chain[-1] != n:
        chain.append(int(parent[chain[-1]]))
    chain.reverse()
    idx = np.array(chain)
    vertices = np.stack([Y[idx] / 2.0, X[idx] / 2.0], axis=1)
    return _result(True, grid, vertices, float(g2) / 2.0 * grid.resolution, int(expansions), int(checks), n)


def any_angle_shortest_path(grid: OccupancyGrid, start, goal) -> AnyAngleResult:
    """The exact any-angle shortest path from the centre of cell ``start`` to that of ``goal``.

    See the module docstring for what is exact about it: the infimum of free path lengths
    among the closed occupied squares (outside the grid occupied) with the corner-safe
    pinch rule, computed as the shortest path in the visibility graph of the start, the
    goal and the convex obstacle corners. Every path of :func:`~astarlab.planners.plan` is
    feasible here, so ``length`` is a lower bound for theirs.

    Args:
        grid: the occupancy grid.
        start, goal: cells ``(row, col)``.

    Returns:
        :class:`AnyAngleResult` (a :class:`~astarlab.planners.PlanResult`) with
        ``method="any_angle"``: ``points`` the polyline in world coordinates (start centre,
        corners, goal centre), ``vertices`` the same in grid ``(row, col)`` coordinates,
        ``length`` in world units, ``cells`` EMPTY (corners are not cells). No path:
        ``found=False``, empty arrays, ``length=inf``. ``start == goal``: one point,
        length 0.

    Raises:
        ValueError: start/goal not a pair of integers, outside the grid, or occupied
            (the message says which), as for :func:`~astarlab.planners.plan`.
    """
    return _solve(grid, start, goal)


def any_angle_shortest_path_world(grid: OccupancyGrid, start_xy, goal_xy,
                                  robot_radius: float = 0.0) -> AnyAngleResult:
    """:func:`any_angle_shortest_path` between world points, as :func:`~astarlab.planners.plan_world`.

    The grid is inflated by ``robot_radius`` with :meth:`OccupancyGrid.inflate` (the same
    corroded map ``plan_world`` plans on), the points are mapped to the cells containing
    them and the path runs between those cells' CENTRES (not ``start_xy``/``goal_xy``).

    Raises:
        ValueError: as :func:`~astarlab.planners.plan_world`: a point that is not a finite
            pair, lies outside the map, in an occupied cell, or within ``robot_radius`` of an
            obstacle; a negative or non-finite ``robot_radius``.
    """
    inflated, start, goal = planning_cells(grid, start_xy, goal_xy, robot_radius)
    return _solve(inflated, start, goal)
