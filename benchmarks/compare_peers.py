"""Our planner against the alternatives a user would pick, side by side: same budget, same cost.

Christmas map, paper scenario, base weights (1, 5, 10, 1), N = 8 free nodes, population 500,
``--iterations`` iterations (default 50) and ``--runs`` independent runs (default 30) per method:

- spso_jax SPSO: the runs as one jitted, vmapped call (``spso_jax.batching.study.compile_plans``),
  with the default group-wise global-best update (groups of about 50) and synchronous
  (``update_groups=1``, the update evosax's and PySwarms' PSOs use);
- spso_jax SPSO-DPP: ``--runs`` dynamic flights (8 re-plans each, ``--dpp-iterations``
  iterations a plan) with ``spso_jax.batching.study.compile_flights``;
- NumPy SPSO: the same algorithm in vectorised NumPy (benchmarks/numpy_spso.py), the runs on one
  batch axis;
- the loop-by-loop port of the reference cost (tests/reference_loop.py), one path at a time, on
  ``--loop-evals`` random paths: the per-evaluation baseline (no optimiser around it);
- evosax's PSO (ask/tell) on our JAX kernel (decode_spherical + path_cost), runs vmapped;
- PySwarms' GlobalBestPSO on the NumPy cost, runs one after another (its API has one swarm).

The peers search the unit cube mapped affinely onto our spherical box (r, psi, phi), with the
settings of ours where their API has them (see ``notes`` in the output). Wall time is the median
over ``--repeats`` calls after a warm-up call, compile time apart; evaluations / s counts every
cost evaluation of the call, initial population included. Mean best cost is over the feasible runs.
A peer library that is missing or fails is reported as such, not left out.

Run: PYTHONPATH=. python benchmarks/compare_peers.py [--iterations 50] [--runs 30] [--repeats 3]
     [--dpp-iterations 10] [--loop-evals 2000] [--only NAME ...] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import tempfile
import time
import traceback
from importlib import metadata
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from spso_jax import decode_spherical, open_terrain, paper_scenario, path_cost, spherical_search_box
from spso_jax.batching.study import compile_flights, compile_plans
from spso_jax.optimizers.swarm_plan import default_update_groups

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
import numpy_spso  # noqa: E402

DEFAULT_JSON = HERE / "results" / "compare_peers.json"
N_NODES = 8
METHODS = (
    "ours_spso",
    "ours_spso_sync",
    "ours_dpp",
    "numpy_spso",
    "loop_reference",
    "evosax_pso",
    "pyswarms_gbest",
)
# The reference SPSO settings (spso_jax.spso defaults), used by every swarm here.
INERTIA, DAMPING, COGNITIVE, SOCIAL, VELOCITY_FRACTION = 1.0, 0.98, 1.5, 1.5, 0.5


class NotInstalled(Exception):
    """A peer library could not be imported."""


def version(package: str) -> str | None:
    """The installed version of ``package``, or None where it is not installed."""
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def median_time(call, repeats: int, *, warm_up: bool = True):
    """(median seconds, all samples, last result) of ``call()`` after one warm-up call."""
    result = call() if warm_up else None
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        result = call()
        samples.append(time.perf_counter() - started)
    return statistics.median(samples), samples, result


def cost_summary(costs) -> dict:
    """Mean and std of the finite best costs, and how many of the runs are feasible ("k/n")."""
    costs = np.asarray(costs, np.float64).ravel()
    finite = costs[np.isfinite(costs)]
    return dict(
        mean_best_cost=float(finite.mean()) if finite.size else math.inf,
        std_best_cost=float(finite.std()) if finite.size else math.nan,
        feasible=f"{finite.size}/{costs.size}",
    )


def row(
    method, label, *, evaluations, median_s, samples, compile_s=None, costs=None, notes="", **extra
):
    """One method's result row: its timing (seconds), evaluation rate, cost summary and notes."""
    out = dict(
        method=method,
        label=label,
        status="ok",
        runs=extra.pop("runs", None),
        evaluations=int(evaluations),
        compile_s=compile_s,
        median_s=median_s,
        samples_s=samples,
        evaluations_per_s=evaluations / median_s,
        notes=notes,
    )
    out.update(
        cost_summary(costs)
        if costs is not None
        else dict(mean_best_cost=None, std_best_cost=None, feasible=None)
    )
    out.update(extra)
    return out


# --- the methods -------------------------------------------------------------------------------


