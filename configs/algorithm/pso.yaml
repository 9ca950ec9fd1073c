# The Cartesian PSO baseline: particles are the free nodes' x, y, z. Values are the defaults.
name: pso
settings:
  inertia: 1.0
  inertia_damping: 0.98
  cognitive: 1.5
  social: 1.5
  velocity_fraction: 0.5
  max_init_draws: 20
  update_groups: null
