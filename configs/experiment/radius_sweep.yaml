# @package _global_
# The paper's Test 3: the chosen case (base), motion radii 50, 100 and 200, averaged over runs.
experiment:
  name: radius_sweep
  algorithms: null
  step_floor: 0.5     # SPSO's smallest step: half the even spacing (see docs/dynamic.md)
  tests:
    radius_sweep: {kind: dynamic, cases: null, motion_radius: "${motion_radius}", runs: "${runs}"}
motion_radius: [50.0, 100.0, 200.0]
