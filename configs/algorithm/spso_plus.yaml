# SPSO+: SPSO in two searches, a narrow-windowed one warm-starting the usual one.
# Generated from spso_jax/optimizers/options.py by `python -m spso_jax.app.config`: edit
# the definitions there, not this file. Values are the defaults.
name: spso_plus
settings:
  inertia: 1.0  # inertia weight w of iteration 0; [0, inf]
  inertia_damping: 0.98  # factor applied to w each iteration; (0, 1]
  cognitive: 1.5  # c1, the pull towards a particle's own best; [0, inf]
  social: 1.5  # c2, the pull towards the swarm's best; [0, inf]
  velocity_fraction: 0.5  # velocity limit as a fraction of each variable's search-box width; (0, 1]
  max_init_draws: 20  # bound on the draws of the initial swarm while it is wholly infeasible; integer >= 1
  update_groups: null  # groups moved one after another, the global best updated after each; a divisor of P (1: synchronous, P: particle by particle); null: groups of about 50; integer >= 1, or null
  angle_range: 0.7853981633974483  # half-width of the elevation and azimuth windows, radians; (0, 1.5708]
  azimuth_window: bearing  # centre of the azimuth window: the goal's bearing, or the reference program's atan2(dy, dx); bearing, reference
  polish_steps: 0  # Adam steps on the best particle after the swarm (0: none); integer >= 0
  polish_learning_rate: 0.001  # the polish's Adam step size, in units of each variable's search-box width; (0, 1]
  step_floor: null  # null: the experiment's (experiment.step_floor)
  azimuth_range: null  # half-width of the azimuth window alone, radians; null: angle_range; (0, 3.14159], or null
  risk_nodes: 0  # next way-points whose motion risk the search adds to the cost: the expected depth in a danger band once the threats have moved (0: none); integer >= 0
  motion_risk: 2.0  # the motion risk's weight, in units of the threat weight b2; [0, inf]
  threat_reach: null  # how far a threat may move at each way-point, grid units; null: a dynamic flight's motion radius (a static plan: no motion risk); [0, inf], or null
  cost_kernel: unrolled  # the members' cost kernel: unrolled (fast to run) or compact (about half the compile time, slower to run; for small studies); unrolled, compact
  first_window: 0.3  # half-width of both angle windows of a first search of T // 2 iterations, whose best path warm-starts a second at the usual windows, radians; null: one search; (0, 1.5708], or null
  first_window_step: 0.0  # radians added to both of the first search's windows while a draw of P paths in them has no feasible one, up to the usual windows (each draw P evaluations); 0: one window; [0, inf]
  second_search: seeded  # after a first search: seeded (its best path one of the second search's particles) or fresh (the second search starts afresh and the cheaper plan of the two is kept); seeded, fresh
  swarms: 1  # independent swarms sharing the population, the best plan kept; integer >= 1
  refine_generations: 0  # generations of an evosax strategy refining the searches' best path, taken from the last search's iterations (0: none; needs evosax); integer >= 0
  refine_strategy: Sep_CMA_ES  # the refinement's distribution-based evosax strategy (Sep_CMA_ES, SNES, ...; CMA_ES's eigendecomposition can hang where two CPU devices run it at once); a name
  refine_std: 0.02  # the refinement's initial standard deviation, in units of the box; (0, 1]
  danger_margin: 0.0  # grid units added to the danger band S while searching, so that plans keep clear of where the threats may move; the plan's cost is taken at the true S; [0, inf]
