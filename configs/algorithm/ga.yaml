# The genetic-algorithm baseline on Cartesian nodes. Values are the defaults.
name: ga
settings:
  tournament_size: 2
  crossover_rate: 0.9
  crossover_eta: 15.0
  mutation_rate: null   # null: 1 / (3 N)
  mutation_eta: 20.0
  elites: 2
  max_init_draws: 20
