"""``spso-jax experiment=leaderboard``: a suite's runs, results.json, leaderboard.md, figures."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from ..files import write_atomic
from ..suite.instances import suite_instances
from ..suite.leaderboard import (
    DEFAULT_ENTRANTS,
    best_known_costs,
    custom_optimizer,
    entrant,
    run_leaderboard,
    split_budget,
)
from ..suite.statistics import cost_matrix
from .leaderboard_figures import anytime_curves, instance_thumbnails, performance_profile
from .leaderboard_report import leaderboard_markdown, write_leaderboard
from .plotting import save_figure

SCHEMA = "spso_jax.leaderboard/1"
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
    entrants = leaderboard_entrants(config)
    instances = suite_instances(suite_name(suite.instances))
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
        )
    ]
    figures = {}
    if config.plots:
        figures = leaderboard_figures(
            outcome.records, output_dir, outcome.histories, budget, instances, outcome.best_paths
        )
    written.append(
        write_leaderboard(output_dir / "leaderboard.md", document_markdown(document, figures))
    )
    rate = timing["static"]["evaluations_per_s"]
    return "\n".join(
        [
            f"spso-jax leaderboard: {len(instances)} instances, {len(entrants)} optimizers, "
            f"{len(outcome.records)} runs in {wall_s:.0f} s "
            f"(static track {rate / 1e6:.2f}M evaluations/s while running)",
            *(f"  failed: {name}: {message}" for name, message in outcome.failures.items()),
            *(f"  wrote {path}" for path in written + [output_dir / p for p in figures.values()]),
        ]
    )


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


def leaderboard_figures(records, folder: Path, histories, budget, instances, best_paths) -> dict:
    """Writes the figures into ``folder``; returns label -> file name."""
    figures = {}
    for track in ("static", "dynamic"):
        problems, algorithms, costs = cost_matrix(records, track)
        if not problems:
            continue
        scores = np.median(costs, axis=2)
        name = f"profile_{track}.png"
        save_figure(performance_profile(scores, algorithms), folder / name)
        figures[f"performance profile, {track} track"] = name
        if track == "static" and histories:
            evaluations = {
                algorithm: budget["population"] * np.arange(2, budget["iterations"] + 2)
                for algorithm in histories
            }
            best = np.min(np.where(np.isfinite(costs), costs, np.inf), axis=(1, 2))
            known = best_known_costs()
            best = np.minimum(best, [known.get(problem, np.inf) for problem in problems])
            by_name = dict(zip(problems, best, strict=True))
            best = np.array([by_name[name] for name in instances])  # the histories' order
            save_figure(
                anytime_curves(histories, evaluations, list(histories), best),
                folder / "anytime.png",
            )
            figures["anytime curves, static track"] = "anytime.png"
    if instances:
        save_figure(instance_thumbnails(instances, best_paths), folder / "instances.png")
        figures["instances and their best static paths"] = "instances.png"
    return figures