def bench_ours_spso(ctx, update_groups=None):
    """spso_jax SPSO's runs as one compiled, vmapped call; ``update_groups=1``: synchronous."""
    a = ctx.args
    keys = jax.random.split(jax.random.key(a.seed), a.runs)
    weights = jnp.tile(ctx.scenario.weights[None], (a.runs, 1))
    started = time.perf_counter()
    groups = default_update_groups(a.population) if update_groups is None else update_groups
    compiled, arguments = compile_plans(
        keys,
        weights,
        ctx.scenario,
        optimizer="spso",
        n_nodes=N_NODES,
        population=a.population,
        iterations=a.iterations,
        update_groups=groups,
    )
    compile_s = time.perf_counter() - started
    median_s, samples, result = median_time(
        lambda: jax.block_until_ready(compiled(*arguments)), a.repeats
    )
    sync = update_groups == 1
    return row(
        "ours_spso_sync" if sync else "ours_spso",
        f"spso_jax SPSO{' synchronous (update_groups=1)' if sync else ''}, "
        f"{a.runs} runs vmapped in one jit",
        runs=a.runs,
        evaluations=np.asarray(result.evaluations).sum(),
        median_s=median_s,
        samples=samples,
        compile_s=compile_s,
        costs=result.best_cost,
        notes=f"study.compile_plans; float32; {groups} update groups of {a.population // groups}",
    )


def bench_ours_dpp(ctx):
    """spso_jax SPSO-DPP: ``--runs`` dynamic flights as one compiled call, motion radius 50."""
    a = ctx.args
    keys = jax.random.split(jax.random.key(a.seed), a.runs)
    motion_keys = jax.random.split(jax.random.key(a.seed + 1), a.runs)
    radii = jnp.full((a.runs,), 50.0)
    weights = jnp.tile(ctx.scenario.weights[None], (a.runs, 1))
    started = time.perf_counter()
    compiled, arguments = compile_flights(
        keys,
        motion_keys,
        radii,
        weights,
        ctx.scenario,
        optimizer="spso",
        n_waypoints=N_NODES + 2,
        population=a.population,
        iterations=a.dpp_iterations,
    )
    compile_s = time.perf_counter() - started
    median_s, samples, result = median_time(
        lambda: jax.block_until_ready(compiled(*arguments)), a.repeats
    )
    feasible = np.asarray(result.feasible)
    return row(
        "ours_dpp",
        f"spso_jax SPSO-DPP, {a.runs} flights (run_flights), {a.dpp_iterations} it/plan",
        runs=a.runs,
        evaluations=np.asarray(result.evaluations).sum(),
        median_s=median_s,
        samples=samples,
        compile_s=compile_s,
        costs=np.asarray(result.checkpoint_costs)[:, 0],
        notes=(
            f"8 re-plans per flight at {a.population} x {a.dpp_iterations}, motion radius 50; "
            f"best cost column = cost 1 (checkpoint-1 plan, {a.dpp_iterations} iterations, "
            f"not the static budget); flights feasible {int(feasible.sum())}/{feasible.size}"
        ),
    )


def bench_numpy_spso(ctx):
    """The vectorised NumPy SPSO of benchmarks/numpy_spso.py, the runs on one batch axis."""
    a = ctx.args
    np_scenario = numpy_spso.from_scenario(ctx.scenario, dtype=np.dtype(a.numpy_dtype))
    groups = default_update_groups(a.population)

    def call():
        return numpy_spso.spso_np(
            np.random.default_rng(a.seed),
            np_scenario,
            N_NODES,
            a.population,
            a.iterations,
            runs=a.runs,
            update_groups=groups,
        )

    median_s, samples, result = median_time(call, a.repeats, warm_up=False)
    return row(
        "numpy_spso",
        f"NumPy SPSO, {a.runs} runs vectorised",
        runs=a.runs,
        evaluations=result.evaluations.sum(),
        median_s=median_s,
        samples=samples,
        costs=result.best_cost,
        notes=f"benchmarks/numpy_spso.py; {a.numpy_dtype}; same algorithm, {groups} update groups",
    )


