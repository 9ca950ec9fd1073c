"""Single plans on the paper's map: static ones, and the first plans of the averaged flights.

python benchmarks/spso_plus_plans.py --optimizers spso spso_plus spso_plus:second_search=fresh
python benchmarks/spso_plus_plans.py --first-plans --optimizers spso_plus:first_window_step=0.05

Static: 10 free nodes, 500 x 200, one plan per key of jax.random.split(jax.random.key(7), 30).
First plans (``--first-plans``): the plan at checkpoint 1 of each flight of `spso-jax
experiment=averaged runs=30` (seed r and motion seed 100000 + r, the threats moved once by up to
R = 50 before it, 8 free nodes, 500 x 200, step floor 0.5), made with that flight's key: for
SPSO and spso_plus the flights' own first plans. Prints the mean, median, best and worst cost
over the 30 plans of each case, and how many cost more than 1000.
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np
from flight_threat_costs import parsed

from spso_jax import OPTIMIZERS, christmas_terrain, move_threats, paper_scenario
from spso_jax.app.experiment import MOTION_SEED_OFFSET
from spso_jax.flight.dynamic import START_STREAM

CASES = ("base", "safer", "shorter", "safest")
PLANS = 30
FLIGHT_PLAN = dict(n_nodes=8, population=500, iterations=200, step_floor=0.5)
STATIC_PLAN = dict(n_nodes=10, population=500, iterations=200)


def first_plan_problems(scenario):
    """(30,) keys and stacked scenarios of the averaged flights' first plans."""
    layouts, keys = [], []
    for run in range(PLANS):
        motion_key = jax.random.fold_in(jax.random.key(MOTION_SEED_OFFSET + run), START_STREAM)
        layouts.append(
            move_threats(motion_key, scenario, scenario.start, 50.0, segment_end=scenario.start)
        )
        keys.append(jax.random.fold_in(jax.random.split(jax.random.key(run), 8)[0], 0))
    return jnp.stack(keys), scenario._replace(threats=jnp.stack(layouts))


def plan_costs(optimizer, settings, keys, scenarios, sizes) -> np.ndarray:
    """(30,) best costs of one vmapped call (scenarios batched along the threats only)."""
    batched = jax.tree.map(lambda _: None, scenarios)._replace(
        threats=None if scenarios.threats.ndim == 2 else 0
    )
    plan = jax.jit(
        jax.vmap(
            lambda key, scenario: OPTIMIZERS[optimizer](key, scenario, **sizes, **settings),
            in_axes=(0, batched),
        )
    )
    return np.asarray(plan(keys, scenarios).best_cost)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--optimizers", nargs="+", default=["spso", "spso_plus"])
    parser.add_argument("--first-plans", action="store_true", help="the flights' first plans")
    parser.add_argument("--cases", nargs="+", default=None, choices=CASES)
    arguments = parser.parse_args()
    terrain = christmas_terrain()
    cases = arguments.cases or (CASES[:3] if arguments.first_plans else CASES)
    kind = "first plans of the averaged flights" if arguments.first_plans else "static plans"
    print(f"{PLANS} {kind}, paper's map\n")
    print("| case | optimizer | mean | median | best | worst | above 1000 |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for case in cases:
        scenario = paper_scenario(terrain, case)
        if arguments.first_plans:
            keys, scenarios = first_plan_problems(scenario)
            sizes = FLIGHT_PLAN
        else:
            keys, scenarios = jax.random.split(jax.random.key(7), PLANS), scenario
            sizes = STATIC_PLAN
        for entrant in arguments.optimizers:
            optimizer, settings = parsed(entrant)
            cost = plan_costs(optimizer, settings, keys, scenarios, sizes)
            print(
                f"| {case} | {entrant} | {cost.mean():.1f} | {np.median(cost):.1f} | "
                f"{cost.min():.1f} | {cost.max():.1f} | {np.sum(cost > 1000)} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
