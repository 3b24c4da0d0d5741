"""The paper reproduction's parts: the transcribed published numbers (against the shared
transcription), the detour window, the standing-person routes, and the Table 1 analyses
(inflection range over all optimal paths, the 4-connected baseline) against brute force."""

from __future__ import annotations

import math
import re
from collections import deque
from pathlib import Path

import numpy as np
import pytest

from astarlab import evaluate as ev
from astarlab.planners import OccupancyGrid, any_angle_shortest_path, line_of_sight, path_metrics
from astarlab.planners.analysis import four_connected_path, inflection_range

PAPER_MD = Path(__file__).resolve().parents[1].parent / "shared" / "paper" / "README.md"


# ------------------------------------------------------------------------------ published numbers
def _md_table(text: str, heading: str) -> dict[str, list[str]]:
    """Rows of the first markdown table after ``heading``: ``{first cell: other cells}``."""
    body = text[text.index(heading):]
    rows = {}
    for line in body.splitlines()[1:]:
        if line.startswith("## ") and rows:
            break
        if line.startswith("|") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = cells[1:]
    return rows


def _num(cell: str) -> float:
    return float(re.match(r"[-\d.]+", cell.replace("−", "-")).group())


@pytest.mark.skipif(not PAPER_MD.exists(), reason="../shared/paper is absent (user clone)")
def test_published_numbers_match_the_shared_transcription():
    text = PAPER_MD.read_text()
    pub = ev.published()
    t1 = _md_table(text, "## Table 1")
    for col, name in enumerate(("traditional A*", "improved, iteration 1", "improved, iteration 2")):
        assert pub["table1"][name]["inflection_points"] == _num(t1["inflection points"][col])
        assert pub["table1"][name]["length_m"] == _num(t1["path length [m]"][col])
    t2 = _md_table(text, "## Table 2")
    keys = {"A*: path length [m]": "length_astar", "A*: turns": "turns_astar",
            "A*: time of movement [s]": "time_astar", "improved: path length [m]": "length_improved",
            "improved: turns": "turns_improved", "improved: time of movement [s]": "time_improved",
            "improved: iterations": "iterations", "length reduction [%]": "length_red",
            "turn reduction [%]": "turns_red"}  # fmt: skip
    for label, key in keys.items():
        assert [r[key] for r in pub["table2"]] == [_num(c) for c in t2[label]], label
    for r in pub["table2"]:  # the derived time reductions, from the time rows
        assert r["time_red"] == pytest.approx(100 * (r["time_astar"] - r["time_improved"]) / r["time_astar"],
                                              abs=0.05)  # fmt: skip
    t3 = _md_table(text, "## Table 3")
    keys = {"APF: minimum safe distance [cm]": ("dist_apf", 0.01),
            "APF: distance to bypass the obstacle [m]": ("bypass_apf", 1),
            "APF: time to complete the avoidance [s]": ("time_apf", 1),
            "improved: minimum safe distance [cm]": ("dist_improved", 0.01),
            "improved: distance to bypass [m]": ("bypass_improved", 1),
            "improved: time to complete the avoidance [s]": ("time_improved", 1),
            "bypass distance reduction [%]": ("bypass_red", 1),
            "avoidance time reduction [%]": ("time_red", 1)}  # fmt: skip
    for label, (key, scale) in keys.items():
        cells = [_num(c) * scale for c in t3[label]]
        assert [r[key] for r in pub["table3"]] == pytest.approx(cells[:5]), label
        assert pub["table3_mean"][key] == pytest.approx(cells[5]), label


def test_published_numbers_ship_with_the_package():
    assert ev.PUBLISHED_FILE.exists() and "provenance" in ev.published()