def bench_loop_reference(ctx):
    """The loop-by-loop reference cost on ``--loop-evals`` random paths, one at a time."""
    import reference_loop

    a = ctx.args
    s = numpy_spso.from_scenario(ctx.scenario)
    lower, upper = numpy_spso.spherical_box_np(s, N_NODES)
    omega = lower + np.random.default_rng(a.seed).random((a.loop_evals, N_NODES, 3)) * (
        upper - lower
    )
    heights = np.asarray(ctx.scenario.terrain.heights)
    weights = tuple(float(w) for w in s.weights)

    def call():
        costs = np.empty(a.loop_evals)
        for i in range(a.loop_evals):
            nodes = reference_loop.decode(s.start, omega[i], s.lower, s.upper)
            terms = reference_loop.cost_terms(
                nodes,
                s.start,
                s.goal,
                s.threats,
                heights,
                s.lower[2],
                s.upper[2],
                s.drone_size,
                s.danger_distance,
            )
            costs[i] = reference_loop.weighted_cost(terms, weights)
        return costs

    median_s, samples, costs = median_time(call, a.repeats, warm_up=False)
    # same cost: the loop port and the vectorised NumPy cost agree on these paths
    vectorised = numpy_spso.path_cost_np(numpy_spso.decode_np(omega, s), s)
    finite = np.isfinite(costs)
    same_inf = bool((finite == np.isfinite(vectorised)).all())
    rel = float(
        np.max(np.abs(costs[finite] - vectorised[finite]) / np.abs(costs[finite]), initial=0.0)
    )
    return row(
        "loop_reference",
        f"reference cost, loop port, {a.loop_evals} paths one at a time",
        evaluations=a.loop_evals,
        median_s=median_s,
        samples=samples,
        notes=(
            f"tests/reference_loop.py decode + cost_terms (float64); "
            f"cost evaluation only, no optimiser; "
            f"vs numpy_spso cost: infeasible agree {same_inf}, max rel diff {rel:.1e}"
        ),
    )


def bench_evosax(ctx):
    """evosax's PSO (ask/tell) on our JAX kernel, the runs vmapped; NotInstalled without it."""
    try:
        from evosax.algorithms import PSO
    except Exception as error:  # ImportError, or an incompatible jax/flax
        raise NotInstalled(f"{type(error).__name__}: {error}") from None
    a = ctx.args
    scenario = ctx.scenario
    box = spherical_search_box(scenario, N_NODES)
    lower, width = box.lower.reshape(-1), (box.upper - box.lower).reshape(-1)
    dims = lower.size
    strategy = PSO(population_size=a.population, solution=jnp.zeros(dims))
    params = strategy.default_params.replace(
        inertia_coeff=INERTIA, cognitive_coeff=COGNITIVE, social_coeff=SOCIAL
    )

    def fitness(unit):  # (P, V) in [0, 1] -> (P,) our kernel's cost
        omega = (lower[None] + unit * width[None]).reshape(-1, N_NODES, 3)
        return path_cost(decode_spherical(omega, scenario), scenario)

    def run(key):
        init_key, draw_key, loop_key = jax.random.split(key, 3)
        population = jax.random.uniform(draw_key, (a.population, dims))
        state = strategy.init(init_key, population, fitness(population), params)

        def generation(state, inputs):
            t, step_key = inputs
            ask_key, tell_key = jax.random.split(step_key)
            step_params = params.replace(inertia_coeff=INERTIA * DAMPING ** t.astype(jnp.float32))
            population, state = strategy.ask(ask_key, state, step_params)
            population = jnp.clip(population, 0.0, 1.0)  # evosax's PSO has no bounds: clamp
            state, _ = strategy.tell(tell_key, population, fitness(population), state, step_params)
            return state, state.best_fitness

        steps = (jnp.arange(a.iterations), jax.random.split(loop_key, a.iterations))
        state, history = jax.lax.scan(generation, state, steps)
        return state.best_fitness, history

    keys = jax.random.split(jax.random.key(a.seed), a.runs)
    batched = jax.jit(jax.vmap(run))
    started = time.perf_counter()
    compiled = batched.lower(keys).compile()
    compile_s = time.perf_counter() - started
    median_s, samples, (best, _) = median_time(
        lambda: jax.block_until_ready(compiled(keys)), a.repeats
    )
    return row(
        "evosax_pso",
        f"evosax {version('evosax')} PSO (ask/tell) on our JAX kernel, {a.runs} runs vmapped",
        runs=a.runs,
        evaluations=a.runs * a.population * (a.iterations + 1),
        median_s=median_s,
        samples=samples,
        compile_s=compile_s,
        costs=best,
        notes=(
            "unit cube -> our box; w = 0.98^t via params, c1 = c2 = 1.5; "
            "evosax draws r1, r2 per particle (not per variable), has no velocity limit and no "
            "bounds: positions clamped before evaluation; synchronous global best"
        ),
    )


class _QuietPyswarmsLogging:
    """PySwarms' Reporter (created at import and by every optimiser) configures the root logger
    and writes ./report.log unless $LOG_CFG names a logging config: give it an empty one."""

    def __enter__(self):
        self.folder = tempfile.TemporaryDirectory()
        config = Path(self.folder.name) / "logging.yaml"
        config.write_text("version: 1\ndisable_existing_loggers: false\n")
        self.saved = os.environ.get("LOG_CFG")
        os.environ["LOG_CFG"] = str(config)
        return self

    def __exit__(self, *exc):
        if self.saved is None:
            os.environ.pop("LOG_CFG", None)
        else:
            os.environ["LOG_CFG"] = self.saved
        self.folder.cleanup()


