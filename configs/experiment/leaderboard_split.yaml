# @package _global_
# The leaderboard as one job per optimizer, for a cluster: run with -m, then merge the jobs:
#   spso-jax -m experiment=leaderboard_split hydra/launcher=slurm hydra.launcher.partition=...
#   spso-jax-report multirun/DATE/TIME
defaults:
  - leaderboard
hydra:
  sweeper:
    params:
      experiment.algorithms: "[spso],[spso_plus],[pso],[ga],[evosax.CMA_ES],[evosax.Sep_CMA_ES],[evosax.DifferentialEvolution],[evosax.PSO],[evosax.SNES],[evosax.xNES],[evosax.Open_ES]"
