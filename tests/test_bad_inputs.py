"""Every bad input gets a named error (issue 13): one table of cases, each a call that must raise the
given exception type with a message naming the problem -- the file, key, line or argument, what was
expected and (where there is one) what was given.

Layers: the map readers (ROS map_server YAML + PGM, Moving AI ``.map``), ``OccupancyGrid`` itself,
the planners' world points and cells, every agent's parameters (checked when the agent is built,
not at its first step), the env config, and the command line (``astarlab.evaluate.main`` returns 2
and prints the message). A case's regex is matched with ``re.search``; it is written from the
expected wording, not copied from the output.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from astarlab.agents import agent_params, make_agent
from astarlab.agents.collision_monitor import CollisionMonitor
from astarlab.agents.controller import RPPParams
from astarlab.agents.costmap import DynamicCostmap
from astarlab.agents.planner_agent import PlannerAgent
from astarlab.agents.registry import AGENT_NAMES
from astarlab.agents.rl import SubgoalTracker
from astarlab.agents.stop_and_turn import StopAndTurn
from astarlab.planners import GridFormatError, OccupancyGrid, plan, plan_world

PGM_2x2 = b"P5\n2 2\n255\n" + bytes([0, 254, 254, 0])
YAML_KEYS = {"image": "m.pgm", "resolution": "0.05", "origin": "[0.0, 0.0, 0.0]", "negate": "0",
             "occupied_thresh": "0.65", "free_thresh": "0.196"}


# ------------------------------------------------------------------------------------ builders
def ros(tmp: Path, pgm: bytes = PGM_2x2, **keys) -> Path:
    """Write m.pgm and m.yaml (map_saver's keys, ``keys`` replacing them; a value None drops the
    key, ``extra`` is appended as raw text)."""
    (tmp / "m.pgm").write_bytes(pgm)
    extra = keys.pop("extra", "")
    merged = {**YAML_KEYS, **keys}
    text = "".join(f"{k}: {v}\n" for k, v in merged.items() if v is not None) + extra
    (tmp / "m.yaml").write_text(text)
    return tmp / "m.yaml"


def read_ros(**keys):
    return lambda tmp: OccupancyGrid.from_ros_yaml(ros(tmp, **keys))


def read_pgm(pgm: bytes):
    return lambda tmp: OccupancyGrid.from_ros_yaml(ros(tmp, pgm=pgm))


def read_yaml_text(text: str):
    def call(tmp):
        (tmp / "m.yaml").write_text(text)
        return OccupancyGrid.from_ros_yaml(tmp / "m.yaml")

    return call


def read_movingai(text: str):
    def call(tmp):
        (tmp / "a.map").write_text(text)
        return OccupancyGrid.from_movingai(tmp / "a.map")

    return call


def image_is_a_directory(tmp):
    (tmp / "sub").mkdir()
    return OccupancyGrid.from_ros_yaml(ros(tmp, image="sub"))


def yaml_is_a_directory(tmp):
    (tmp / "d.yaml").mkdir()
    return OccupancyGrid.from_ros_yaml(tmp / "d.yaml")


def now(fn, *args, **kwargs):
    """A case calling ``fn(*args, **kwargs)`` (no files needed)."""
    return lambda tmp: fn(*args, **kwargs)


def _stub_env():
    """What an agent's constructor may read (no simulator needed to reject a parameter)."""
    cfg = {"v_max": 0.5, "w_max": 1.0, "dt": 0.1, "robot_radius": 0.2, "lidar_range": 8.0,
           "lidar_min_range": 0.12, "goal_tolerance": 0.25, "lidar_noise": 0.0}
    angles = np.linspace(-math.pi, math.pi, 36, endpoint=False)
    u = SimpleNamespace(config=cfg, lidar_angles=angles, static_map=None,
                        action_space=gym.spaces.Box(-1, 1, (2,), np.float32),
                        last_info={"step": 0, "time": 0.0, "pose": (0.0, 0.0, 0.0), "goal": (1.0, 0.0)})
    u.unwrapped = u
    return u


def agent(name, **params):
    return lambda tmp: make_agent(name, _stub_env(), **params)


def env_config(**kw):
    def call(tmp):
        from astarlab.envs.config import default_config, validate_config

        return validate_config({**default_config(), **kw})

    return call


def grid(occ=None, **kw):
    return OccupancyGrid(np.zeros((2, 2), bool) if occ is None else occ, **kw)


