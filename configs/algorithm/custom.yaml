# A planner of one's own that satisfies the Optimizer protocol (spso_jax.optimizers.registry):
# algorithm=custom algorithm.target=mypackage.module:planner (importable; see docs/leaderboard.md).
name: custom
target: null
settings: {}
