# @package hydra.launcher
# Multirun jobs in parallel local processes (joblib/loky): spso-jax -m hydra/launcher=local_processes ...
# Each worker is a fresh interpreter that compiles its own programs (keep progress=false so that
# they share JAX's persistent compilation cache) and runs XLA on all cores: n_jobs x cores threads.
defaults:
  - joblib
n_jobs: 2
