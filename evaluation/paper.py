"""The paper's tables: its published numbers (:func:`published`), Table 1 (loop optimization layers
against the any-angle optimum), Table 2 (the pairs driven with each tracker), Table 3 (a person standing
on five routes), the safety-margin sweep and the dynamic-person table. The runs themselves and
``TABLES.md`` are in :mod:`astarlab.evaluation.paper_suite`.

``astarlab.planners`` is imported inside the functions that plan: it loads numba, and importing
:mod:`astarlab.evaluate` should stay light.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np

from astarlab.envs.scenarios import CROSSING_VARIANTS, STANDING_ROUTES, TABLE2_PAIRS, lab_map

from .common import nan_float
from .metrics import (
    AVOID_FRONT_DEG,
    AVOID_GOAL_HEADING_DEG,
    AVOID_TRIGGER_RANGE,
    DETOUR_TOLERANCE,
    TURN_MIN_ANGLE_DEG,
    TURN_OMEGA_THRESHOLD,
    avoidance_metrics,
    detour_window,
    max_deviation,
    path_length,
)
from .stats import mean_ci
from .table import Table

#: The default safety margins swept on the standing-person table (the improved agent's extra inflation).
SAFETY_MARGINS = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
#: Simulated time limit (s) of the Table 2 and standing-person runs: the paper drove every run to its end
#: (its own A* runs take up to 80 s at 0.5 m/s), so the env's 60 s default must not cut a slow motion short.
PAPER_EPISODE_SECONDS = 300.0
#: The two motions compared: the paper's (rotate in place, drive straight, stop at each vertex) and ours.
TRACKERS = ("stop_and_turn", "pure_pursuit")
TRACKER_NAMES = {"stop_and_turn": "stop-and-turn (the paper's motion)",
                  "pure_pursuit": "regulated pure pursuit"}  # fmt: skip
#: The paper's published numbers, shipped beside ``evaluate.py`` at the package root.
PUBLISHED_FILE = Path(__file__).resolve().parents[1] / "paper_published.json"


@functools.cache
def _published_text() -> str:
    return PUBLISHED_FILE.read_text()


def published() -> dict:
    """The paper's published numbers (``paper_published.json``, shipped with the package; its
    ``provenance`` key says where they come from). The file is read once; each call returns a
    fresh dict."""
    return json.loads(_published_text())


PAPER_DEFINITIONS = f"""\
Definitions (all computed by the harness from the recorded trajectory, never by the agents):

* **path length** -- distance driven by the robot (sum of distances between consecutive recorded
  positions, one per 0.1 s control step). Table 1 and the "planned" columns are lengths of the
  planned polylines instead.
* **inflection points** (Table 1) -- interior nodes of the planned polyline where its direction changes
  (`astarlab.planners.path_metrics`).
* **any-angle optimum** -- the exact Euclidean shortest path on the same inflated grid
  (`astarlab.planners.any_angle_shortest_path`); "÷ opt." is a path's length over it (>= 1).
* **number of turns** -- maximal runs of consecutive control steps with |omega| > {TURN_OMEGA_THRESHOLD} rad/s
  (omega from consecutive recorded headings) of one sign, whose net heading change exceeds
  {TURN_MIN_ANGLE_DEG:.0f} deg.
* **time of movement** -- simulated time from reset to reaching the goal (successful runs).
* **iterations** -- layers of the paper's loop iterative optimization that removed nodes, for the
  start/goal pair on the agent's planning map (the lab map inflated by robot radius + safety margin).
* **minimum safe distance** -- the smallest distance between the robot's and the person's surfaces
  (robot radius 0.2 m, person radius from the env) over the whole episode.
* **detour window** (standing person; `detour_window`) -- starts at the last state before the robot
  first leaves its route (centre farther than {DETOUR_TOLERANCE} m from it, still short of the person); ends
  at the first later state in which it is back within {DETOUR_TOLERANCE} m of the route past the person (or
  at the goal, if it arrives before rejoining). The route is the start -> goal segment, except where a
  planner agent's planning map (robot radius + safety margin) does not let it drive that segment: then
  it is the agent's improved A* path on that map (`standing_route`; only route 2 from a 0.25 m margin
  and route 5 from 0.45 m: route 2 passes 0.40 m from a block).
  **Bypass distance** = distance driven inside the window; **avoidance time** = its duration.
