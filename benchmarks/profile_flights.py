"""Where batched SPSO-DPP flights spend their time: XLA's fused loops by self time, from a profile.

One call of F flights (paper's map, base weights, radius 50) is traced with ``jax.profiler``
(a Perfetto trace of the CPU thunks), after a warm-up call; each fused loop's own time (its
time minus that of the thunks it runs) is summed over the call. A loop that runs once a group
step is called ``checkpoints x iterations x update_groups`` times: its time per call is its share
of one group step.

Run: python benchmarks/profile_flights.py [--optimizer spso] [--runs 25] [--iterations 20]
     [--population 500] [--top 25] [--json OUT]
"""

from __future__ import annotations

import argparse
import collections
import gzip
import json
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp

from spso_jax import christmas_terrain, paper_scenario
from spso_jax.batching.study import compile_flights

# Perfetto events that are the runtime's own bookkeeping or the host thread waiting, not a loop's
# work
NOT_LOOPS = ("$", "Threadpool", "ThunkExecutor::Execute (wait")


def self_times(trace: Path) -> tuple[collections.Counter, collections.Counter]:
    """Per event name: microseconds of own time and the number of calls.

    Own time is an event's duration minus that of the events nested in it, thread by thread.
    """
    events = json.load(gzip.open(trace))["traceEvents"]
    by_thread = collections.defaultdict(list)
    for event in events:
        if event.get("ph") == "X" and not event["name"].startswith(NOT_LOOPS):
            by_thread[event["tid"]].append(event)
    own, calls = collections.Counter(), collections.Counter()
    for thread_events in by_thread.values():
        thread_events.sort(key=lambda event: (event["ts"], -event["dur"]))
        open_events = []
        for event in thread_events:
            while open_events and open_events[-1]["ts"] + open_events[-1]["dur"] <= event["ts"]:
                open_events.pop()
            if open_events:
                own[open_events[-1]["name"]] -= event["dur"]
            own[event["name"]] += event["dur"]
            calls[event["name"]] += 1
            open_events.append(event)
    return own, calls


def main(argv=None) -> dict:
    """Profiles one call of the flights, prints the loops by own time and returns them."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--optimizer", default="spso", choices=("spso", "pso", "ga"))
    parser.add_argument(
        "--runs", type=int, default=25, help="flights in the call (25: one device's share of 50)"
    )
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--population", type=int, default=500)
    parser.add_argument("--top", type=int, default=25)
    parser.add_argument("--json", default=None, help="write the results here as JSON")
    args = parser.parse_args(argv)
    scenario = paper_scenario(christmas_terrain(), "base")
    keys = jax.random.split(jax.random.key(0), args.runs)
    motion = jax.random.split(jax.random.key(1), args.runs)
    radii, weights = (
        jnp.full((args.runs,), 50.0),
        jnp.tile(jnp.asarray(scenario.weights), (args.runs, 1)),
    )
    settings = dict(step_floor=0.5) if args.optimizer == "spso" else {}
    run, arguments = compile_flights(
        keys,
        motion,
        radii,
        weights,
        scenario,
        optimizer=args.optimizer,
        population=args.population,
        iterations=args.iterations,
        **settings,
    )
    jax.block_until_ready(run(*arguments))
    with tempfile.TemporaryDirectory() as folder:
        jax.profiler.start_trace(folder, create_perfetto_trace=True)
        started = time.perf_counter()
        jax.block_until_ready(run(*arguments))
        wall = time.perf_counter() - started
        jax.profiler.stop_trace()
        own, calls = self_times(next(Path(folder).rglob("perfetto_trace.json.gz")))
    busy = sum(own.values())
    print(
        f"{args.runs} {args.optimizer} flights, {args.population} x {args.iterations} a plan, "
        f"{jax.device_count()} {jax.devices()[0].platform} device(s), jax {jax.__version__}, "
        f"{time.strftime('%Y-%m-%d %H:%M')}: {wall:.3f} s wall (profiled), "
        f"{busy / 1e6:.3f} s in loops"
    )
    print("\n| loop | calls | ms | us a call | share |\n|---|---|---|---|---|")
    rows = []
    for name, microseconds in own.most_common(args.top):
        rows.append(
            dict(
                loop=name,
                calls=calls[name],
                ms=microseconds / 1e3,
                us_per_call=microseconds / calls[name],
            )
        )
        print(
            f"| {name} | {calls[name]} | {microseconds / 1e3:.1f} | "
            f"{microseconds / calls[name]:.1f} | {microseconds / busy:.1%} |"
        )
    results = dict(
        optimizer=args.optimizer,
        runs=args.runs,
        iterations=args.iterations,
        population=args.population,
        wall_s=wall,
        busy_s=busy / 1e6,
        loops=rows,
    )
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