Z22 = np.zeros((2, 2))
OPEN4 = OccupancyGrid(np.zeros((4, 4), bool), 0.5)
G = GridFormatError
V = ValueError
MAP = r"m\.yaml: "
MAI = r"a\.map: "
TH01 = r" must be a finite number in \[0, 1\], got "
NEG = r"'negate' must be 0 or 1 \(or true/false\), got "
RES = r"'resolution' must be a finite number > 0, got "
ORI = r"'origin' must be a list \[x, y, yaw\] of numbers, got "
IMG = r"'image' must name an image file \(a path string\), got "
GE0 = r" must be a finite number >= 0, got "
BOOL = r" must be a bool \(true or false\), got "
MOVINGAI = "type octile\nheight {h}\nwidth {w}\nmap\n"

# (id, call(tmp_path), exception type, regex the message must match)
CASES = [
    # --------------------------------------------------------------- ROS map_server YAML: each key
    ("occupied_thresh-word", read_ros(occupied_thresh="high"), G,
     MAP + "'occupied_thresh'" + TH01 + "'high'"),
    ("free_thresh-word", read_ros(free_thresh="low"), G, MAP + "'free_thresh'" + TH01 + "'low'"),
    ("occupied_thresh-above-1", read_ros(occupied_thresh="1.5"), G,
     MAP + "'occupied_thresh'" + TH01 + r"1\.5"),
    ("free_thresh-negative", read_ros(free_thresh="-0.1"), G, MAP + "'free_thresh'" + TH01 + r"-0\.1"),
    ("occupied_thresh-nan", read_ros(occupied_thresh=".nan"), G, MAP + "'occupied_thresh'" + TH01 + "nan"),
    ("occupied_thresh-bool", read_ros(occupied_thresh="true"), G, MAP + "'occupied_thresh'" + TH01 + "True"),
    ("free-above-occupied", read_ros(free_thresh="0.7", occupied_thresh="0.6"), G,
     MAP + r"free_thresh 0\.7 exceeds occupied_thresh 0\.6"),
    ("negate-word", read_ros(negate="maybe"), G, MAP + NEG + "'maybe'"),
    ("negate-fraction", read_ros(negate="0.7"), G, MAP + NEG + r"0\.7"),
    ("negate-2", read_ros(negate="2"), G, MAP + NEG + "2"),
    ("resolution-word", read_ros(resolution="fine"), G, MAP + RES + "'fine'"),
    ("resolution-zero", read_ros(resolution="0"), G, MAP + RES + "0"),
    ("resolution-negative", read_ros(resolution="-0.05"), G, MAP + RES + r"-0\.05"),
    ("resolution-inf", read_ros(resolution=".inf"), G, MAP + RES + "inf"),
    ("resolution-bool", read_ros(resolution="true"), G, MAP + RES + "True"),
    ("origin-yaw-nan", read_ros(origin="[0.0, 0.0, .nan]"), G,
     MAP + r"'origin\[2\]' must be a finite number, got nan"),
    ("origin-yaw-nonzero", read_ros(origin="[0.0, 0.0, 0.5]"), G,
     MAP + r"'origin' yaw must be 0, got 0\.5: only axis-aligned maps are supported"),
    ("origin-one-element", read_ros(origin="[1.0]"), G, MAP + ORI + r"\[1\.0\]"),
    ("origin-four-elements", read_ros(origin="[1, 2, 0, 4]"), G, MAP + ORI + r"\[1, 2, 0, 4\]"),
    ("origin-scalar", read_ros(origin="5"), G, MAP + ORI + "5"),
    ("origin-x-word", read_ros(origin="[a, 0, 0]"), G,
     MAP + r"'origin\[0\]' must be a finite number, got 'a'"),
    ("origin-y-nan", read_ros(origin="[0, .nan, 0]"), G,
     MAP + r"'origin\[1\]' must be a finite number, got nan"),
    ("image-directory", image_is_a_directory, G,
     MAP + r"'image' must name an image file, got 'sub', which is a directory"),
    ("image-empty", read_ros(image="''"), G, MAP + IMG + "''"),
    ("image-list", read_ros(image="[a, b]"), G, MAP + IMG + r"\['a', 'b'\]"),
    ("image-key-missing", read_ros(image=None), G, MAP + "missing key 'image'"),
    ("resolution-key-missing", read_ros(resolution=None), G, MAP + "missing key 'resolution'"),
    ("origin-key-missing", read_ros(origin=None), G, MAP + "missing key 'origin'"),
    ("image-not-found", read_ros(image="other.pgm"), FileNotFoundError,
     r"other\.pgm: map image not found \(named by the YAML's 'image'\)"),
    ("mode-unknown", read_ros(extra="mode: fancy\n"), G,
     MAP + r"unknown mode 'fancy' \(trinary, scale or raw\)"),
    ("mode-number", read_ros(extra="mode: 5\n"), G, MAP + r"unknown mode 5 \(trinary, scale or raw\)"),
    ("key-typo", read_ros(occupied_thresh=None, extra="ocupied_thresh: 0.9\n"), G,
     MAP + r"unknown key 'ocupied_thresh' \(did you mean 'occupied_thresh'\?\)"),
    ("yaml-not-a-mapping", read_yaml_text("- a\n- b\n"), G,
     MAP + "expected a YAML mapping of map_server keys, got list"),
    ("yaml-invalid", read_yaml_text("image: [unclosed\n"), G, MAP + "not valid YAML"),
    ("yaml-missing", lambda tmp: OccupancyGrid.from_ros_yaml(tmp / "nope.yaml"), FileNotFoundError,
     r"nope\.yaml: map file not found"),
    ("yaml-is-a-directory", yaml_is_a_directory, G, r"d\.yaml: not a regular file"),
    ("unknown-policy", lambda tmp: OccupancyGrid.from_ros_yaml(ros(tmp), unknown="maybe"), V,
     "unknown must be 'occupied' or 'free', got 'maybe'"),
    # --------------------------------------------------------------- the image
    ("pgm-short", read_pgm(b"P5\n4 4\n255\n" + bytes(10)), G,
     r"m\.pgm: PGM data shorter than width x height \(4 x 4\): 10 of 16 bytes"),
    ("pgm-header", read_pgm(b"P5\n4 x\n255\n" + bytes(16)), G, r"m\.pgm: malformed PGM header"),
    ("pgm-maxval-zero", read_pgm(b"P5\n2 2\n0\n" + bytes(4)), G,
     r"m\.pgm: bad PGM size or maxval: 2 x 2, maxval 0"),
    ("p2-extra-values", read_pgm(b"P2\n2 1\n255\n0 0 7\n"), G,
     r"m\.pgm: PGM data longer than width x height \(2 x 1\): 3 values"),
    ("p2-negative", read_pgm(b"P2\n2 1\n255\n0 -5\n"), G, r"m\.pgm: P2 data holds a negative value -5"),
    ("p2-non-integer", read_pgm(b"P2\n2 1\n255\n0 x\n"), G, r"m\.pgm: P2 data holds a non-integer value"),
    ("p2-above-maxval", read_pgm(b"P2\n2 1\n100\n0 200\n"), G, r"m\.pgm: pixel value above maxval 100"),
    ("image-not-an-image", read_pgm(b"hello, not an image"), G, r"m\.pgm: unreadable map image"),
    # --------------------------------------------------------------- Moving AI .map
    ("movingai-row-too-long", read_movingai(MOVINGAI.format(h=2, w=4) + ".....\n....\n"), G,
     MAI + r"line 5 \(map row 0\) has 5 characters, the header's width is 4"),
    ("movingai-row-too-short", read_movingai(MOVINGAI.format(h=2, w=4) + "....\n...\n"), G,
     MAI + r"line 6 \(map row 1\) has 3 characters, the header's width is 4"),
    ("movingai-extra-rows", read_movingai(MOVINGAI.format(h=2, w=4) + "....\n....\n@@@@\n"), G,
     MAI + r"line 7 holds more map data than the header's height 2 \(1 extra lines\)"),
    ("movingai-too-few-rows", read_movingai(MOVINGAI.format(h=3, w=4) + "....\n....\n"), G,
     MAI + r"map data shorter than width x height \(4 x 3\): 2 rows of 3"),
    ("movingai-height-word", read_movingai(MOVINGAI.format(h="three", w=4) + "....\n"), G,
     MAI + "height/width are not integers"),
    ("movingai-no-width", read_movingai("type octile\nheight 1\nmap\n....\n"), G,
     MAI + "header lacks 'width'"),
    ("movingai-zero-height", read_movingai(MOVINGAI.format(h=0, w=4)), G,
     MAI + "height and width must be positive, got 0 x 4"),
    ("movingai-no-map-line", read_movingai("type octile\nheight 1\nwidth 4\n"), G,
     MAI + "no 'map' line ends the header"),
    ("movingai-terrain", read_movingai(MOVINGAI.format(h=1, w=2) + ".x\n"), G,
     MAI + r"unknown terrain character 'x' on line 5 \(row 0, column 1\); valid: "),
    ("movingai-repeated-key", read_movingai("type octile\nheight 1\nheight 2\nwidth 2\nmap\n..\n"), G,
     MAI + "header line 3 repeats 'height'"),
    ("movingai-malformed-header", read_movingai("type octile\nheight 1 2\nwidth 2\nmap\n..\n"), G,
     MAI + r"malformed header line 2: 'height 1 2' \(expected 'key value'\)"),
    # --------------------------------------------------------------- OccupancyGrid / from_array
    ("array-nan", now(OccupancyGrid.from_array, np.array([[0.0, np.nan]])), G,
     r"occupied holds NaN \(first at index \(0, 1\)\); a map cell is 0/1 or True/False"),
    ("array-fraction", now(OccupancyGrid.from_array, np.array([[0.0, 0.1]])), G,
     r"occupied must hold only 0/1 or True/False, got 0\.1 at index \(0, 1\) "
     r"\(for a numeric map pass threshold="),
    ("array-int-2", now(OccupancyGrid.from_array, np.array([[2, 0]])), G,
     r"occupied must hold only 0/1 or True/False, got 2 at index \(0, 0\)"),
    ("array-strings", now(OccupancyGrid.from_array, np.array([["#", "."]])), G,
     "occupied must be a bool or numeric array, got dtype <U1"),
    ("array-1d", now(OccupancyGrid.from_array, np.zeros(5)), G,
     r"occupied must be a non-empty 2-D array, got shape \(5,\)"),
    ("array-threshold-word", now(OccupancyGrid.from_array, Z22, threshold="x"), G,
     "threshold must be a finite number, got 'x'"),
    ("array-threshold-nan-cell", now(OccupancyGrid.from_array, np.array([[np.nan]]), threshold=0.5), G,
     "occupied holds NaN"),
    ("origin-three-tuple", now(OccupancyGrid.from_array, Z22, origin=(0, 0, 0)), G,
     r"origin must be an \(x, y\) pair of finite numbers, got \(0, 0, 0\)"),
    ("origin-scalar-arg", now(grid, origin=3.0), G,
     r"origin must be an \(x, y\) pair of finite numbers, got 3\.0"),
    ("origin-nan", now(OccupancyGrid.from_array, Z22, origin=(math.nan, 0)), G,
     "origin x must be a finite number, got nan"),
    ("resolution-arg-word", now(OccupancyGrid.from_array, Z22, resolution="x"), G,
     "resolution must be a finite number > 0, got 'x'"),
    ("resolution-arg-bool", now(OccupancyGrid.from_array, Z22, resolution=True), G,
     "resolution must be a finite number > 0, got True"),
    ("origin-yaw-arg", now(grid, origin_yaw=math.inf), G, "origin_yaw must be a finite number, got inf"),
    ("unknown-mask-shape", now(grid, unknown=np.zeros((3, 3), bool)), G,
     r"unknown mask shape \(3, 3\) does not match occupied shape \(2, 2\)"),
    ("unknown-mask-fraction", now(grid, np.zeros((1, 2), bool), unknown=[[0.5, 0]]), G,
     r"unknown must hold only 0/1 or True/False, got 0\.5"),
    ("inflate-word", lambda tmp: grid().inflate("x"), V, "inflation radius" + GE0 + "'x'"),
    ("inflate-negative", lambda tmp: grid(np.ones((2, 2), bool)).inflate(-1), V,
     "inflation radius" + GE0 + "-1"),
    ("inflate-distance-shape",
     lambda tmp: grid(np.ones((2, 2), bool)).inflate(0.5, distance=np.zeros((3, 1))),
     V, r"distance field shape \(3, 1\) does not match the grid's \(2, 2\)"),
    # --------------------------------------------------------------- planners: points and cells
    ("plan-world-string", now(plan_world, OPEN4, ("a", 1.0), (1.5, 1.5)), V,
     r"start must be a world \(x, y\) pair of numbers, got \('a', 1\.0\)"),
    ("plan-world-bool", now(plan_world, OPEN4, (True, 1.0), (1.5, 1.5)), V,
     r"start must be a world \(x, y\) pair of numbers, got \(True, 1\.0\)"),
    ("plan-world-nan", now(plan_world, OPEN4, (0.5, 0.5), (math.nan, 1.0)), V,
     r"goal must be finite, got \(nan, 1\.0\)"),
    ("plan-cell-bool", now(plan, OPEN4, (True, 0), (3, 3)), V,
     r"start must be a \(row, col\) pair of integers, got \(True, 0\)"),
    ("plan-cell-outside", now(plan, OPEN4, (0, 0), (9, 3)), V,
     r"goal cell \(9, 3\) is outside the grid \(rows 0\.\.3, cols 0\.\.3\)"),
    ("plan-unknown-method", now(plan, OPEN4, (0, 0), (3, 3), method="rrt"), V,
     "unknown method 'rrt'; valid: "),
    ("plan-unknown-option", now(plan, OPEN4, (0, 0), (3, 3), method="astar", speed=2), V,
     r"unknown option\(s\) speed for method 'astar'; valid: "),
    # --------------------------------------------------------------- agent parameters (at construction)
    ("max_path_deviation-word", agent("improved_astar", max_path_deviation="x"), V,
     "parameter max_path_deviation" + GE0 + "'x'"),
    ("pass_speed-negative", agent("improved_astar", pass_speed=-1), V, "parameter pass_speed" + GE0 + "-1"),
    ("stuck_time-nan", agent("astar", stuck_time=math.nan), V, "parameter stuck_time" + GE0 + "nan"),
    ("wait_global_period-none", agent("theta_star", wait_global_period=None), V,
     "parameter wait_global_period" + GE0 + "None"),
    ("block_stop_dist-word", agent("improved_astar", block_stop_dist="far"), V,
     "parameter block_stop_dist" + GE0 + "'far'"),
    ("max_obstacle_range-word", agent("improved_astar", max_obstacle_range="x"), V,
     "parameter max_obstacle_range" + GE0 + "'x'"),
    ("lateral_margin-negative", agent("improved_astar", lateral_margin=-1), V,
     "parameter lateral_margin" + GE0 + "-1"),
    ("backoff_speed-bool", agent("improved_astar", backoff_speed=True), V,
     "parameter backoff_speed" + GE0 + "True"),
    ("local_replan-string", agent("improved_astar", local_replan="yes"), V,
     "parameter local_replan" + BOOL + "'yes'"),
    ("optimize_splice-string", agent("improved_astar", optimize_splice="yes"), V,
     "parameter optimize_splice" + BOOL + "'yes'"),
    ("optimize_splice-astar", agent("astar", optimize_splice=True), V,
     "parameter optimize_splice needs method 'improved', got method 'astar'"),
    ("use_rotate_to_heading-int", agent("improved_astar", use_rotate_to_heading=1), V,
     "parameter use_rotate_to_heading" + BOOL + "1"),
    ("tracker-unknown", agent("improved_astar", tracker="carrot"), V,
     r"parameter tracker must be one of the valid trackers: \['pure_pursuit', 'stop_and_turn'\], "
     r"got 'carrot'"),
    ("method-unknown", lambda tmp: PlannerAgent(_stub_env(), method="dijkstra"), V,
     r"parameter method must be one of the valid methods: \['improved', 'astar', 'theta_star'\], "
     r"got 'dijkstra'"),
    ("plan_kwargs-string", agent("improved_astar", plan_kwargs="fast"), V,
     r"parameter plan_kwargs must be None or a dict of astarlab\.planners\.plan options, got 'fast'"),
    ("plan_kwargs-bad-weight", agent("astar", plan_kwargs={"weight": -1}), V,
     r"parameter plan_kwargs: weight must be a finite number .*, got -1"),
    ("plan_kwargs-unknown-option", agent("theta_star", plan_kwargs={"jump_points": True}), V,
     r"parameter plan_kwargs: unknown option\(s\) jump_points for method 'theta_star'"),
    ("arc_clearance-negative", agent("improved_astar", arc_clearance=-0.1), V,
     r"parameter arc_clearance must be None or a finite number >= 0, got -0\.1"),
    ("static_match_dist-word", agent("improved_astar", static_match_dist="x"), V,
     "parameter static_match_dist must be None or a finite number >= 0, got 'x'"),
    ("seed-negative", agent("improved_astar", seed=-1), V,
     "parameter seed must be None or an integer >= 0, got -1"),
    ("seed-float", agent("apf", seed=1.5), V, r"parameter seed must be None or an integer >= 0, got 1\.5"),
    ("random-seed-word", agent("random", seed="x"), V,
     "parameter seed must be None or an integer >= 0, got 'x'"),
    ("desired_linear_vel-zero", agent("improved_astar", desired_linear_vel=0), V,
     "parameter desired_linear_vel must be None or a finite number > 0, got 0"),
    ("rotate_angle-above-pi", agent("improved_astar", rotate_to_heading_min_angle=4), V,
     r"parameter rotate_to_heading_min_angle must be a finite number in \[0, 3\.14159\d*\], got 4"),
    ("min_clearance_lookahead-zero", agent("improved_astar", min_clearance_lookahead_dist=0), V,
     "parameter min_clearance_lookahead_dist must be a finite number > 0, got 0"),
    ("lookahead-min-above-max", agent("improved_astar", min_lookahead_dist=2.0), V,
     r"min_lookahead_dist 2\.0 exceeds max_lookahead_dist 0\.9"),
    ("apf-k_att-zero", agent("apf", k_att=0), V, "parameter k_att must be a finite number > 0, got 0"),
    ("apf-sectors-fraction", agent("apf", sectors=2.5), V,
     r"parameter sectors must be an integer >= 1, got 2\.5"),
    ("apf-escape-unknown", agent("apf", escape="teleport"), V,
     r"parameter escape must be one of the valid escapes: \['wall_follow', 'random_walk'\], got 'teleport'"),
    ("apf-eta-negative", agent("apf", eta=-0.1), V, r"parameter eta" + GE0 + r"-0\.1"),
    ("agent-unknown-parameter", agent("improved_astar", lookahed_dist=0.5), V,
     r"unknown parameter\(s\) \['lookahed_dist'\] for agent 'improved_astar'; "
     r"valid parameters: .*lookahead_dist"),
    ("agent-unknown-name", agent("dijkstra"), V, "unknown agent 'dijkstra'; valid agents: .*improved_astar"),
    ("agent-fixed-parameter", agent("astar", method="improved"), V,
     r"parameter\(s\) \['method'\] of agent 'astar' are fixed by its name"),
    # --------------------------------------------------------------- the agents' parts built directly
    ("rpp-bool", now(RPPParams, use_rotate_to_heading="yes"), V,
     "RPP parameter use_rotate_to_heading" + BOOL + "'yes'"),
    ("rpp-lookahead-zero", now(RPPParams, lookahead_dist=0), V,
     "RPP parameter lookahead_dist must be a finite number > 0, got 0"),
    ("monitor-dt-zero", now(CollisionMonitor, 0.2, 0.0, np.zeros(4), 5.0), V,
     r"dt must be a finite number > 0, got 0\.0"),
    ("monitor-parameter-negative", now(CollisionMonitor, 0.2, 0.1, np.zeros(4), 5.0, stop_dist=-0.1), V,
     "parameter stop_dist" + GE0 + r"-0\.1"),
    ("monitor-unknown-parameter", now(CollisionMonitor, 0.2, 0.1, np.zeros(4), 5.0, stop_distance=0.1), V,
     r"unknown collision monitor parameters \['stop_distance'\]"),
    ("stop-and-turn-negative", now(StopAndTurn, None, vertex_xy_tolerance=-1), V,
     "stop-and-turn parameter vertex_xy_tolerance" + GE0 + "-1"),
    ("costmap-radius-word", now(DynamicCostmap, OPEN4, robot_radius="x"), V,
     "costmap robot_radius" + GE0 + "'x'"),
    ("costmap-not-a-grid", now(DynamicCostmap, np.zeros((4, 4))), TypeError,
     "static_map must be an OccupancyGrid, got ndarray"),
    ("subgoal-lookahead-zero", now(SubgoalTracker, lookahead=0.0), V,
     r"subgoal lookahead must be a finite number > 0, got 0\.0"),
    ("subgoal-method-unknown", now(SubgoalTracker, method="rrt"), V,
     r"subgoal method must be one of the valid methods: \['improved', 'astar', 'theta_star'\], got 'rrt'"),
    # --------------------------------------------------------------- env config (already named)
    ("config-dt-bool", env_config(dt=True), V, r"config 'dt' must be a finite number > 0(\.0)?, got True"),
    ("config-lidar_beams-fraction", env_config(lidar_beams=2.5), V,
     r"config 'lidar_beams' must be an integer >= 1, got 2\.5"),
    ("config-lidar_range-negative", env_config(lidar_range=-1.0), V,
     r"config 'lidar_range' must be a finite number > 0(\.0)?, got -1\.0"),
]