* **3 m window** (`avoidance_window`; extra columns, and the dynamic-person table) -- starts when
  the person's centre is within {AVOID_TRIGGER_RANGE:.0f} m of the robot's and within
  +-{AVOID_FRONT_DEG:.0f} deg of its heading; ends at the first later state with the person behind
  the robot (relative bearing > 90 deg) and the robot heading within {AVOID_GOAL_HEADING_DEG:.0f} deg
  of its goal. It includes the approach, which is the same for both agents.
* **deviation** (dynamic person) -- the largest distance of the robot from its start -> goal line, and of
  the person from their own straight crossing line.
* **reduction** -- (baseline - improved) / baseline x 100 %, on the mean row of the means (as the paper's
  mean rows are): positive means the improved A* agent is shorter / faster / has fewer turns (for the
  safe distance: positive means it passes closer). A run that fails (collision, timeout) has no
  bypass or avoidance time ("–").
"""


def lab_grid():
    """The lab map (:func:`astarlab.envs.scenarios.lab_map`) of Tables 1 and 2."""
    return lab_map()


def reduction(base, new) -> float:
    """``(base - new) / base`` in percent (NaN unless both are finite and ``base > 0``)."""
    base, new = nan_float(base), nan_float(new)
    if not (math.isfinite(base) and math.isfinite(new)) or base <= 0:
        return math.nan  # a relative change of a zero or negative baseline means nothing
    return 100.0 * (base - new) / base


def pct(v) -> str:
    """A signed percentage with one decimal (``–`` if not finite)."""
    v = nan_float(v)
    return "–" if not math.isfinite(v) else f"{v + 0.0:+.1f} %"


def _layers_of(grid, cells):
    """The loop-optimization layers of a cell path (``loop_optimize``; at least one), as arrays."""
    from astarlab.planners import loop_optimize

    return [np.asarray(c) for c in loop_optimize(grid, cells)]


def _path_row(name: str, pts, base_len: float, optimum: float, paper: dict | None) -> dict:
    from astarlab.planners import path_metrics

    m = path_metrics(pts)
    paper = paper or {}
    return {
        "path": name,
        "nodes": int(m["nodes"]),
        "inflection_points": int(m["inflection_points"]),
        "paper_inflection_points": paper.get("inflection_points", math.nan),
        "length_m": float(m["length"]),
        "paper_length_m": paper.get("length_m", math.nan),
        "length_reduction": pct(reduction(base_len, m["length"])),
        "over_optimum": float(m["length"]) / optimum if optimum > 0 else math.nan,
        "turning_deg": math.degrees(float(m["turning_angle"])),
    }


def _optimum(grid, start_cell, goal_cell) -> float:
    from astarlab.planners import any_angle_shortest_path

    res = any_angle_shortest_path(grid, start_cell, goal_cell)
    return float(res.length) if res.found else math.nan


def paper_table1(grid=None, pair=None, robot_radius: float | None = None) -> tuple[Table, dict]:
    """Table 1: inflection points and length of the A* path and of every loop-optimization layer,
    with the paper's three published columns beside ours and each length over the exact any-angle
    optimum.

    ``pair`` defaults to the longest (by A* length) of ``TABLE2_PAIRS``; plans on the lab map
    inflated by the robot radius. Extra, labelled rows: weighted A* with D = 2 and D = 5 and a
    4-connected shortest path (alternative "traditional A*" baselines), each with its loop
    optimization. Returns the table and ``{"grid", "start", "goal", "paths", "robot_radius",
    "optimum_m", "inflection_range"}`` (``paths`` for the Figure 7/8 analogue).
    """
    from astarlab.planners import plan  # on use: astarlab.planners loads numba
    from astarlab.planners.analysis import inflection_range

    grid = lab_grid() if grid is None else grid
    rr = 0.2 if robot_radius is None else float(robot_radius)
    if pair is None:
        pair = _longest_pair(grid, rr)
    start, goal = (tuple(float(v) for v in p) for p in pair)
    inflated = grid.inflate(rr)
    sc, gc = (tuple(int(v) for v in inflated.world_to_cell(p)) for p in (start, goal))
    a = plan(inflated, sc, gc, method="astar")
    if not a.found:
        raise RuntimeError(f"Table 1 pair {start} -> {goal} has no path on the lab map inflated by {rr} m")
    pub = published()["table1"]
    opt = _optimum(inflated, sc, gc)
    paths, rows = _table1_layer_rows(inflated, a, opt, pub)
    rows += _table1_extra_rows(inflated, sc, gc, a.length, opt)
    rows += _table1_square_rows(grid.inflate(rr, kernel="square"), sc, gc)
    lo, hi = inflection_range(inflated, sc, gc)
    title = f"Table 1: {start} -> {goal}"
    table = Table(rows, list(_T1_HEADERS), _T1_HEADERS, title=title, formats=_T1_FORMATS)
    info = {"grid": grid, "start": start, "goal": goal, "paths": paths, "robot_radius": rr,
            "optimum_m": opt, "inflection_range": (lo, hi)}  # fmt: skip
    return table, info


_T1_HEADERS = {"path": "path", "nodes": "nodes", "inflection_points": "inflection points",
               "paper_inflection_points": "paper", "length_m": "length [m]", "paper_length_m": "paper [m]",
               "length_reduction": "length vs A*", "over_optimum": "÷ opt.",
               "turning_deg": "turning [°]"}  # fmt: skip
_T1_FORMATS = {"length_m": ".2f", "paper_length_m": ".3f", "over_optimum": ".3f", "turning_deg": ".0f",
               "paper_inflection_points": ".0f"}  # fmt: skip


def _longest_pair(grid, rr: float):
    """The Table 2 pair with the longest A* path on ``grid`` inflated by ``rr``."""
    from astarlab.planners import plan_world

    lengths = [plan_world(grid, s, g, method="astar", robot_radius=rr).length for s, g in TABLE2_PAIRS]
    return TABLE2_PAIRS[int(np.argmin([-v if math.isfinite(v) else math.inf for v in lengths]))]


def _table1_layer_rows(inflated, a, opt: float, pub: dict) -> tuple[dict, list[dict]]:
    """The A* path ``a`` and its loop-optimization layers (at least two rows): ``(paths, rows)``."""
    paths = {"traditional A*": np.asarray(a.points)}
    layers = _layers_of(inflated, a.cells)
    for i in range(max(2, len(layers))):
        paths[f"improved, iteration {i + 1}"] = inflated.cell_to_world(layers[min(i, len(layers) - 1)])
    rows = [_path_row(n, p, a.length, opt, pub.get(n)) for n, p in paths.items()]
    for i, r in enumerate(rows[1:]):
        if i >= len(layers) - 1:
            r["path"] += " (converged)" if i == len(layers) - 1 else " (= converged, no change)"
    return paths, rows


def _table1_extra_rows(inflated, sc, gc, base_len: float, opt: float) -> list[dict]:
    """Weighted A* (D = 2, 5) and a 4-connected shortest path, each with its loop optimization."""
    from astarlab.planners import plan
    from astarlab.planners.analysis import four_connected_path

    extra = []
    for label, cells in (
        ("extra: weighted A*, D = 2", plan(inflated, sc, gc, method="astar", weight=2.0).cells),
        ("extra: weighted A*, D = 5", plan(inflated, sc, gc, method="astar", weight=5.0).cells),
        ("extra: 4-connected shortest path", four_connected_path(inflated, sc, gc)),
    ):
        pts = inflated.cell_to_world(cells)
        extra.append(_path_row(label, pts, base_len, opt, None))
        imp = _layers_of(inflated, cells)
        extra.append(_path_row(f"{label[7:]} + loop optimization ({len(imp)} it.)",
                               inflated.cell_to_world(imp[-1]), base_len, opt, None))  # fmt: skip
        extra[-1]["path"] = "extra: " + extra[-1]["path"]
    return extra


def _ends_free(grid, *cells) -> bool:
    """Whether every cell lies on ``grid`` and is free (a search from an occupied cell is an error)."""
    return all(grid.in_bounds(c) and not grid.occupied[c] for c in cells)


def _table1_square_rows(square, sc, gc) -> list[dict]:
    """A* and its loop optimization on the map eroded with a square kernel (``kernel="square"``),
    each against that map's own A* length and any-angle optimum; none if the square's larger
    diagonal growth covers the start or the goal."""
    from astarlab.planners import plan

    if not _ends_free(square, sc, gc):
        return []
    a = plan(square, sc, gc, method="astar")
    if not a.found:
        return []
    opt = _optimum(square, sc, gc)
    imp = _layers_of(square, a.cells)
    return [_path_row("extra: square-eroded map, traditional A*", a.points, a.length, opt, None),
            _path_row(f"extra: square-eroded map, improved ({len(imp)} it.)", square.cell_to_world(imp[-1]),
                      a.length, opt, None)]  # fmt: skip


def paper_erosion_kernels(grid=None, robot_radius: float = 0.2) -> Table:
    """Every Table 2 pair: inflection points of the A*, improved and any-angle optimal paths on the lab
    map eroded by the robot radius with a disc (ours) and with a square kernel (image erosion)."""
    from astarlab.planners import any_angle_shortest_path, path_metrics, plan
    from astarlab.planners.grid import INFLATION_KERNELS

    grid = lab_grid() if grid is None else grid
    maps = {k: grid.inflate(float(robot_radius), kernel=k) for k in INFLATION_KERNELS}
    rows = []
    for p, (s, g) in enumerate(TABLE2_PAIRS):
        row = {"pair": str(p + 1)}
        for kernel, m in maps.items():
            sc, gc = (tuple(int(v) for v in m.world_to_cell(q)) for q in (s, g))
            if not _ends_free(m, sc, gc):  # the pair's start or goal lies in this kernel's growth
                row.update({f"{kernel}_{key}": math.nan for key in ("astar", "improved", "optimum", "ratio")})
                continue
            opt = any_angle_shortest_path(m, sc, gc)
            imp = plan(m, sc, gc, method="improved")
            for key, res in (("astar", plan(m, sc, gc, method="astar")), ("improved", imp), ("optimum", opt)):
                infl = path_metrics(res.points)["inflection_points"] if res.found else math.nan
                row[f"{kernel}_{key}"] = infl
            row[f"{kernel}_ratio"] = imp.length / opt.length if imp.found and opt.found else math.nan
        rows.append(row)
    headers = {"pair": "pair"}
    for kernel in maps:
        headers.update({f"{kernel}_astar": f"{kernel}: A* infl.",
                        f"{kernel}_improved": f"{kernel}: improved infl.",
                        f"{kernel}_optimum": f"{kernel}: optimum infl.",
                        f"{kernel}_ratio": f"{kernel}: improved ÷ opt."})  # fmt: skip
    fmt = {k: ".4f" for k in headers if k.endswith("_ratio")}
    return Table(rows, list(headers), headers, title="inflection points by erosion kernel", formats=fmt)


def paper_optimum_ratios(grid=None, robot_radius: float = 0.2) -> Table:
    """Every Table 2 pair on the Table 1 map: A*, improved and Theta* lengths over the any-angle optimum."""
    from astarlab.planners import plan

    grid = lab_grid() if grid is None else grid
    inflated = grid.inflate(float(robot_radius))
    rows = []
    for p, (s, g) in enumerate(TABLE2_PAIRS):
        sc, gc = (tuple(int(v) for v in inflated.world_to_cell(q)) for q in (s, g))
        opt = _optimum(inflated, sc, gc)
        row = {"pair": str(p + 1), "optimum_m": opt}
        for m in ("astar", "improved", "theta_star"):
            row[m] = plan(inflated, sc, gc, method=m).length / opt
        rows.append(row)
    headers = {"pair": "pair", "optimum_m": "any-angle optimum [m]", "astar": "A* ÷ opt.",
               "improved": "improved ÷ opt.", "theta_star": "Theta* ÷ opt."}  # fmt: skip
    fmt = {"optimum_m": ".3f", "astar": ".4f", "improved": ".4f", "theta_star": ".4f"}
    return Table(rows, list(headers), headers, title="length over the any-angle optimum", formats=fmt)


def run_label(name: str, tracker: str, margin: float | None = None, default_margin: float = 0.1) -> str:
    """The agent spec string of a paper-suite run (the default tracker and margin are not spelled)."""
    params = []
    if margin is not None and margin != default_margin:
        params.append(f"safety_margin={margin}")
    if tracker != "pure_pursuit" and name != "apf":
        params.append(f"tracker={tracker}")
    return name + (":" + ",".join(params) if params else "")


def _t2_planned(inflated, start, goal) -> dict:
    """Planned-path metrics of one Table 2 pair on the agents' planning map ``inflated``."""
    from astarlab.planners import path_metrics, plan

    sc, gc = (tuple(int(v) for v in inflated.world_to_cell(q)) for q in (start, goal))
    a = plan(inflated, sc, gc, method="astar")
    imp = plan(inflated, sc, gc, method="improved")
    if not (a.found and imp.found):
        return {"iterations": 0}
    pa, pi = path_metrics(a.points), path_metrics(imp.points)
    return {"plan_len_astar": pa["length"], "plan_len_improved": pi["length"],
            "plan_infl_astar": pa["inflection_points"], "plan_infl_improved": pi["inflection_points"],
            "iterations": len(imp.layers)}  # fmt: skip


