"""The machine's limit for the cost kernel: XLA's cost analysis against peak flops and bandwidth.

Run: python benchmarks/bench_limit.py [--batch 50000] [--repeats 7] [--json OUT]

XLA counts the flops, transcendentals and bytes of one compiled call; a large float32 matrix
product measures the peak flop rate and a large copy the memory bandwidth. Their ratio bounds the
evaluations per second any implementation of the same arithmetic could reach on this machine.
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

from spso_jax import decode_spherical, open_terrain, paper_scenario, path_cost, spherical_search_box


def median_seconds(compiled, *args, repeats: int) -> float:
    """Median wall seconds of ``repeats`` calls of ``compiled(*args)``, after one warm-up call."""
    jax.block_until_ready(compiled(*args))
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        samples.append(time.perf_counter() - started)
    return statistics.median(samples)


def peak_flops(repeats: int, size: int = 2048) -> float:
    """float32 flop/s of a (size x size) matrix product (2 size^3 flops)."""
    a = jax.random.normal(jax.random.key(0), (size, size), jnp.float32)
    b = jax.random.normal(jax.random.key(1), (size, size), jnp.float32)
    compiled = jax.jit(jnp.matmul).lower(a, b).compile()
    return 2 * size**3 / median_seconds(compiled, a, b, repeats=repeats)


def peak_bandwidth(repeats: int, megabytes: int = 256) -> float:
    """Bytes/s of streaming a large array through memory in place (read and write counted).

    The buffer is donated, so no call pays for allocating and faulting in a fresh output.
    """
    x = jnp.ones((megabytes * 2**20 // 4,), jnp.float32)
    compiled = jax.jit(lambda v: v + 1.0, donate_argnums=0).lower(x).compile()
    x = jax.block_until_ready(compiled(x))
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        x = jax.block_until_ready(compiled(x))
        samples.append(time.perf_counter() - started)
    return 2 * x.nbytes / statistics.median(samples)


def analysed(compiled) -> dict:
    """XLA's count of flops, transcendentals and bytes accessed in one call of ``compiled``."""
    analysis = compiled.cost_analysis()
    analysis = analysis[0] if isinstance(analysis, (list, tuple)) else analysis
    return {
        name: float(analysis.get(name, 0.0))
        for name in ("flops", "transcendentals", "bytes accessed")
    }


def main() -> None:
    """Measures the machine's peaks and each kernel's rate; prints the table against the limit."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument("--batch", type=int, default=50_000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", default=None, help="write the results here as JSON")
    args = parser.parse_args()
    terrain = open_terrain(args.terrain)
    scenario = paper_scenario(terrain, "reference")
    box = spherical_search_box(scenario, 10)
    omega = jax.random.uniform(
        jax.random.key(0), (args.batch, 10, 3), minval=box.lower, maxval=box.upper
    )
    points = decode_spherical(omega, scenario)
    flops, bandwidth = peak_flops(args.repeats), peak_bandwidth(args.repeats)
    rows = []
    for what, function, operand in (
        ("path_cost", lambda p: path_cost(p, scenario), points),
        ("decode + path_cost", lambda o: path_cost(decode_spherical(o, scenario), scenario), omega),
    ):
        compiled = jax.jit(function).lower(operand).compile()
        counts = {name: value / args.batch for name, value in analysed(compiled).items()}
        measured = args.batch / median_seconds(compiled, operand, repeats=args.repeats)
        by_flops = flops / max(counts["flops"], 1.0)
        by_bytes = bandwidth / max(counts["bytes accessed"], 1.0)
        limit = min(by_flops, by_bytes)
        rows.append(
            dict(
                what=what,
                per_evaluation=counts,
                measured_per_s=measured,
                limit_by_flops=by_flops,
                limit_by_bytes=by_bytes,
                limit_per_s=limit,
                fraction_of_limit=measured / limit,
            )
        )
    device = jax.devices()[0]
    header = (
        f"jax {jax.__version__}, {device.platform} ({device.device_kind}), {platform.machine()}, "
        f"batch {args.batch}, {time.strftime('%Y-%m-%d')}; "
        f"peak {flops / 1e9:.1f} GFLOP/s (matmul), {bandwidth / 1e9:.1f} GB/s (copy)"
    )
    print(header)
    print(
        "| kernel | flops / eval | transcendentals / eval | bytes / eval | measured evals/s "
        "| limit evals/s (flops, bytes) | fraction of limit |\n|---|---|---|---|---|---|---|"
    )
    for row in rows:
        c = row["per_evaluation"]
        print(
            f"| {row['what']} | {c['flops']:,.0f} | {c['transcendentals']:,.0f} | "
            f"{c['bytes accessed']:,.0f} | {row['measured_per_s']:,.0f} | "
            f"{row['limit_per_s']:,.0f} ({row['limit_by_flops']:,.0f}, "
            f"{row['limit_by_bytes']:,.0f}) | {row['fraction_of_limit']:.0%} |"
        )
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(
            json.dumps(
                dict(environment=header, peak_flops=flops, peak_bandwidth=bandwidth, rows=rows),
                indent=2,
            )
        )


if __name__ == "__main__":
    main()