@pytest.mark.parametrize("call, exc, pattern", [pytest.param(c, e, p, id=i) for i, c, e, p in CASES])
def test_bad_input_gets_a_named_error(tmp_path, call, exc, pattern):
    with pytest.raises(exc) as info:
        call(tmp_path)
    assert re.search(pattern, str(info.value)), f"message {str(info.value)!r} does not match {pattern!r}"


def test_the_table_is_large_and_its_ids_unique():
    ids = [c[0] for c in CASES]
    assert len(ids) >= 60 and len(set(ids)) == len(ids)


# ------------------------------------------------------------------------------ valid inputs still load
def test_valid_variants_of_the_bad_cases_still_load(tmp_path):
    """The accepted forms next to the rejected ones: negate as a YAML bool, a 2-element origin,
    integer thresholds, trailing blanks in a Moving AI file, 0/1 numeric arrays, a threshold."""
    g = OccupancyGrid.from_ros_yaml(ros(tmp_path, negate="true", origin="[1, 2]", occupied_thresh="1",
                                        free_thresh="0"))
    assert g.origin == (1.0, 2.0) and g.origin_yaw == 0.0 and g.resolution == 0.05
    # p > 1 never holds, p < 0 never: every pixel is unknown, so occupied by default
    assert g.occupied.all() and g.unknown.all()
    (tmp_path / "a.map").write_text(MOVINGAI.format(h=2, w=3) + ".@.  \n...\n\n\n")
    m = OccupancyGrid.from_movingai(tmp_path / "a.map")
    assert m.occupied.tolist() == [[False, True, False], [False, False, False]]
    assert OccupancyGrid.from_array(np.array([[0.0, 1.0]])).occupied.tolist() == [[False, True]]
    probs = np.array([[0.1, 0.65, 0.9]])
    assert OccupancyGrid.from_array(probs, threshold=0.65).occupied.tolist() == [[False, False, True]]


