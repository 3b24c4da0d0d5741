# The crowd suite (`astarlab-evaluate --suite crowd`): the five default agents and ORCA in two crowds --
# the lab with 10 people who react to the robot (the env's default), and CrowdNav's circle crossing (5 people
# on a 4 m circle walking to the antipodal point, ORCA, ignoring the robot: the scenario's presets) with
# the env's robot (0.5 m/s, radius 0.2 m). 100 episodes each; results/crowd/<run>/ and a summary of both
# in results/crowd/summary.md (with the social metrics and, for the circle, CrowdNav's terms).
version: 1
name: crowd
description: 6 agents x 100 lab episodes with 10 people, and x 100 circle-crossing episodes
agents: [improved_astar, astar, theta_star, apf, ppo, orca]
seeds: 0
skip_unavailable: true
runs:
  - name: lab10
    scenario: lab
    people: 10
    episodes: 100
  - name: circle_crossing
    scenario: circle_crossing
    people: 5
    episodes: 100
