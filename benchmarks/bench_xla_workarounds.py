"""The swarm's two fusion workarounds against ``jax.lax.optimization_barrier``, side by side.

``spso_jax._xla.stored`` (a division by a 1 XLA cannot fold) and ``spso_jax._xla.kept_apart``
(a conditional XLA cannot decide) keep XLA:CPU from copying cheap producers into the loops that
read them. This script builds each work twice in one process, once as the package has it and
once with the swarm's two helpers replaced by ``optimization_barrier`` versions, compiles both
(compile time apart), checks whether their outputs are bitwise the same, and times their calls
alternating: 30 SPSO-DPP flights (500 x 50), one unbatched 500 x 200 plan, and one
``update_groups=1`` plan (100 x 200), where the conditional serves.

Run: JAX_PLATFORMS=cpu python benchmarks/bench_xla_workarounds.py [--repeats 7] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import jax
import jax.numpy as jnp
import numpy as np

from spso_jax import christmas_terrain, paper_scenario, spso
from spso_jax.batching.study import lower_flights
from spso_jax.optimizers import swarm


def barrier_stored(x, one):
    """``spso_jax._xla.stored`` with an optimization barrier in place of the division."""
    del one
    return jax.lax.optimization_barrier(x)


def barrier_kept_apart(f, x, count):
    """``spso_jax._xla.kept_apart`` with an optimization barrier in place of the conditional."""
    del count
    return jax.lax.optimization_barrier(f(x))


def build(work: str, scenario, runs: int):
    """(compiled call, its arguments, compile seconds) of ``work`` with the swarm as it is now."""
    jax.clear_caches()
    started = time.perf_counter()
    if work == "flights":
        batch = lower_flights(
            jax.random.split(jax.random.key(0), runs),
            jax.random.split(jax.random.key(1), runs),
            jnp.full((runs,), 50.0),
            jnp.tile(scenario.weights[None], (runs, 1)),
            scenario,
            optimizer="spso",
            population=500,
            iterations=50,
        )
        return batch.compile(), batch.arguments, time.perf_counter() - started
    settings = dict(population=500) if work == "plan" else dict(population=100, update_groups=1)
    run = jax.jit(lambda key: spso(key, scenario, n_nodes=10, iterations=200, **settings))
    arguments = (jax.random.key(0),)
    return run.lower(*arguments).compile(), arguments, time.perf_counter() - started


def main(argv=None) -> dict:
    """Builds, checks and times each work in both variants; prints a Markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    scenario = paper_scenario(christmas_terrain())
    originals = swarm.stored, swarm.kept_apart
    report = {}
    print(f"jax {jax.__version__}, {jax.devices()[0].platform}, {time.strftime('%Y-%m-%d %H:%M')}")
    print("| work | variant | compile s | median s | min s | max s | bitwise the same |")
    print("|---|---|---|---|---|---|---|")
    for work in ("flights", "plan", "one group"):
        variants = {}
        for variant in ("workarounds", "optimization_barrier"):
            barrier = variant == "optimization_barrier"
            swarm.stored, swarm.kept_apart = (
                (barrier_stored, barrier_kept_apart) if barrier else originals
            )
            variants[variant] = build(work, scenario, args.runs)
        swarm.stored, swarm.kept_apart = originals
        outputs = {name: jax.block_until_ready(run(*a)) for name, (run, a, _) in variants.items()}
        try:
            jax.tree.map(np.testing.assert_array_equal, *outputs.values())
            same = True
        except AssertionError:
            same = False
        samples = {name: [] for name in variants}
        for _ in range(args.repeats):
            for name, (run, arguments, _) in variants.items():
                started = time.perf_counter()
                jax.block_until_ready(run(*arguments))
                samples[name].append(time.perf_counter() - started)
        for name, (_, _, compile_s) in variants.items():
            times = samples[name]
            print(
                f"| {work} | {name} | {compile_s:.1f} | {statistics.median(times):.4f} | "
                f"{min(times):.4f} | {max(times):.4f} | {'yes' if same else 'no'} |",
                flush=True,
            )
        report[work] = dict(samples=samples, same=same)
    if args.json:
        with open(args.json, "w") as file:
            json.dump(report, file, indent=2)
    return report


if __name__ == "__main__":
    main()