def test_every_agent_parameter_has_a_rule_and_the_defaults_pass():
    for name in AGENT_NAMES:
        if name in ("ppo", "sac", "sb3"):  # need a checkpoint; their rules are checked below
            continue
        cls = type(make_agent(name, _stub_env()))
        assert set(agent_params(name)) <= set(cls.RULES) == set(cls.PARAMS), name
    from astarlab.agents.rl import SB3Agent

    assert set(SB3Agent.RULES) == set(SB3Agent.PARAMS)
    with pytest.raises(ValueError, match=r"parameter deterministic must be a bool \(true or false\), got"):
        SB3Agent.resolve_params({"deterministic": "no"})


# ------------------------------------------------------------------------------ the command line
@pytest.mark.parametrize(
    "spec, pattern",
    [
        ("improved_astar:max_path_deviation=x",
         r"agent 'improved_astar:max_path_deviation=x': "
         r"parameter max_path_deviation must be a finite number >= 0"),
        ("improved_astar:pass_speed=-1", r"parameter pass_speed must be a finite number >= 0, got -1"),
        ("apf:escape=teleport", r"parameter escape must be one of the valid escapes"),
    ],
    ids=["max_path_deviation", "pass_speed", "apf-escape"],
)
def test_cli_rejects_a_bad_agent_spec_before_running(tmp_path, capsys, spec, pattern):
    from astarlab.evaluate import main

    out = tmp_path / "out"
    rc = main(["--agents", spec, "--episodes", "1", "--humans", "0", "--out", str(out), "--no-plots"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert re.search(pattern, err), err
    assert not (out / "episodes.csv").exists()


def test_cli_rejects_a_bad_map_file(tmp_path, capsys):
    from astarlab.evaluate import main

    path = ros(tmp_path, negate="maybe")
    argv = ["--scenario", f"ros:{path}", "--agents", "astar", "--episodes", "1", "--out", str(tmp_path / "o")]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert re.search(r"m\.yaml: 'negate' must be 0 or 1 \(or true/false\), got 'maybe'", err), err
