"""A/B of this checkout's spso_jax against the package at another git revision, calls alternating.

Both versions are imported into one process (the other one as ``spso_rev``, from ``git archive``),
each lowers and compiles the same work: a batch of static plans (``study.lower_plans``, the
default), dynamic flights (``--flights``, ``study.lower_flights``), one unbatched plan
(``--single``), or the public kernel as a user calls it, ``path_cost(decode_spherical(omega))``
on ``--batch`` spherical paths of 8 nodes (``--kernel``), the same through
``spherical_path_cost(omega)`` where a version has it (``--spherical``, the pair where it has
not), or ``path_cost`` alone on those paths, decoded beforehand (``--cost``). Then their calls
alternate, so that the machine's drift falls on both alike. Prints the time of tracing and
lowering, of XLA's compiling, the median wall time and the evaluation rate of each, their ratio,
and whether every output leaf is bitwise the same.

Run: PYTHONPATH=. python benchmarks/compare_revisions.py REV [--optimizer spso]
     [--flights | --single | --kernel | --spherical | --cost] [--runs 30] [--batch 50000]
     [--population 500] [--iterations 50] [--repeats 7] [--json OUT]
"""

from __future__ import annotations

import argparse
import importlib
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from spso_jax import christmas_terrain, decode_spherical

ROOT = Path(__file__).resolve().parent.parent


