# spso-jax: the seed paper's experiments (SPSO-DPP against PSO and GA) on a chosen terrain.
# A bare `spso-jax` runs `experiment=paper`; see configs/experiment/ for the others.
defaults:
  - config_schema     # the typed schema (spso_jax/config.py): unknown keys and wrong types fail at once
  - terrain: christmas   # the paper's map, packaged; terrain=synthetic for quick runs
  - case: base
  - algorithm: spso
  - suite: default     # the leaderboard's instances and budgets (experiment=leaderboard)
  - _self_
  - experiment: paper

seed: 0               # optimiser seed of run 0; run r uses seed + r
motion_seed: null     # threat-motion seed of run 0 (null: seed + 100000); run r uses motion_seed + r
runs: 10              # runs per case and motion radius
population: 500       # particles (GA: individuals) per plan
iterations: 200       # iterations (GA: generations) per plan
n_nodes: 10           # free nodes of a static plan (experiment=plan)
n_waypoints: 10       # way-points of a dynamic flight, start and goal included
motion_radius: [50.0] # threat-motion radii, grid units (a list sweeps them)
motion_model: random_walk  # or drifting (heading kept, motion_radius per checkpoint)
prediction_window: 2  # checkpoints of observed threat centres behind a predictive plan's velocity estimate
motion_at_start: true # threats move before the first plan too (false: the first plan sees them unmoved)
warm_start: true      # each re-plan is warm-started with what is left of the previous plan (never ends worse than it)
scenario:             # null: the paper's geometry
  start: null         # [x, y, z]
  goal: null          # [x, y, z]
  threats: null       # [[x, y, z, R], ...]
plots: true           # figures (PNG, and one GIF) next to results.json
progress: true        # a line per phase: tracing, compiling, running
checkpoint_progress: false  # also a line per checkpoint, from inside the flights (keeps their programs out of the compilation cache)
compilation_cache: true  # keep traced and compiled programs in the user cache folder for later runs
chunk_size: null      # runs computed at once (null: 8 a core on a CPU, as many as half the free memory holds on a GPU)
resume: false         # go on with the finished chunks of a stopped run in this run directory (hydra.run.dir=...)
