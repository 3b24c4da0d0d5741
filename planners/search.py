"""Grid search: A*, the paper's line of sight and loop iterative optimization, Theta*.

Implements Section 2 of "An Improved A* Algorithm Based on Loop Iterative Optimization
in Mobile Robot Path Planning":

* Section 2.1, Eq. 1-2 -- :func:`astar`: ``f(n) = g(n) + h(n)`` with ``h = D * Euclid``
  (``D`` = ``weight``), 8-connected, straight step 1 and diagonal sqrt(2) (times the
  resolution in world units).
* Section 2.3, Eq. 3-6 -- :func:`line_of_sight` ``mode="bresenham"``: the integer
  decision-variable line check; ``mode="corner_safe"`` is the conservative variant used
  everywhere by default.
* Section 2.2, Fig. 1-2 -- :func:`loop_optimize`: Local_start / Local_goal /
  Last_local_goal, iterated layer after layer until the node count stops falling.
* :func:`plan` ``method="improved"`` = A* followed by the loop optimization.
* ``astar(..., jump_points=True)``: the same search space and optimal length through jump
  point search (no-corner-cutting variant, 64-cell bitset scans) -- the fast exact mode.

All hot loops are compiled numba kernels (:mod:`astarlab.planners._kernels_astar` and its siblings,
``cache=True``); the search buffers (``g``, stamps, parents, heap) are reused across calls
through a small cache keyed by grid size, and the closed set uses generation counters, so
a search does no work proportional to the grid area (jump point search also keeps the
grid's bitsets, rebuilt only when the cells change -- checked by a fast comparison).

Cells are ``(row, col)``; row 0 is the map's lowest y (see :class:`OccupancyGrid`).
The kernels hold the GIL, so concurrent calls from threads are safe but not parallel.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from . import _kernels_astar as KS
from . import _kernels_heap as KH
from . import _kernels_jps as KJ
from . import _kernels_los as KL
from . import _kernels_theta as KT
from .cells import as_cells, check_cell, check_grid, flat_occupancy, planning_cells
from .checks import check_number
from .grid import OccupancyGrid
from .metrics import geodesic_distance, path_metrics

__all__ = [
    "PlanResult",
    "astar",
    "geodesic_distance",
    "line_of_sight",
    "loop_optimize",
    "path_metrics",
    "plan",
    "plan_world",
    "planning_cells",
    "theta_star",
]

HEURISTICS = {"euclidean": KH.HEUR_EUCLID, "octile": KH.HEUR_OCTILE}
LOS_MODES = {"bresenham": KH.LOS_BRESENHAM, "corner_safe": KH.LOS_CORNER_SAFE}
METHODS = ("improved", "astar", "theta_star")
SQRT2 = math.sqrt(2.0)


@dataclass
class PlanResult:
    """The outcome of one planning call.

    Attributes:
        found: whether a path exists. When ``False``: ``cells`` is an empty ``(0, 2)``
            int64 array, ``points`` an empty ``(0, 2)`` float array, ``length`` is ``inf``
            and ``layers`` is ``[]``.
        cells: ``N x 2`` int64 ``(row, col)`` path nodes, start first, goal last.
        points: ``N x 2`` float world ``(x, y)`` of the cell centres of ``cells``.
        length: polyline length of ``points`` in world units.
        expansions: nodes expanded by the search (for ``"improved"``: by its A*).
        layers: ``"improved"`` only -- the loop-optimization layers (iteration 1, 2, ...;
            the raw A* path is not included; ``layers[-1]`` is ``cells``). Otherwise ``[]``.
        method: ``"astar"``, ``"improved"`` or ``"theta_star"``.
    """

    found: bool
    cells: np.ndarray
    points: np.ndarray
    length: float
    expansions: int = 0
    layers: list = field(default_factory=list)
    method: str = "astar"

    @property
    def nodes(self) -> int:
        """Number of path nodes."""
        return int(self.cells.shape[0])


# ------------------------------------------------------------ buffer cache
class _Workspace:
    """Search buffers for grids of ``n`` cells, reused across calls (see ``_kernels_heap``)."""

    __slots__ = ("n", "g", "sp", "kk", "hk", "hn", "bx", "heads", "hf", "gen", "dirs")

    def __init__(self, n: int) -> None:
        self.n = n
        self.g = np.empty(n, np.float64)
        self.sp = np.zeros(n, np.int64)  # generation stamp << 32 | parent
        self.kk = np.empty(n, np.int64)  # A*: the key each node was expanded with
        cap = min(n + 16, 1 << 16)
        self.hk = np.empty(cap, np.int64)
        self.hn = np.empty(cap, np.int32)
        self.bx = np.empty(cap, np.int32)  # A* bucket queue: entry links (entry nodes in hn)
        self.heads = np.empty(KH.N_BUCKETS, np.int32)  # ... and bucket tops
        self.hf = np.empty(0, np.float64)  # Theta* heap keys (its nodes in hn), sized like hn on use
        self.gen = 0
        self.dirs = np.empty((8, 2), np.int64)  # jump point search scratch

    def next_gen(self) -> int:
        self.gen += 1
        if self.gen >= (1 << 30):  # keep 2*gen + 1 below 2**31
            self.sp[:] = 0
            self.gen = 1
        return self.gen

    def grow_heap(self) -> None:
        """Double the smallest of the heap/bucket pools (A*, jump point search, Theta*); never shrink one."""
        cap = 2 * min(self.hk.shape[0], self.hn.shape[0], self.bx.shape[0])
        if self.hk.shape[0] < cap:
            self.hk = np.empty(cap, np.int64)
        if self.hn.shape[0] < cap:
            self.hn = np.empty(cap, np.int32)
        if self.bx.shape[0] < cap:
            self.bx = np.empty(cap, np.int32)


_WORKSPACES: OrderedDict[int, _Workspace] = OrderedDict()
_MAX_WORKSPACES = 4
_F_BITS = 20  # f key quantum 2**-20 cells
_MAX_WEIGHT = 1e6


def _key_params(n: int, h: int, w: int, weight: float) -> tuple[float, int, float]:
    """``(fscale, tb, tscale)`` of the A* int64 heap key for this grid and weight.

    ``f`` is bounded by ``sqrt(2) * n`` (a simple path) plus the largest heuristic; it gets
    ``log2(fmax) + 20`` high bits, the inverted tie-break ``g`` the remaining low bits."""
    gmax = SQRT2 * n + 1.0
    fmax = gmax + weight * math.hypot(h, w) + 2.0
    fint = math.ceil(math.log2(fmax))
    qbits = min(_F_BITS, 54 - fint)
    tb = 62 - fint - qbits
    return float(2.0**qbits), tb, ((1 << tb) - 1) / gmax


_BITSETS: OrderedDict[tuple, tuple] = OrderedDict()
_CLEARANCE: OrderedDict[tuple, tuple] = OrderedDict()


def _per_grid(cache: OrderedDict, grid: OccupancyGrid, occ: np.ndarray, build):
    """``build()`` for this grid's cells, cached per occupancy array (at most four entries).

    A cached entry is reused only if the grid's cells still equal the copy taken when it was
    built (a ~25 us comparison on 512 x 512), so editing a grid in place is safe."""
    key = (id(grid.occupied), grid.occupied.shape)
    entry = cache.get(key)
    if entry is not None:
        copy, value = entry
        same = (np.array_equal(copy.view(np.uint64), occ.view(np.uint64)) if occ.size % 8 == 0
                else np.array_equal(copy, occ))
        if same:
            cache.move_to_end(key)
            return value
    value = build()
    cache[key] = (occ.copy(), value)
    if len(cache) > _MAX_WORKSPACES:
        cache.popitem(last=False)
    return value


def _bitsets(grid: OccupancyGrid, occ: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row/column bitsets of the grid for jump point search (cached, see :func:`_per_grid`)."""
    h, w = grid.occupied.shape
    return _per_grid(_BITSETS, grid, occ, lambda: KJ.build_bitsets(occ, h, w))