# ---------------------------------------------------------------------------------- detour window
def _swerve(offset=1.0, rejoin=True):
    """Along y = 0 to x = 3, up to y = offset by x = 4, along it to x = 6, back down by x = 7
    (or not, with ``rejoin=False``), on to x = 10; 0.1 m steps. A person stands at (5, 0)."""
    pts = [(x, 0.0) for x in np.arange(0, 3.0, 0.1)]
    pts += [(3.0 + 0.1 * i, offset * 0.1 * i) for i in range(1, 11)]
    pts += [(4.0 + 0.1 * i, offset) for i in range(1, 21)]
    if rejoin:
        pts += [(6.0 + 0.1 * i, offset * (1.0 - 0.1 * i)) for i in range(1, 11)]
        pts += [(7.0 + 0.1 * i, 0.0) for i in range(1, 31)]
    else:
        pts += [(6.0 + 0.1 * i, offset) for i in range(1, 41)]
    return np.array(pts)


def test_detour_window_brackets_the_swerve():
    xy = _swerve()
    k0, k1 = ev.detour_window(xy, (0.0, 0.0), (10.0, 0.0), (5.0, 0.0))
    # leaves (d > 0.1 m) at x = 3.2 (d = 0.2; at x = 3.1 d = 0.1 is not > 0.1) -> k0 is the state before
    assert xy[k0] == pytest.approx((3.1, 0.1))
    assert xy[k1] == pytest.approx((6.9, 0.1))  # first state back within 0.1 m, past the person
    expected = 9 * 0.1 * math.sqrt(2) + 2.0 + 9 * 0.1 * math.sqrt(2)  # (3.1, 0.1) up, along, down
    assert ev.path_length(xy[k0 : k1 + 1]) == pytest.approx(expected)


def test_detour_window_tolerance_and_failures():
    xy = _swerve()
    k0, k1 = ev.detour_window(xy, (0.0, 0.0), (10.0, 0.0), (5.0, 0.0), tolerance=0.35)
    assert xy[k0] == pytest.approx((3.3, 0.3)) and xy[k1] == pytest.approx((6.7, 0.3))
    # never leaves the route before the person: no detour
    straight = np.column_stack([np.arange(0, 10, 0.1), np.zeros(100)])
    assert ev.detour_window(straight, (0.0, 0.0), (10.0, 0.0), (5.0, 0.0)) is None
    # leaves only after passing the person: not a detour around it
    late = _swerve()
    late[:, 0] += 3.0
    assert ev.detour_window(late, (0.0, 0.0), (20.0, 0.0), (5.0, 0.0)) is None
    # leaves and never comes back: none, unless the run reached its goal (then its last state)
    away = _swerve(rejoin=False)
    assert ev.detour_window(away, (0.0, 0.0), (10.0, 0.0), (5.0, 0.0)) is None
    assert ev.detour_window(away, (0.0, 0.0), (10.0, 0.0), (5.0, 0.0), completed=True)[1] == len(away) - 1


def test_detour_window_does_not_depend_on_the_route_frame():
    xy = _swerve()
    ang = 0.7
    rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    off = np.array([2.0, -1.0])
    a = ev.detour_window(xy, (0.0, 0.0), (10.0, 0.0), (5.0, 0.0))
    b = ev.detour_window(xy @ rot.T + off, off, rot @ [10.0, 0.0] + off, rot @ [5.0, 0.0] + off)
    assert a == b


