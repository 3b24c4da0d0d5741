"""``AStarLab-v0``: a diff-drive robot with a 360-degree lidar in a lab full of furniture and people."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..planners.geometry import wrap_angle
from . import scenarios as _sc
from .config import RENDER_MODES, default_config, episode_config, make_config
from .observation import GOAL_DISTANCE_CAP, dict_observation_space, flat_observation_space
from .reward import GeodesicPotential, Reward, geodesic_field, min_gap

__all__ = ["AStarLabEnv", "EpisodeEnded", "OUTCOMES", "default_config"]

OUTCOMES = ("running", "success", "collision_obstacle", "collision_human", "timeout")


class EpisodeEnded(gym.error.ResetNeeded, RuntimeError):
    """``step()`` after the episode ended (terminated or truncated): call ``reset()`` first.

    A :class:`gymnasium.error.ResetNeeded` (what ``OrderEnforcing`` raises for a step before
    any reset) and a :class:`RuntimeError`."""


def _human_specs(humans, extent) -> list:
    """The reset option ``humans`` (``None`` or a list of HumanSpec / dicts of their fields) as
    HumanSpecs whose waypoints lie inside the map ``extent`` ``(x0, x1, y0, y1)``."""
    if humans is None:
        humans = []
    if not isinstance(humans, (list, tuple)):
        raise ValueError(
            f"reset option 'humans' must be a list of HumanSpec (or []), got {type(humans).__name__}"
        )
    specs = []
    for i, h in enumerate(humans):
        if isinstance(h, dict):
            try:
                h = _sc.HumanSpec(**h)
            except (TypeError, ValueError) as exc:
                raise ValueError(
                    f"reset option 'humans'[{i}]: {exc} (fields: route, speed, behaviour, loop, start_delay)"
                ) from None
        if not isinstance(h, _sc.HumanSpec):
            raise ValueError(
                f"reset option 'humans'[{i}] must be a HumanSpec or a dict of its fields, got {h!r}"
            )
        x0, x1, y0, y1 = extent
        r = h.route
        out = np.flatnonzero((r[:, 0] <= x0) | (r[:, 0] >= x1) | (r[:, 1] <= y0) | (r[:, 1] >= y1))
        if out.size:
            raise ValueError(
                f"reset option 'humans'[{i}]: waypoint {tuple(float(v) for v in r[out[0]])} lies outside "
                f"the map (x in [{x0:.3f}, {x1:.3f}], y in [{y0:.3f}, {y1:.3f}])"
            )
        specs.append(h)
    return specs


def _warn_if_crowd_short(cfg: dict, placed: int) -> None:
    """Warn when the scenario placed fewer people than ``num_humans`` asked for."""
    asked = int(cfg["num_humans"])
    if placed < asked:
        hr = float(cfg["human_radius"])
        near = max(float(cfg["human_min_start_distance"]), hr + float(cfg["robot_radius"]) + 0.1)
        warnings.warn(
            f"AStarLab-v0: placed {placed} of the {asked} people asked for (num_humans={asked}): "
            f"no more fit in the robot's part of the {cfg['scenario']!r} map with "
            f"human_radius={hr:g} m, {2 * hr + 0.2:g} m apart and at least "
            f"{near:g} m from the robot's start; "
            f"info['num_humans'] is the number placed",
            UserWarning,
            stacklevel=3,
        )


class AStarLabEnv(gym.Env):
    """
    ## Description

    A differential-drive robot (a disc of radius 0.2 m) must reach a goal in a cluttered
    laboratory -- by default the paper's 10 m x 7 m lab of desks, shelves, pillars and
    0.8 m doors -- while people walk around it (Helbing & Molnar's social force model,
    routed through free space). The world is a pymunk 7 simulation
    (:class:`~astarlab.envs.world.World`); the robot senses with a single-line 360-degree
    lidar cast exactly against walls and people. Scenarios: ``"lab"``, ``"random"``
    (procedural rooms and corridors), ``"crossing"`` (the paper's Table 3 set-up: a
    person crosses the robot's route, five fixed variants), ``"circle_crossing"`` and
    ``"square_crossing"`` (CrowdNav's test scenarios, Chen et al., ICRA 2019: an open square
    floor, the robot from (0, -4) to (0, 4), people on a 4 m circle walking to the antipodal
    point, or between the two sides of a 10 m square) and ``"ros:<map.yaml>"`` (any ROS
    map_server map); see :mod:`astarlab.envs.scenarios`.

    What a policy may use. A planner policy may read the **static map**
    (``env.unwrapped.static_map``, the un-inflated
    :class:`~astarlab.planners.OccupancyGrid`, fixed for the episode once ``reset``
    returns), its own **pose** (localization: ``info["pose"]``), the **lidar** and the
    **goal** (``info["goal"]`` in the world frame, ``obs["goal"]`` in the robot frame).
    It must never read people's states: ``env.unwrapped.human_positions()`` exists for
    the evaluation harness and the renderer only; people are to be detected through
    the lidar.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: ``v = a[0] * v_max`` (m/s; **reverse is allowed**) and
    ``w = a[1] * w_max`` (rad/s, counter-clockwise positive). Values outside [-1, 1] are
    clipped; the world then applies the acceleration limits ``a_max`` (m/s^2) and
    ``alpha_max`` (rad/s^2). A NaN or infinite action raises ``ValueError``.

    ## Observation Space

    ``observation="dict"`` (the default): a ``Dict`` of float32 boxes:

    * ``"lidar"``, shape ``(lidar_beams,)``, bounds [0, 1]: ranges / ``lidar_range``
      (no return = 1.0; the ratio is taken in float64 and clipped to [0, 1] before the
      cast, so every part of every observation lies in ``observation_space``);
    * ``"goal"``, shape ``(2,)``, bounds [0, 30] x [-pi, pi]: Euclidean distance to the
      goal (m, capped at 30) and its bearing (rad) in the robot frame;
    * ``"velocity"``, shape ``(2,)``, bounds [-v_max, v_max] x [-w_max, w_max]: the
      executed ``(v, w)`` after the acceleration limits.

    Beam ``i`` points at ``-pi + 2 pi i / lidar_beams`` rad from the heading
    (counter-clockwise; ``env.unwrapped.lidar_angles``). Readings are clipped to
    ``[lidar_min_range, lidar_range]``; ``lidar_noise`` adds Gaussian noise (std, m)
    before clipping, drawn from the env's seeded generator.

    ``observation="flat"``: one float32 ``Box`` of ``lidar_beams + 4`` values, the same
    parts concatenated in the fixed order ``goal`` (distance, bearing), ``lidar`` (beam 0
    first), ``velocity`` (v, w) -- :data:`astarlab.envs.FLAT_ORDER`, the Dict's own key
    order, so it equals ``gymnasium.spaces.flatten`` of the dict observation -- with the
    parts' bounds concatenated the same way (for ``NormalizeObservation``, ``MlpPolicy`` and
    libraries without Dict support). ``env.unwrapped.dict_observation_space`` is the Dict in
    either mode; :func:`astarlab.envs.flatten_observation` /
    :func:`~astarlab.envs.unflatten_observation` convert between the two (a dict-trained
    policy on a flat env, or back). ``observation`` defines the space, so it is fixed at make
    time: a different value in ``reset(options=...)`` raises ``ValueError``.

    ## Rewards

    Each step's reward is the sum of the terms reported in ``info["reward_terms"]``:

    * ``progress = reward_progress * (d_prev - d_now)``: potential-based shaping on the
      geodesic distance to the goal ``d`` (a distance field computed once per reset by
      :func:`astarlab.planners.geodesic_distance` on the map inflated by
      ``robot_radius`` and coarsened to ``distance_field_cell``; bilinear lookup that
      skips cells the robot's centre cannot reach, or the nearest reachable value within
      0.5 m plus the distance to it, clipped at the field's maximum);
    * ``success = reward_success`` (+10) on reaching the goal;
    * ``collision = reward_collision`` (-10) on touching a wall or a person;
    * ``time = reward_time * dt`` (-0.01 per step);
    * ``intrusion = reward_intrusion * (1 - s / intrusion_distance)`` while the surface
      distance ``s`` to the nearest person is below ``intrusion_distance`` (0.45 m);
      set ``reward_intrusion=0`` to disable.

    ## Starting State

    The scenario's start pose (at rest) and goal -- for ``"lab"``, ``"random"`` and
    ``"ros:"`` both drawn uniformly from cells free after inflating the map by
    ``robot_radius + safety_margin``, in one connected component, at least
    ``min_goal_distance`` apart (a component smaller than that warns and draws from its
    farther half); people at their routes' starts, at least
    ``human_min_start_distance`` from the robot. ``"crossing"`` always starts at
    (-4, 0) heading +x with the goal at (4, 0) and has exactly its one scripted person
    (``num_humans`` is ignored there). ``"circle_crossing"`` / ``"square_crossing"`` start at
    (0, -r) heading +y with the goal at (0, r), ``r = crowd_circle_radius`` (4 m), on an open
    floor centred on the origin whose border walls lie at least 3 m beyond every start and
    goal; people are placed by CrowdNav's rules (a start on the circle with +-v/2 noise in x
    and y walking to its antipode, or a random point of one side of the
    ``crowd_square_width`` square walking to a random point of the other), redrawn when
    closer than the two radii + 0.2 m to the robot's start or goal or to earlier people; they
    stop at their goals. When fewer people fit than ``num_humans`` asks
    for (the robot's part of the map is full at the people's spacing, or ``human_radius``
    is too wide for its passages), the env places those that fit, warns (a
    ``UserWarning`` saying how many were placed of how many asked) and reports the count
    in ``info["num_humans"]``. ``reset(options=...)`` can fix
    ``"start"`` ``(x, y, theta)``, ``"goal"`` ``(x, y)``, ``"humans"`` (a list of
    :class:`~astarlab.envs.scenarios.HumanSpec` or dicts of its fields, waypoints inside
    the map; ``[]`` for none), ``"scenario"`` and
    any config key except the space-defining ones (``observation``, ``lidar_beams``,
    ``v_max``, ``w_max``, ``render_mode``, ``render_size``), for that episode only. A start or goal
    in a wall, or an unreachable goal, raises ``ValueError``.

    ## Episode End

    * Termination: success (robot centre within ``goal_tolerance`` of the goal) or a
      collision with an obstacle or a person (pymunk ``Space.on_collision``).
    * Truncation: after ``max_episode_seconds`` of simulated time (60 s = 600 steps),
      enforced by the env itself (``info["outcome"] == "timeout"``); the registration
      adds no ``TimeLimit`` wrapper.
    * ``step()`` after the episode ended (terminated or truncated) raises
      :class:`EpisodeEnded` (a :class:`gymnasium.error.ResetNeeded` and a
      ``RuntimeError``): call ``reset()``. Gymnasium's and SB3's vector envs reset
      finished sub-envs themselves.

    ``info`` holds ``"outcome"`` (``"running"``, ``"success"``, ``"collision_obstacle"``,
    ``"collision_human"``, ``"timeout"``), ``"is_success"``, ``"pose"`` ``(x, y,
    theta)``, ``"velocity"`` ``(v, w)``, ``"goal"`` ``(x, y)``, ``"time"`` (simulated s),
    ``"step"``, ``"geodesic_distance"``, ``"min_obstacle_distance"`` and
    ``"min_human_distance"`` (robot surface to the nearest wall / person surface, m;
    ``inf`` without people), ``"num_humans"`` (people in the episode) and
    ``"reward_terms"``. Nothing in it depends on wall-clock
    time.

    ## Arguments

    ```python
    import gymnasium as gym
    import astarlab  # registers AStarLab-v0 (or use "astarlab:AStarLab-v0")
    env = gym.make("AStarLab-v0", scenario="lab", num_humans=5, lidar_beams=360,
                   render_mode="rgb_array")
    ```

    Every key of :func:`default_config` is a make kwarg (or pass ``config={...}``):
    ``scenario``, ``num_humans``, ``human_speed``, ``human_radius``, ``human_behaviour``,
    ``humans_react_to_robot``, ``human_min_start_distance``, ``crossing_variant``,
    ``social_force``, ``human_policy`` (how people move: ``"social_force"``, Helbing & Molnar's
    model, the default, or ``"orca"``, van den Berg et al.'s ORCA as CrowdNav's people, with the
    walls as obstacles and the robot a non-reciprocating neighbour when
    ``humans_react_to_robot``), ``crowd_circle_radius``, ``crowd_square_width``,
    ``safety_margin``, ``min_goal_distance``, ``lidar_beams``,
    ``lidar_range``, ``lidar_min_range``, ``lidar_noise``, ``observation`` (``"dict"`` or
    ``"flat"``), ``robot_radius``, ``v_max``,
    ``w_max``, ``a_max``, ``alpha_max``, ``dt``, ``substeps``, ``max_episode_seconds``,
    ``goal_tolerance``, the ``reward_*`` weights, ``intrusion_distance``,
    ``distance_field_cell``, ``render_mode`` (``None``, ``"rgb_array"``, ``"human"``) and
    ``render_size`` (longest side of a frame, px). Unknown keys and bad values raise
    ``ValueError`` naming them. The robot must travel less than its radius per physics
    step, ``v_max * dt / substeps < robot_radius`` (else it could jump through a wall
    between two collision checks); the error names the bound and the ``substeps`` that
    would do.

    **Scenario presets.** A scenario may bring config values
    (:data:`astarlab.envs.scenarios.SCENARIO_PRESETS`): the CrowdNav scenarios bring CrowdNav's
    people -- ``num_humans=5``, ``human_radius=0.3``, ``human_speed=(1.0, 1.0)``,
    ``human_policy="orca"``, ``humans_react_to_robot=False`` -- and ``max_episode_seconds=25``.
    A preset value applies only to keys the user did not set (make kwargs or the ``config``
    dict, even when set to the default value), as highway-env merges its ``default_config``
    with the user's: ``gym.make("AStarLab-v0", scenario="circle_crossing", v_max=1.0)`` gets
    CrowdNav's people and 25 s with the user's ``v_max``. ``reset(options={"scenario": ...})``
    swaps the presets for that episode (keys set by the user or in the options are kept). The
    robot's own ``v_max``, ``robot_radius`` and ``goal_tolerance`` are never in a preset.

    ## Version History

    * v0: Initial version.
    * v0 (issue 13, same id; same dynamics): the lidar ratio is taken in float64 and
      clipped to the declared [0, 1] (float32 factors gave readings of 1.0000001 and
      could differ in the last bit); ``step()`` after the end
      raises :class:`EpisodeEnded` instead of simulating on; configs that could tunnel
      (``v_max * dt / substeps >= robot_radius``) are rejected; a crowd that does not fit
      warns and ``info["num_humans"]`` gives the count placed, so does an unreachable
      ``min_goal_distance``; a ROS map's cache is keyed on the YAML and its image; bad
      ``social_force`` values fail at make time, bad ``humans`` reset options (missing
      fields, non-bool ``loop``, waypoints outside the map) with errors naming them.
    * v0 (issue 14, same id; same dynamics, the default observation unchanged): config key
      ``observation="flat"``, one Box of goal, lidar, velocity (:data:`~astarlab.envs.FLAT_ORDER`).
    * v0 (issue 16, same id; the default dynamics unchanged): config key ``human_policy="orca"``
      moves the people by ORCA (:mod:`astarlab.envs.people.orca`) instead of the social force;
      scenarios ``"circle_crossing"`` and ``"square_crossing"`` (CrowdNav's protocol) with
      scenario presets applied to the keys the user did not set.
    * v0 (session 13, same id; the default dynamics unchanged): ``social_force`` parameter
      ``give_up_after`` (0, off): from that consecutive stuck event on with the robot in its way, a
      person walks on to the first later waypoint it can reach round the robot.
    """

    metadata = {"render_modes": RENDER_MODES, "render_fps": 10}

    def __init__(self, config: dict | None = None, render_mode: str | None = None, **kwargs):
        super().__init__()
        base = make_config(config, render_mode, kwargs)
        self._base_config = base
        self.config = dict(base)
        self.render_mode = base["render_mode"]

        beams = int(base["lidar_beams"])
        self.lidar_angles = -math.pi + 2.0 * math.pi * np.arange(beams, dtype=np.float64) / beams
        self.lidar_angles.flags.writeable = False
        vm, wm = float(base["v_max"]), float(base["w_max"])
        self._v_max, self._w_max = vm, wm
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        #: the ``observation="dict"`` space, also in a flat env (for ``gymnasium.spaces.unflatten``)
        self.dict_observation_space = dict_observation_space(beams, vm, wm)
        self._flat = base["observation"] == "flat"
        self.observation_space = (
            flat_observation_space(self.dict_observation_space) if self._flat else self.dict_observation_space
        )
        self.world = None
        self._world_key = None
        self.scenario = None
        self.static_map = None
        self.goal = None
        self.last_info: dict = {}
        self._path_overlay = None
        self._renderer = None
        self._human_view = None
        self._potential = None
        self._reward = None
        self._ready = False

    # -------------------------------------------------------------- helpers
    @staticmethod
    def default_config() -> dict:
        return default_config()

    def _episode_config(self, options: dict | None) -> tuple[dict, dict]:
        return episode_config(self._base_config, options)

    def _get_world(self, grid, cfg):
        key = (
            id(grid),
            float(cfg["robot_radius"]),
            float(cfg["dt"]),
            int(cfg["substeps"]),
            float(cfg["a_max"]),
            float(cfg["alpha_max"]),
            float(cfg["human_radius"]),
            bool(cfg["humans_react_to_robot"]),
            repr(cfg["social_force"]),
            str(cfg["human_policy"]),
        )
        if self.world is None or self._world_key != key or self.world.grid is not grid:
            from .world import World

            self.world = World(
                grid,
                robot_radius=key[1],
                dt=key[2],
                substeps=key[3],
                v_max=self._v_max,
                w_max=self._w_max,
                a_max=key[4],
                alpha_max=key[5],
                human_radius=key[6],
                humans_react_to_robot=key[7],
                social_force=cfg["social_force"],
                human_policy=key[9],
            )
            self._world_key = key
        return self.world

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        cfg, extra = self._episode_config(options)
        rng = self.np_random
        s1, s2 = (int(v) for v in rng.integers(0, 2**63 - 1, size=2))
        scen_rng = np.random.default_rng(s1)
        self._noise_rng = np.random.default_rng(s2)
        scenario = _sc.make_scenario(
            cfg["scenario"], scen_rng, cfg, start=extra.get("start"), goal=extra.get("goal")
        )
        if "humans" in extra:
            scenario.humans = _human_specs(extra["humans"], scenario.grid.extent)
        elif cfg["scenario"] != "crossing":
            _warn_if_crowd_short(cfg, len(scenario.humans))
        grid = scenario.grid
        radius = float(cfg["robot_radius"])
        cg, (field, cap) = geodesic_field(grid, scenario.goal, radius, float(cfg["distance_field_cell"]))
        scell = tuple(int(v) for v in cg.world_to_cell(scenario.start[:2]))
        if not field[scell] < math.inf:
            raise ValueError(
                f"goal {scenario.goal} is not reachable from start {scenario.start[:2]} "
                f"on the map inflated by the robot radius {radius} m"
            )
        world = self._get_world(grid, cfg)
        world.reset(scenario.start, scenario.humans, scen_rng)

        self.config = cfg
        self.scenario = scenario
        self.static_map = grid
        self.goal = (float(scenario.goal[0]), float(scenario.goal[1]))
        self._potential = GeodesicPotential(cg, field, cap)
        self._reward = Reward(cfg)
        self._dt = float(cfg["dt"])
        self._max_steps = max(1, int(math.ceil(float(cfg["max_episode_seconds"]) / self._dt - 1e-9)))
        self._range = float(cfg["lidar_range"])
        self._range_min = float(cfg["lidar_min_range"])
        self._inv_range = 1.0 / self._range
        self._noise = float(cfg["lidar_noise"])
        self._tol = float(cfg["goal_tolerance"])
        self._has_humans = world.num_humans > 0
        self._r_sum = float(cfg["robot_radius"]) + world.human_radius
        self._dh = self._human_gap()
        self._path_overlay = None
        self._steps = 0
        x, y, _ = world.robot_pose
        self._phi = self._potential(x, y)
        self._done = False
        self._ready = True
        obs = self._observe()
        info = self._make_info("running", False, None)
        self.last_info = info
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _observe(self) -> dict | np.ndarray:
        world = self.world
        r = world.lidar(self.lidar_angles, self._range_min, self._range)
        if self._noise > 0.0:
            r = np.clip(
                r + self._noise_rng.normal(0.0, self._noise, r.shape[0]), self._range_min, self._range
            )
        # float64 ratio clipped to the Box's [0, 1] before the cast: float32 factors could
        # round the no-return reading to 1.0000001 (e.g. lidar_range=0.85); rounding to
        # float32 is monotone, so a value <= 1.0 stays <= 1.0
        lidar = np.minimum(r * self._inv_range, 1.0).astype(np.float32)
        self._last_ranges = r
        x, y, th = world.robot_pose
        dx = self.goal[0] - x
        dy = self.goal[1] - y
        dist = math.hypot(dx, dy)
        bearing = wrap_angle(math.atan2(dy, dx) - th)
        v, w = world.robot_velocity
        vm, wm = self._v_max, self._w_max
        v = vm if v > vm else (-vm if v < -vm else v)
        w = wm if w > wm else (-wm if w < -wm else w)
        self._goal_dist = dist
        goal = np.array((dist if dist < GOAL_DISTANCE_CAP else GOAL_DISTANCE_CAP, bearing), dtype=np.float32)
        velocity = np.array((v, w), dtype=np.float32)
        if self._flat:  # observation.FLAT_ORDER
            return np.concatenate((goal, lidar, velocity))
        return {"lidar": lidar, "goal": goal, "velocity": velocity}

    def _make_info(self, outcome: str, success: bool, terms: dict | None) -> dict:
        world = self.world
        x, y, th = world.robot_pose
        v, w = world.robot_velocity
        return {
            "outcome": outcome,
            "is_success": success,
            "pose": (x, y, th),
            "velocity": (float(v), float(w)),
            "goal": self.goal,
            "time": self._steps * self._dt,
            "step": self._steps,
            "geodesic_distance": self._phi,
            "min_obstacle_distance": world.nearest_obstacle_distance(),
            "min_human_distance": self._dh,
            "num_humans": world.num_humans,
            "reward_terms": terms
            if terms is not None
            else {"progress": 0.0, "success": 0.0, "collision": 0.0, "time": 0.0, "intrusion": 0.0},
        }

    def step(self, action):
        if not self._ready:
            raise RuntimeError("AStarLabEnv.step called before reset()")
        if self._done:
            raise EpisodeEnded(
                f"AStarLabEnv.step called after the episode ended (outcome "
                f"{self.last_info['outcome']!r} at step {self._steps}); call reset() first"
            )
        try:
            a = action if type(action) is np.ndarray else np.asarray(action, dtype=np.float64)
            if a.shape != (2,):
                a = a.reshape(2)
            a0 = float(a[0])
            a1 = float(a[1])
        except (TypeError, ValueError):
            raise ValueError(f"action must be 2 numbers (v, w) in [-1, 1], got {action!r}") from None
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(f"action must be finite, got {action!r} (NaN or inf)")
        a0 = 1.0 if a0 > 1.0 else (-1.0 if a0 < -1.0 else a0)
        a1 = 1.0 if a1 > 1.0 else (-1.0 if a1 < -1.0 else a1)
        world = self.world
        world.step(a0 * self._v_max, a1 * self._w_max)
        self._steps += 1
        obs = self._observe()
        x, y, _ = world.robot_pose
        phi = self._potential(x, y)
        dh = self._dh = self._human_gap()
        success = False
        terminated = True
        if world.collided_human:
            outcome = "collision_human"
        elif world.collided_obstacle:
            outcome = "collision_obstacle"
        elif self._goal_dist <= self._tol:
            outcome = "success"
            success = True
        else:
            terminated = False
            outcome = "timeout" if self._steps >= self._max_steps else "running"
        truncated = outcome == "timeout"
        self._done = terminated or truncated
        reward, terms = self._reward.step(self._phi, phi, dh, outcome)
        self._phi = phi
        info = self._make_info(outcome, success, terms)
        self.last_info = info
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), terminated, truncated, info

    def _human_gap(self) -> float:
        """Robot surface to the nearest person's surface (m; ``inf`` without people)."""
        if not self._has_humans:
            return math.inf
        x, y, _ = self.world.robot_pose
        return min_gap(self.world.human_positions, x, y, self._r_sum)

    # ------------------------------------------------------------ accessors
    def human_positions(self) -> np.ndarray:
        """People's centres ``(H, 2)`` -- for the evaluation harness and rendering only;
        agents must not read it (see the class docstring)."""
        if self.world is None:
            return np.zeros((0, 2))
        return self.world.human_positions

    def set_path_overlay(self, points) -> None:
        """Draw ``points`` (``N x 2`` world coordinates, or ``None`` to clear) on rendered frames."""
        if points is None:
            self._path_overlay = None
            return
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ValueError(f"path overlay must be an N x 2 array of world points, got shape {p.shape}")
        self._path_overlay = p.copy()

    # ------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                "Set render_mode at make time, e.g. gym.make('AStarLab-v0', render_mode='rgb_array')"
            )
            return None
        if not self._ready:
            raise RuntimeError("AStarLabEnv.render called before reset()")
        frame = self._frame()
        if self.render_mode == "rgb_array":
            return frame
        from .render import HumanWindow

        if self._human_view is None:
            self._human_view = HumanWindow(title="AStarLab-v0", fps=self.metadata["render_fps"])
        self._human_view.show(frame)
        return None

    def _frame(self) -> np.ndarray:
        from .render import Renderer

        grid = self.static_map
        r = self._renderer
        if r is None or r.grid is not grid or r.robot_radius != float(self.config["robot_radius"]):
            r = self._renderer = Renderer(
                grid,
                size=int(self._base_config["render_size"]),
                robot_radius=float(self.config["robot_radius"]),
            )
        world = self.world
        x, y, th = world.robot_pose
        rr = self._last_ranges
        hit = rr < self._range
        ang = self.lidar_angles[hit] + th
        hits = np.stack([x + rr[hit] * np.cos(ang), y + rr[hit] * np.sin(ang)], axis=1)
        return r.draw(
            pose=(x, y, th),
            goal=self.goal,
            goal_tolerance=self._tol,
            humans=world.human_positions,
            human_radius=world.human_radius,
            lidar_hits=hits,
            path=self._path_overlay,
        )

    def close(self):
        if self._human_view is not None:
            self._human_view.close()
            self._human_view = None
        self._renderer = None

    # ------------------------------------------------------------- pickling
    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_human_view"] = None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
