# @package _global_
# One SPSO-DPP flight per run and motion radius with the chosen algorithm and case.
experiment:
  name: dynamic
  algorithms: null
  step_floor: 0.5     # SPSO's smallest step: half the even spacing (see docs/dynamic.md)
  tests:
    dynamic: {kind: dynamic, cases: null, motion_radius: "${motion_radius}", runs: "${runs}"}
runs: 1
motion_radius: [50.0]  # defined here too: the tests above interpolate it while this file is composed
