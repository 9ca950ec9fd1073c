"""What the per-checkpoint progress callback costs: the same batched flights with and without it.

Run: python benchmarks/bench_progress.py [--runs 30] [--population 500] [--iterations 50]
     [--repeats 5]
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
from spso_jax.app.progress import CheckpointProgress
from spso_jax.batching.study import compile_flights


def main() -> None:
    """Times the same flights with and without progress reports; prints the overhead."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--population", type=int, default=500)
    parser.add_argument("--iterations", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", default=None, help="write the results here as JSON")
    args = parser.parse_args()
    terrain = open_terrain(args.terrain)
    scenario = paper_scenario(terrain, "base")
    keys = jax.random.split(jax.random.key(0), args.runs)
    motion = jax.random.split(jax.random.key(1), args.runs)
    radii, weights = (
        jnp.full((args.runs,), 50.0),
        jnp.tile(jnp.asarray(scenario.weights), (args.runs, 1)),
    )
    lines = []
    variants = {
        "without progress": None,
        "with progress": CheckpointProgress(lines.append, "spso", 8),
    }
    programs = {
        name: compile_flights(
            keys,
            motion,
            radii,
            weights,
            scenario,
            population=args.population,
            iterations=args.iterations,
            on_checkpoint=report,
        )
        for name, report in variants.items()
    }
    samples = {name: [] for name in programs}
    for _ in range(args.repeats):  # interleaved, so that both see the same machine
        for name, (run, arguments) in programs.items():
            jax.block_until_ready(run(*arguments))
            if variants[name] is not None:
                variants[name].reported.clear()  # report every checkpoint of the timed run again
            started = time.perf_counter()
            jax.block_until_ready(run(*arguments))
            samples[name].append(time.perf_counter() - started)
    medians = {name: statistics.median(values) for name, values in samples.items()}
    overhead = medians["with progress"] / medians["without progress"] - 1
    print(
        f"{args.runs} flights, {args.population} x {args.iterations} per plan, "
        f"median of {args.repeats}, jax {jax.__version__} on {jax.devices()[0].platform}, "
        f"{time.strftime('%Y-%m-%d')}"
    )
    print("| variant | median s |\n|---|---|")
    for name, value in medians.items():
        print(f"| {name} | {value:.3f} |")
    print(f"progress overhead: {overhead:+.1%} ({len(lines)} progress lines)")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(
            json.dumps(dict(samples=samples, medians=medians, overhead=overhead), indent=2)
        )


if __name__ == "__main__":
    main()
