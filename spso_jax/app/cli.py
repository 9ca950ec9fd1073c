"""The spso-jax command line (Hydra): runs an experiment and writes results.json and tables.md."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from pathlib import Path

import hydra
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from .. import configs  # noqa: F401  (registers the typed schema)
from ..batching.sharding import usable_cores
from ..optimizers.options import SETTINGS
from ..optimizers.swarm_plan import default_update_groups
from ..validation import check_choice
from .chunk_store import ChunkStore
from .config import APP_DEFAULTS, check_config
from .experiment import ExperimentTest, run_experiment
from .figure_worker import FigureWorker
from .interrupts import StopOnSignals, StudyStopped


def load_terrain(terrain_config):
    """The terrain a config names and where it came from.

    Returns:
      ``(terrain, path)``: the :class:`~spso_jax.Terrain` and the file it was read from (the
      packaged data file for the paper's map, None for the synthetic map).
    """
    from ..problem.terrain import christmas_path, christmas_terrain, load_geotiff, synthetic_terrain

    source = terrain_config.source
    if source == "synthetic":
        return synthetic_terrain(seed=int(terrain_config.seed or 0)), None
    if source == "christmas":
        return christmas_terrain(), str(christmas_path())
    if source == "file":
        path = hydra.utils.to_absolute_path(str(terrain_config.path))
        return load_geotiff(path), path
    raise ValueError(f"terrain.source must be synthetic, christmas or file, got {source!r}")


def build_scenario(config: DictConfig, terrain):
    """The paper's scenario on ``terrain`` with the config's case and ``scenario`` replacements."""
    from ..problem.scenario import paper_scenario

    geometry = {
        name: OmegaConf.to_object(config.scenario[name])
        if config.scenario[name] is not None
        else None
        for name in ("start", "goal", "threats")
    }
    return paper_scenario(terrain, "base", weights=list(config.case.weights), **geometry)


def experiment_tests(config: DictConfig) -> list[ExperimentTest]:
    """The experiment's tests; ``cases: null`` means the ``case`` group's case."""
    from ..problem.scenario import WEIGHT_CASES

    def weights_of(name):
        if name == config.case.name:
            return tuple(float(w) for w in config.case.weights)
        check_choice("experiment case", name, WEIGHT_CASES)
        return WEIGHT_CASES[name]

    tests = []
    for name, spec in config.experiment.tests.items():
        cases = [config.case.name] if spec.cases is None else list(spec.cases)
        radii = spec.get("motion_radius")
        radii = [] if radii is None else list(radii) if OmegaConf.is_list(radii) else [radii]
        tests.append(
            ExperimentTest(
                name=str(name),
                kind=str(spec.kind),
                cases=tuple((c, weights_of(c)) for c in cases),
                motion_radii=tuple(float(r) for r in radii),
                runs=int(spec.runs),
                planner=str(spec.planner),
                motion_model=None if spec.motion_model is None else str(spec.motion_model),
            )
        )
    return tests


def experiment_algorithms(config: DictConfig) -> dict[str, dict]:
    """Algorithm name -> settings: the experiment's list, or the ``algorithm`` group's choice.

    Every algorithm gets the top-level ``population`` and ``iterations``; the one chosen in the
    ``algorithm`` group also gets its ``algorithm.settings``, the others their defaults. SPSO's
    ``step_floor`` is the experiment's (``experiment.step_floor``) unless
    ``algorithm.settings.step_floor`` sets it. The swarms' ``update_groups`` is resolved to its
    number (``null``: :func:`~spso_jax.optimizers.swarm_plan.default_update_groups`), so that
    ``results.json`` records the grouping the flights used, whatever the default of the day.
    """
    names = (
        [config.algorithm.name]
        if config.experiment.algorithms is None
        else list(config.experiment.algorithms)
    )
    algorithms = {}
    for name in names:
        settings = dict(population=int(config.population), iterations=int(config.iterations))
        if name == config.algorithm.name:
            settings.update(OmegaConf.to_container(config.algorithm.settings))
        if "step_floor" in APP_DEFAULTS.get(name, {}) and settings.get("step_floor") is None:
            settings["step_floor"] = float(config.experiment.step_floor)
        if settings.get("update_groups") is None and "update_groups" in SETTINGS[name]:
            swarm_size = settings["population"]  # spso_plus: each of its swarms is grouped
            if "swarms" in SETTINGS[name]:
                swarm_size //= int(settings.get("swarms") or SETTINGS[name]["swarms"].default)
            settings["update_groups"] = default_update_groups(swarm_size)
        algorithms[str(name)] = settings
    return algorithms


# settings that change what a run writes or shows, not its outcomes: a resumed run may change them
OUTPUT_SETTINGS = ("plots", "progress", "checkpoint_progress", "compilation_cache", "resume")


def study_fingerprint(config: DictConfig) -> dict:
    """What decides a study's outcomes: the resolved config but for :data:`OUTPUT_SETTINGS`,
    the library's sources, and JAX's version, backend and precision (a resumed run must match)."""
    import jax

    from ..batching.program_cache import library_digest

    settings = OmegaConf.to_container(config, resolve=True)
    for name in OUTPUT_SETTINGS:
        settings.pop(name, None)
    return dict(
        config=settings,
        library=library_digest(),
        jax=jax.__version__,
        backend=jax.default_backend(),
        x64=bool(jax.config.jax_enable_x64),
    )


def summary(document: dict, files: list[Path]) -> str:
    """The one-screen summary printed at the end of a run."""
    import numpy as np

    from .tables import METHOD_NAMES, summarize_costs

    terrain, timing = document["terrain"], document["timing"]
    lines = [
        f"spso-jax {document['experiment']}: {len(document['runs'])} runs on "
        f"{terrain['source']} terrain {tuple(terrain['shape'])}",
        f"  {timing['evaluations']:,} evaluations: compile {timing['compile_s']:.1f} s, "
        f"run {timing['run_s']:.1f} s ({timing['evaluations_per_s'] / 1e6:.2f}M/s), "
        f"wall {timing['wall_s']:.1f} s on {document['environment']['backend']}",
    ]
    groups = {}
    for record in document["runs"]:
        groups.setdefault(
            (record["test"], record["case"], record["motion_radius"], record["algorithm"]), []
        ).append(record)
    for (test, case, radius, algorithm), runs in groups.items():
        costs = summarize_costs(np.asarray([r["checkpoint_costs"] for r in runs], float))
        feasible = sum(r["feasible"] for r in runs)
        where = f"{test} {case}" + ("" if radius is None else f" R={radius:g}")
        trend = " -> ".join(
            f"{mean:.1f}" for mean, _, _ in (costs if len(costs) <= 2 else (costs[0], costs[-1]))
        )
        note = "  ALL INFEASIBLE" if feasible == 0 else ""
        lines.append(
            f"  {where:<28} {METHOD_NAMES.get(algorithm, algorithm):<5} cost {trend:<22} "
            f"feasible {feasible}/{len(runs)}{note}"
        )
    lines += [f"  wrote {path}" for path in files]
    return "\n".join(lines)


def run(config: DictConfig, output_dir: Path) -> str:
    """Runs the configured experiment and writes its outputs into ``output_dir``.

    Each finished chunk of runs is kept in ``output_dir/chunks`` until ``results.json`` is
    written; with ``resume=true`` the chunks already there are taken instead of run. SIGINT and
    SIGTERM stop the run between chunks (:class:`~spso_jax.app.interrupts.StudyStopped`).

    Returns:
      The one-screen summary of :func:`summary`.
    """
    started = time.perf_counter()
    # Hydra's logging shows INFO lines; JAX's backend probe ("Unable to initialize backend 'tpu'")
    # is not news to a user
    logging.getLogger("jax._src.xla_bridge").setLevel(logging.WARNING)
    check_config(config)
    if config.experiment.name == "leaderboard":
        return _run_leaderboard(config, output_dir)
    # a second process for the figures, its imports overlapping the experiment's tracing and flights
    with FigureWorker() if config.plots else contextlib.nullcontext() as worker:
        return _run(config, output_dir, started, worker)


def _run_leaderboard(config: DictConfig, output_dir: Path) -> str:
    """:func:`run` of ``experiment=leaderboard``."""
    import jax

    from ..problem.terrain import default_cache_dir
    from .leaderboard_command import run_leaderboard_command

    if config.compilation_cache:
        jax.config.update("jax_compilation_cache_dir", str(default_cache_dir() / "jax"))
    say = (lambda line: print(line, file=sys.stderr, flush=True)) if config.progress else None
    return run_leaderboard_command(config, output_dir, say)


def _run(config: DictConfig, output_dir: Path, started: float, worker: FigureWorker | None) -> str:
    """:func:`run` after the checks, with the figures' worker (None without figures)."""
    import jax

    from ..problem.terrain import default_cache_dir, heights_sha256
    from .results_file import SCHEMA, environment, write_results
    from .tables import render_tables

    program_cache = None
    if config.compilation_cache:
        jax.config.update("jax_compilation_cache_dir", str(default_cache_dir() / "jax"))
        program_cache = default_cache_dir() / "programs"
    terrain, terrain_path = load_terrain(config.terrain)
    scenario = build_scenario(config, terrain)
    tests = experiment_tests(config)
    algorithms = experiment_algorithms(config)
    say = (lambda line: print(line, file=sys.stderr, flush=True)) if config.progress else None
    store = ChunkStore(output_dir, study_fingerprint(config), resume=bool(config.resume))
    if store.resumed and say:
        say(f"resuming: taking the finished chunks in {store.folder}")
    with StopOnSignals() as stop:
        outcome = run_experiment(
            scenario,
            tests,
            algorithms,
            seed=int(config.seed),
            motion_seed=None if config.motion_seed is None else int(config.motion_seed),
            n_nodes=int(config.n_nodes),
            n_waypoints=int(config.n_waypoints),
            motion_model=str(config.motion_model),
            prediction_window=int(config.prediction_window),
            motion_at_start=bool(config.motion_at_start),
            warm_start=bool(config.warm_start),
            progress=say,
            checkpoint_progress=bool(config.checkpoint_progress),
            compile_threads=usable_cores(),
            program_cache=program_cache,
            chunk_size=config.chunk_size,
            store=store,
            stop=stop,
        )
    records, timing, examples = outcome
    sha256 = heights_sha256(terrain)
    document = dict(
        schema=SCHEMA,
        experiment=str(config.experiment.name),
        config=OmegaConf.to_container(config, resolve=True),
        terrain=dict(
            source=str(config.terrain.source),
            path=terrain_path,
            shape=list(terrain.heights.shape),
            sha256=sha256,
        ),
        environment=environment(),
        algorithms=algorithms,  # each optimiser's settings as flown, defaults resolved
        timing=dict(timing.as_dict(), wall_s=round(time.perf_counter() - started, 3)),
        runs=records,
    )
    output_dir.mkdir(parents=True, exist_ok=True)
    files = [write_results(output_dir / "results.json", document)]
    store.remove()  # the records are in results.json
    header = (
        f"Experiment `{document['experiment']}` on the {config.terrain.source} terrain "
        f"{tuple(terrain.heights.shape)}; {config.population} x {config.iterations} per plan."
    )
    from ..files import write_atomic

    files.append(
        write_atomic(
            output_dir / "tables.md", render_tables(records, terrain_sha256=sha256, header=header)
        )
    )
    if config.plots:
        from .figures import experiment_figures

        # Hydra's logging would show matplotlib's INFO lines
        logging.getLogger("matplotlib").setLevel(logging.WARNING)
        say and say("drawing figures ...")
        files += experiment_figures(records, examples, scenario, output_dir, worker=worker)
    return summary(document, files)


@hydra.main(version_base="1.3", config_path="pkg://spso_jax.configs", config_name="config")
def _hydra_main(config: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    output_dir = Path(HydraConfig.get().runtime.output_dir)
    with _reported_errors():
        try:
            print(run(config, output_dir))
        except StudyStopped as stopped:
            overrides = [
                item
                for item in HydraConfig.get().overrides.task
                if not item.startswith(("resume=", "hydra.run.dir="))
            ]
            command = " ".join(
                ["spso-jax", *overrides, "resume=true", f"hydra.run.dir={output_dir}"]
            )
            print(
                f"spso-jax: {stopped}: the finished chunks are kept in {output_dir / 'chunks'}; "
                f"to go on: {command}",
                file=sys.stderr,
            )
            sys.exit(128 + stopped.signal_number)


def use_every_core() -> None:
    """Makes each CPU core a JAX CPU device, so that the batched flights are split across them.

    XLA runs one device's program on about one core; as many devices as cores run the shards
    side by side (benchmarks/bench_sharding.py measures it). Called before anything
    starts JAX's backend; left alone when ``XLA_FLAGS`` already sets a device count. GPUs are
    unaffected (the flag only shapes the CPU platform).
    """
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_force_host_platform_device_count" in flags:
        return
    os.environ["XLA_FLAGS"] = (
        f"{flags} --xla_force_host_platform_device_count={usable_cores()}".strip()
    )


def short_message(error: BaseException, limit: int = 8) -> str:
    """An error and its causes in a few lines, without Hydra's search paths and object dumps."""
    lines, seen = [], set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        listing = False  # Hydra lists a group's options one a line: they go on one
        for line in str(error).splitlines():
            text = line.strip()
            if text.startswith(
                ("Config search path", "full_key:", "object_type", "reference_type")
            ):
                break
            if listing and text:
                lines[-1] += (" " if lines[-1].endswith(":") else ", ") + text
            elif text and text not in lines:
                lines.append(text)
            listing = (listing and bool(text)) or text.startswith("Available options in")
        error = error.__cause__
    return "\n".join(lines[:limit])


def main() -> None:
    """Entry point of ``spso-jax``: bad settings, files or overrides exit 2 with a short message.

    ``SPSO_JAX_DEBUG=1`` shows the full traceback instead.
    """
    # Hydra raises instead of printing, so errors land here
    os.environ.setdefault("HYDRA_FULL_ERROR", "1")
    use_every_core()
    with _reported_errors():
        _hydra_main()


@contextlib.contextmanager
def _reported_errors():
    """Turns bad-input errors into a short message on stderr and exit code 2."""
    try:
        yield
    except (ValueError, OSError, HydraException, OmegaConfBaseException) as error:
        if os.environ.get("SPSO_JAX_DEBUG"):
            raise
        print(f"spso-jax: error: {short_message(error)}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