def _compare_rows(pairs_, metrics, paper_rows, base: str, new: str) -> list[dict]:
    """Rows ``{label, <m>_<base>, <m>_<new>, <m>_red, paper_<m>_...}`` for ``(label, base row,
    new row)`` triples and a mean row (means of the finite pairs, reduction of the means)."""
    rows = []
    for (label, a, b), pub in zip(pairs_, paper_rows):
        row = {"label": label}
        for key, m in metrics:
            row[f"{m}_{base}"], row[f"{m}_{new}"] = nan_float(a.get(key)), nan_float(b.get(key))
            row[f"{m}_red"] = pct(reduction(row[f"{m}_{base}"], row[f"{m}_{new}"]))
            for who in (base, new):
                row[f"paper_{m}_{who}"] = nan_float((pub or {}).get(f"{m}_{who}"))
            row[f"paper_{m}_red"] = pct(reduction(row[f"paper_{m}_{base}"], row[f"paper_{m}_{new}"]))
        row["outcomes"] = f"{a.get('outcome', '–')} / {b.get('outcome', '–')}"
        rows.append(row)
    mean = {"label": "mean", "outcomes": ""}
    for _, m in metrics:
        both = [r for r in rows if math.isfinite(r[f"{m}_{base}"]) and math.isfinite(r[f"{m}_{new}"])]
        for pre in ("", "paper_"):
            src = both if not pre else rows
            for who in (base, new):
                mean[f"{pre}{m}_{who}"] = mean_ci([r[f"{pre}{m}_{who}"] for r in src])[0]
            mean[f"{pre}{m}_red"] = pct(reduction(mean[f"{pre}{m}_{base}"], mean[f"{pre}{m}_{new}"]))
    rows.append(mean)
    return rows


