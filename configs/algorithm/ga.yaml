# The genetic-algorithm baseline on Cartesian nodes.
# Generated from spso_jax/optimizers/options.py by `python -m spso_jax.app.config`: edit
# the definitions there, not this file. Values are the defaults.
name: ga
settings:
  tournament_size: 2  # entrants of each tournament (at most the population); integer >= 1
  crossover_rate: 0.9  # probability that a pair of parents is crossed (SBX); [0, 1]
  crossover_eta: 15.0  # SBX distribution index (larger: children nearer their parents); [0, inf]
  mutation_rate: null  # probability that a variable mutates (polynomial mutation); null: 1 / (3 N); [0, 1], or null
  mutation_eta: 20.0  # polynomial mutation's distribution index; [0, inf]
  elites: 2  # best genomes kept into the next generation (below the population); integer >= 0
  max_init_draws: 20  # bound on the draws of the initial population while it is wholly infeasible; integer >= 1
  cost_kernel: unrolled  # the members' cost kernel: unrolled (fast to run) or compact (about half the compile time, slower to run; for small studies); unrolled, compact