def _clearance(grid: OccupancyGrid, occ: np.ndarray) -> np.ndarray:
    """Every cell's chessboard distance to the nearest obstacle, flat ``uint16`` (Theta*'s fast line of
    sight; cached, see :func:`_per_grid`)."""
    h, w = grid.occupied.shape

    def build():
        out = np.empty(h * w, np.uint16)
        KL.clearance_kernel(occ, h, w, out)
        return out

    return _per_grid(_CLEARANCE, grid, occ, build)


def _workspace(n: int) -> _Workspace:
    ws = _WORKSPACES.get(n)
    if ws is None:
        ws = _Workspace(n)
        _WORKSPACES[n] = ws
        if len(_WORKSPACES) > _MAX_WORKSPACES:
            _WORKSPACES.popitem(last=False)
    else:
        _WORKSPACES.move_to_end(n)
    return ws


# --------------------------------------------------------------- validation
def _weight(weight) -> float:
    return check_number("weight", weight, minimum=0, maximum=_MAX_WEIGHT)


def los_mode_code(mode) -> int:
    """The kernels' code of a line-of-sight mode name (:data:`LOS_MODES`); a ``ValueError`` naming the
    valid ones for any other value."""
    try:
        return LOS_MODES[mode]
    except (KeyError, TypeError):
        raise ValueError(f"unknown line-of-sight mode {mode!r}; valid: {', '.join(LOS_MODES)}") from None


