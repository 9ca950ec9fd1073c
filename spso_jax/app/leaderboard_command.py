"""``spso-jax experiment=leaderboard``: a suite's runs, results.json, leaderboard.md, figures."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from ..files import write_atomic, write_atomic_with
from ..optimizers.options import COST_KERNELS
from ..problem.cost import path_cost
from ..suite.instances import InstancesInTheMaking, suite_instances
from ..suite.leaderboard import (
    DEFAULT_ENTRANTS,
    best_known_costs,
    custom_optimizer,
    entrant,
    run_leaderboard,
    split_budget,
)
from ..suite.statistics import cost_matrix
from ..validation import check_choice, check_level
from .leaderboard_figures import anytime_curves, instance_thumbnails, performance_profile
from .leaderboard_report import leaderboard_markdown, write_leaderboard
from .plotting import save_figure

SCHEMA = "spso_jax.leaderboard/1"
PATHS = "paths.npz"  # anytime histories and best paths, beside results.json
RECORD_KEYS = ("instance", "track", "algorithm", "seed", "success", "evaluations", "wall_s")


def leaderboard_entrants(config: DictConfig) -> list:
    """The entrants: ``experiment.algorithms`` (default every registered optimiser), and the
    ``algorithm=custom`` planner of ``algorithm.target`` when chosen."""
    names = list(config.experiment.algorithms or DEFAULT_ENTRANTS)
    if config.algorithm.name == "custom":
        if not config.algorithm.get("target"):
            raise ValueError("algorithm.target must name the planner, module:function")
        names.append(custom_optimizer(str(config.algorithm.target)))
    return [entrant(name) for name in dict.fromkeys(names)]


def run_leaderboard_command(
    config: DictConfig, output_dir: Path, say: Callable[[str], None] | None
) -> str:
    """Checks the settings, runs the leaderboard and writes its files into ``output_dir``.

    Returns:
      A few lines: the files written and the rate.
    """
    started = time.perf_counter()
    suite = config.suite
    population, dynamic_population = int(suite.population), int(suite.dynamic_population)
    budget = dict(
        n_nodes=int(config.n_nodes),
        population=population,
        iterations=split_budget(int(suite.evaluations), population, "suite.evaluations"),
    )
    dynamic_budget = dict(
        n_waypoints=int(config.n_waypoints),
        population=dynamic_population,
        iterations=split_budget(
            int(suite.dynamic_evaluations), dynamic_population, "suite.dynamic_evaluations"
        ),
    )
    check_choice("suite.cost_kernel", str(suite.cost_kernel), COST_KERNELS)
    level = check_level("suite.optimization_level", suite.get("optimization_level"))
    entrants = leaderboard_entrants(config)
    instances = InstancesInTheMaking(suite_name(suite.instances))
    dynamic = list(suite.dynamic_instances or ())
    outcome = run_leaderboard(
        instances,
        entrants,
        seeds=int(suite.seeds),
        budget=budget,
        dynamic=dynamic,
        dynamic_seeds=int(suite.dynamic_seeds),
        dynamic_budget=dynamic_budget,
        motion_radii=[float(radius) for radius in suite.motion_radius],
        seed=int(config.seed),
        chunk_size=int(config.chunk_size or 2),
        one_evosax_program=bool(suite.one_evosax_program),
        cost_kernel=str(suite.cost_kernel),
        optimization_level=level,
        progress=say,
    )
    wall_s = time.perf_counter() - started
    from .results_file import environment

    timing = {**outcome.timing, "wall_s": wall_s}
    for track in ("static", "dynamic"):
        part = timing[track]
        part["evaluations_per_s"] = part["evaluations"] / part["run_s"] if part["run_s"] else 0.0
    document = dict(
        schema=SCHEMA,
        experiment="leaderboard",
        suite=suite_name(suite.instances),
        config=OmegaConf.to_container(config, resolve=True),
        environment=environment(),
        budget={"static": budget, "dynamic": dynamic_budget if dynamic else None},
        timing=timing,
        failures=outcome.failures,
        records=outcome.records,
    )
    written = [
        write_atomic(
            output_dir / "results.json", json.dumps(document, indent=1, allow_nan=False) + "\n"
        ),
        save_paths(output_dir / PATHS, outcome.histories, outcome.best_paths, list(instances)),
    ]
    written += write_outputs(
        document, output_dir, load_paths(output_dir / PATHS), config.plots, instances
    )
    rate = timing["static"]["evaluations_per_s"]
    return "\n".join(
        [
            f"spso-jax leaderboard: {len(instances)} instances, {len(entrants)} optimizers, "
            f"{len(outcome.records)} runs in {wall_s:.0f} s "
            f"(static track {rate / 1e6:.2f}M evaluations/s while running)",
            *(f"  failed: {name}: {message}" for name, message in outcome.failures.items()),
            *(f"  wrote {path}" for path in written),
        ]
    )


def save_paths(path: Path, histories: dict, best_paths: dict, instances: list[str]) -> Path:
    """Writes the anytime histories and best paths (``paths.npz``) beside ``results.json``."""
    arrays = {}
    for algorithm, history in histories.items():
        for name, rows in zip(instances, history, strict=True):
            arrays[f"history|{algorithm}|{name}"] = rows
    for name, points in best_paths.items():
        if points is not None:
            arrays[f"path|{name}"] = points
    return write_atomic_with(path, lambda temporary: np.savez_compressed(temporary, **arrays))


def load_paths(*paths: Path) -> tuple[dict, dict]:
    """``(histories, points)`` of one or more ``paths.npz``: (algorithm, instance) -> (S, T)
    best costs, and instance -> [(M, 3) path, ...] (every file's best path)."""
    histories, points = {}, {}
    for path in paths:
        with np.load(path) as arrays:
            for key in arrays.files:
                kind, *names = key.split("|")
                if kind == "history":
                    histories[tuple(names)] = arrays[key]
                else:
                    points.setdefault(names[0], []).append(arrays[key])
    return histories, points


def write_outputs(
    document: dict, folder: Path, paths: tuple[dict, dict], plots: bool, instances=None
) -> list:
    """leaderboard.md and (``plots``) its figures of a results document, into ``folder``."""
    figures = leaderboard_figures(document, folder, *paths, instances) if plots else {}
    markdown = document_markdown(document, figures)
    return [write_leaderboard(folder / "leaderboard.md", markdown)] + [
        folder / name for name in figures.values()
    ]


def suite_name(instances) -> str:
    """``suite.instances`` as :func:`~spso_jax.suite_instances` takes it (a list: comma-joined)."""
    return instances if isinstance(instances, str) else ",".join(map(str, instances))


def document_markdown(document: dict, figures: dict[str, str]) -> str:
    """leaderboard.md of a results document (one run's, or several merged)."""
    timing = document["timing"]
    notes = [
        f"suite `{document['suite']}`; static plans of "
        f"{_budget_text(document['budget']['static'])}"
        + (
            f"; dynamic flights of {document['budget']['dynamic']['n_waypoints']} way-points, "
            f"each plan {_budget_text(document['budget']['dynamic'])}"
            if document["budget"].get("dynamic")
            else ""
        ),
        f"wall time {timing['wall_s']:.0f} s; static track: compile "
        f"{timing['static']['compile_s']:.0f} s "
        f"(summed over programs, overlapping the runs), run {timing['static']['run_s']:.1f} s at "
        f"{timing['static']['evaluations_per_s'] / 1e6:.2f}M evaluations/s"
        + (
            f"; dynamic track: run {timing['dynamic']['run_s']:.1f} s at "
            f"{timing['dynamic']['evaluations_per_s'] / 1e6:.2f}M evaluations/s"
            if timing["dynamic"]["run_s"]
            else ""
        ),
        f"jax {document['environment']['jax']}, {document['environment']['backend']}, "
        f"{len(document['environment']['devices'])} devices",
    ]
    return leaderboard_markdown(
        document["records"],
        best_known=best_known_costs(),
        figures=figures,
        failures=document["failures"],
        title="Leaderboard",
        notes=notes,
    )


def _budget_text(budget: dict) -> str:
    evaluations = budget["population"] * (budget["iterations"] + 1)
    return f"{budget['population']} x {budget['iterations']} ({evaluations} evaluations)"


def leaderboard_figures(
    document: dict, folder: Path, histories: dict, points: dict, instances=None
) -> dict:
    """Writes the figures of a results document into ``folder``; returns label -> file name.

    ``histories`` and ``points`` are :func:`load_paths`'s; an instance's thumbnail shows the
    lowest-cost of its best paths; ``instances`` (name -> scenario) default to the package's
    instances of those names.
    """
    records, figures, known = document["records"], {}, best_known_costs()
    for track in ("static", "dynamic"):
        problems, algorithms, costs = cost_matrix(records, track)
        if not problems:
            continue
        name = f"profile_{track}.png"
        save_figure(performance_profile(np.median(costs, axis=2), algorithms), folder / name)
        figures[f"performance profile, {track} track"] = name
        if track != "static" or not histories:
            continue
        budget = document["budget"]["static"]
        best = np.minimum(
            np.min(costs, axis=(1, 2)), [known.get(problem, np.inf) for problem in problems]
        )
        kept = [a for a in algorithms if all((a, p) in histories for p in problems)]
        stacked = {a: np.stack([histories[a, p] for p in problems]) for a in kept}
        spent = budget["population"] * np.arange(2, budget["iterations"] + 2)
        save_figure(
            anytime_curves(stacked, dict.fromkeys(kept, spent), kept, best),
            folder / "anytime.png",
        )
        figures["anytime curves, static track"] = "anytime.png"
    names = problems_of(records, "static")
    if names:
        if instances is None:
            instances = suite_instances(",".join(names)) if _named(document) else {}
        if instances:
            best_paths = {name: _lowest(points.get(name), instances[name]) for name in names}
            save_figure(instance_thumbnails(instances, best_paths), folder / "instances.png")
            figures["instances and their best static paths"] = "instances.png"
    return figures


def problems_of(records: list[dict], track: str) -> list[str]:
    """The instance names of a track's records, in order."""
    return list(dict.fromkeys(r["instance"] for r in records if r["track"] == track))


def _named(document: dict) -> bool:
    """Whether the document's instances are the package's (not a yaml file's)."""
    return not str(document["suite"]).endswith((".yaml", ".yml"))


def _lowest(paths, scenario):
    """The path of lowest cost among ``paths`` (same-shape (M, 3) arrays; None: none)."""
    if not paths:
        return None
    costs = np.asarray(path_cost(np.stack(paths), scenario))
    return paths[int(np.argmin(costs))]


def is_leaderboard(path: Path) -> bool:
    """Whether ``path`` (a results.json) is a leaderboard's."""
    try:
        return json.loads(Path(path).read_text()).get("schema") == SCHEMA
    except (OSError, ValueError, AttributeError):
        return False


def merge_leaderboards(paths: list[Path]) -> tuple[dict, tuple[dict, dict]]:
    """One results document of several leaderboard jobs (a multirun over optimisers or instance
    slices), and their paths files merged.

    Raises:
      ValueError: jobs of different budgets, or two jobs holding the same run.
    """
    documents = [json.loads(Path(path).read_text()) for path in paths]
    budgets = {json.dumps(document["budget"], sort_keys=True) for document in documents}
    if len(budgets) > 1:
        raise ValueError(f"the leaderboards under these folders have {len(budgets)} budgets")
    merged = dict(documents[0])
    merged["suite"] = ",".join(dict.fromkeys(d["suite"] for d in documents))
    merged["records"] = [record for document in documents for record in document["records"]]
    merged["failures"] = {k: v for document in documents for k, v in document["failures"].items()}
    timing = {"wall_s": sum(d["timing"]["wall_s"] for d in documents)}
    for track in ("static", "dynamic"):
        part = {
            key: sum(d["timing"][track][key] for d in documents)
            for key in ("compile_s", "run_s", "evaluations")
        }
        part["evaluations_per_s"] = part["evaluations"] / part["run_s"] if part["run_s"] else 0.0
        timing[track] = part
    merged["timing"] = timing
    cost_matrix(merged["records"], "static")  # raises on a run held twice
    cost_matrix(merged["records"], "dynamic")
    files = [Path(path).parent / PATHS for path in paths]
    return merged, load_paths(*[file for file in files if file.exists()])
