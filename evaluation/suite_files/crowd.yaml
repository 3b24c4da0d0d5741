# The crowd suite (`astarlab-evaluate --suite crowd`): the five default agents on 20 lab episodes with
# 10 people who do not react to the robot.
version: 1
name: crowd
description: 5 agents x 20 lab episodes, 10 people who ignore the robot
agents: [improved_astar, astar, theta_star, apf, ppo]
scenario: lab
people:
  count: 10
  humans_react_to_robot: false
episodes: 20
seeds: 0
skip_unavailable: true