def _empty_result(method: str, expansions: int = 0) -> PlanResult:
    return PlanResult(False, np.empty((0, 2), np.int64), np.empty((0, 2), np.float64), math.inf,
                      expansions, [], method)


# ---------------------------------------------------------------------- A*
def astar(grid: OccupancyGrid, start, goal, *, heuristic: str = "euclidean", weight: float = 1.0,
          corner_cutting: bool = False, jump_points: bool = False) -> PlanResult:
    """8-connected A* (paper Section 2.1, Eq. 1-2).

    ``f(n) = g(n) + h(n)`` (Eq. 1); ``h = D * Euclid(n, goal)`` with ``D = weight`` (Eq. 2),
    or ``weight * octile(n, goal)`` for ``heuristic="octile"``. Straight steps cost 1 and
    diagonal steps sqrt(2) cells; the result's ``length`` is in world units (times
    ``grid.resolution``). With ``weight <= 1`` both heuristics are admissible and
    consistent, so the path is optimal; with ``weight > 1`` it is weighted A* (no
    re-expansion of closed nodes, length within ``weight`` times the optimum).

    Open list: with ``weight <= 1`` nodes are queued in buckets of ``f`` 1/16 cell wide
    (O(1) per push and pop, where a heap pays O(log n)); a node expanded before its best
    ``g`` is known is reopened, and the search stops only when no queued ``f`` is below the
    best goal cost, so the length stays optimal. Among equally short parents a node keeps
    the one exact ``f`` order expands first, so the path is the one a heap-ordered A* finds
    (up to exactly equal keys). ``weight > 1`` uses a binary heap.

    Args:
        grid: the occupancy grid.
        start, goal: cells ``(row, col)``.
        heuristic: ``"euclidean"`` (the paper's) or ``"octile"`` (tighter: the same optimal
            length, fewer expansions; the chosen path may differ among equal-length ones).
        weight: ``D`` in Eq. 2, in ``[0, 1e6]`` (0 gives Dijkstra).
        corner_cutting: ``False`` (default) is the Moving AI rule -- a diagonal move needs
            both orthogonal neighbours it passes free. ``True`` allows any diagonal move into
            a free cell (even between two diagonally touching obstacles).
        jump_points: search with jump point search (Harabor & Grastien, the variant without
            corner cutting) instead of expanding every cell: the same graph, the same optimal
            length, far fewer expansions on open maps. ``cells`` is still the full cell path
            (an optimal one, possibly a different one than plain A* picks); ``expansions``
            counts jump points. Requires ``corner_cutting=False``.

    Returns:
        :class:`PlanResult` with ``method="astar"``. No path: ``found=False``, empty
        ``(0, 2)`` arrays and ``length=inf``.

    Exact ties in ``f`` go to the larger ``g`` (the deeper node). The search is
    deterministic: the same grid and cells always give the same path.

    Raises:
        ValueError: start/goal not a pair of integers, outside the grid, or occupied
            (the message says which); unknown heuristic; bad weight.
    """
    sr, sc, gr, gc, hmode, w = _astar_args(grid, start, goal, heuristic, weight, corner_cutting, jump_points)
    h, wd = grid.occupied.shape
    ws = _workspace(h * wd)
    s_node, g_node = sr * wd + sc, gr * wd + gc
    status, length, exp = _run_astar(grid, ws, s_node, g_node, hmode, w, corner_cutting, jump_points)
    ox, oy = grid.origin
    res = grid.resolution
    cells, pts = _path(status, ws, s_node, g_node, wd, ox, oy, res, jump_points)
    return PlanResult(status == KH.STATUS_FOUND, cells, pts, float(length) * res, int(exp), [], "astar")