def bench_pyswarms(ctx):
    """PySwarms' GlobalBestPSO on the NumPy cost, one run after another; NotInstalled without it."""
    with _QuietPyswarmsLogging():
        try:
            import pyswarms
            from pyswarms.single import GlobalBestPSO
        except Exception as error:
            raise NotInstalled(f"{type(error).__name__}: {error}") from None
        return _bench_pyswarms(ctx, pyswarms, GlobalBestPSO)


def _bench_pyswarms(ctx, pyswarms, GlobalBestPSO):
    a = ctx.args
    s = numpy_spso.from_scenario(ctx.scenario, dtype=np.dtype(a.numpy_dtype))
    lower, upper = numpy_spso.spherical_box_np(s, N_NODES)
    width = upper - lower
    dims = lower.size

    def objective(unit):  # (P, V) -> (P,)
        omega = (lower + unit.reshape(-1, N_NODES, 3) * width).astype(s.start.dtype)
        return numpy_spso.path_cost_np(numpy_spso.decode_np(omega, s), s)

    def call():
        best, evaluations = np.empty(a.runs), 0
        for run in range(a.runs):
            np.random.seed(a.seed + run)  # PySwarms draws from NumPy's global generator
            # GlobalBestPSO never sets a global best while every cost is +inf (it then fails on an
            # empty best position), so the initial swarm is redrawn while wholly infeasible, as
            # ours is; those draws count as evaluations.
            for _ in range(20):
                init = np.random.uniform(0.0, 1.0, (a.population, dims))
                evaluations += a.population
                if np.isfinite(objective(init)).any():
                    break
            evaluations -= a.population  # the last draw is evaluated again by its first iteration
            optimizer = GlobalBestPSO(
                n_particles=a.population,
                dimensions=dims,
                options={"c1": COGNITIVE, "c2": SOCIAL, "w": INERTIA},
                bounds=(np.zeros(dims), np.ones(dims)),
                bh_strategy="nearest",
                velocity_clamp=(-VELOCITY_FRACTION, VELOCITY_FRACTION),
                vh_strategy="unmodified",
                oh_strategy={"w": "lin_variation"},
                init_pos=init,
            )
            with np.errstate(invalid="ignore"):  # inf - inf in its ftol test
                best[run], _ = optimizer.optimize(objective, iters=a.iterations + 1, verbose=False)
            evaluations += a.population * (a.iterations + 1)
        return best, evaluations

    median_s, samples, (best, evaluations) = median_time(call, a.repeats, warm_up=False)
    return row(
        "pyswarms_gbest",
        f"PySwarms {pyswarms.__version__} GlobalBestPSO on the NumPy cost, {a.runs} runs in turn",
        runs=a.runs,
        evaluations=evaluations,
        median_s=median_s,
        samples=samples,
        costs=best,
        notes=(
            f"unit cube -> our box; {a.numpy_dtype}; c1 = c2 = 1.5, w linear 1 -> 0.4 "
            "(lin_variation; no geometric damping in its API), velocity clamp 0.5, "
            "positions clamped (nearest), no velocity mirroring, initial velocities random, "
            "initial swarm redrawn while wholly infeasible; synchronous global best"
        ),
    )


BENCHES = dict(
    ours_spso=bench_ours_spso,
    ours_spso_sync=lambda ctx: bench_ours_spso(ctx, update_groups=1),
    ours_dpp=bench_ours_dpp,
    numpy_spso=bench_numpy_spso,
    loop_reference=bench_loop_reference,
    evosax_pso=bench_evosax,
    pyswarms_gbest=bench_pyswarms,
)
LABELS = dict(
    evosax_pso="evosax PSO",
    pyswarms_gbest="pyswarms",
    ours_spso="spso_jax SPSO",
    ours_spso_sync="spso_jax SPSO synchronous",
    ours_dpp="spso_jax SPSO-DPP",
    numpy_spso="NumPy SPSO",
    loop_reference="reference loop port",
)


class Context:
    """What every method reads: the parsed arguments and the scenario."""

    def __init__(self, args, scenario):
        self.args, self.scenario = args, scenario


def fmt(value, spec):
    """``value`` formatted with ``spec``, or a dash for a missing value."""
    return "—" if value is None else format(value, spec)


