# SPSO: particles are spherical steps (magnitude, elevation, azimuth). Values are the defaults.
name: spso
settings:
  inertia: 1.0
  inertia_damping: 0.98
  cognitive: 1.5
  social: 1.5
  velocity_fraction: 0.5
  angle_range: 0.7853981633974483  # pi / 4
  azimuth_window: bearing          # or reference (the MATLAB program's centre)
  max_init_draws: 20
  update_groups: null              # null: groups of about 50 particles
  polish_steps: 0                  # Adam steps on the best particle after the swarm (0: none)
  polish_learning_rate: 0.001      # in units of each variable's search-box width
  step_floor: null                 # smallest step r as a fraction of the even spacing (0: the reference's box);
                                   # null: the experiment's (experiment.step_floor)
