"""Metric functions of the evaluation harness on hand-made trajectories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from astarlab import evaluate as ev

DT = 0.1


def unicycle(commands, start=(0.0, 0.0, 0.0), dt=DT):
    """Integrate (v, w, steps) segments exactly (constant v, w per step) -> t, x, y, theta (N+1)."""
    x, y, th = start
    ts, xs, ys, ths = [0.0], [x], [y], [th]
    for v, w, steps in commands:
        for _ in range(steps):
            if abs(w) < 1e-12:
                x += v * dt * math.cos(th)
                y += v * dt * math.sin(th)
            else:
                x += v / w * (math.sin(th + w * dt) - math.sin(th))
                y -= v / w * (math.cos(th + w * dt) - math.cos(th))
            th = math.atan2(math.sin(th + w * dt), math.cos(th + w * dt))
            ts.append(ts[-1] + dt)
            xs.append(x)
            ys.append(y)
            ths.append(th)
    return np.array(ts), np.array(xs), np.array(ys), np.array(ths)


def square_commands(side=1.0, v=0.5, w=math.pi / 4):
    """Drive a side, turn 90 deg in place (at pi/4 rad/s: 20 steps of 4.5 deg), three corners, four sides."""
    straight = (v, 0.0, round(side / (v * DT)))
    corner = (0.0, w, round((math.pi / 2) / (w * DT)))
    return [straight, corner, straight, corner, straight, corner, straight]


# ------------------------------------------------------------------------------------------- turns
def test_square_path_has_three_turns_of_90_degrees_and_270_cumulative():
    t, x, y, th = unicycle(square_commands())
    # the hand-made path really is a closed unit square
    assert x[-1] == pytest.approx(0.0, abs=1e-9) and y[-1] == pytest.approx(0.0, abs=1e-9)
    assert ev.path_length(np.column_stack([x, y])) == pytest.approx(4.0)
    turns = ev.turn_segments(th, t)
    assert len(turns) == 3 == ev.count_turns(th, t)
    for first, last, angle in turns:
        assert math.degrees(angle) == pytest.approx(90.0)
        assert last - first + 1 == 20  # every corner step, nothing else
    assert math.degrees(ev.cumulative_turning(th)) == pytest.approx(270.0)


def test_square_polyline_of_corners_counts_three_turns():
    # Headings along a square traced clockwise, two samples per side: 0, -90, 180, 90 deg.
    th = np.radians([0.0, 0.0, -90.0, -90.0, 180.0, 180.0, 90.0, 90.0])
    assert ev.count_turns(th) == 3
    assert [round(math.degrees(a)) for *_, a in ev.turn_segments(th)] == [-90, -90, -90]
    assert math.degrees(ev.cumulative_turning(th)) == pytest.approx(270.0)
    # Without a straight step between the corners they form one maximal stretch: one turn of -270 deg.
    merged = ev.turn_segments(np.radians([0.0, -90.0, 180.0, 90.0]))
    assert len(merged) == 1 and math.degrees(merged[0][2]) == pytest.approx(-270.0)


def test_straight_line_has_no_turns_and_no_turning():
    t, x, y, th = unicycle([(0.5, 0.0, 50)], start=(0.0, 0.0, 0.7))
    assert ev.count_turns(th, t) == 0
    assert ev.cumulative_turning(th) == 0.0
    assert ev.path_length(np.column_stack([x, y])) == pytest.approx(2.5)


def test_heading_jitter_below_the_rate_threshold_is_not_a_turn():
    rng = np.random.default_rng(0)
    th = 0.3 + rng.uniform(-0.009, 0.009, 200)  # |dtheta| < 0.018 rad per 0.1 s -> |omega| < 0.18 rad/s
    assert ev.count_turns(th) == 0
    assert ev.cumulative_turning(th) > 0  # jitter still accumulates turning angle


def test_slow_arc_is_below_threshold_and_small_fast_turn_below_15_degrees():
    # 90 deg at 0.15 rad/s: every step below 0.2 rad/s -> no turn, though the heading changed by 90 deg.
    t, _, _, th = unicycle([(0.3, 0.15, round((math.pi / 2) / (0.15 * DT)))])
    assert ev.count_turns(th, t) == 0
    assert math.degrees(ev.cumulative_turning(th)) == pytest.approx(90.0, abs=0.5)
    # 12 deg at 0.35 rad/s is above the rate threshold but below 15 deg; 18 deg is a turn.
    for deg, expected in ((12, 0), (18, 1)):
        steps = deg // 2  # 2 deg per 0.1 s step = 0.35 rad/s
        w = math.radians(2.0) / DT
        t, _, _, th = unicycle([(0.3, 0.0, 5), (0.3, w, steps), (0.3, 0.0, 5)])
        assert ev.count_turns(th, t) == expected


def test_threshold_boundaries_are_parameters():
    t, _, _, th = unicycle([(0.3, 0.15, 110)])  # about 94.5 deg at 0.15 rad/s
    assert ev.count_turns(th, t) == 0
    assert ev.count_turns(th, t, omega_threshold=0.1) == 1
    assert ev.count_turns(th, t, omega_threshold=0.1, min_angle_deg=100.0) == 0


def test_s_curve_counts_two_turns_of_opposite_sign():
    w = math.radians(45.0) / (10 * DT)
    t, _, _, th = unicycle([(0.4, w, 10), (0.4, -w, 10)])
    turns = ev.turn_segments(th, t)
    assert [round(math.degrees(a)) for *_, a in turns] == [45, -45]
    assert math.degrees(ev.cumulative_turning(th)) == pytest.approx(90.0)


def test_turn_across_the_pi_wrap_is_one_small_turn():
    th = np.radians([170.0, 175.0, 180.0, -175.0, -170.0])
    turns = ev.turn_segments(th)
    assert len(turns) == 1 and math.degrees(turns[0][2]) == pytest.approx(20.0)
    assert math.degrees(ev.cumulative_turning(th)) == pytest.approx(20.0)


def test_turns_use_recorded_times_when_steps_are_uneven():
    th = np.radians([0.0, 10.0, 20.0])  # 10 deg per step
    # over 0.1 s steps omega = 1.75 rad/s (a turn); over 1 s steps 0.175 rad/s (not a turn)
    assert ev.count_turns(th, [0.0, 0.1, 0.2]) == 1
    assert ev.count_turns(th, [0.0, 1.0, 2.0]) == 0
    with pytest.raises(ValueError, match="one entry per recorded state"):
        ev.count_turns(th, [0.0, 0.1])


# ---------------------------------------------------------------------------- lengths, SPL, proximity
def test_path_length_of_known_polylines():
    assert ev.path_length([[0, 0], [3, 4]]) == 5.0
    assert ev.path_length([[0, 0], [3, 4], [3, 0]]) == 9.0
    assert ev.path_length([[1, 1]]) == 0.0
    assert ev.path_length(np.zeros((0, 2))) == 0.0


@pytest.mark.parametrize(
    ("success", "optimum", "driven", "expected"),
    [
        (True, 10.0, 12.5, 0.8),
        (True, 10.0, 10.0, 1.0),
        (True, 10.0, 8.0, 1.0),  # drove less than the optimum (goal tolerance): capped at 1
        (True, 4.0, 16.0, 0.25),
        (False, 10.0, 10.0, 0.0),
        (False, 10.0, 3.0, 0.0),
    ],
)
def test_spl_known_values(success, optimum, driven, expected):
    assert ev.spl(success, optimum, driven) == pytest.approx(expected)


def test_spl_mean_over_episodes_matches_hand_computation():
    eps = [(True, 10, 12.5), (False, 5, 1), (True, 6, 6), (True, 3, 4)]
    assert np.mean([ev.spl(*e) for e in eps]) == pytest.approx((0.8 + 0 + 1 + 0.75) / 4)


def test_time_within_counts_steps_ending_inside_the_radius():
    d = [0.30, 1.0, 0.40, 0.30, 0.50, 0.44, 0.45]  # the reset state (0.30) takes no time; 0.45 is not < 0.45
    assert ev.time_within(d) == pytest.approx(0.3)
    assert ev.time_within(d, radius=0.5) == pytest.approx(0.4)
    assert ev.time_within(d, times=[0, 1, 2, 4, 5, 6, 7]) == pytest.approx(1 + 2 + 1)  # steps of 1, 2, 1 s
    assert ev.time_within([np.inf, np.inf, np.inf]) == 0.0
    assert ev.time_within([0.1]) == 0.0


# --------------------------------------------------------------------------------------- intervals
def test_mean_ci_of_constant_data_is_degenerate():
    assert ev.mean_ci([2.5] * 7) == (2.5, 2.5, 2.5)


def test_mean_ci_matches_published_t_quantile():
    m, lo, hi = ev.mean_ci([1, 2, 3, 4, 5])
    # t_{0.975, 4} = 2.776445 (standard tables); sd = sqrt(2.5)
    half = 2.776445 * math.sqrt(2.5) / math.sqrt(5)
    assert m == 3.0
    assert lo == pytest.approx(3.0 - half, abs=1e-5) and hi == pytest.approx(3.0 + half, abs=1e-5)


def test_mean_ci_drops_non_finite_and_handles_tiny_samples():
    assert ev.mean_ci([1.0, np.inf, None, np.nan, 1.0]) == (1.0, 1.0, 1.0)
    m, lo, hi = ev.mean_ci([4.0])
    assert m == 4.0 and math.isnan(lo) and math.isnan(hi)
    assert all(math.isnan(v) for v in ev.mean_ci([]))


def test_wilson_interval_known_values():
    p, lo, hi = ev.wilson_ci(0, 10)
    assert p == 0 and lo == 0 and hi == pytest.approx(0.2775, abs=1e-4)
    p, lo, hi = ev.wilson_ci(5, 10)
    assert p == 0.5 and lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    p, lo, hi = ev.wilson_ci(20, 20)
    assert p == 1 and hi == 1 and lo == pytest.approx(0.8389, abs=1e-4)
    assert all(math.isnan(v) for v in ev.wilson_ci(0, 0))


# --------------------------------------------------------------------------------------- avoidance
def straight_pass(person=(5.0, -0.5), step=0.1, end=10.0):
    x = np.arange(0.0, end + 1e-9, step)
    xy = np.column_stack([x, np.zeros_like(x)])
    th = np.zeros(len(x))
    hum = np.tile(np.asarray(person, float), (len(x), 1))
    return xy, th, hum


def test_avoidance_window_of_a_straight_pass():
    xy, th, hum = straight_pass()
    k0, k1 = ev.avoidance_window(xy, th, hum, (10.0, 0.0))
    # in range (<= 3 m) from x >= 5 - sqrt(9 - 0.25) = 2.04 -> x = 2.1; behind (> 90 deg) from x > 5 -> 5.1
    assert xy[k0, 0] == pytest.approx(2.1) and xy[k1, 0] == pytest.approx(5.1)
    traj = {
        "x": xy[:, 0],
        "y": xy[:, 1],
        "theta": th,
        "t": np.arange(len(xy)) * DT,
        "humans": hum[:, None, :],
    }
    m = ev.avoidance_metrics(traj, (10.0, 0.0), robot_radius=0.2, human_radius=0.25)
    assert m["bypass_distance_m"] == pytest.approx(3.0)
    assert m["avoidance_time_s"] == pytest.approx(3.0)  # 30 steps of 0.1 s
    assert m["min_person_dist_m"] == pytest.approx(0.5 - 0.45)


def test_avoidance_window_needs_the_person_in_front_and_a_course_back_to_the_goal():
    xy, th, hum = straight_pass(person=(-1.0, 0.0))  # always behind the robot
    assert ev.avoidance_window(xy, th, hum, (10.0, 0.0)) is None
    xy, th, hum = straight_pass()
    # goal far to the left of the final heading: past the person but never back on course
    assert ev.avoidance_window(xy, th, hum, (10.0, 30.0)) is None
    # a person beyond 3 m the whole time
    xy, th, hum = straight_pass(person=(5.0, -3.5))
    assert ev.avoidance_window(xy, th, hum, (10.0, 0.0)) is None
    traj = {
        "x": xy[:, 0],
        "y": xy[:, 1],
        "theta": th,
        "t": np.arange(len(xy)) * DT,
        "humans": hum[:, None, :],
    }
    m = ev.avoidance_metrics(traj, (10.0, 0.0), 0.2, 0.25)
    assert math.isnan(m["bypass_distance_m"]) and math.isnan(m["avoidance_time_s"])
    assert m["min_person_dist_m"] == pytest.approx(3.5 - 0.45)


def test_avoidance_window_detour_includes_the_swerve():
    # Robot swerves up around a person standing on its line, then heads back to the goal.
    pts = [(x, 0.0) for x in np.arange(0, 3.0, 0.1)]
    pts += [(3.0 + 0.1 * i, 0.1 * i) for i in range(1, 11)]  # up at 45 deg to (4, 1)
    pts += [(4.0 + 0.1 * i, 1.0) for i in range(1, 21)]  # along y = 1 past the person to (6, 1)
    pts += [(6.0 + 0.1 * i, 1.0 - 0.1 * i) for i in range(1, 11)]  # down at -45 deg to (7, 0)
    pts += [(7.0 + 0.1 * i, 0.0) for i in range(1, 11)]
    xy = np.array(pts)
    th = np.arctan2(np.diff(xy[:, 1]), np.diff(xy[:, 0]))
    th = np.concatenate([th, th[-1:]])  # heading of the segment leaving each point
    hum = np.tile([5.0, 0.0], (len(xy), 1))
    k0, k1 = ev.avoidance_window(xy, th, hum, (8.0, 0.0))
    assert xy[k0, 0] == pytest.approx(2.0)  # first within 3 m, straight ahead

    def wrapdeg(a):
        return abs((math.degrees(a) + 180.0) % 360.0 - 180.0)

    def done(k):  # scalar reference of the end condition
        bearing = wrapdeg(math.atan2(hum[k, 1] - xy[k, 1], hum[k, 0] - xy[k, 0]) - th[k])
        goal_err = wrapdeg(math.atan2(0.0 - xy[k, 1], 8.0 - xy[k, 0]) - th[k])
        return bearing > 90.0 and goal_err <= 30.0

    expected = next(k for k in range(k0 + 1, len(xy)) if done(k))
    assert k1 == expected
    assert 5.0 < xy[k1, 0] < 7.0  # past the person, during the swerve back (heading -45 deg)
    assert ev.path_length(xy[k0 : k1 + 1]) > xy[k1, 0] - xy[k0, 0]  # the detour is longer than the chord


# ------------------------------------------------------------------------------------ seeds, tables
def test_episode_seeds_depend_only_on_run_seed_and_index():
    a = [ev.episode_seed(7, i) for i in range(50)]
    assert a == [ev.episode_seed(7, i) for i in range(50)]
    assert len(set(a)) == 50
    assert a[:10] != [ev.episode_seed(8, i) for i in range(10)]
    assert ev.episode_seed(7, 3) == a[3]


def test_summarize_outcomes_sum_to_one_and_use_successes_for_path_metrics():
    rows = []
    for i, oc in enumerate(["success", "success", "collision_human", "timeout", "error"]):
        rows.append(
            {
                "agent": "a",
                "episode": i,
                "outcome": oc,
                "path_length_m": 10.0 + i,
                "time_to_goal_s": 20.0 + i if oc == "success" else None,
                "turns": i,
                "turning_deg": 90.0,
                "spl": 0.5 if oc == "success" else 0.0,
                "min_person_dist_m": 0.3,
                "min_obstacle_dist_m": 0.1,
                "time_near_person_s": 1.0,
                "planning_time_s": 0.01,
                "replans": 1,
                "step_wall_ms": 2.0,
            }  # fmt: skip
        )
    table = ev.summarize(rows)
    r = table.rows[0]
    assert r["episodes"] == 5 and r["error"] == 1
    assert sum(r[oc] for oc in ev.OUTCOMES) + r["error"] / 5 == pytest.approx(1.0)
    assert r["path_length_m"] == pytest.approx(10.5)  # successes only
    assert r["time_to_goal_s"] == pytest.approx(20.5)
    assert r["spl"] == pytest.approx((0.5 + 0.5 + 0 + 0) / 4)  # all non-error episodes
    assert r["planning_ms"] == pytest.approx(10.0)
    md = table.to_markdown()
    assert md.splitlines()[0].startswith("| agent | n | success")
    assert "| 0.40 [0.12, 0.77] |" in md  # success 2/5 with its Wilson interval [0.1176, 0.7693]


def test_table_markdown_and_access():
    t = ev.Table(
        [{"a": 1, "b": 2.5, "b_lo": 2.0, "b_hi": 3.0}, {"a": 2, "b": float("nan")}], headers={"b": "B"}
    )
    assert t.columns == ["a", "b"]
    assert t["a"] == [1, 2] and t[1]["a"] == 2 and len(t) == 2
    assert t.row(a=2)["a"] == 2
    lines = t.to_markdown().splitlines()
    assert lines[0] == "| a | B |"
    assert lines[2] == "| 1 | 2.500 [2.000, 3.000] |"
    assert lines[3] == "| 2 | – |"


def _field_optimum(grid, start_xy, goal_xy, radius):
    """The reference: the whole geodesic field to the goal (Dijkstra, tested against scipy) on the grid
    inflated by ``radius`` (goal cell freed), read at the start cell."""
    from astarlab.planners import geodesic_distance

    inf = grid.inflate(radius)
    goal = tuple(int(v) for v in grid.world_to_cell(goal_xy))
    inf.occupied[goal] = False
    start = tuple(int(v) for v in grid.world_to_cell(start_xy))
    return float(geodesic_distance(inf, goal)[start])


def test_optimal_length_equals_the_geodesic_field_on_the_lab_map():
    from astarlab.envs.maps import lab_map
    from astarlab.evaluation.metrics import optimal_length

    grid = lab_map()
    free = np.argwhere(~grid.inflate(0.2).occupied)
    rng = np.random.default_rng(7)
    for _ in range(25):
        s, g = (grid.cell_to_world(free[rng.integers(len(free))]) for _ in range(2))
        ref = _field_optimum(grid, s, g, 0.2)
        assert math.isfinite(ref)
        assert optimal_length(grid, s, g, 0.2) == pytest.approx(ref, rel=1e-12)


def test_optimal_length_blocked_start_cut_off_start_and_unreachable_goal():
    from astarlab.evaluation.metrics import optimal_length
    from astarlab.planners import OccupancyGrid

    occ = np.zeros((40, 60), bool)
    occ[:, 30] = True  # a wall splits the room: the right half is cut off
    occ[10:30, 10] = True
    grid = OccupancyGrid.from_array(occ, resolution=0.1)
    goal = grid.cell_to_world((20, 5))
    # a start inside the inflation (0.05 m from the wall at col 10): the nearest reachable cell within two
    # radii plus the straight distance to it, computed here by brute force over the field
    start = np.array(grid.cell_to_world((20, 11)))
    from astarlab.planners import geodesic_distance

    inf = grid.inflate(0.25)
    assert inf.occupied[20, 11]
    field_ = geodesic_distance(inf, (20, 5))
    best = min(field_[r, c] + math.dist(grid.cell_to_world((r, c)), start)
               for r in range(15, 26) for c in range(6, 17) if math.isfinite(field_[r, c]))
    assert optimal_length(grid, start, goal, 0.25) == pytest.approx(best, rel=1e-12)
    # a start on the far side of the splitting wall: no reachable cell near it
    assert optimal_length(grid, grid.cell_to_world((20, 45)), goal, 0.25) == math.inf
    # a goal off the grid is an error, not a number
    with pytest.raises(ValueError, match="goal"):
        optimal_length(grid, start, (-5.0, -5.0), 0.25)