def _compare_headers(metrics_labels, base_label: str, new_label: str, base: str, new: str) -> dict:
    h = {"label": "pair"}
    for m, text in metrics_labels:
        h[f"{m}_{base}"] = f"{text} {base_label}"
        h[f"{m}_{new}"] = f"{text} {new_label}"
        h[f"{m}_red"] = "red."
        h[f"paper_{m}_{base}"] = f"paper {base_label}"
        h[f"paper_{m}_{new}"] = f"paper {new_label}"
        h[f"paper_{m}_red"] = "paper red."
    return h


def paper_table2(results, grid, pairs, inflation: float, tracker: str = "stop_and_turn") -> Table:
    """Table 2 from the driven runs with one tracker: astar vs improved_astar on the Table 2 pairs,
    the paper's published values beside ours, and the planned paths' metrics."""

    by = {(r["agent"], r["episode"]): r for r, _ in results if r["scenario"] == "lab"}
    pub = {row["pair"]: row for row in published()["table2"]}
    triples, paper_rows, planned = [], [], []
    inflated = grid.inflate(inflation)  # the agents' planning map
    for p in pairs:
        a, b = dict(by[(run_label("astar", tracker), p)]), dict(by[(run_label("improved_astar", tracker), p)])
        for r in (a, b):
            r["time_to_goal_s"] = r["time_to_goal_s"] if r["success"] else None
        start, goal = TABLE2_PAIRS[p]
        pl = _t2_planned(inflated, start, goal)
        b = {**b, "iterations": pl.get("iterations")}
        triples.append((f"{p + 1}: ({start[0]:.2f}, {start[1]:.2f}) -> ({goal[0]:.2f}, {goal[1]:.2f})", a, b))
        paper_rows.append(pub.get(p + 1))
        planned.append(pl)
    metrics = (("path_length_m", "length"), ("turns", "turns"), ("time_to_goal_s", "time"))
    rows = _compare_rows(triples, metrics, paper_rows, "astar", "improved")
    for row, pl, pr in zip(rows, planned, paper_rows):
        row.update({k: nan_float(pl.get(k)) for k in ("plan_len_astar", "plan_len_improved",
                                                        "plan_infl_astar", "plan_infl_improved",
                                                        "iterations")})  # fmt: skip
        row["paper_iterations"] = nan_float((pr or {}).get("iterations"))
    mean = rows[-1]
    for k in ("plan_len_astar", "plan_len_improved", "plan_infl_astar", "plan_infl_improved", "iterations",
              "paper_iterations"):
        mean[k] = mean_ci([r[k] for r in rows[:-1]])[0]
    headers = _compare_headers([("length", "length [m]"), ("turns", "turns"), ("time", "time [s]")],
                               "A*", "impr.", "astar", "improved")  # fmt: skip
    headers.update({"iterations": "iterations", "paper_iterations": "paper it.",
                    "plan_len_astar": "planned length A* [m]", "plan_len_improved": "planned impr. [m]",
                    "plan_infl_astar": "planned infl. A*", "plan_infl_improved": "planned infl. impr.",
                    "outcomes": "outcome A* / impr."})  # fmt: skip
    fmt = {k: ".2f" for k in headers if k.endswith(("length_astar", "length_improved")) or "plan_len" in k}
    fmt.update({k: ".1f" for k in headers if k.endswith(("time_astar", "time_improved", "turns_astar",
                                                          "turns_improved", "iterations"))})  # fmt: skip
    fmt.update({"plan_infl_astar": ".1f", "plan_infl_improved": ".1f"})
    return Table(rows, list(headers), headers, title=f"Table 2 ({TRACKER_NAMES[tracker]})", formats=fmt)


