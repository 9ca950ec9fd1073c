"""Flown costs of two runs of one experiment compared flight by flight (same seeds and motion).

spso-jax experiment=averaged runs=100 'experiment.tests.averaged.cases=[safer]' \
    algorithm=spso hydra.run.dir=runs/spso
spso-jax experiment=averaged runs=100 'experiment.tests.averaged.cases=[safer]' \
    algorithm=spso_plus hydra.run.dir=runs/spso_plus
python benchmarks/paired_flights.py runs/spso/results.json runs/spso_plus/results.json
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy import stats

from spso_jax.app.results_file import read_results
from spso_jax.app.tables import cost_cell, summarize_costs


def flown_costs(path: str) -> dict:
    """(case, seed, motion seed) -> flown cost of each flight without a collision in ``path``."""
    return {
        (run["case"], run["seed"], run["motion_seed"]): float(run["flown_cost"])
        for run in read_results(path)["runs"]
        if run.get("flown_cost") is not None and not run["collided"]
    }


def mean_se(values: np.ndarray) -> str:
    """``mean ± standard error`` of (flights,) values, as the results' tables write it."""
    ((mean, std, infinite),) = summarize_costs(values[:, None])
    return cost_cell(mean, std, len(values), infinite)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("baseline", help="results.json of the baseline run")
    parser.add_argument("contender", help="results.json of the run compared with it")
    arguments = parser.parse_args()
    baseline, contender = flown_costs(arguments.baseline), flown_costs(arguments.contender)
    shared = sorted(set(baseline) & set(contender))
    if not shared:
        raise SystemExit("the two runs share no flight (case, seed and motion seed)")
    print(
        "| case | flights | baseline mean ± SE | contender mean ± SE | mean difference ± SE "
        "| contender lower / higher | Wilcoxon p |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    for case in sorted({flight[0] for flight in shared}):
        keys = [flight for flight in shared if flight[0] == case]
        baseline_costs = np.array([baseline[k] for k in keys])
        contender_costs = np.array([contender[k] for k in keys])
        difference = contender_costs - baseline_costs
        p = stats.wilcoxon(contender_costs, baseline_costs).pvalue if np.any(difference) else 1.0
        print(
            f"| {case} | {len(keys)} | {mean_se(baseline_costs)} | {mean_se(contender_costs)} | "
            f"{mean_se(difference)} | {(difference < 0).sum()} / {(difference > 0).sum()} "
            f"| {p:.2g} |"
        )


if __name__ == "__main__":
    main()
