"""SPSO-DPP flights with other global-best update groupings: speed and flown quality, many seeds.

Each grouping flies the same ``--seeds`` flights (optimiser and threat-motion seeds 0..S-1, base
weights, motion radius 50, the paper's budget of 500 particles x 200 iterations a plan) as one
compiled ``study.compile_flights`` program; compile time is reported apart. Run with one CPU
device per core, as ``spso-jax`` does:

Run: XLA_FLAGS=--xla_force_host_platform_device_count=2 python benchmarks/flight_groups.py
     [--seeds 100] [--groups 50 10] [--iterations 200] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from spso_jax import christmas_terrain, paper_scenario
from spso_jax.batching.study import compile_flights


def flights(scenario, seeds: int, groups: int, iterations: int) -> dict:
    """One grouping's row: wall and compile seconds, the rate and the flown results."""
    keys = jax.random.split(jax.random.key(0), seeds)
    motion_keys = jax.random.split(jax.random.key(1), seeds)
    started = time.perf_counter()
    run, arguments = compile_flights(
        keys,
        motion_keys,
        jnp.full((seeds,), 50.0),
        jnp.tile(scenario.weights, (seeds, 1)),
        scenario,
        optimizer="spso",
        population=500,
        iterations=iterations,
        update_groups=groups,
    )
    compile_s = time.perf_counter() - started
    started = time.perf_counter()
    result = jax.block_until_ready(run(*arguments))
    wall_s = time.perf_counter() - started
    cost = np.asarray(result.flown_cost)
    finite = np.isfinite(cost)
    return dict(
        groups=groups,
        compile_s=compile_s,
        wall_s=wall_s,
        evaluations_per_s=float(np.sum(result.evaluations)) / wall_s,
        mean=float(cost[finite].mean()),
        sem=float(cost[finite].std(ddof=1) / np.sqrt(finite.sum())),
        median=float(np.median(cost[finite])),
        costs=cost.tolist(),
        feasible=float(np.mean(np.asarray(result.feasible))),
        collisions=int(np.sum(result.collisions)),
    )


def main() -> None:
    """Flies every grouping of ``--groups`` and prints their table (and writes ``--json``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument(
        "--groups", type=int, nargs="+", default=[50, 10], help="update_groups (divisors of 500)"
    )
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    scenario = paper_scenario(christmas_terrain())
    rows = [flights(scenario, args.seeds, groups, args.iterations) for groups in args.groups]
    print(
        f"{args.seeds} SPSO-DPP flights, 500 x {args.iterations} a plan, jax {jax.__version__}, "
        f"{jax.local_device_count()} {jax.default_backend()} devices, "
        f"{time.strftime('%Y-%m-%d %H:%M')}\n"
    )
    print(
        "| update_groups | compile s | wall s | evaluations / s | flown cost mean +- s.e. "
        f"| median | minus groups={rows[0]['groups']}, same seeds | feasible | collisions |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    first = np.asarray(rows[0]["costs"])
    for r in rows:
        paired = np.asarray(r["costs"]) - first  # a flight infeasible in either grouping drops out
        paired = paired[np.isfinite(paired)]
        paired_sem = paired.std(ddof=1) / np.sqrt(len(paired)) if len(paired) > 1 else 0.0
        print(
            f"| {r['groups']} | {r['compile_s']:.1f} | {r['wall_s']:.1f} | "
            f"{r['evaluations_per_s']:,.0f} | {r['mean']:.1f} +- {r['sem']:.1f} | "
            f"{r['median']:.1f} | {paired.mean():+.1f} +- {paired_sem:.1f} | "
            f"{r['feasible']:.2f} | {r['collisions']} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
