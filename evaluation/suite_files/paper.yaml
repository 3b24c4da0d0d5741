# The paper suite (`astarlab-evaluate --suite paper`, `make paper`): Tables 1-3 of the paper. Its runs
# are fixed by the protocol (astarlab.evaluation.paper_suite): agents astar, improved_astar, apf with
# both trackers, the Table 2 pairs, the five standing-person routes, the five crossing variants. The
# parameters below are what the protocol reads from this file.
version: 1
name: paper
description: the paper's Tables 1-3, the safety-margin sweep and the dynamic-person table
protocol: paper
seeds: 0
paper:
  margins: [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]   # the Table 3 safety-margin sweep (m)
  person_reacts: true   # the walking person reacts to the robot (--person-ignores-robot: false)
  quick: false          # --paper-quick: two pairs, routes, variants and margins
