"""SPSO against the Cartesian PSO, the GA and evosax's strategies on the paper's map, same budget.

10 seeds each on the Christmas map, base weights (1, 5, 10, 1), 8 free nodes from the paper's
start, population 500 and 200 iterations (generations), each method's seeds run as one vmapped
call. With evosax installed (``pip install -e ".[evosax]"``), each of ``--strategies`` runs
through ``spso_jax.optimizers.evosax_planner`` on SPSO's spherical box at the same budget.

Run: python benchmarks/compare_optimizers.py [--terrain PATH] [--seeds 10]
     [--strategies CMA_ES SNES ...] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import numpy as np

from spso_jax import OPTIMIZERS, open_terrain, paper_scenario
from spso_jax.optimizers.registry import PAPER_OPTIMIZERS


def main() -> None:
    """Plans with every method over the same seeds; prints the table (and writes ``--json``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--case", default="base")
    parser.add_argument("--json", default=None)
    parser.add_argument(
        "--strategies",
        nargs="*",
        default=["CMA_ES", "DifferentialEvolution", "SNES", "PSO"],
        help="evosax strategies to compare (when evosax is installed)",
    )
    args = parser.parse_args()
    scenario = paper_scenario(open_terrain(args.terrain), args.case)
    keys = jax.random.split(jax.random.key(0), args.seeds)
    settings = dict(n_nodes=8, population=500, iterations=200)
    report = {}
    print(
        f"{args.seeds} seeds (jax.random.split(jax.random.key(0), {args.seeds})), "
        f"case {args.case}, 8 free nodes, 500 x 200, "
        f"jax {jax.__version__} on {jax.devices()[0].device_kind}\n"
    )
    print(
        "| method | mean F | std | best | worst | feasible | evaluations per run | compile s "
        "| run s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    methods = {name.upper(): (OPTIMIZERS[name], {}) for name in PAPER_OPTIMIZERS}
    if "evosax" in OPTIMIZERS:
        methods |= {
            f"evosax {strategy}": (OPTIMIZERS["evosax"], dict(strategy=strategy))
            for strategy in args.strategies
        }
    for name, (optimizer, extra) in methods.items():
        batched = jax.jit(
            jax.vmap(
                lambda k, optimizer=optimizer, extra=extra: optimizer(
                    k, scenario, **settings, **extra
                )
            )
        )
        started = time.perf_counter()
        compiled = batched.lower(keys).compile()
        compile_s = time.perf_counter() - started
        started = time.perf_counter()
        result = jax.block_until_ready(compiled(keys))
        run_s = time.perf_counter() - started
        costs = np.asarray(result.best_cost, np.float64)
        feasible = np.isfinite(costs)
        evaluations = np.asarray(result.evaluations)
        report[name] = dict(
            costs=costs.tolist(),
            terms=np.asarray(result.best_terms).tolist(),
            evaluations=evaluations.tolist(),
            compile_s=compile_s,
            run_s=run_s,
        )
        finite = costs[feasible] if feasible.any() else np.asarray([np.inf])
        print(
            f"| {name} | {finite.mean():.1f} | {finite.std():.1f} | {finite.min():.1f} | "
            f"{finite.max():.1f} | {feasible.sum()}/{costs.size} | "
            f"{evaluations.min():,}-{evaluations.max():,} | {compile_s:.1f} | {run_s:.2f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