def main(argv=None) -> dict:
    """Runs the methods of ``--only``, prints the table and returns the report (JSON-ready)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument("--case", default="base", help="weight case of paper_scenario")
    parser.add_argument("--population", type=int, default=500)
    parser.add_argument("--iterations", type=int, default=50)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--dpp-iterations", type=int, default=10, help="iterations of each SPSO-DPP re-plan"
    )
    parser.add_argument(
        "--loop-evals", type=int, default=2000, help="paths costed by the loop port"
    )
    parser.add_argument("--numpy-dtype", default="float64", choices=("float64", "float32"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--only", nargs="+", choices=METHODS, default=list(METHODS), help="methods to run"
    )
    parser.add_argument(
        "--json", default=str(DEFAULT_JSON), help="write the results here ('' for none)"
    )
    args = parser.parse_args(argv)
    scenario = paper_scenario(open_terrain(args.terrain), args.case)
    ctx = Context(args, scenario)

    device = jax.devices()[0]
    environment = dict(
        date=time.strftime("%Y-%m-%d %H:%M"),
        python=platform.python_version(),
        machine=platform.machine(),
        processor=platform.processor(),
        cpu_count=os.cpu_count(),
        device=f"{device.platform} ({device.device_kind})",
        versions={
            p: version(p) for p in ("jax", "jaxlib", "numpy", "optax", "evosax", "flax", "pyswarms")
        },
    )
    settings = dict(
        terrain=args.terrain,
        case=args.case,
        weights=np.asarray(scenario.weights).tolist(),
        n_nodes=N_NODES,
        population=args.population,
        iterations=args.iterations,
        runs=args.runs,
        repeats=args.repeats,
        dpp_iterations=args.dpp_iterations,
        loop_evals=args.loop_evals,
        numpy_dtype=args.numpy_dtype,
        seed=args.seed,
    )
    print(
        f"# compare_peers: {args.runs} runs x population {args.population} x "
        f"{args.iterations} iterations, N = {N_NODES}, case {args.case}; median of {args.repeats}",
        flush=True,
    )
    rows = []
    for name in args.only:
        print(f"... {name}", file=sys.stderr, flush=True)
        try:
            result = BENCHES[name](ctx)
        except NotInstalled as error:
            result = dict(method=name, label=LABELS[name], status=f"not installed: {error}")
        except Exception as error:
            traceback.print_exc()
            result = dict(
                method=name, label=LABELS[name], status=f"failed: {type(error).__name__}: {error}"
            )
        rows.append(result)
        print(
            f"    {result['status']}"
            + (f", {result['median_s']:.2f} s" if result["status"] == "ok" else ""),
            file=sys.stderr,
            flush=True,
        )

    by_method = {r["method"]: r for r in rows if r["status"] == "ok"}
    ratios = {}
    if "numpy_spso" in by_method:
        base = by_method["numpy_spso"]["evaluations_per_s"]
        for name in (
            "ours_spso",
            "ours_spso_sync",
            "ours_dpp",
            "evosax_pso",
            "pyswarms_gbest",
            "loop_reference",
        ):
            if name in by_method:
                ratios[f"{name}/numpy_spso"] = by_method[name]["evaluations_per_s"] / base

    header = (
        f"jax {environment['versions']['jax']}, numpy {environment['versions']['numpy']}, "
        f"{environment['device']}, {environment['cpu_count']} CPUs, {environment['date']}"
    )
    print(header + "\n")
    print(
        "| method | status | evaluations | compile s | median s | evaluations / s "
        "| mean best cost | feasible |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        if r["status"] != "ok":
            print(f"| {r['label']} | {r['status']} | | | | | | |")
            continue
        print(
            f"| {r['label']} | ok | {r['evaluations']:,} | {fmt(r['compile_s'], '.2f')} | "
            f"{r['median_s']:.3f} | {r['evaluations_per_s']:,.0f} | "
            f"{fmt(r['mean_best_cost'], '.1f')} | {r['feasible'] or '—'} |"
        )
    print()
    for r in rows:
        if r["status"] == "ok" and r["notes"]:
            print(f"- {r['label']}: {r['notes']}")
    if ratios:
        print()
        for name, ratio in ratios.items():
            print(f"- evaluations / s ratio {name}: {ratio:.2f}")
    for r in rows:
        if r["status"] != "ok":
            print(f"- {LABELS[r['method']]}: {r['status']}")

    report = dict(environment=environment, settings=settings, rows=rows, ratios=ratios)
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        temporary = out.with_name(out.name + ".tmp")
        temporary.write_text(json.dumps(report, indent=2, default=float))
        temporary.replace(out)
        print(f"\nwrote {out}")
    return report


if __name__ == "__main__":
    main()