def _astar_args(grid, start, goal, heuristic, weight, corner_cutting, jump_points):
    """The checked arguments of :func:`astar`: ``(sr, sc, gr, gc, heuristic mode, weight)``."""
    check_grid(grid)
    sr, sc = check_cell(grid, start, "start")
    gr, gc = check_cell(grid, goal, "goal")
    try:
        hmode = HEURISTICS[heuristic]
    except (KeyError, TypeError):
        raise ValueError(f"unknown heuristic {heuristic!r}; valid: {', '.join(HEURISTICS)}") from None
    w = _weight(weight)
    if jump_points and corner_cutting:
        raise ValueError("jump_points=True requires corner_cutting=False")
    return sr, sc, gr, gc, hmode, w


def _run_astar(grid, ws, s_node, g_node, hmode, w, corner_cutting, jump_points):
    """Run the A* kernel that fits (jump points, bucket queue or heap) until its open list fits in the
    workspace; returns the kernel's ``(status, length in cells, expansions)``."""
    h, wd = grid.occupied.shape
    fscale, tb, tscale = _key_params(h * wd, h, wd, w)
    occ = flat_occupancy(grid)
    while True:
        if jump_points:
            rb, cb = _bitsets(grid, occ)
            status, length, exp = KJ.jps_kernel(
                occ, rb, cb, h, wd, s_node, g_node, hmode, w, ws.g, ws.sp, ws.next_gen(), ws.hk, ws.hn,
                fscale, tb, tscale, ws.dirs)
        else:
            # weight <= 1: consistent heuristic, the bucket queue; above: the heap (see the kernels)
            kernel = KS.astar_kernel if w <= 1.0 else KS.wastar_kernel
            status, length, exp = kernel(
                occ, h, wd, s_node, g_node, hmode, w, bool(corner_cutting), ws.g, ws.sp, ws.kk, ws.next_gen(),
                ws.hk, ws.hn, ws.bx, ws.heads, KH.BUCKET_QUANTUM, fscale, tb, tscale)
        if status != KH.STATUS_HEAP_FULL:
            return status, length, exp
        ws.grow_heap()


def _path(status, ws, s_node, g_node, wd, ox, oy, res, jumps=False):
    """Cells and world points of a search's path, read from the parent links (empty if not found)."""
    if status != KH.STATUS_FOUND:
        return np.empty((0, 2), np.int64), np.empty((0, 2), np.float64)
    extract = KJ.extract_jump_path if jumps else KS.extract_path
    return extract(ws.sp, s_node, g_node, wd, ox, oy, res)


