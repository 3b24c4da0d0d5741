# The crowdnav suite (`astarlab-evaluate --suite crowdnav`): CrowdNav's test protocol (C. Chen et al.,
# "Crowd-Robot Interaction", ICRA 2019): 500 circle-crossing episodes (its test size) -- 5 people of
# radius 0.3 m at 1 m/s on a 4 m circle walking to the antipodal point, driven by ORCA and ignoring the
# robot, 25 s limit (the scenario's presets) -- with CrowdNav's robot: radius 0.3 m, goal reached
# within its radius (goal_tolerance 0.3), at CrowdNav's 1 m/s and at the paper's 0.5 m/s. The physics
# bound v_max * dt / substeps < robot_radius holds with the default substeps (1.0 * 0.1 / 10 = 0.01 m).
# The planner's cruise speed (desired_linear_vel, by default the env's v_max) is set explicitly to each
# run's speed; person_radius (the size the planner assumes for an unexplained lidar cluster) is
# CrowdNav's 0.3 m in both. --agents replaces these agent entries.
# The runs named *-evasion turn on the planner agents' predictive evasion (agents/evasion.py: dodge
# the tracked people's constant-velocity predictions), which is off by default.
# Each run's summary.md has a "CrowdNav" section: success, collision and timeout rates, the mean
# navigation time over successes and the discomfort frequency (too-close steps / steps, 0.2 m).
version: 1
name: crowdnav
description: CrowdNav's protocol, 500 circle-crossing episodes, the robot at 1 m/s and at 0.5 m/s, predictive evasion off and on
scenario: circle_crossing
people: 5
episodes: 500
seeds: 0
skip_unavailable: true
runs:
  - name: v1.0
    agents:
      - {name: improved_astar, label: improved_astar, params: {desired_linear_vel: 1.0, person_radius: 0.3}}
    config: {v_max: 1.0, robot_radius: 0.3, goal_tolerance: 0.3}
  - name: v0.5
    agents:
      - {name: improved_astar, label: improved_astar, params: {person_radius: 0.3}}
    config: {v_max: 0.5, robot_radius: 0.3, goal_tolerance: 0.3}
  - name: v1.0-evasion
    agents:
      - {name: improved_astar, label: improved_astar+evasion,
         params: {desired_linear_vel: 1.0, person_radius: 0.3, evasion: true}}
    config: {v_max: 1.0, robot_radius: 0.3, goal_tolerance: 0.3}
  - name: v0.5-evasion
    agents:
      - {name: improved_astar, label: improved_astar+evasion, params: {person_radius: 0.3, evasion: true}}
    config: {v_max: 0.5, robot_radius: 0.3, goal_tolerance: 0.3}