@functools.cache
def standing_route(route: int, inflation: float | None) -> np.ndarray:
    """The way a planner agent whose planning map is the crossing room inflated by ``inflation``
    (robot radius + safety margin) takes on standing-person route ``route`` without the person, as
    a polyline from the route's start to its goal: the straight segment where it keeps that
    clearance (every route does at the default margin), else the improved A* path on that map
    (route 2 passes 0.40 m from a block, so from a 0.25 m margin its straight segment is inside the
    inflation). ``None`` (a robot without a planning map: APF) -- the straight segment. The array is
    read-only (it is cached)."""
    from astarlab.agents.costmap import nearest_free
    from astarlab.agents.registry import agent_defaults
    from astarlab.envs.scenarios import crossing_map
    from astarlab.planners import line_of_sight, plan

    start, goal = (np.asarray(q, dtype=float) for q in STANDING_ROUTES[route])
    straight = np.array([start, goal])
    straight.flags.writeable = False
    if inflation is None:
        return straight
    grid = crossing_map().inflate(inflation)
    snap = float(agent_defaults("improved_astar")["snap_radius"])  # an end inside the inflation is snapped
    reach = int(math.ceil(snap / grid.resolution))
    sc, gc = (nearest_free(grid.free, grid.world_to_cell(q), reach) for q in (start, goal))
    if sc is None or gc is None or line_of_sight(grid, sc, gc):
        return straight
    res = plan(grid, sc, gc, method="improved")
    if not res.found:
        return straight
    pts = np.asarray(res.points, dtype=float)
    way = np.vstack([start, pts[1:-1], goal])
    way.flags.writeable = False
    return way


