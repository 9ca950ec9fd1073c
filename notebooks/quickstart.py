# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # spso_jax quick start
#
# This notebook plans paths for a UAV flying over hilly terrain among cylinder-shaped threats
# (think radar or no-fly zones). It walks through five steps:
#
# 1. load a terrain and build the seed paper's scenario;
# 2. plan one path with SPSO, the spherical-vector particle swarm optimiser, and look at it;
# 3. fly the path while the threats move, re-planning at every way-point (SPSO-DPP);
# 4. run a small batched study: several flights for two weight cases and two motion radii;
# 5. call the solver inside your own `jax.jit` and `jax.vmap`, here to sweep the threat weight.
#
# A path's cost is F = b1 J1 + b2 J2 + b3 J3 + b4 J4, where J1 is its length, J2 its threat
# cost (infinite inside a threat), J3 its altitude cost and J4 its smoothness cost. The
# weights b1..b4 say how much each term matters.

# %% [markdown]
# ## Budgets
#
# All the work the notebook does is set in the next cell. The defaults finish in a couple of
# minutes on a laptop; the paper's own budgets are in the comments. Each optimiser run costs
# about `POPULATION x ITERATIONS` cost evaluations, and every new combination of the shape
# settings (nodes, way-points, population, iterations) is compiled once.
#
# Setting the environment variable `SPSO_JAX_QUICK=1` before starting Jupyter shrinks every
# budget to a smoke test (the automated test of this notebook does that): the figures then
# show barely optimised, shorter paths.

# %%
import os

POPULATION = 200  # particles per swarm (paper: 500)
ITERATIONS = 100  # iterations per plan (paper: 200)
RUNS = 3  # runs per case, radius or weight in steps 4 and 5 (paper: 10)
N_WEIGHTS = 8  # threat weights b2 in the sweep of step 5
N_NODES = 10  # free nodes of a static path, between start and goal (paper: 10)
N_WAYPOINTS = 10  # way-points of a dynamic flight, start and goal included (paper: 10)
SEED = 0

if os.environ.get("SPSO_JAX_QUICK") == "1":  # smoke-test budgets
    POPULATION, ITERATIONS, RUNS, N_WEIGHTS, N_NODES, N_WAYPOINTS = 16, 4, 2, 4, 5, 5

# %% [markdown]
# ## 1. Terrain and scenario
#
# A terrain is a grid of ground heights in metres; x runs along columns and y along rows, in
# grid cells numbered from 1. `christmas_terrain()` is the paper's map, packaged with spso_jax,
# so this notebook needs no download; `synthetic_terrain()` is a procedural map of the same size
# and height range, and `load_geotiff(path)` reads a GeoTIFF of your own.
#
# `paper_scenario` places the paper's start, goal and six threats on it, with one of the
# paper's weight cases. `"base"` weighs length 1, threats 5, altitude 10 and smoothness 1.

# %%
# Show figures inline: the plotting functions return matplotlib Figures, not pyplot windows.
# %matplotlib inline
import time

import jax
import jax.numpy as jnp
import numpy as np
from matplotlib.figure import Figure

from spso_jax import (
    WEIGHT_CASES,
    christmas_terrain,
    paper_scenario,
    plan_dynamic,
    run_study,
    spso,
)
from spso_jax.app.cost_plots import plot_convergence, plot_mean_costs
from spso_jax.app.plotting import plot_checkpoints, plot_flight_3d

terrain = christmas_terrain()  # or synthetic_terrain(), or load_geotiff("my_dem.tif")
scenario = paper_scenario(terrain, "base")

print(
    "terrain:",
    terrain.heights.shape,
    "cells, heights",
    float(terrain.heights.min()),
    "to",
    float(terrain.heights.max()),
    "m",
)
print("start:", scenario.start, " goal:", scenario.goal)
print("threats (x, y, z, R):")
print(scenario.threats)
print("weight cases:", WEIGHT_CASES)

# %% [markdown]
# ## 2. One static path with SPSO
#
# `spso` takes a random key and the scenario and returns a `PlanResult`: the best path's
# points (`best_points`, start and goal included, z above ground), its cost `best_cost`, its
# four terms `best_terms` and the best cost after each iteration (`history`).
#
# The solver is compiled the first time it meets a new combination of shape settings
# (`n_nodes`, `population`, `iterations`), which takes a while (tens of seconds on a small
# CPU); a second call with a new key reuses the compiled program and is fast.