def import_revision(revision: str, folder: Path):
    """The package at ``revision``, imported as ``spso_rev`` from an archive in ``folder``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "spso_jax"], capture_output=True, check=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    (folder / "spso_jax").rename(folder / "spso_rev")
    sys.path.insert(0, str(folder))
    return importlib.import_module("spso_rev")


def compiled_batch(package, args):
    """The batch of ``args`` on the paper's map, base weights, lowered and compiled by ``package``.

    Returns:
      (run, arguments, (trace + lower seconds, XLA compile seconds)).
    """
    try:  # the layer subpackages, or the flat modules of older revisions
        study = importlib.import_module(package.__name__ + ".batching.study")
    except ModuleNotFoundError:
        study = importlib.import_module(package.__name__ + ".study")
    # the paper's map from the current package: older revisions may not ship it
    scenario = package.paper_scenario(package.Terrain(jnp.asarray(christmas_terrain().heights)))
    keys = jax.random.split(jax.random.key(0), args.runs)
    weights = jnp.tile(scenario.weights[None], (args.runs, 1))
    started = time.perf_counter()
    if args.kernel_work:
        box = package.spherical_search_box(scenario, 8)
        omega = jax.random.uniform(
            jax.random.key(0), (args.batch, 8, 3), minval=box.lower, maxval=box.upper
        )
        if args.cost:
            points = decode_spherical(
                omega, scenario
            )  # this checkout's decoder: both cost the same points
            run, arguments = jax.jit(lambda p: package.path_cost(p, scenario)), (points,)
        elif args.spherical and hasattr(package, "spherical_path_cost"):
            run, arguments = jax.jit(lambda o: package.spherical_path_cost(o, scenario)), (omega,)
        else:
            run, arguments = (
                jax.jit(
                    lambda o: package.path_cost(package.decode_spherical(o, scenario), scenario)
                ),
                (omega,),
            )
        lowered = run.lower(*arguments)
    elif args.single:
        plan = getattr(package, args.optimizer)
        run = jax.jit(
            lambda key: plan(
                key, scenario, n_nodes=8, population=args.population, iterations=args.iterations
            )
        )
        lowered, arguments = run.lower(keys[0]), (keys[0],)
    elif args.flights:
        motion_keys = jax.random.split(jax.random.key(1), args.runs)
        batch = study.lower_flights(
            keys,
            motion_keys,
            jnp.full((args.runs,), 50.0),
            weights,
            scenario,
            optimizer=args.optimizer,
            population=args.population,
            iterations=args.iterations,
        )
        lowered, arguments = batch, batch.arguments
    else:
        batch = study.lower_plans(
            keys,
            weights,
            scenario,
            optimizer=args.optimizer,
            n_nodes=10,
            population=args.population,
            iterations=args.iterations,
        )
        lowered, arguments = batch, batch.arguments
    traced = time.perf_counter()
    run = lowered.compile()
    return run, arguments, (traced - started, time.perf_counter() - traced)


def main(argv=None) -> dict:
    """Runs the A/B, prints its table and returns the result (JSON-ready)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision")
    parser.add_argument("--optimizer", default="spso")
    work = parser.add_mutually_exclusive_group()
    work.add_argument(
        "--flights", action="store_true", help="dynamic flights instead of static plans"
    )
    work.add_argument("--single", action="store_true", help="one unbatched plan (8 nodes)")
    work.add_argument(
        "--kernel", action="store_true", help="decode + cost of --batch spherical paths"
    )
    work.add_argument(
        "--spherical",
        action="store_true",
        help="spherical_path_cost of --batch spherical paths "
        "(decode + cost where a version lacks it)",
    )
    work.add_argument(
        "--cost", action="store_true", help="path_cost alone of --batch decoded paths"
    )
    parser.add_argument("--batch", type=int, default=50_000)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--population", type=int, default=500)
    parser.add_argument("--iterations", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    # --batch paths of 8 nodes, not plans or flights
    args.kernel_work = args.kernel or args.spherical or args.cost
    sys.path.insert(0, str(ROOT))
    with tempfile.TemporaryDirectory() as folder:
        packages = {
            "checkout": importlib.import_module("spso_jax"),
            args.revision: import_revision(args.revision, Path(folder)),
        }
        batches = {name: compiled_batch(package, args) for name, package in packages.items()}
    outputs = {
        name: jax.block_until_ready(run(*arguments))
        for name, (run, arguments, _) in batches.items()
    }
    samples = {name: [] for name in batches}
    for _ in range(args.repeats):
        for name, (run, arguments, _) in batches.items():
            started = time.perf_counter()
            jax.block_until_ready(run(*arguments))
            samples[name].append(time.perf_counter() - started)
    first, second = (jax.tree.leaves(out) for out in outputs.values())
    identical = len(first) == len(second) and all(
        np.array_equal(a, b) for a, b in zip(first, second, strict=True)
    )
    medians = {name: statistics.median(times) for name, times in samples.items()}
    if args.kernel_work:
        kernel = (
            "path_cost"
            if args.cost
            else "spherical_path_cost"
            if args.spherical
            else "decode + path_cost"
        )
        what = f"{kernel} of {args.batch} paths of 8 nodes"
    elif args.single:
        what = (
            f"one unbatched plan, {args.optimizer}, 8 nodes, {args.population} x {args.iterations}"
        )
    else:
        what = (
            f"{args.runs} {'flights' if args.flights else 'plans'}, {args.optimizer}, "
            f"{args.population} x {args.iterations}"
        )
    print(
        f"{what}, jax {jax.__version__}, "
        f"{jax.local_device_count()} {jax.default_backend()} devices, "
        f"{time.strftime('%Y-%m-%d %H:%M')}\n"
    )
    # cost evaluations a call: the batch, or those the plans and flights count (fallbacks included)
    evaluations = {
        name: args.batch if args.kernel_work else int(np.sum(out.evaluations))
        for name, out in outputs.items()
    }
    rates = {name: evaluations[name] / medians[name] for name in batches}
    print(
        "| version | trace + lower s | compile s | wall s (median) | evaluations / s |\n"
        "|---|---|---|---|---|"
    )
    for name, (_, _, (trace_s, compile_s)) in batches.items():
        print(
            f"| {name} | {trace_s:.1f} | {compile_s:.1f} | {medians[name]:.3f} | "
            f"{rates[name]:,.0f} |"
        )
    speedup = medians[args.revision] / medians["checkout"]
    print(
        f"\ncheckout {speedup:.2f}x as fast as {args.revision}; "
        f"outputs bitwise the same: {identical}"
    )
    result = dict(
        what=what,
        trace_s={n: b[2][0] for n, b in batches.items()},
        compile_s={n: b[2][1] for n, b in batches.items()},
        samples=samples,
        medians=medians,
        evaluations=evaluations,
        rates=rates,
        speedup=speedup,
        identical=identical,
    )
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
