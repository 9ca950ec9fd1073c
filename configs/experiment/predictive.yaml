# @package _global_
# Reactive against predictive SPSO-DPP (the chosen algorithm) on both threat-motion models: the
# same seeds, cases and radii in all four tests. `tables.md` compares collisions, clearance,
# flown length and flown cost.
experiment:
  name: predictive
  algorithms: null
  step_floor: 0.5     # SPSO's smallest step: half the even spacing (see docs/dynamic.md)
  tests:
    random_walk_reactive: {kind: dynamic, cases: null, motion_radius: "${motion_radius}", runs: "${runs}",
                           planner: reactive, motion_model: random_walk}
    random_walk_predictive: {kind: dynamic, cases: null, motion_radius: "${motion_radius}", runs: "${runs}",
                             planner: predictive, motion_model: random_walk}
    drifting_reactive: {kind: dynamic, cases: null, motion_radius: "${motion_radius}", runs: "${runs}",
                        planner: reactive, motion_model: drifting}
    drifting_predictive: {kind: dynamic, cases: null, motion_radius: "${motion_radius}", runs: "${runs}",
                          planner: predictive, motion_model: drifting}
runs: 100
motion_radius: [50.0]  # defined here too: the tests above interpolate it while this file is composed
