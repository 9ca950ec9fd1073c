# An evosax 0.3 strategy on SPSO's spherical steps (needs `pip install -e ".[evosax]"`).
# Generated from spso_jax/optimizers/options.py by `python -m spso_jax.app.config`: edit
# the definitions there, not this file. Values are the defaults.
name: evosax
settings:
  strategy: CMA_ES  # a strategy of evosax.algorithms (CMA_ES, SNES, DifferentialEvolution, ...); a name
  std_init: 0.25  # initial standard deviation of a distribution-based strategy, in units of the box; (0, inf]
  angle_range: 0.7853981633974483  # half-width of the elevation and azimuth windows, radians; (0, 1.5708]
  azimuth_range: null  # half-width of the azimuth window alone, radians; null: angle_range; (0, 3.14159], or null
  step_floor: 0.0  # smallest step r as a fraction of the even spacing |start - goal| / N (0: the reference's box); [0, 2]
  cost_kernel: unrolled  # the members' cost kernel: unrolled (fast to run) or compact (about half the compile time, slower to run; for small studies); unrolled, compact