# ------------------------------------------------------------- line of sight
def line_of_sight(grid: OccupancyGrid, a, b, *, mode: str = "corner_safe") -> bool:
    """Whether the segment between the centres of cells ``a`` and ``b`` is obstacle-free.

    ``mode="bresenham"``: the paper's integer decision-variable line (Section 2.3,
    Eq. 3-6) in all eight octants -- one cell per step of the major axis; true when all
    those cells (endpoints included) are free. It can miss cells the segment clips and
    slip between two diagonally touching obstacles.

    ``mode="corner_safe"`` (default): every cell the segment enters is checked, and a
    segment through an exact cell corner also needs both side cells free -- so a true
    answer means the segment meets no point of any occupied (closed) cell square and
    never squeezes between diagonally touching occupied cells (cf. Nav2 Theta*,
    navigation2 issue #5863 / PR #5908). It accepts a subset of what bresenham accepts.

    An occupied endpoint gives ``False``. ``line_of_sight(a, b)`` is symmetric in
    ``corner_safe`` mode; in ``bresenham`` mode the half-way ties round towards ``b``.

    Raises:
        ValueError: ``a``/``b`` not integer pairs or outside the grid (naming which), or
            an unknown ``mode``.
    """
    check_grid(grid)
    m = los_mode_code(mode)
    r0, c0 = check_cell(grid, a, "a", need_free=False)
    r1, c1 = check_cell(grid, b, "b", need_free=False)
    return bool(KL.los(flat_occupancy(grid), grid.occupied.shape[1], r0, c0, r1, c1, m))


# -------------------------------------------------- loop iterative optimization
def loop_optimize(grid: OccupancyGrid, cells, *, max_iterations: int = 10,
                  los_mode: str = "corner_safe") -> list[np.ndarray]:
    """The paper's loop iterative optimization (Section 2.2, Fig. 1-2).

    Each iteration walks the current path: from Local_start, Local_goal is extended node by
    node along the path while the line of sight (``los_mode``) Local_start -> Local_goal
    holds; the last visible node (Last_local_goal) is committed and becomes the next
    Local_start, until the global Goal is committed. The committed nodes form the layer,
    which is the next iteration's input. Iterations stop when the node count no longer
    decreases or after ``max_iterations``.

    Args:
        grid: the occupancy grid.
        cells: ``N x 2`` ``(row, col)`` path, e.g. ``astar(...).cells``. Consecutive nodes
            are taken as connected (a pair that fails the line of sight is kept as is).
        max_iterations: at least 1.
        los_mode: ``"corner_safe"`` (default) or ``"bresenham"`` (the paper's plain check).

    Returns:
        The layers ``[layer 1, layer 2, ...]`` as ``n_i x 2`` int64 arrays. The input path
        is NOT included: ``layers[0]`` is iteration 1's output, ``layers[-1]`` the converged
        path. Layer 1 is always returned; each later layer has strictly fewer nodes than
        the one before (the final, non-improving iteration is not repeated). Every layer
        keeps the input's first and last node.

    Raises:
        ValueError: malformed/empty ``cells``, a cell outside the grid, ``max_iterations``
            < 1, or an unknown ``los_mode``.
    """
    check_grid(grid)
    iters = check_number("max_iterations", max_iterations, minimum=1, integer=True)
    m = los_mode_code(los_mode)
    arr = as_cells(grid, cells)
    rows, cols, counts = KL.loop_optimize_kernel(
        flat_occupancy(grid), grid.occupied.shape[1], np.ascontiguousarray(arr[:, 0]),
        np.ascontiguousarray(arr[:, 1]), iters, m)
    layers = []
    i = 0
    for k in counts:
        layers.append(np.stack([rows[i:i + k], cols[i:i + k]], axis=1))
        i += k
    return layers


# ------------------------------------------------------------------ Theta*
def _theta_open_list(open_list, weight: float) -> str:
    """Theta*'s open list: ``"buckets"`` (the default for ``weight <= 1``) or ``"heap"``."""
    if open_list is None:
        return "buckets" if weight <= 1.0 else "heap"
    if open_list not in ("buckets", "heap"):
        raise ValueError(f"open_list must be 'buckets', 'heap' or None, got {open_list!r}")
    if open_list == "buckets" and weight > 1.0:
        raise ValueError(f"open_list='buckets' needs weight <= 1 (a consistent heuristic), got {weight}")
    return open_list


