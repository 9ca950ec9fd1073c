# @package hydra.launcher
# Multirun jobs as SLURM jobs (submitit): spso-jax -m hydra/launcher=slurm hydra.launcher.partition=gpu ...
# Needs `pip install hydra-submitit-launcher`; one job per sweep point, one GPU each.
defaults:
  - submitit_slurm
timeout_min: 120
nodes: 1
tasks_per_node: 1
cpus_per_task: 8
gpus_per_node: 1
mem_gb: 32
