"""Throughput of batched SPSO-DPP flights (run_flights) against the number of runs.

Each row is one jitted study of R vmapped dynamic flights (one weight case, one motion radius,
10 way-points: 8 plans of P x T a flight), compiled once (compile time reported apart) and then
called ``--repeats`` times; the median call gives the wall time and the cost evaluations a second.

Run: python benchmarks/bench_dynamic.py [--quick] [--runs 1 10 30 100] [--repeats 3]
Writes benchmarks/results/bench_dynamic-<date>.json (or --json OUT).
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

from spso_jax import open_terrain, paper_scenario
from spso_jax.batching.study import compile_flights

RESULTS = Path(__file__).resolve().parent / "results"


def measure(
    scenario, runs: int, *, optimizer: str, population: int, iterations: int, repeats: int
) -> dict:
    """Compile and time one study of ``runs`` flights; returns a result row."""
    started = time.perf_counter()
    compiled, args = compile_flights(
        jax.random.split(jax.random.key(0), runs),
        jax.random.split(jax.random.key(1), runs),
        jnp.full((runs,), 50.0),
        jnp.tile(scenario.weights, (runs, 1)),
        scenario,
        optimizer=optimizer,
        population=population,
        iterations=iterations,
    )
    compile_s = time.perf_counter() - started
    result = jax.block_until_ready(compiled(*args))  # warm-up
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        samples.append(time.perf_counter() - started)
    wall_s = statistics.median(samples)
    evaluations = int(result.evaluations.sum())
    return dict(
        optimizer=optimizer,
        runs=runs,
        population=population,
        iterations=iterations,
        compile_s=compile_s,
        wall_s=wall_s,
        samples_s=samples,
        evaluations=evaluations,
        evaluations_per_s=evaluations / wall_s,
        iteration_ms=1e3 * wall_s / (8 * iterations),
        mean_first_cost=float(
            jnp.nanmean(
                jnp.where(
                    jnp.isfinite(result.checkpoint_costs[..., 0]),
                    result.checkpoint_costs[..., 0],
                    jnp.nan,
                )
            )
        ),
    )


def main() -> None:
    """Times the studies of each ``--runs`` count; prints the table and writes it as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="20 iterations a plan instead of 200")
    parser.add_argument("--runs", type=int, nargs="+", default=[1, 10, 30, 100])
    parser.add_argument("--optimizer", default="spso", choices=("spso", "pso", "ga"))
    parser.add_argument("--population", type=int, default=500)
    parser.add_argument(
        "--iterations", type=int, default=None, help="default 200 (20 with --quick)"
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument(
        "--json", default=None, help="write the results here instead of benchmarks/results/"
    )
    parser.add_argument("--figure", default=None, help="draw the scaling curve into this PNG")
    args = parser.parse_args()
    iterations = args.iterations or (20 if args.quick else 200)
    terrain = open_terrain(args.terrain)
    scenario = paper_scenario(terrain, "base")
    device = jax.devices()[0]
    environment = (
        f"jax {jax.__version__}, {device.platform} ({device.device_kind}), "
        f"{platform.processor() or platform.machine()}, terrain {tuple(terrain.heights.shape)}, "
        f"{time.strftime('%Y-%m-%d %H:%M')}"
    )
    print(environment)
    print(
        "| runs | compile s | wall s (median) | ms / iteration | evaluations / s |\n"
        "|---|---|---|---|---|"
    )
    rows = []
    for runs in args.runs:
        row = measure(
            scenario,
            runs,
            optimizer=args.optimizer,
            population=args.population,
            iterations=iterations,
            repeats=args.repeats,
        )
        rows.append(row)
        print(
            f"| {runs} | {row['compile_s']:.1f} | {row['wall_s']:.3f} | "
            f"{row['iteration_ms']:.2f} | {row['evaluations_per_s']:,.0f} |",
            flush=True,
        )
    out = (
        Path(args.json)
        if args.json
        else RESULTS / f"bench_dynamic-{time.strftime('%Y%m%d-%H%M%S')}.json"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(dict(environment=environment, rows=rows), indent=2))
    print(f"written {out}")
    if args.figure:
        print(f"written {scaling_figure(rows, environment, Path(args.figure))}")


def scaling_figure(rows: list[dict], environment: str, path: Path) -> Path:
    """Evaluations per second and wall time against the number of runs, log-log."""
    from matplotlib.figure import Figure

    from spso_jax.app.plotting import save_figure

    runs = [row["runs"] for row in rows]
    figure = Figure(figsize=(8.4, 3.4), layout="constrained")
    rate, wall = figure.subplots(1, 2)
    rate.loglog(runs, [row["evaluations_per_s"] for row in rows], marker="o")
    rate.set(xlabel="flights in one call", ylabel="cost evaluations / s", title="throughput")
    wall.loglog(runs, [row["wall_s"] for row in rows], marker="o")
    wall.set(xlabel="flights in one call", ylabel="wall time s (compile apart)", title="wall time")
    figure.suptitle(environment, fontsize="small")
    return save_figure(figure, path)


if __name__ == "__main__":
    main()