def _dense_distance(points, route, n=20001):
    """Brute force: distance and arc length of each point's nearest sample of the densely sampled route."""
    route = np.asarray(route, dtype=float)
    seg = np.hypot(*np.diff(route, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.linspace(0.0, cum[-1], n)
    samples = np.column_stack([np.interp(s, cum, route[:, 0]), np.interp(s, cum, route[:, 1])])
    d = np.hypot(points[:, None, 0] - samples[None, :, 0], points[:, None, 1] - samples[None, :, 1])
    j = np.argmin(d, axis=1)
    return d[np.arange(len(points)), j], s[j]


def test_detour_window_on_a_bent_route_against_brute_force():
    """A route that bends (the way a robot takes round a wall it must keep clear of): the window is
    measured from it, not from the straight start -> goal segment, which the robot never rejoins."""
    route = np.array([(0.0, 0.0), (5.0, 0.5), (10.0, 0.0)])
    person = (5.0, 0.5)
    s_ = np.linspace(0.0, 1.0, 201)
    along = np.vstack([route[0] + s_[:100, None] * (route[1] - route[0]) * 2,
                       route[1] + (s_[100:, None] - 0.5) * (route[2] - route[1]) * 2])
    bump = np.clip(0.6 - 1.2 * np.abs(along[:, 0] - 5.0) / 2.0, 0.0, None)  # up to 0.6 m off, x in 4..6
    xy = along + np.column_stack([np.zeros(len(along)), bump])
    d, s = _dense_distance(xy, route)
    s_obs = _dense_distance(np.array([person]), route)[1][0]
    first = int(np.argmax((d > 0.1 + 1e-3) & (s < s_obs)))
    back = np.flatnonzero((s >= s_obs) & (d <= 0.1 - 1e-3) & (np.arange(len(xy)) > first))
    k0, k1 = ev.detour_window(xy, route[0], route[-1], person, route=route)
    assert k0 == first - 1 and k1 == back[0]
    # the straight segment: the robot is 0.3-0.5 m off it past the person, so the window never closes
    assert ev.detour_window(xy[:150], route[0], route[-1], person) is None
    # a two-point route is the segment
    assert ev.detour_window(xy, route[0], route[-1], person, route=route[[0, -1]]) == \
        ev.detour_window(xy, route[0], route[-1], person)


def test_the_standing_routes_agent_way_keeps_its_clearance():
    """The way an improved A* agent takes on a standing route without the person (the detour window's
    route): the straight segment where that keeps robot radius + margin from the walls, else a path
    that does. Route 2 passes 0.40 m from a block: inside the inflation from a 0.25 m margin."""
    from astarlab.envs.scenarios import STANDING_ROUTES, crossing_map
    from astarlab.evaluation.paper import standing_route

    grid = crossing_map()
    dist = grid.distance_field()

    def clearance(poly):
        seg = np.hypot(*np.diff(poly, axis=0).T)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        s = np.linspace(0.0, cum[-1], 4000)
        pts = np.column_stack([np.interp(s, cum, poly[:, 0]), np.interp(s, cum, poly[:, 1])])
        cells = grid.world_to_cell(pts)
        return dist[cells[:, 0], cells[:, 1]].min()

    for k, (a, b) in enumerate(STANDING_ROUTES):
        for inflation in (None, 0.3):  # APF; a 0.1 m margin (and so the default 0.05 m): the segment
            assert np.array_equal(standing_route(k, inflation), np.array([a, b], dtype=float))
    straight = np.array(STANDING_ROUTES[1], dtype=float)
    assert clearance(straight) < 0.55 - grid.resolution
    bent = standing_route(1, 0.55)
    assert len(bent) > 2 and np.array_equal(bent[[0, -1]], straight)
    assert clearance(bent) >= 0.55 - grid.resolution


def test_max_deviation():
    xy = _swerve(offset=0.8)
    assert ev.max_deviation(xy, (0.0, 0.0), goal=(10.0, 0.0)) == pytest.approx(0.8)
    assert ev.max_deviation(xy, (0.0, 0.0), direction=0.0) == pytest.approx(0.8)
    assert ev.max_deviation(xy, (0.0, 0.0), direction=math.pi / 2) == pytest.approx(xy[:, 0].max())


# ------------------------------------------------------------------------------ standing routes
def test_standing_routes_are_free_straight_lines_with_the_person_at_the_midpoint():
    from astarlab.envs.scenarios import STANDING_ROUTES, crossing_map, standing_person

    grid = crossing_map()
    dist = grid.distance_field()
    inflated = grid.inflate(0.3)  # robot radius + a 0.1 m margin (more than the default 0.05 m)
    for k, (s, g) in enumerate(STANDING_ROUTES):
        start, goal, humans = standing_person(k)
        assert start[:2] == s and goal == g
        assert start[2] == pytest.approx(math.atan2(g[1] - s[1], g[0] - s[0]))
        assert len(humans) == 1 and humans[0].behaviour == "static" and humans[0].speed == 0
        assert humans[0].route[0] == pytest.approx(((s[0] + g[0]) / 2, (s[1] + g[1]) / 2))
        pts = np.asarray(s) + np.linspace(0, 1, 500)[:, None] * (np.asarray(g) - np.asarray(s))
        cells = grid.world_to_cell(pts)
        assert dist[cells[:, 0], cells[:, 1]].min() >= 0.4 - grid.resolution
        assert line_of_sight(inflated, tuple(cells[0]), tuple(cells[-1]))
    with pytest.raises(ValueError, match="standing route"):
        standing_person(5)


# ----------------------------------------------------------------------- Table 1 analyses
def _random_grid(rng, h, w, density):
    occ = rng.random((h, w)) < density
    free = np.argwhere(~occ)
    if len(free) < 2:
        return None
    i, j = rng.choice(len(free), size=2, replace=False)
    return OccupancyGrid.from_array(occ, 1.0, (0.0, 0.0)), tuple(free[i]), tuple(free[j])


def _neighbours(occ, r, c):
    h, w = occ.shape
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if (dr or dc) and 0 <= r + dr < h and 0 <= c + dc < w and not occ[r + dr, c + dc]:
                if dr and dc and (occ[r, c + dc] or occ[r + dr, c]):
                    continue
                yield r + dr, c + dc, math.sqrt(2.0) if dr and dc else 1.0


def _all_optimal_paths(occ, s, g):
    """Every shortest 8-connected path s -> g, by exhaustive search (small grids only)."""
    import heapq

    dist = {s: 0.0}
    pq = [(0.0, s)]
    while pq:
        d, u = heapq.heappop(pq)
        if d > dist[u] + 1e-12:
            continue
        for r, c, w in _neighbours(occ, *u):
            if d + w < dist.get((r, c), math.inf) - 1e-12:
                dist[(r, c)] = d + w
                heapq.heappush(pq, (d + w, (r, c)))
    if g not in dist:
        return []
    total = dist[g]
    paths = []

    def walk(u, path, length):
        if u == g:
            paths.append(list(path))
            return
        for r, c, w in _neighbours(occ, *u):
            v = (r, c)
            if v in dist and abs(dist[v] - (length + w)) < 1e-9 and length + w <= total + 1e-9:
                path.append(v)
                walk(v, path, length + w)
                path.pop()

    walk(s, [s], 0.0)
    return paths


def test_inflection_range_matches_exhaustive_enumeration():
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 150:
        case = _random_grid(rng, int(rng.integers(2, 7)), int(rng.integers(2, 7)), rng.uniform(0, 0.35))
        if case is None:
            continue
        grid, s, g = case
        paths = _all_optimal_paths(grid.occupied, s, g)
        if not paths or len(paths) > 5000:
            continue
        counts = [path_metrics(np.asarray(p, float))["inflection_points"] for p in paths]
        assert inflection_range(grid, s, g) == (min(counts), max(counts)), (grid.occupied, s, g)
        checked += 1


def test_inflection_range_errors_and_trivial_cases():
    grid = OccupancyGrid.from_array(np.zeros((4, 6), bool), 1.0, (0.0, 0.0))
    assert inflection_range(grid, (1, 1), (1, 1)) == (0, 0)
    assert inflection_range(grid, (0, 0), (0, 5)) == (0, 0)  # one straight optimal path
    assert inflection_range(grid, (0, 0), (3, 5)) == (1, 4)  # 3 diagonals + 2 straights, any order
    occ = np.zeros((3, 3), bool)
    occ[:, 1] = True
    walled = OccupancyGrid.from_array(occ, 1.0, (0.0, 0.0))
    with pytest.raises(ValueError, match="no 8-connected path"):
        inflection_range(walled, (0, 0), (0, 2))
    with pytest.raises(ValueError, match="start cell .* occupied"):
        inflection_range(walled, (0, 1), (0, 2))
    with pytest.raises(ValueError, match="goal cell .* outside"):
        inflection_range(walled, (0, 0), (5, 5))


def _bfs4_length(occ, s, g):
    h, w = occ.shape
    seen = {s: 0}
    q = deque([s])
    while q:
        r, c = q.popleft()
        for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if 0 <= rr < h and 0 <= cc < w and not occ[rr, cc] and (rr, cc) not in seen:
                seen[(rr, cc)] = seen[(r, c)] + 1
                q.append((rr, cc))
    return seen.get(g)


def test_four_connected_path_is_a_shortest_valid_path():
    rng = np.random.default_rng(3)
    for _ in range(300):
        case = _random_grid(rng, int(rng.integers(2, 12)), int(rng.integers(2, 12)), rng.uniform(0, 0.45))
        if case is None:
            continue
        grid, s, g = case
        path = four_connected_path(grid, s, g)
        ref = _bfs4_length(grid.occupied, s, g)
        if ref is None:
            assert len(path) == 0
            continue
        assert len(path) == ref + 1 and tuple(path[0]) == s and tuple(path[-1]) == g
        assert not grid.occupied[path[:, 0], path[:, 1]].any()
        assert np.all(np.abs(np.diff(path, axis=0)).sum(axis=1) == 1)


# ---------------------------------------------------------------------------------- Table 1
def test_paper_table1_has_the_published_columns_and_the_optimum():
    table, info = ev.paper_table1()
    rows = {r["path"].split(" (")[0]: r for r in table.rows}
    pub = ev.published()["table1"]
    for name in ("traditional A*", "improved, iteration 1", "improved, iteration 2"):
        assert rows[name]["paper_length_m"] == pub[name]["length_m"]
        assert rows[name]["paper_inflection_points"] == pub[name]["inflection_points"]
    assert all(r["over_optimum"] >= 1.0 - 1e-9 for r in table.rows)
    assert any(r["path"].startswith("extra: 4-connected") for r in table.rows)
    assert sum(r["path"].startswith("extra: weighted A*") for r in table.rows) == 4
    lo, hi = info["inflection_range"]
    assert lo <= rows["traditional A*"]["inflection_points"] <= hi
    assert sum(r["path"].startswith("extra: square-eroded map") for r in table.rows) == 2


def test_table1_leaves_out_the_square_rows_when_the_square_growth_covers_the_start():
    occ = np.zeros((60, 60), dtype=bool)
    occ[20:40, 20:40] = True
    grid = OccupancyGrid.from_array(occ, resolution=0.05)
    start = (1.025 - 0.2, 1.025 - 0.2)  # 0.2 m off the block's corner cell along both axes: 0.28 m away
    cell = tuple(int(v) for v in grid.world_to_cell(start))
    assert not grid.inflate(0.2).occupied[cell] and grid.inflate(0.2, kernel="square").occupied[cell]
    table, _ = ev.paper_table1(grid, pair=(start, (2.8, 2.8)), robot_radius=0.2)
    assert table.rows[0]["path"] == "traditional A*"
    assert not any(r["path"].startswith("extra: square-eroded map") for r in table.rows)


def test_erosion_kernel_square_corner_is_one_bend_the_disc_rounds_it_into_several():
    # one block, the start below-left of it, the goal above-right: the shortest way bends round one corner
    occ = np.zeros((40, 40), dtype=bool)
    occ[15:25, 15:25] = True
    grid = OccupancyGrid.from_array(occ, resolution=0.05)
    bends = {}
    for kernel in ("disc", "square"):
        res = any_angle_shortest_path(grid.inflate(0.2, kernel=kernel), (8, 6), (32, 34))
        bends[kernel] = path_metrics(res.points)["inflection_points"]
    assert bends["square"] == 1 and bends["disc"] >= 2
    table = ev.paper_erosion_kernels()
    assert len(table.rows) == 5
    for r in table.rows:  # the lab: the same on every Table 2 pair, and both improved paths near optimal
        assert r["square_optimum"] <= r["disc_optimum"]
        assert 1.0 - 1e-9 <= r["disc_ratio"] <= 1.02 and 1.0 - 1e-9 <= r["square_ratio"] <= 1.02
