"""Planners: occupancy grids, A*, the paper's line of sight and loop iterative optimization, Theta*.

This layer imports neither :mod:`astarlab.envs` nor :mod:`astarlab.agents`.

Public API (names fixed):

* :class:`OccupancyGrid` -- grids from ROS map_server YAML/PGM and Moving AI maps.
* :func:`astar` -- 8-connected A* with ``h = D * Euclid`` (paper Eq. 1-2) or octile.
* :func:`line_of_sight` -- the paper's Bresenham check (Eq. 3-6) and a corner-safe variant.
* :func:`loop_optimize` -- the paper's loop iterative optimization (Section 2.2, Fig. 1-2).
* :func:`theta_star` -- the any-angle peer.
* :func:`plan` / :func:`plan_world` -- one entry point for every method.
* :func:`path_metrics` -- length, nodes, inflection points, turning angle.
* :func:`geodesic_distance` -- 8-connected distance-to-goal field (reward shaping, SPL).
* :func:`any_angle_shortest_path` / :func:`any_angle_shortest_path_world` -- the exact
  any-angle shortest path (visibility graph of convex corners), the yardstick for the others.
* :func:`costmap_astar` / :func:`walk_distance` -- A* on a per-cell cost map (with a cost
  limit) and the walking-distance field (with a distance limit); the people router's searches.
* :func:`merge_turns` -- fewer stops for a stop-and-turn robot: runs of same-direction turns
  merged into one corner where line of sight allows (not a step of the paper; an agent option).
* :func:`orca_velocity` (with :func:`select_neighbors`, :func:`select_obstacle_edges`,
  :func:`rect_obstacles`, :func:`segment_obstacles`) -- one agent's ORCA velocity (van den Berg
  et al. 2011, RVO2's algorithm), compiled; shared by the ORCA people and the ``orca`` agent.
"""

from ._kernels_orca import (
    orca_velocity,
    rect_obstacles,
    segment_obstacles,
    select_neighbors,
    select_obstacle_edges,
)
from .anyangle import AnyAngleResult, any_angle_shortest_path, any_angle_shortest_path_world
from .costmap import costmap_astar, walk_distance
from .grid import GridFormatError, OccupancyGrid
from .search import (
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
from .turns import merge_turns

__all__ = [
    "AnyAngleResult",
    "GridFormatError",
    "OccupancyGrid",
    "PlanResult",
    "any_angle_shortest_path",
    "any_angle_shortest_path_world",
    "astar",
    "costmap_astar",
    "geodesic_distance",
    "line_of_sight",
    "loop_optimize",
    "merge_turns",
    "orca_velocity",
    "path_metrics",
    "plan",
    "plan_world",
    "rect_obstacles",
    "segment_obstacles",
    "select_neighbors",
    "select_obstacle_edges",
    "theta_star",
    "walk_distance",
]