def theta_star(grid: OccupancyGrid, start, goal, *, weight: float = 1.0,
               los_mode: str = "corner_safe", open_list: str | None = None) -> PlanResult:
    """Theta* (Nash, Daniel, Koenig & Felner 2007), the any-angle peer of the improved A*.

    Searches the same 8-connected graph as :func:`astar` (no corner cutting), but a node's
    parent may be any earlier node it sees: when the parent of the expanded node has line
    of sight (``los_mode``, corner-safe by default) to a neighbour, the neighbour hangs off
    that parent directly. ``h = weight * Euclid``. Path nodes are the parent chain
    (any-angle waypoints); ``length`` is their polyline length in world units. With the
    corner-safe check and ``weight <= 1`` the length never exceeds the optimal 8-connected
    length. Errors and the no-path result are as for :func:`astar`.

    This is basic Theta* (a line of sight per relaxed neighbour), made faster: the check is
    skipped when neither the any-angle nor the grid-edge cost would improve the neighbour; the
    corner-safe check starting more than 3 cells from every obstacle, or crossing more than 20 rows
    and 20 columns, walks the grid's clearance map (chessboard distance to the nearest obstacle),
    jumping through open space, and otherwise tests
    the cells it crosses one row (or column) run at a time on jump point search's bitsets (both
    built once per grid and cached), each giving exactly the plain walk's answer.

    ``open_list``: ``"buckets"`` (the default with ``weight <= 1``) -- :func:`astar`'s bucket queue
    (``f`` in 1/16-cell buckets, last in first out inside one; O(1) per push and pop), searching on
    until no queued ``f`` is below the goal cost found and reopening a closed node that a grid edge
    improves, so the bound above still holds; inside a bucket the expansion order is not basic
    Theta*'s, so the parent a node keeps can differ between near-equal ones (on 2,572 random small
    grids 89 % of the paths were the heap's, the lengths -1.9 % to +2.7 % of its, mean -0.003 %;
    on the benchmark's large grids and Moving AI maps the mean per grid was -0.4 % to +0.01 %);
    ``"heap"`` (the default above 1) -- a binary heap on full-precision ``f`` (ties to the larger
    ``g``, read from the search state): basic Theta*'s expansion order, path and expansion count
    exactly, 1.2-1.7x slower on those grids.
    """
    check_grid(grid)
    sr, sc = check_cell(grid, start, "start")
    gr, gc = check_cell(grid, goal, "goal")
    w = _weight(weight)
    m = los_mode_code(los_mode)
    ol = _theta_open_list(open_list, w)
    h, wd = grid.occupied.shape
    ws = _workspace(h * wd)
    occ = flat_occupancy(grid)
    ox, oy = grid.origin
    res = grid.resolution
    s_node, g_node = sr * wd + sc, gr * wd + gc
    if m == KH.LOS_CORNER_SAFE:
        clr = _clearance(grid, occ)
        rb, cb = _bitsets(grid, occ)
    else:
        clr, rb, cb = np.zeros(1, np.uint16), np.zeros((1, 1), np.uint64), np.zeros((1, 1), np.uint64)
    kernel = KT.theta_star_kernel if ol == "buckets" else KT.theta_star_heap_kernel
    while True:
        if ws.hf.shape[0] != ws.hn.shape[0]:
            ws.hf = np.empty(ws.hn.shape[0], np.float64)
        status, length, exp = kernel(occ, clr, rb, cb, h, wd, s_node, g_node, w, m, ws.g, ws.sp,
                                     ws.next_gen(), ws.hf, ws.hn, ws.bx, ws.heads)
        if status != KH.STATUS_HEAP_FULL:
            break
        ws.grow_heap()
    cells, pts = _path(status, ws, s_node, g_node, wd, ox, oy, res)
    length = _chain_length(cells, length) if ol == "buckets" else length
    return PlanResult(status == KH.STATUS_FOUND, cells, pts, float(length) * res, int(exp), [], "theta_star")