def _route_inflation(label: str, robot_radius: float) -> float | None:
    """Robot radius + the safety margin of a planner agent's run label; ``None`` for APF."""
    from astarlab.agents.registry import agent_defaults

    from .episodes import parse_agent

    spec = parse_agent(label)
    defaults = agent_defaults(spec.name)
    if "safety_margin" not in defaults:
        return None
    return robot_radius + float(dict(spec.params).get("safety_margin", defaults["safety_margin"]))


def _standing_metrics(r: dict, traj: dict, robot_radius: float, human_radius: float) -> dict:
    """Min distance, detour window and 3 m window of one standing-person run."""

    out = {"min_person_dist_m": math.nan, "bypass_distance_m": math.nan, "avoidance_time_s": math.nan,
           "bypass_3m": math.nan, "time_3m": math.nan}  # fmt: skip
    if r["outcome"] == "error" or not len(traj["t"]):
        return out
    goal = (r["goal_x"], r["goal_y"])
    m3 = avoidance_metrics(traj, goal, robot_radius, human_radius)
    out["min_person_dist_m"] = m3["min_person_dist_m"]
    if r["outcome"] == "collision_human":
        return out  # the avoidance failed: no bypass, no avoidance time
    out["bypass_3m"], out["time_3m"] = m3["bypass_distance_m"], m3["avoidance_time_s"]
    k = int(r["episode"]) - 100
    start, route_goal = STANDING_ROUTES[k]
    xy = np.column_stack([traj["x"], traj["y"]])
    person = np.asarray(traj["humans"], dtype=float)[0, 0]
    route = standing_route(k, _route_inflation(r["agent"], robot_radius))
    win = detour_window(xy, start, route_goal, person, completed=r["outcome"] == "success", route=route)
    if win is not None:
        k0, k1 = win
        out["bypass_distance_m"] = path_length(xy[k0 : k1 + 1])
        out["avoidance_time_s"] = float(traj["t"][k1] - traj["t"][k0])
    return out