# %%
start = time.perf_counter()
plan = spso(
    jax.random.key(SEED), scenario, n_nodes=N_NODES, population=POPULATION, iterations=ITERATIONS
)
plan.best_cost.block_until_ready()
print(f"first call (compiles, then runs): {time.perf_counter() - start:.1f} s")

start = time.perf_counter()
spso(
    jax.random.key(SEED + 1),
    scenario,
    n_nodes=N_NODES,
    population=POPULATION,
    iterations=ITERATIONS,
).best_cost.block_until_ready()
print(f"second call, new key (runs only): {time.perf_counter() - start:.2f} s")

j1, j2, j3, j4 = np.asarray(plan.best_terms)
print(f"best cost F = {float(plan.best_cost):.1f}")
print(f"J1 length {j1:.1f}, J2 threat {j2:.2f}, J3 altitude {j3:.2f}, J4 smoothness {j4:.2f}")

# %% [markdown]
# The 3-D view draws the terrain, the threats as translucent cylinders and the path at its
# absolute altitude. Every figure function returns a matplotlib `Figure`; putting it last in a
# cell displays it, and `spso_jax.app.plotting.save_figure(fig, "path.png")` writes it to a file.

# %%
plot_flight_3d(plan, scenario)

# %% [markdown]
# ## 3. A dynamic flight (SPSO-DPP)
#
# Now the threats move. The UAV flies `N_WAYPOINTS` way-points (the paper: 10); at each
# checkpoint on the way (every way-point but the last two: 8 in the paper) it plans again from
# where it stands to the goal, flies one segment of the new plan, and then every threat moves
# at random by up to `motion_radius` cells. The whole flight is one compiled `lax.scan`.
#
# The result holds the cost of each checkpoint's plan, the flown way-points, every plan and
# threat layout, and whether the flight stayed clear of the threats.

# %%
flight = plan_dynamic(
    jax.random.key(SEED),
    scenario,
    motion_radius=50.0,
    n_waypoints=N_WAYPOINTS,
    population=POPULATION,
    iterations=ITERATIONS,
)

print("cost of each checkpoint's plan:", np.round(np.asarray(flight.checkpoint_costs), 1))
print("feasible:", bool(flight.feasible))
print(f"flown length: {float(flight.flown_length):.1f}")
print(f"closest approach to a collision zone: {float(flight.min_clearance):.1f} cells")

# %% [markdown]
# Each panel is one checkpoint seen from above: the threats where they stood then (filled
# circles, with the danger band as a ring), the path flown so far (dash-dotted), the segment
# being flown (solid) and the plan for the rest of the way (dashed). The cost falls as the
# remaining path gets shorter.

# %%
plot_checkpoints(flight, scenario)

# %% [markdown]
# The convergence plot shows how each checkpoint's plan improved, iteration by iteration.

# %%
plot_convergence({"SPSO-DPP": flight.histories})

# %% [markdown]
# ## 4. A small batched study
#
# `run_study` flies `runs` flights for every weight case and motion radius as one compiled,
# vectorised computation. Run i uses the same random keys in every case and radius, so the
# cases are compared on equal terms. Every field of the result leads with the axes
# (cases, radii, runs).
#
# `"safer"` raises the threat weight b2 from 5 to 100. In the table, "feasible" is the share
# of flights that never entered a threat's collision zone, and the clearance is the closest a
# flight came to one (negative: it cut through).

# %%
CASES = ("base", "safer")
RADII = (50.0, 100.0)

study = run_study(
    jax.random.key(SEED),
    scenario,
    cases=CASES,
    motion_radii=RADII,
    runs=RUNS,
    n_waypoints=N_WAYPOINTS,
    population=POPULATION,
    iterations=ITERATIONS,
)
print("checkpoint costs:", study.checkpoint_costs.shape, "(cases, radii, runs, checkpoints)")

feasible = np.asarray(study.feasible)
length = np.asarray(study.flown_length)
clearance = np.asarray(study.min_clearance)
print(f"{'case':<8} {'radius':>6} {'feasible':>9} {'mean length':>12} {'mean clearance':>15}")
for c, case in enumerate(CASES):
    for r, radius in enumerate(RADII):
        print(
            f"{case:<8} {radius:>6.0f} {feasible[c, r].mean():>9.0%} "
            f"{length[c, r].mean():>12.1f} {clearance[c, r].mean():>15.1f}"
        )

