"""Throughput of one study of SPSO-DPP flights against the chunk size it runs in.

The same F flights (paper's map, base weights, radii 50, 100 and 200 in turn) run through
``run_flights`` with each ``chunk_size``: a warm-up call of one chunk compiles the program, then
``--repeats`` calls of the whole study are timed; the median gives the rate. Every chunk size
must give the same flights bitwise (checked against the first).

Run: XLA_FLAGS=--xla_force_host_platform_device_count=2 python benchmarks/bench_chunks.py \\
     [--flights 400] [--chunks 8 16 32 64 128] [--population 500] [--iterations 20] \\
     [--repeats 3] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from spso_jax import christmas_terrain, paper_scenario, run_flights


def main(argv=None) -> list[dict]:
    """Times the study at each chunk size; prints a Markdown table and returns its rows."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=400)
    parser.add_argument("--chunks", type=int, nargs="+", default=[8, 16, 32, 64, 128])
    parser.add_argument("--population", type=int, default=500)
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", default=None, help="write the rows here as JSON")
    args = parser.parse_args(argv)
    scenario = paper_scenario(christmas_terrain(), "base")
    count = args.flights
    inputs = (
        jax.random.split(jax.random.key(0), count),
        jax.random.split(jax.random.key(1), count),
        jnp.asarray(np.resize([50.0, 100.0, 200.0], count)),
        jnp.tile(jnp.asarray(scenario.weights), (count, 1)),
    )
    settings = dict(population=args.population, iterations=args.iterations, step_floor=0.5)
    devices = jax.local_devices()
    print(
        f"{count} flights of {args.population} x {args.iterations}, {len(devices)} "
        f"{devices[0].platform} device(s), {platform.machine()}, jax {jax.__version__}, "
        f"{time.strftime('%Y-%m-%d %H:%M')}"
    )
    print(
        "\n| chunk size | flights a device | compile + first chunk s | wall s (median) "
        "| evaluations / s | same flights |\n|---|---|---|---|---|---|"
    )
    rows, reference = [], None
    for size in args.chunks:
        started = time.perf_counter()
        warm = tuple(leaf[:size] for leaf in inputs)
        jax.block_until_ready(run_flights(*warm, scenario, chunk_size=size, **settings))
        compile_s = time.perf_counter() - started
        walls = []
        for _ in range(args.repeats):
            started = time.perf_counter()
            flights = jax.block_until_ready(
                run_flights(*inputs, scenario, chunk_size=size, **settings)
            )
            walls.append(time.perf_counter() - started)
        flights = jax.tree.map(np.asarray, flights)
        reference = flights if reference is None else reference
        same = all(
            np.array_equal(a, b)
            for a, b in zip(jax.tree.leaves(reference), jax.tree.leaves(flights), strict=True)
        )
        wall = statistics.median(walls)
        evaluations = int(np.sum(flights.evaluations, dtype=np.int64))
        row = dict(
            chunk_size=size,
            per_device=size / len(devices),
            compile_s=compile_s,
            wall_s=wall,
            evaluations=evaluations,
            evaluations_per_s=evaluations / wall,
            same=same,
        )
        rows.append(row)
        print(
            f"| {size} | {row['per_device']:g} | {compile_s:.1f} | {wall:.2f} | "
            f"{row['evaluations_per_s']:,.0f} | {'yes' if same else 'NO'} |",
            flush=True,
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return rows


if __name__ == "__main__":
    main()
