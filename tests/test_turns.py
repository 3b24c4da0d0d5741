"""``planners.merge_turns``: runs of same-direction turns merged into one corner, for a robot that
stops at every vertex. The references are a brute-force enumeration of every sequence of the
function's moves (keep a segment / replace a run by its best corner, written here again from the
definition with the public ``line_of_sight``), and the function's stated properties: every segment
has line of sight, the ends are kept, the cost ``length + vertex_cost * vertices`` never rises."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import astarlab  # noqa: F401  (registers AStarLab-v0)
from astarlab.agents import make_agent
from astarlab.planners import OccupancyGrid, line_of_sight, merge_turns, plan

RES = 0.05
MAX_RUN_TURN = math.radians(150)


def _disc_grid(rng, h=26, w=26):
    """Free space with a few discs: paths round them wrap in runs of small turns."""
    occ = np.zeros((h, w), dtype=bool)
    rr, cc = np.mgrid[0:h, 0:w]
    for _ in range(int(rng.integers(1, 4))):
        r0, c0, rad = rng.uniform(4, h - 4), rng.uniform(4, w - 4), rng.uniform(1.5, 5.0)
        occ |= (rr - r0) ** 2 + (cc - c0) ** 2 <= rad * rad
    return OccupancyGrid(occ, RES)


def _turn(a, b, c):
    d1, d2 = np.subtract(b, a), np.subtract(c, b)
    return math.atan2(d1[0] * d2[1] - d1[1] * d2[0], d1[0] * d2[0] + d1[1] * d2[1])


def _cost(cells, vertex_cost):
    pts = np.asarray(cells, dtype=float) * RES
    return float(np.hypot(*np.diff(pts, axis=0).T).sum()) + vertex_cost * (len(cells) - 2)


def _run_ok(cells, i, j):
    """Interior nodes i+1..j-1 (>= 2) turn one way, no straight node or reversal, total <= 150 deg."""
    turns = [_turn(cells[k - 1], cells[k], cells[k + 1]) for k in range(i + 1, j)]
    if any(t == 0.0 or abs(t) >= math.pi for t in turns):
        return False
    return (all(t > 0 for t in turns) or all(t < 0 for t in turns)) and abs(sum(turns)) <= MAX_RUN_TURN


def _corner(grid, cells, i, j, radius=2):
    a, a1, b1, b = (np.asarray(cells[k], dtype=float) for k in (i, i + 1, j - 1, j))
    m = np.column_stack([a1 - a, -(b1 - b)])
    if abs(np.linalg.det(m)) < 1e-12:
        return None
    t, u = np.linalg.solve(m, b - a)
    if t <= 0 or u <= 0:
        return None
    p = np.floor(a + t * (a1 - a) + 0.5).astype(int)
    best = None
    h, w = grid.occupied.shape
    for r in range(p[0] - radius, p[0] + radius + 1):
        for c in range(p[1] - radius, p[1] + radius + 1):
            if not (0 <= r < h and 0 <= c < w) or grid.occupied[r, c]:
                continue
            length = math.hypot(r - a[0], c - a[1]) + math.hypot(b[0] - r, b[1] - c)
            if best is not None and length >= best[0]:
                continue
            if line_of_sight(grid, tuple(cells[i]), (r, c)) and line_of_sight(grid, (r, c), tuple(cells[j])):
                best = (length, (r, c))
    return None if best is None else best[1]


def _brute_force(grid, cells, vertex_cost):
    """The least cost over every sequence of moves, by plain recursion (no memo)."""
    n = len(cells)

    def rest(i, path):
        if i == n - 1:
            return _cost(path, vertex_cost)
        best = rest(i + 1, [*path, tuple(cells[i + 1])])
        for j in range(i + 3, n):
            if not _run_ok(cells, i, j):
                if any(_turn(cells[k - 1], cells[k], cells[k + 1]) == 0.0 for k in range(i + 1, j)):
                    break
                continue
            q = _corner(grid, cells, i, j)
            if q is not None:
                best = min(best, rest(j, [*path, q, tuple(cells[j])]))
        return best

    return rest(0, [tuple(cells[0])])


def _paths(seed, count):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        grid = _disc_grid(rng)
        free = np.argwhere(~grid.occupied)
        a, b = free[rng.choice(len(free), 2, replace=False)]
        method = ("improved", "theta_star", "astar")[len(out) % 3]
        res = plan(grid, tuple(a), tuple(b), method=method)
        if res.found and 4 <= len(res.cells) <= 30:
            out.append((grid, res.cells, float(rng.uniform(0.0, 0.6))))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_the_merged_path_is_the_least_cost_sequence_of_moves_against_brute_force(seed):
    merged_some = 0
    for grid, cells, cost in _paths(seed, 30):
        out = merge_turns(grid, cells, vertex_cost=cost)
        assert _cost(out, cost) == pytest.approx(_brute_force(grid, cells, cost), abs=1e-9)
        merged_some += len(out) < len(cells)
    assert merged_some >= 5  # the cases exercise merging, not only the identity


@pytest.mark.parametrize("seed", range(3))
def test_every_segment_has_line_of_sight_the_ends_are_kept_and_the_cost_never_rises(seed):
    for grid, cells, cost in _paths(100 + seed, 30):
        out = merge_turns(grid, cells, vertex_cost=cost)
        assert tuple(out[0]) == tuple(cells[0]) and tuple(out[-1]) == tuple(cells[-1])
        assert len(out) <= len(cells)
        assert all(line_of_sight(grid, tuple(p), tuple(q)) for p, q in zip(out[:-1], out[1:]))
        assert _cost(out, cost) <= _cost(cells, cost) + 1e-9


def test_a_path_round_a_disc_loses_its_small_turns():
    """Past a disc of radius 12 cells the improved A* path is LOS-minimal with three interior
    vertices; with a stop worth 0.4 m they become one corner beyond the disc's top, the point
    where the lines of the path's first and last segments meet (within the 2-cell search)."""
    rr, cc = np.mgrid[0:44, 0:44]
    grid = OccupancyGrid((rr - 22) ** 2 + (cc - 22) ** 2 <= 144, RES)
    res = plan(grid, (22, 1), (22, 42), method="improved")
    out = merge_turns(grid, res.cells, vertex_cost=0.4)
    assert len(res.cells) == 5 and len(out) == 3
    a, a1, b1, b = (np.asarray(res.cells[k], dtype=float) for k in (0, 1, -2, -1))
    t, _ = np.linalg.solve(np.column_stack([a1 - a, -(b1 - b)]), b - a)
    assert np.abs(out[1] - (a + t * (a1 - a))).max() <= 2
    assert _cost(out, 0.4) < _cost(res.cells, 0.4)


