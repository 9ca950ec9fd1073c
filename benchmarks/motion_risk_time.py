"""The time of an SPSO plan with the motion risk beside one without: 500 x 200 on paper-safer.

python benchmarks/motion_risk_time.py

Each plan is compiled first; then seven plans of each are timed, alternately, and the medians
printed. The risk (3 way-points, a reach of 50) adds no evaluations, only the work of each.
"""

import time

import jax
import numpy as np

from spso_jax import christmas_terrain, paper_scenario, spso

scenario = paper_scenario(christmas_terrain(), "safer")
plans = {
    "cost alone": jax.jit(lambda key: spso(key, scenario, step_floor=0.5).best_cost),
    "with the motion risk": jax.jit(
        lambda key: spso(key, scenario, step_floor=0.5, risk_nodes=3, threat_reach=50.0).best_cost
    ),
}
times = {name: [] for name in plans}
for plan in plans.values():
    plan(jax.random.key(0)).block_until_ready()  # compile apart
for seed in range(1, 8):  # alternated
    for name, plan in plans.items():
        start = time.perf_counter()
        plan(jax.random.key(seed)).block_until_ready()
        times[name].append(time.perf_counter() - start)
for name, values in times.items():
    print(f"{name}: median {np.median(values):.3f} s over {len(values)} plans")
