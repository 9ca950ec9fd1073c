"""Sharded flights: each device vmapping its own shard (shard_map) against XLA's partitioner.

Both programs fly the same flights from the same sharded inputs, in one process: ``jit(vmap(...))``
left to the partitioner, and ``study.run_flights``'s program, which runs each device's shard
through ``jax.shard_map``. Calls alternate between the two, so that a drift in the machine's speed
hits both; medians over ``--repeats`` calls each, compile apart.

Run: XLA_FLAGS=--xla_force_host_platform_device_count=2 python benchmarks/bench_sharding.py
     [--optimizers spso ga] [--runs 30] [--iterations 20] [--repeats 6]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import jax
import jax.numpy as jnp

from spso_jax import open_terrain, paper_scenario
from spso_jax.batching import sharding, study


def measure(scenario, optimizer: str, runs: int, iterations: int, repeats: int) -> list[dict]:
    """Rows for the partitioner's program and the shard_map one, timed alternately."""
    keys, motion_keys = (
        jax.random.split(jax.random.key(0), runs),
        jax.random.split(jax.random.key(1), runs),
    )
    # the flights' arguments and static settings as study.run_flights builds them
    arguments, static, _ = study._flight_arguments(
        keys,
        motion_keys,
        jnp.full((runs,), 50.0),
        jnp.tile(scenario.weights, (runs, 1)),
        scenario,
        optimizer,
        10,
        dict(iterations=iterations, population=500),
    )
    flights = study._vmapped_flights(static["optimizer"], 10, static["settings"])
    programs, compile_s, results = {}, {}, {}
    for name, function in (
        ("automatic partitioner", flights),
        ("shard_map per device", sharding.per_device(flights, 4)),
    ):
        started = time.perf_counter()
        programs[name] = jax.jit(function).lower(*arguments).compile()
        compile_s[name] = time.perf_counter() - started
        results[name] = jax.block_until_ready(programs[name](*arguments))  # warm-up
    first, second = results.values()
    assert bool(jnp.all(first.checkpoint_costs == second.checkpoint_costs)), (
        "the two programs disagree"
    )
    samples = {name: [] for name in programs}
    for _ in range(repeats):
        for name, program in programs.items():
            started = time.perf_counter()
            jax.block_until_ready(program(*arguments))
            samples[name].append(time.perf_counter() - started)
    evaluations = int(first.evaluations.sum())
    return [
        dict(
            optimizer=optimizer,
            program=name,
            runs=runs,
            iterations=iterations,
            compile_s=compile_s[name],
            wall_s=statistics.median(times),
            samples_s=times,
            evaluations_per_s=evaluations / statistics.median(times),
        )
        for name, times in samples.items()
    ]


def main() -> None:
    """Times both programs of each optimiser, calls alternating; prints the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--optimizers", nargs="+", default=["spso", "ga"], choices=("spso", "pso", "ga")
    )
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=6)
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument("--json", default=None, help="write the rows here")
    args = parser.parse_args()
    terrain = open_terrain(args.terrain)
    scenario = paper_scenario(terrain)
    rows = [
        row
        for name in args.optimizers
        for row in measure(scenario, name, args.runs, args.iterations, args.repeats)
    ]
    print(
        f"jax {jax.__version__}, {jax.local_device_count()} {jax.default_backend()} devices, "
        f"{time.strftime('%Y-%m-%d %H:%M')}; {args.runs} flights, 500 x {args.iterations} a plan"
    )
    print(
        "| optimizer | program | compile s | wall s (median) | evaluations / s |\n"
        "|---|---|---|---|---|"
    )
    for row in rows:
        print(
            f"| {row['optimizer']} | {row['program']} | {row['compile_s']:.1f} | "
            f"{row['wall_s']:.3f} | {row['evaluations_per_s']:,.0f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
