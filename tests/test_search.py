"""Unit tests of astarlab.planners.search: behaviour on hand-made grids and every documented error."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from astarlab.planners import (
    OccupancyGrid,
    PlanResult,
    astar,
    geodesic_distance,
    line_of_sight,
    loop_optimize,
    path_metrics,
    plan,
    plan_world,
    theta_star,
)
from astarlab.planners import search as S

SQRT2 = math.sqrt(2.0)
ROSMAPS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "rosmaps"


def grid_from(rows: list[str], resolution: float = 1.0, origin=(0.0, 0.0)) -> OccupancyGrid:
    """'#' = occupied; rows[0] is grid row 0."""
    return OccupancyGrid.from_array(np.array([[ch == "#" for ch in r] for r in rows]), resolution, origin)


# ------------------------------------------------------------------- A*
def test_astar_open_grid_lengths_and_points():
    grid = OccupancyGrid.from_array(np.zeros((6, 9), bool), resolution=0.5, origin=(-1.0, 2.0))
    res = astar(grid, (0, 0), (0, 8))
    assert isinstance(res, PlanResult) and res.found and res.method == "astar" and res.layers == []
    assert res.length == pytest.approx(8 * 0.5)
    assert res.cells.dtype == np.int64 and res.cells.shape == (9, 2)
    np.testing.assert_allclose(res.points, grid.cell_to_world(res.cells))
    assert res.points[0] == pytest.approx((-0.75, 2.25))
    diag = astar(grid, (0, 0), (5, 8))
    assert diag.length == pytest.approx((5 * SQRT2 + 3) * 0.5)
    assert diag.nodes == 9 and diag.expansions >= 9


def test_astar_start_equals_goal():
    grid = OccupancyGrid.from_array(np.zeros((3, 3), bool))
    res = astar(grid, (1, 1), (1, 1))
    assert res.found and res.length == 0.0 and res.cells.tolist() == [[1, 1]]


def test_astar_no_path_is_documented_empty_result():
    grid = grid_from(["..#..", "..#..", "..#.."])
    res = astar(grid, (0, 0), (2, 4))
    assert res.found is False and math.isinf(res.length)
    assert res.cells.shape == (0, 2) and res.cells.dtype == np.int64
    assert res.points.shape == (0, 2) and res.layers == []
    for method in ("improved", "astar", "theta_star"):
        r = plan(grid, (0, 0), (2, 4), method=method)
        assert not r.found and r.cells.shape == (0, 2) and math.isinf(r.length) and r.method == method


def test_corner_cutting_rule():
    grid = grid_from([".#", "#."])
    assert not astar(grid, (0, 0), (1, 1)).found  # Moving AI rule: both orthogonal cells must be free
    cut = astar(grid, (0, 0), (1, 1), corner_cutting=True)
    assert cut.found and cut.length == pytest.approx(SQRT2)
    one = grid_from([".#", ".."])  # a single blocked side also forbids the diagonal
    assert astar(one, (0, 0), (1, 1)).length == pytest.approx(2.0)
    assert astar(one, (0, 0), (1, 1), corner_cutting=True).length == pytest.approx(SQRT2)


def test_jump_points_option_and_bitset_cache():
    rng = np.random.default_rng(5)
    occ = rng.random((50, 70)) < 0.2
    occ[0, 0] = occ[49, 69] = False
    grid = OccupancyGrid.from_array(occ, resolution=0.1)
    plain = astar(grid, (0, 0), (49, 69))
    jps = astar(grid, (0, 0), (49, 69), jump_points=True)
    assert plain.found and jps.found and jps.length == pytest.approx(plain.length)
    assert jps.expansions < plain.expansions and len(jps.cells) == len(plain.cells)
    # edit the grid in place: the cached bitsets must not be reused
    grid.occupied[:, 35] = True
    assert not astar(grid, (0, 0), (49, 69), jump_points=True).found
    grid.occupied[20:30, 33:38] = False
    again = astar(grid, (0, 0), (49, 69), jump_points=True)
    assert again.found and again.length == pytest.approx(astar(grid, (0, 0), (49, 69)).length)
    imp = plan(grid, (0, 0), (49, 69), jump_points=True)
    assert imp.found and imp.length <= again.length
    with pytest.raises(ValueError, match="jump_points=True requires corner_cutting=False"):
        astar(grid, (0, 0), (49, 69), jump_points=True, corner_cutting=True)


def test_weighted_astar_bounded_and_deterministic():
    rng = np.random.default_rng(4)
    occ = rng.random((40, 50)) < 0.25
    occ[0, 0] = occ[39, 49] = False
    grid = OccupancyGrid.from_array(occ)
    opt = astar(grid, (0, 0), (39, 49))
    assert opt.found
    for w in (0.0, 0.5, 1.5, 3.0):
        r = astar(grid, (0, 0), (39, 49), weight=w)
        assert opt.length - 1e-9 <= r.length <= max(w, 1.0) * opt.length + 1e-9
    oct_ = astar(grid, (0, 0), (39, 49), heuristic="octile")
    assert oct_.length == pytest.approx(opt.length) and oct_.expansions <= opt.expansions
    again = [astar(grid, (0, 0), (39, 49)).cells for _ in range(3)]
    assert all(np.array_equal(again[0], a) for a in again)


def test_buffers_reused_across_grids_and_heap_growth():
    rng = np.random.default_rng(7)
    grids = []
    for shape in ((30, 30), (17, 41), (30, 30)):
        occ = rng.random(shape) < 0.2
        occ[0, 0] = occ[-1, -1] = False
        grids.append(OccupancyGrid.from_array(occ))
    goals = [(g.shape[0] - 1, g.shape[1] - 1) for g in grids]
    first = [astar(g, (0, 0), goal) for g, goal in zip(grids, goals)]
    second = [astar(g, (0, 0), goal) for g, goal in zip(grids[::-1], goals[::-1])][::-1]
    for a, b in zip(first, second):
        assert a.found == b.found and np.array_equal(a.cells, b.cells) and a.length == b.length
    # a tiny heap forces the overflow-and-retry path; the answer must not change
    big = OccupancyGrid.from_array(np.zeros((60, 60), bool))
    ref = astar(big, (0, 0), (59, 59), weight=0.0)
    w_ref = astar(big, (0, 0), (59, 59), weight=2.0)  # weighted A*: the heap kernel
    th_ref = theta_star(big, (0, 0), (59, 59))
    ws = S._workspace(60 * 60)

    def shrink():
        ws.hk = np.empty(16, np.int64)
        ws.hn = np.empty(16, np.int32)
        ws.bx = np.empty(16, np.int32)

    shrink()
    again = astar(big, (0, 0), (59, 59), weight=0.0)
    assert ws.hk.shape[0] > 16 and again.length == ref.length and np.array_equal(again.cells, ref.cells)
    shrink()
    w_again = astar(big, (0, 0), (59, 59), weight=2.0)
    assert ws.hk.shape[0] > 16 and np.array_equal(w_again.cells, w_ref.cells)
    shrink()  # Theta* shares the node pool hn with the A* heaps
    th = theta_star(big, (0, 0), (59, 59))
    assert ws.hn.shape[0] > 16 and ws.hf.shape == ws.hn.shape
    assert th.length == th_ref.length and np.array_equal(th.cells, th_ref.cells)


@pytest.mark.parametrize(
    ("start", "goal", "match"),
    [
        ((5, 0), (0, 0), r"start cell \(5, 0\) is outside the grid \(rows 0\.\.2, cols 0\.\.3\)"),
        ((0, 0), (0, -1), r"goal cell \(0, -1\) is outside the grid"),
        ((1, 1), (0, 0), r"start cell \(1, 1\) is occupied"),
        ((0, 0), (1, 1), r"goal cell \(1, 1\) is occupied"),
        ((0.5, 0), (0, 0), r"start must be a \(row, col\) pair of integers"),
        ((0, 0), "ab", r"goal must be a \(row, col\) pair of integers"),
        ((0, 0), (1, 2, 3), r"goal must be a \(row, col\) pair of integers"),
    ],
)
def test_start_goal_errors(start, goal, match):
    grid = grid_from(["....", ".#..", "...."])
    for fn in (astar, theta_star, plan):
        with pytest.raises(ValueError, match=match):
            fn(grid, start, goal)


def test_astar_option_errors():
    grid = OccupancyGrid.from_array(np.zeros((3, 3), bool))
    with pytest.raises(ValueError, match=r"unknown heuristic 'manhattan'; valid: euclidean, octile"):
        astar(grid, (0, 0), (2, 2), heuristic="manhattan")
    for bad in (-1.0, math.nan, math.inf, 1e7, "x"):
        with pytest.raises(ValueError, match=r"weight must be a finite number in \[0, 1000000\.0\], got "):
            astar(grid, (0, 0), (2, 2), weight=bad)
    with pytest.raises(TypeError, match="grid must be an OccupancyGrid"):
        astar(np.zeros((3, 3), bool), (0, 0), (2, 2))


# --------------------------------------------------------- line of sight
def test_line_of_sight_basics_and_errors():
    grid = grid_from([".....", "..#..", "....."])
    assert line_of_sight(grid, (0, 0), (0, 4))
    assert not line_of_sight(grid, (1, 0), (1, 4))
    assert not line_of_sight(grid, (1, 2), (1, 2))  # occupied endpoint
    assert line_of_sight(grid, (0, 0), (0, 0))
    with pytest.raises(ValueError, match=r"mode 'supercover'; valid: bresenham, corner_safe"):
        line_of_sight(grid, (0, 0), (0, 1), mode="supercover")
    with pytest.raises(ValueError, match=r"a cell \(3, 0\) is outside the grid"):
        line_of_sight(grid, (3, 0), (0, 1))
    with pytest.raises(ValueError, match=r"b cell \(0, 5\) is outside the grid"):
        line_of_sight(grid, (0, 0), (0, 5))


# ---------------------------------------------------- loop optimization
def test_loop_optimize_layers_on_a_known_grid():
    rows = [
        "...#.#....",
        "..........",
        ".....#....",
        "....#..#.#",
        "...#.....#",
        ".##..#.#..",
        "#.#..#....",
        ".#.#....#.",
    ]
    grid = grid_from(rows)
    base = astar(grid, (0, 0), (7, 9))
    layers = loop_optimize(grid, base.cells)
    counts = [len(layer) for layer in layers]
    assert len(layers) >= 2 and counts == sorted(counts, reverse=True) and len(set(counts)) == len(counts)
    assert counts[0] < len(base.cells)
    for layer in layers:
        assert tuple(layer[0]) == (0, 0) and tuple(layer[-1]) == (7, 9)
        assert all(line_of_sight(grid, a, b) for a, b in zip(layer[:-1], layer[1:]))
    # each layer is a subsequence of its input (nodes are only ever dropped)
    for prev, layer in zip([base.cells] + layers[:-1], layers):
        it = iter(map(tuple, prev))
        assert all(any(p == q for q in it) for p in map(tuple, layer))
    one = loop_optimize(grid, base.cells, max_iterations=1)
    assert len(one) == 1 and np.array_equal(one[0], layers[0])
    res = plan(grid, (0, 0), (7, 9))
    assert all(np.array_equal(a, b) for a, b in zip(res.layers, layers))


def test_loop_optimize_straight_and_trivial_paths():
    grid = OccupancyGrid.from_array(np.zeros((5, 5), bool))
    straight = np.array([[0, i] for i in range(5)])
    assert [layer.tolist() for layer in loop_optimize(grid, straight)] == [[[0, 0], [0, 4]]]
    assert [layer.tolist() for layer in loop_optimize(grid, [[2, 2]])] == [[[2, 2]]]
    assert [layer.tolist() for layer in loop_optimize(grid, [[2, 2], [2, 3]])] == [[[2, 2], [2, 3]]]
    # the paper's plain check squeezes through touching corners; corner_safe does not
    occ = np.zeros((3, 3), bool)
    occ[0, 1] = occ[1, 0] = True
    g2 = OccupancyGrid.from_array(occ)
    path = np.array([[0, 0], [1, 1], [2, 2]])
    assert loop_optimize(g2, path, los_mode="bresenham")[-1].tolist() == [[0, 0], [2, 2]]
    assert loop_optimize(g2, path)[-1].tolist() == [[0, 0], [1, 1], [2, 2]]


def test_loop_optimize_errors():
    grid = OccupancyGrid.from_array(np.zeros((4, 4), bool))
    with pytest.raises(ValueError, match="cells is empty"):
        loop_optimize(grid, np.empty((0, 2), int))
    with pytest.raises(ValueError, match=r"cells must be an N x 2 array of \(row, col\), got shape \(3,\)"):
        loop_optimize(grid, [1, 2, 3])
    with pytest.raises(ValueError, match=r"cells\[1\] = \(4, 0\) is outside the grid"):
        loop_optimize(grid, [[0, 0], [4, 0]])
    with pytest.raises(ValueError, match="cells must hold integer"):
        loop_optimize(grid, [[0, 0], [0.5, 1]])
    with pytest.raises(ValueError, match="max_iterations must be an integer >= 1, got 0"):
        loop_optimize(grid, [[0, 0], [1, 1]], max_iterations=0)
    with pytest.raises(ValueError, match="max_iterations must be an integer >= 1"):
        loop_optimize(grid, [[0, 0], [1, 1]], max_iterations=2.5)
    with pytest.raises(ValueError, match="unknown line-of-sight mode"):
        loop_optimize(grid, [[0, 0], [1, 1]], los_mode="exact")


# ---------------------------------------------------------------- plan
def test_plan_methods_agree_with_their_functions():
    rng = np.random.default_rng(11)
    occ = rng.random((30, 40)) < 0.25
    occ[2, 2] = occ[27, 37] = False
    grid = OccupancyGrid.from_array(occ, resolution=0.05, origin=(1.0, -1.0))
    base = astar(grid, (2, 2), (27, 37))
    assert base.found
    imp = plan(grid, (2, 2), (27, 37), method="improved")
    assert imp.method == "improved" and imp.expansions == base.expansions
    assert np.array_equal(imp.cells, imp.layers[-1])
    np.testing.assert_allclose(imp.points, grid.cell_to_world(imp.cells))
    d = np.diff(imp.points, axis=0)
    assert imp.length == pytest.approx(np.hypot(d[:, 0], d[:, 1]).sum())
    assert imp.length <= base.length + 1e-12
    assert np.array_equal(plan(grid, (2, 2), (27, 37), method="astar").cells, base.cells)
    th = plan(grid, (2, 2), (27, 37), method="theta_star")
    assert th.method == "theta_star" and th.length == theta_star(grid, (2, 2), (27, 37)).length
    one = plan(grid, (2, 2), (27, 37), max_iterations=1, heuristic="octile")
    assert len(one.layers) == 1
    for method in ("improved", "theta_star"):  # the paper's plain check is available everywhere
        plain = plan(grid, (2, 2), (27, 37), method=method, los_mode="bresenham")
        assert plain.found
        pairs = zip(plain.cells[:-1], plain.cells[1:])
        assert all(line_of_sight(grid, a, b, mode="bresenham") for a, b in pairs)


def test_plan_errors():
    grid = OccupancyGrid.from_array(np.zeros((4, 4), bool))
    with pytest.raises(ValueError, match=r"unknown method 'dijkstra'; valid: improved, astar, theta_star"):
        plan(grid, (0, 0), (3, 3), method="dijkstra")
    with pytest.raises(ValueError, match=r"option\(s\) max_iterations for method 'astar'; valid: heuristic"):
        plan(grid, (0, 0), (3, 3), method="astar", max_iterations=3)
    with pytest.raises(ValueError, match=r"unknown option\(s\) heuristic for method 'theta_star'"):
        plan(grid, (0, 0), (3, 3), method="theta_star", heuristic="octile")
    with pytest.raises(ValueError, match="unknown line-of-sight mode"):
        plan(grid, (0, 0), (3, 3), los_mode="nope")


# ---------------------------------------------------------- plan_world
def test_plan_world_inflates_and_converts():
    occ = np.zeros((40, 60), bool)
    occ[10:30, 28:32] = True
    grid = OccupancyGrid.from_array(occ, resolution=0.1, origin=(-3.0, -2.0))
    res = plan_world(grid, (-2.5, 0.0), (2.5, 0.0), method="improved", robot_radius=0.3)
    assert res.found
    inflated = grid.inflate(0.3)
    assert not inflated.occupied[res.cells[:, 0], res.cells[:, 1]].any()
    assert all(line_of_sight(inflated, a, b) for a, b in zip(res.cells[:-1], res.cells[1:]))
    assert tuple(res.cells[0]) == tuple(grid.world_to_cell((-2.5, 0.0)))
    assert tuple(res.cells[-1]) == tuple(grid.world_to_cell((2.5, 0.0)))
    np.testing.assert_allclose(res.points, grid.cell_to_world(res.cells))
    plain = plan_world(grid, (-2.5, 0.0), (2.5, 0.0), method="astar")
    assert plain.found and plain.length < astar(inflated, res.cells[0], res.cells[-1]).length


def test_plan_world_errors():
    occ = np.zeros((20, 20), bool)
    occ[10, 10] = True
    grid = OccupancyGrid.from_array(occ, resolution=0.1)
    with pytest.raises(ValueError, match=r"start \(5, 0\.5\) lies outside the map \(x in \[0, 2\), y in"):
        plan_world(grid, (5.0, 0.5), (0.5, 0.5))
    with pytest.raises(ValueError, match=r"goal \(1\.05, 1\.05\) lies in an occupied cell \(10, 10\)"):
        plan_world(grid, (0.5, 0.5), (1.05, 1.05))
    with pytest.raises(ValueError, match=r"goal \(1\.05, 1\.25\) lies within robot_radius=0\.25 of an"):
        plan_world(grid, (0.5, 0.5), (1.05, 1.25), robot_radius=0.25)
    with pytest.raises(ValueError, match="robot_radius must be a finite number >= 0"):
        plan_world(grid, (0.5, 0.5), (1.5, 1.5), robot_radius=-0.1)
    with pytest.raises(ValueError, match=r"start must be a world \(x, y\) pair of numbers"):
        plan_world(grid, (0.5,), (1.5, 1.5))
    with pytest.raises(ValueError, match="goal must be finite"):
        plan_world(grid, (0.5, 0.5), (math.nan, 1.5))
    with pytest.raises(ValueError, match="unknown method 'rrt'"):
        plan_world(grid, (0.5, 0.5), (1.5, 1.5), method="rrt")


@pytest.mark.skipif(not (ROSMAPS / "depot.yaml").exists(), reason="shared ROS maps not found")
def test_plan_world_on_the_depot_map():
    grid = OccupancyGrid.from_ros_yaml(ROSMAPS / "depot.yaml")
    inflated = grid.inflate(0.2)
    free = np.argwhere(~inflated.occupied)
    field = geodesic_distance(inflated, tuple(free[len(free) // 2]))
    reach = np.argwhere(np.isfinite(field))
    a, b = reach[0], reach[-1]
    start_xy, goal_xy = grid.cell_to_world(a), grid.cell_to_world(b)
    for method in ("astar", "improved", "theta_star"):
        res = plan_world(grid, start_xy, goal_xy, method=method, robot_radius=0.2)
        assert res.found
        assert all(line_of_sight(inflated, p, q) for p, q in zip(res.cells[:-1], res.cells[1:]))
    imp = plan_world(grid, start_xy, goal_xy, robot_radius=0.2)
    ast = plan_world(grid, start_xy, goal_xy, method="astar", robot_radius=0.2)
    assert ast.length == pytest.approx(geodesic_distance(inflated, tuple(b))[tuple(a)], rel=1e-12)
    assert imp.length <= ast.length and imp.nodes < ast.nodes


# --------------------------------------------------------- path_metrics
def test_path_metrics_values():
    m = path_metrics([(0, 0), (1, 0), (1, 1), (2, 2), (3, 3)])
    assert m["length"] == pytest.approx(2 + 2 * SQRT2)
    assert m["nodes"] == 5 and m["inflection_points"] == 2
    assert m["turning_angle"] == pytest.approx(math.pi / 2 + math.pi / 4)
    straight = path_metrics(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [2.0, 2.0], [5.0, 5.0]]))
    assert straight["inflection_points"] == 0 and straight["turning_angle"] == 0.0
    assert straight["length"] == pytest.approx(5 * SQRT2) and straight["nodes"] == 5
    back = path_metrics([(0, 0), (1, 0), (0, 0)])
    assert back["turning_angle"] == pytest.approx(math.pi) and back["inflection_points"] == 1
    for pts in ([], [(1.0, 2.0)]):
        assert path_metrics(np.reshape(np.asarray(pts, float), (-1, 2))) == {
            "length": 0.0, "nodes": len(pts), "inflection_points": 0, "turning_angle": 0.0}


def test_path_metrics_of_plans():
    grid = grid_from(["......", "..##..", "..##..", "......"])
    res = plan(grid, (0, 0), (3, 5), method="astar")
    m = path_metrics(res.points)
    assert m["length"] == pytest.approx(res.length) and m["nodes"] == res.nodes
    d = np.diff(res.cells, axis=0)
    assert m["inflection_points"] == int(np.any(d[1:] != d[:-1], axis=1).sum())


def test_path_metrics_errors():
    with pytest.raises(ValueError, match=r"points must be an N x 2 array of \(x, y\), got shape \(3,\)"):
        path_metrics([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="points must be finite"):
        path_metrics([(0.0, 0.0), (math.inf, 1.0)])


# ------------------------------------------------------ geodesic_distance
def test_geodesic_distance_values_and_errors():
    grid = grid_from(["....", ".##.", "....", "###."], resolution=0.5)
    d = geodesic_distance(grid, (0, 0))
    assert d.shape == (4, 4) and d[0, 0] == 0.0
    assert d[0, 3] == pytest.approx(1.5) and d[2, 0] == pytest.approx(1.0)
    assert d[2, 3] == pytest.approx(2.5)  # both diagonals past the '##' block would cut a corner
    assert geodesic_distance(grid, (0, 0), corner_cutting=True)[2, 3] == pytest.approx(0.5 * (3 + SQRT2))
    assert np.isinf(d[1, 1]) and np.isinf(d[3, 0])
    assert d[3, 3] == pytest.approx(astar(grid, (3, 3), (0, 0)).length)
    walled = grid_from([".#.", "##.", "..."])
    assert np.isinf(geodesic_distance(walled, (0, 0))[2, 2])
    assert np.isinf(geodesic_distance(walled, (0, 0), corner_cutting=True)[2, 2])  # (1, 1) is a wall too
    with pytest.raises(ValueError, match=r"goal cell \(0, 1\) is occupied"):
        geodesic_distance(walled, (0, 1))
    with pytest.raises(ValueError, match=r"goal cell \(9, 9\) is outside the grid"):
        geodesic_distance(walled, (9, 9))
