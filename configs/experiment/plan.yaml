# @package _global_
# One static plan (n_nodes free nodes) per run with the chosen algorithm and case.
experiment:
  name: plan
  algorithms: null    # null: the algorithm group's
  tests:
    plan: {kind: plan, cases: null, motion_radius: null, runs: "${runs}"}
runs: 1