def paper_table3(results, routes, tracker: str, robot_radius: float = 0.2, human_radius: float = 0.25,
                 default_margin: float = 0.1) -> tuple[Table, dict]:  # fmt: skip
    """Table 3 as the paper ran it: a person standing on each of the five routes, APF vs the
    improved A* agent (with ``tracker``), the paper's published values beside ours."""
    per = {}
    for r, traj in results:
        if r["scenario"] == "crossing" and r["episode"] >= 100:
            per[(r["agent"], r["episode"])] = {**r, **_standing_metrics(r, traj, robot_radius, human_radius)}
    pub = {row["setup"]: row for row in published()["table3"]}
    label = run_label("improved_astar", tracker)
    triples = [(str(k + 1), per[("apf", 100 + k)], per[(label, 100 + k)]) for k in routes]
    metrics = (("min_person_dist_m", "dist"), ("bypass_distance_m", "bypass"), ("avoidance_time_s", "time"))
    rows = _compare_rows(triples, metrics, [pub.get(k + 1) for k in routes], "apf", "improved")
    if len(routes) == len(pub):  # the paper's own mean row
        mean_pub = published()["table3_mean"]
        for _, m in metrics:
            for who in ("apf", "improved"):
                rows[-1][f"paper_{m}_{who}"] = mean_pub[f"{m}_{who}"]
    for row, (_, a, b) in zip(rows, triples):
        for who, src in (("apf", a), ("improved", b)):
            row[f"bypass3_{who}"], row[f"time3_{who}"] = src["bypass_3m"], src["time_3m"]
    for k in ("bypass3_apf", "bypass3_improved", "time3_apf", "time3_improved"):
        rows[-1][k] = mean_ci([r[k] for r in rows[:-1]])[0]
    headers = _compare_headers([("dist", "min dist [m]"), ("bypass", "bypass [m]"), ("time", "avoid. [s]")],
                               "APF", "impr.", "apf", "improved")  # fmt: skip
    headers["label"] = "set-up"
    headers.update({"bypass3_apf": "3 m window bypass APF", "bypass3_improved": "3 m impr.",
                    "time3_apf": "3 m window time APF", "time3_improved": "3 m impr.",
                    "outcomes": "outcome APF / impr."})  # fmt: skip
    fmt = {k: ".3f" for k in headers if "dist_" in k or "bypass" in k}
    fmt.update({k: ".1f" for k in headers if "time" in k and not k.endswith("_red")})
    table = Table(rows, list(headers), headers, title=f"Table 3 ({TRACKER_NAMES[tracker]})", formats=fmt)
    return table, per


