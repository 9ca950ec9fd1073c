# @package _global_
# The paper's Test 1: cases base, safer and shorter, one run; every algorithm sees the same motion.
experiment:
  name: fixed_motion
  algorithms: null
  step_floor: 0.5     # SPSO's smallest step: half the even spacing (see docs/dynamic.md)
  tests:
    fixed_motion: {kind: dynamic, cases: [base, safer, shorter], motion_radius: "${motion_radius}", runs: "${runs}"}
runs: 1
motion_radius: [50.0]  # defined here too: the tests above interpolate it while this file is composed
