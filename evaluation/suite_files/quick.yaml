# The quick suite (`astarlab-evaluate --suite quick`, `make demo`): the five default agents on 20 lab
# episodes with 5 people. An agent that cannot be built for lack of a module or file (e.g. no PPO
# checkpoint) is skipped with a warning.
version: 1
name: quick
description: 5 agents x 20 lab episodes, 5 people
agents: [improved_astar, astar, theta_star, apf, ppo]
scenario: lab
people: 5
episodes: 20
seeds: 0
skip_unavailable: true
