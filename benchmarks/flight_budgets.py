"""Evaluations per SPSO-DPP flight of two optimisers on suite instances, seeds and motion shared.

python benchmarks/flight_budgets.py --instances paper-base,gen01,gen29 --population 50 \
    --iterations 20 --flights 10 --optimizers spso spso_plus
"""

from __future__ import annotations

import argparse

import jax
import numpy as np

from spso_jax import OPTIMIZERS, plan_dynamic, suite_instances


def flight_evaluations(scenario, optimizer, population, iterations, flights):
    """(flights,) evaluations of each flight (R = 50, 10 way-points, step floor 0.5)."""

    def flight(key, motion_key):
        result = plan_dynamic(
            key,
            scenario,
            optimizer=OPTIMIZERS[optimizer],
            motion_radius=50.0,
            motion_key=motion_key,
            n_waypoints=10,
            population=population,
            iterations=iterations,
            step_floor=0.5,
        )
        return result.evaluations

    keys = jax.random.split(jax.random.key(0), flights)
    motion_keys = jax.random.split(jax.random.key(100000), flights)
    return np.asarray(jax.jit(jax.vmap(flight))(keys, motion_keys))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", default="paper-base,gen01,gen29")
    parser.add_argument("--population", type=int, default=50)
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--flights", type=int, default=10)
    parser.add_argument("--optimizers", nargs=2, default=["spso", "spso_plus"])
    arguments = parser.parse_args()
    first, second = arguments.optimizers
    print(f"| instance | {first} (median) | {second} (median) | ratio of medians | largest ratio |")
    print("|---|---:|---:|---:|---:|")
    sizes = (arguments.population, arguments.iterations, arguments.flights)
    for name, scenario in suite_instances(arguments.instances).items():
        a = flight_evaluations(scenario, first, *sizes)
        b = flight_evaluations(scenario, second, *sizes)
        print(
            f"| {name} | {np.median(a):.0f} | {np.median(b):.0f} | "
            f"{np.median(b) / np.median(a):.3f} | {np.max(b / a):.3f} |"
        )


if __name__ == "__main__":
    main()