def test_bad_arguments_are_named():
    grid = OccupancyGrid(np.zeros((5, 5), dtype=bool), RES)
    cells = [(0, 0), (1, 1), (1, 2), (2, 4)]
    for kwargs, word in (({"vertex_cost": -1.0}, "vertex_cost"), ({"vertex_cost": math.nan}, "vertex_cost"),
                         ({"vertex_cost": 0.1, "max_run_turn": 4.0}, "max_run_turn"),
                         ({"vertex_cost": 0.1, "search_radius": 1.5}, "search_radius"),
                         ({"vertex_cost": 0.1, "los_mode": "fast"}, "line-of-sight mode")):
        with pytest.raises(ValueError, match=word):
            merge_turns(grid, cells, **kwargs)
    with pytest.raises(ValueError, match="outside the grid"):
        merge_turns(grid, [(0, 0), (9, 9)], vertex_cost=0.1)
    with pytest.raises(TypeError, match="OccupancyGrid"):
        merge_turns(np.zeros((5, 5)), cells, vertex_cost=0.1)


def _st_agent(**params):
    env = gym.make("AStarLab-v0", scenario="lab", num_humans=0)
    agent = make_agent("improved_astar", env, tracker="stop_and_turn", **params)
    obs, info = env.reset(seed=11)
    agent.reset(obs, info)
    return env, agent


def test_the_agent_option_drives_fewer_vertices_on_segments_clear_of_the_inflated_walls():
    env, plain = _st_agent()
    env2, merged = _st_agent(vertex_cost=0.42)
    try:
        assert len(merged.path) < len(plain.path)
        grid = merged._costmap.grid
        occ = OccupancyGrid(merged._costmap.static_inflated, grid.resolution, grid.origin)
        cells = [tuple(int(v) for v in grid.world_to_cell(p)) for p in merged.path[1:-1]]
        assert all(line_of_sight(occ, a, b) for a, b in zip(cells[:-1], cells[1:]))
    finally:
        env.close()
        env2.close()
    env3 = gym.make("AStarLab-v0")
    try:
        with pytest.raises(ValueError, match="parameter vertex_cost"):
            make_agent("improved_astar", env3, vertex_cost=-0.1)
    finally:
        env3.close()
