# The Cartesian PSO baseline: particles are the free nodes' x, y, z.
# Generated from spso_jax/optimizers/options.py by `python -m spso_jax.app.config`: edit
# the definitions there, not this file. Values are the defaults.
name: pso
settings:
  inertia: 1.0  # inertia weight w of iteration 0; [0, inf]
  inertia_damping: 0.98  # factor applied to w each iteration; (0, 1]
  cognitive: 1.5  # c1, the pull towards a particle's own best; [0, inf]
  social: 1.5  # c2, the pull towards the swarm's best; [0, inf]
  velocity_fraction: 0.5  # velocity limit as a fraction of each variable's search-box width; (0, 1]
  max_init_draws: 20  # bound on the draws of the initial swarm while it is wholly infeasible; integer >= 1
  update_groups: null  # groups moved one after another, the global best updated after each; a divisor of P (1: synchronous, P: particle by particle); null: groups of about 50; integer >= 1, or null
  cost_kernel: unrolled  # the members' cost kernel: unrolled (fast to run) or compact (about half the compile time, slower to run; for small studies); unrolled, compact
