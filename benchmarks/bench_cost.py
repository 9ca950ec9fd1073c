"""Cost-kernel throughput and SPSO plan wall time, compile time reported apart.

Run: python benchmarks/bench_cost.py [--terrain PATH] [--repeats 7] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import jax

from spso_jax import (
    decode_spherical,
    open_terrain,
    paper_scenario,
    path_cost,
    spherical_search_box,
    spso,
)


def timed(function, *args, repeats: int):
    """(compile seconds, median call seconds) of a jitted function."""
    started = time.perf_counter()
    compiled = jax.jit(function).lower(*args).compile()
    compile_s = time.perf_counter() - started
    jax.block_until_ready(compiled(*args))  # warm-up
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        samples.append(time.perf_counter() - started)
    return compile_s, statistics.median(samples)


def main() -> None:
    """Times the kernel at each batch size and SPSO plans; prints the table, writes ``--json``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", default=None, help="write the results here as JSON")
    args = parser.parse_args()
    terrain = open_terrain(args.terrain)
    scenario = paper_scenario(terrain, "reference")
    n_nodes = 10
    box = spherical_search_box(scenario, n_nodes)
    rows = []
    for batch in (500, 5_000, 50_000, 500_000):
        omega = jax.random.uniform(
            jax.random.key(0), (batch, n_nodes, 3), minval=box.lower, maxval=box.upper
        )
        points = decode_spherical(omega, scenario)
        compile_s, call_s = timed(lambda p: path_cost(p, scenario), points, repeats=args.repeats)
        rows.append(
            dict(
                what=f"path_cost, batch {batch}",
                compile_s=compile_s,
                median_s=call_s,
                evaluations_per_s=batch / call_s,
            )
        )
        compile_s, call_s = timed(
            lambda o: path_cost(decode_spherical(o, scenario), scenario),
            omega,
            repeats=args.repeats,
        )
        rows.append(
            dict(
                what=f"decode + path_cost, batch {batch}",
                compile_s=compile_s,
                median_s=call_s,
                evaluations_per_s=batch / call_s,
            )
        )
    settings = dict(n_nodes=n_nodes, population=500, iterations=200)
    key = jax.random.key(0)
    one = jax.jit(lambda k: spso(k, scenario, **settings))
    compile_s, call_s = timed(one, key, repeats=max(3, args.repeats // 2))
    evaluations = int(one(key).evaluations)
    rows.append(
        dict(
            what="one SPSO plan 500 x 200",
            compile_s=compile_s,
            median_s=call_s,
            evaluations_per_s=evaluations / call_s,
        )
    )
    keys = jax.random.split(key, 10)
    ten = jax.jit(jax.vmap(lambda k: spso(k, scenario, **settings)))
    compile_s, call_s = timed(ten, keys, repeats=max(3, args.repeats // 2))
    evaluations = int(ten(keys).evaluations.sum())
    rows.append(
        dict(
            what="10 vmapped SPSO plans 500 x 200",
            compile_s=compile_s,
            median_s=call_s,
            evaluations_per_s=evaluations / call_s,
        )
    )
    device = jax.devices()[0]
    header = (
        f"jax {jax.__version__}, {device.platform} ({device.device_kind}), "
        f"{platform.processor() or platform.machine()}, "
        f"terrain {tuple(terrain.heights.shape)}, {time.strftime('%Y-%m-%d')}"
    )
    print(header)
    print("| what | compile s | median s | evaluations / s |\n|---|---|---|---|")
    for row in rows:
        print(
            f"| {row['what']} | {row['compile_s']:.2f} | {row['median_s']:.4f} | "
            f"{row['evaluations_per_s']:,.0f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(dict(environment=header, rows=rows), indent=2))


if __name__ == "__main__":
    main()
