# The lab crowds over ten seeds (issue 16's lab goals, estimated on 1,000 episodes per crowd instead of the
# crowd suite's one seed): pure pursuit and the stop-and-turn tracker, with its defaults and with the
# crowd options of sessions 16-18 (vertex_cost, pass_decel, drive_on; each off by default: README, Results).
# `evaluate.py --suite-file scripts/lab_seeds.yaml --workers 2` (13.4 minutes on 2 cores); one run per
# (crowd, seed) under results/lab_seeds/<crowd>/seed<S>/.
version: 1
name: lab_seeds
description: 5 planner-agent configurations x 10 seeds x 100 lab episodes, with 5 and with 10 people
out: ../results/lab_seeds
scenario: lab
episodes: 100
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
agents:
  - {name: improved_astar, label: pure pursuit}
  - {name: improved_astar, label: stop-and-turn, params: {tracker: stop_and_turn}}
  - {name: improved_astar, label: stop-and-turn + drive_on, params: {tracker: stop_and_turn, drive_on: true}}
  - name: improved_astar
    label: stop-and-turn + vertex_cost + pass_decel
    params: {tracker: stop_and_turn, vertex_cost: 0.42, pass_decel: 0.25}
  - name: improved_astar
    label: stop-and-turn + all three
    params: {tracker: stop_and_turn, vertex_cost: 0.42, pass_decel: 0.25, drive_on: true}
runs:
  - name: lab5
    people: 5
  - name: lab10
    people: 10
