# @package _global_
# Every optimizer on every instance of the chosen suite (suite=quick, suite=paper, ...), at equal,
# counted budgets: results.json, leaderboard.md and figures (see docs/leaderboard.md).
# algorithm=custom algorithm.target=module:function adds a planner of one's own.
experiment:
  name: leaderboard
  algorithms: [spso, spso_plus, pso, ga, evosax.CMA_ES, evosax.Sep_CMA_ES,
               evosax.DifferentialEvolution, evosax.PSO, evosax.SNES, evosax.xNES, evosax.Open_ES]
