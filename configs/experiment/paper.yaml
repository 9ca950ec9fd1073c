# @package _global_
# The paper's three tests with SPSO, PSO and GA. `runs` sets the runs of Tests 2 and 3; a test's
# own settings are `experiment.tests.NAME.*` (e.g. experiment.tests.radius_sweep.motion_radius=[25,50]).
experiment:
  name: paper
  algorithms: [spso, pso, ga]
  step_floor: 0.5     # SPSO's smallest step: half the even spacing (see docs/dynamic.md)
  tests:
    fixed_motion: {kind: dynamic, cases: [base, safer, shorter], motion_radius: [50.0], runs: 1}
    averaged: {kind: dynamic, cases: [base, safer, shorter], motion_radius: [50.0], runs: "${runs}"}
    radius_sweep: {kind: dynamic, cases: [base], motion_radius: [50.0, 100.0, 200.0], runs: "${runs}"}
