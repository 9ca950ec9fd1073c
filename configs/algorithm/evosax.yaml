# An evosax 0.3 strategy on SPSO's spherical steps (needs `pip install -e ".[evosax]"`); values are
# the defaults. algorithm.settings.strategy names any of evosax.algorithms (CMA_ES, SNES,
# DifferentialEvolution, PSO, ...).
name: evosax
settings:
  strategy: CMA_ES
  std_init: 0.25
  step_floor: 0.0