def paper_margin_sweep(per: dict, routes, margins, tracker: str, default_margin: float) -> tuple[Table, dict]:
    """The improved agent with more safety margin on the standing-person routes, against APF."""
    apf = [per[("apf", 100 + k)] for k in routes]
    ref = {key: mean_ci([e[key] for e in apf])[0]
           for key in ("min_person_dist_m", "bypass_distance_m", "avoidance_time_s")}  # fmt: skip
    rows = [{"agent": "APF", "margin": math.nan, "success": f"{sum(e['success'] for e in apf)}/{len(apf)}",
             "min_dist": ref["min_person_dist_m"], "bypass": ref["bypass_distance_m"],
             "avoid_time": ref["avoidance_time_s"], "bypass_red": "", "time_red": ""}]  # fmt: skip
    for m in margins:
        eps = [per[(run_label("improved_astar", tracker, m, default_margin), 100 + k)] for k in routes]
        row = {"agent": f"improved A*, margin {m:.2f} m", "margin": m,
               "success": f"{sum(e['success'] for e in eps)}/{len(eps)}",
               "min_dist": mean_ci([e["min_person_dist_m"] for e in eps])[0],
               "bypass": mean_ci([e["bypass_distance_m"] for e in eps])[0],
               "avoid_time": mean_ci([e["avoidance_time_s"] for e in eps])[0]}  # fmt: skip
        row["bypass_red_v"] = reduction(ref["bypass_distance_m"], row["bypass"])
        row["time_red_v"] = reduction(ref["avoidance_time_s"], row["avoid_time"])
        row["bypass_red"], row["time_red"] = pct(row["bypass_red_v"]), pct(row["time_red_v"])
        rows.append(row)
    apf_dist = nan_float(ref["min_person_dist_m"])
    match = next((r for r in rows[1:] if nan_float(r["min_dist"]) >= apf_dist), None)
    headers = {"agent": "agent", "success": "success", "min_dist": "mean min dist [m]",
               "bypass": "mean bypass [m]", "avoid_time": "mean avoid. time [s]",
               "bypass_red": "bypass red. vs APF", "time_red": "time red. vs APF"}  # fmt: skip
    fmt = {"min_dist": ".3f", "bypass": ".3f", "avoid_time": ".1f"}
    title = f"safety margin sweep ({TRACKER_NAMES[tracker]})"
    return Table(rows, list(headers), headers, title=title, formats=fmt), {"match": match, "apf": ref}


def paper_dynamic(results, variants, robot_radius: float = 0.2, human_radius: float = 0.25) -> Table:
    """The walking person (the ``crossing`` variants): APF and the improved agent with each tracker;
    not in the paper. Also how far the robot and the person left their straight lines."""

    idx = {(r["agent"], r["episode"]): (r, t) for r, t in results if r["scenario"] == "crossing"}
    rows = []
    for v in variants:
        for label in ("apf", *(run_label("improved_astar", t) for t in TRACKERS)):
            r, traj = idx[(label, v)]
            row = {"variant": str(v), "agent": label, "outcome": r["outcome"], "replans": r["replans"]}
            m = {"min_person_dist_m": math.nan, "bypass_distance_m": math.nan, "avoidance_time_s": math.nan}
            row["robot_dev"] = row["person_dev"] = math.nan
            if r["outcome"] != "error" and len(traj["t"]):
                m = avoidance_metrics(traj, (r["goal_x"], r["goal_y"]), robot_radius, human_radius)
                if r["outcome"] == "collision_human":
                    m["bypass_distance_m"] = m["avoidance_time_s"] = math.nan
                xy = np.column_stack([traj["x"], traj["y"]])
                row["robot_dev"] = max_deviation(xy, xy[0], goal=(r["goal_x"], r["goal_y"]))
                hum = np.asarray(traj["humans"], dtype=float)[:, 0]
                ang = math.radians(CROSSING_VARIANTS[v]["angle_deg"])
                row["person_dev"] = max_deviation(hum, hum[0], direction=ang)
            row.update(m)
            rows.append(row)
    headers = {"variant": "variant", "agent": "agent", "outcome": "outcome",
               "min_person_dist_m": "min dist [m]", "bypass_distance_m": "3 m window bypass [m]",
               "avoidance_time_s": "3 m window time [s]", "robot_dev": "robot deviation [m]",
               "person_dev": "person deviation [m]", "replans": "replans"}  # fmt: skip
    fmt = {"min_person_dist_m": ".3f", "bypass_distance_m": ".2f", "avoidance_time_s": ".1f",
           "robot_dev": ".2f", "person_dev": ".2f"}  # fmt: skip
    return Table(rows, list(headers), headers, title="dynamic person (not in the paper)", formats=fmt)