# %% [markdown]
# `plot_mean_costs` draws the mean cost at each checkpoint with a band of one standard
# deviation over the runs, one panel per group. Here the panels are the weight cases and the
# lines the motion radii (to pick one flight out of the study for the figures above, index it:
# `jax.tree_util.tree_map(lambda a: a[case, radius, run], study)`).

# %%
by_radius = {f"radius {radius:g}": study.checkpoint_costs[:, r] for r, radius in enumerate(RADII)}
plot_mean_costs(by_radius, CASES, title_prefix="case")

# %% [markdown]
# ## 5. The solver inside your own `jax.jit` and `jax.vmap`
#
# `spso` is a pure JAX function, so you can compose it with your own transformations. The
# scenario is a pytree whose leaves (weights, threats, start, goal, ...) can all be traced;
# only the shape settings must be plain Python numbers.
#
# Here one compiled call plans `RUNS` paths (one per random key) for each of `N_WEIGHTS`
# threat weights b2 between 0.1 and 1000: an inner `vmap` over the keys, an outer one over the
# weights, and `jit` around both. Every weight gets the same keys, so the weights are compared
# on equal terms. Pass the scenario as an argument rather than closing over it, so that the
# terrain is not baked into the program as a constant. Values are checked only when they are
# concrete, so build the scenario (as above) before tracing.


# %%
def plan_with_threat_weight(scenario, b2, key):
    """One SPSO plan with threat weight ``b2``: its best cost () and terms J1..J4 (4,)."""
    weighted = scenario._replace(weights=scenario.weights.at[1].set(b2))
    result = spso(key, weighted, n_nodes=N_NODES, population=POPULATION, iterations=ITERATIONS)
    return result.best_cost, result.best_terms


over_keys = jax.vmap(plan_with_threat_weight, in_axes=(None, None, 0))  # one b2, many keys
sweep = jax.jit(jax.vmap(over_keys, in_axes=(None, 0, None)))  # many b2, the same keys

b2_grid = jnp.geomspace(0.1, 1000.0, N_WEIGHTS)
keys = jax.random.split(jax.random.key(SEED), RUNS)
best_costs, best_terms = sweep(scenario, b2_grid, keys)  # (N_WEIGHTS, RUNS), (N_WEIGHTS, RUNS, 4)

mean_costs, mean_terms = np.asarray(best_costs).mean(axis=1), np.asarray(best_terms).mean(axis=1)
print(f"means over {RUNS} runs per weight")
print(
    f"{'b2':>8} {'best F':>10} {'J1 length':>10} {'J2 threat':>10} {'J3 altitude':>12} "
    f"{'J4 smooth':>10}"
)
for b2, cost, (j1, j2, j3, j4) in zip(np.asarray(b2_grid), mean_costs, mean_terms, strict=True):
    print(f"{b2:8.2f} {cost:10.2f} {j1:10.2f} {j2:10.4f} {j3:12.4f} {j4:10.4f}")

# %% [markdown]
# A larger threat weight makes passing near a threat more expensive, so the paths keep further
# away (J2 falls to 0) at the price of a longer route (J1 grows). Each dot is one run, the line
# their mean; with small budgets the trend is noisy.

# %%
fig = Figure(figsize=(8.5, 3.4), layout="constrained")
panels = zip(fig.subplots(1, 2), (0, 1), ("J1 (path length)", "J2 (threat cost)"), strict=True)
for ax, term, label in panels:
    ax.semilogx(b2_grid, mean_terms[:, term], "-", color="tab:blue", label="mean")
    for run in range(RUNS):
        ax.semilogx(
            b2_grid,
            best_terms[:, run, term],
            ".",
            color="tab:gray",
            label="runs" if run == 0 else None,
        )
    ax.set(xlabel="threat weight b2", ylabel=label, title=f"{label.split()[0]} of the best paths")
    ax.legend(fontsize="small")
fig  # noqa: B018 - a cell's last expression is what the notebook displays

# %% [markdown]
# ## Where next
#
# - `pso` and `ga` are Cartesian particle-swarm and genetic-algorithm baselines with the same
#   signature as `spso`; `plan_dynamic(..., optimizer="pso")` and `run_study(..., optimizer="ga")`
#   fly them.
# - `spso_jax.app.plotting.animate_flight(flight, scenario, "flight.gif")` saves a flight as a GIF.
# - The `spso-jax` command runs the paper's full experiment and writes tables and figures; see
#   the README.
