# @package _global_
# The paper's Test 2: cases base, safer and shorter, costs averaged over runs with random motion.
experiment:
  name: averaged
  algorithms: null
  step_floor: 0.5     # SPSO's smallest step: half the even spacing (see docs/dynamic.md)
  tests:
    averaged: {kind: dynamic, cases: [base, safer, shorter], motion_radius: "${motion_radius}", runs: "${runs}"}
motion_radius: [50.0]  # defined here too: the tests above interpolate it while this file is composed