def _chain_length(cells, g_goal: float) -> float:
    """The bucket Theta*'s length in cells: the goal's ``g``, or the returned polyline's own length where
    that is shorter -- a reopened node leaves its descendants' ``g`` above their chain's length (never
    seen on 2,634 random problems, but possible)."""
    if len(cells) < 2:
        return g_goal
    poly = float(KL.polyline_length(cells[:, 0], cells[:, 1]))
    return poly if poly < g_goal - 1e-9 else g_goal


# ---------------------------------------------------------------- front door
_ASTAR_KW = ("heuristic", "weight", "corner_cutting", "jump_points")
_LOOP_KW = ("max_iterations", "los_mode")
_THETA_KW = ("weight", "los_mode", "open_list")
_METHOD_KW = {"improved": _ASTAR_KW + _LOOP_KW, "astar": _ASTAR_KW, "theta_star": _THETA_KW}


def plan(grid: OccupancyGrid, start, goal, method: str = "improved", **kwargs) -> PlanResult:
    """Plan from cell ``start`` to cell ``goal`` (``(row, col)``) with one of the methods.

    * ``"improved"`` -- the paper's improved A*: :func:`astar` then :func:`loop_optimize`.
      ``cells`` is the final layer, ``layers`` all layers, ``length`` the polyline length of
      the final layer (world units), ``expansions`` those of the A* search. Options:
      ``heuristic``, ``weight``, ``corner_cutting``, ``jump_points``, ``max_iterations``, ``los_mode``.
    * ``"astar"`` -- :func:`astar` (options ``heuristic``, ``weight``, ``corner_cutting``,
      ``jump_points``).
    * ``"theta_star"`` -- :func:`theta_star` (options ``weight``, ``los_mode``, ``open_list``).

    Raises:
        ValueError: unknown method or option (listing the valid ones), plus the errors of
            the underlying functions.
    """
    if method not in _METHOD_KW:
        raise ValueError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
    bad = sorted(set(kwargs) - set(_METHOD_KW[method]))
    if bad:
        valid = ", ".join(_METHOD_KW[method])
        raise ValueError(f"unknown option(s) {', '.join(bad)} for method {method!r}; valid: {valid}")
    if method == "astar":
        return astar(grid, start, goal, **kwargs)
    if method == "theta_star":
        return theta_star(grid, start, goal, **kwargs)
    loop_kw = {k: kwargs[k] for k in _LOOP_KW if k in kwargs}
    if "los_mode" in loop_kw:
        los_mode_code(loop_kw["los_mode"])  # fail before searching
    base = astar(grid, start, goal, **{k: kwargs[k] for k in _ASTAR_KW if k in kwargs})
    if not base.found:
        return _empty_result("improved", base.expansions)
    layers = loop_optimize(grid, base.cells, **loop_kw)
    final = layers[-1]
    length = float(KL.polyline_length(final[:, 0], final[:, 1])) * grid.resolution
    return PlanResult(True, final, grid.cell_to_world(final), length, base.expansions, layers, "improved")


def plan_world(grid: OccupancyGrid, start_xy, goal_xy, method: str = "improved", robot_radius: float = 0.0,
               **kwargs) -> PlanResult:
    """Plan between world points (metres): inflate by ``robot_radius``, convert, :func:`plan`.

    The grid is inflated with :meth:`OccupancyGrid.inflate` (the paper's corroded map:
    every cell whose centre lies within ``robot_radius`` of an occupied cell centre is
    occupied); ``start_xy``/``goal_xy`` are mapped to the cells containing them. The
    result's ``points`` are the centres of the path cells (the first and last are the
    centres of the start and goal cells, not ``start_xy``/``goal_xy`` themselves).

    Raises:
        ValueError: a point that is not a finite pair, lies outside the map, lies in an
            occupied cell, or lies within ``robot_radius`` of an obstacle (the message says
            which point and why); a negative or non-finite ``robot_radius``; plus the errors
            of :func:`plan`.
    """
    if method not in _METHOD_KW:
        check_grid(grid)
        raise ValueError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
    inflated, start, goal = planning_cells(grid, start_xy, goal_xy, robot_radius)
    return plan(inflated, start, goal, method=method, **kwargs)


