"""An experiment's figures: which ones, from which runs, under which file names."""

from __future__ import annotations

import functools
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..problem.scenario import Scenario
from . import cost_plots, plotting


def mean_cost_figures(
    records: list[dict], directory: Path, *, on_paper_map: bool = False
) -> list[Path]:
    """``mean_costs_TEST.png`` for every dynamic test: mean cost per checkpoint by method.

    One panel per weight case, or per motion radius when the test has a single case (both:
    one panel per case and radius). Static plans are skipped. With ``on_paper_map``, the
    paper's published means are drawn beside ours where it publishes them for every panel.
    """
    from .tables import paper_costs

    tests = defaultdict(list)
    for record in records:
        if record["motion_radius"] is not None:
            tests[record.get("test", "runs")].append(record)
    written = []
    for test, runs in tests.items():
        cases = list(dict.fromkeys(r["case"] for r in runs))
        radii = list(dict.fromkeys(r["motion_radius"] for r in runs))
        groups = [(c, r) for c in cases for r in radii]
        labels = [
            f"{c}, R = {r:g}"
            if len(cases) > 1 and len(radii) > 1
            else (c if len(radii) == 1 else f"{r:g}")
            for c, r in groups
        ]
        costs, published = {}, {}
        for algorithm in dict.fromkeys(r["algorithm"] for r in runs):
            paper = [paper_costs(test, case, radius, algorithm) for case, radius in groups]
            if on_paper_map and all(row is not None for row in paper):
                published[algorithm] = np.asarray(paper, float)
            by_group = [
                [
                    r["checkpoint_costs"]
                    for r in runs
                    if r["algorithm"] == algorithm and (r["case"], r["motion_radius"]) == group
                ]
                for group in groups
            ]
            if len({len(g) for g in by_group}) == 1 and by_group[0]:
                costs[algorithm] = np.asarray(by_group, float)
        if not costs:
            continue
        prefix = "case" if len(radii) == 1 else ("radius" if len(cases) == 1 else "")
        figure = cost_plots.plot_mean_costs(
            costs,
            labels,
            title_prefix=prefix,
            published={name: published[name] for name in costs if name in published},
        )
        figure.suptitle(f"{test}: mean cost per checkpoint")
        written.append(plotting.save_figure(figure, directory / f"mean_costs_{test}.png"))
    return written


class FigureJob(NamedTuple):
    """Figures drawn by one call, ``draw(*arguments, directory)``.

    Picklable, so that another process may draw them.

    Attributes:
      draw: a function of this module (or a partial of one); returns the files it wrote.
      arguments: its arguments before the folder (NumPy data).
      cost: its drawing time relative to the others (about seconds on the 2-core machine).
    """

    draw: Callable[..., list[Path]]
    arguments: tuple
    cost: float


def experiment_figures(
    records: list[dict], examples: dict, scenario: Scenario, directory: Path, *, worker=None
) -> list[Path]:
    """Every figure of an experiment, written as PNG (and one GIF) into ``directory``.

    Per test: mean costs (:func:`mean_cost_figures`) and the convergence of its first run by
    method (``convergence_TEST.png``). For the first test: the checkpoint panels of its first
    flight per method (``checkpoints_TEST_METHOD.png``), the 3-D view and the animation of the
    first method's flight (``flight_3d_TEST_METHOD.png``, ``flight_TEST_METHOD.gif``).

    Args:
      records: the experiment's run records.
      examples: (test, algorithm) -> (weights, outcome), as
        :func:`~spso_jax.app.experiment.run_experiment` returns them.
      scenario: the experiment's scenario (its weights are replaced by each example's).
      directory: the output folder.
      worker: None, or a :class:`~spso_jax.app.figure_worker.FigureWorker` that draws about half
        of the figures in its own process while this one draws the rest.

    Returns:
      The files written, in the order above.
    """
    jobs = figure_jobs(records, examples, scenario)
    if worker is None:
        return [path for job in jobs for path in job.draw(*job.arguments, directory)]
    return worker.draw(jobs, directory)


def figure_jobs(records: list[dict], examples: dict, scenario: Scenario) -> list[FigureJob]:
    """The figures of :func:`experiment_figures` as jobs, in its order."""
    import jax

    from ..problem.terrain import heights_sha256
    from .tables import CHRISTMAS_HEIGHTS_SHA256

    on_paper_map = heights_sha256(scenario.terrain) == CHRISTMAS_HEIGHTS_SHA256
    scenario = jax.tree.map(np.asarray, scenario)  # plain data for another process
    jobs = [
        FigureJob(functools.partial(mean_cost_figures, on_paper_map=on_paper_map), (records,), 0.8)
    ]
    tests = list(dict.fromkeys(test for test, _ in examples))
    for test in tests:
        histories = {
            algorithm: outcome.histories if hasattr(outcome, "histories") else outcome.history
            for (name, algorithm), (_, outcome) in examples.items()
            if name == test
        }
        jobs.append(FigureJob(_convergence, (histories, test), 0.3))
    if not tests:
        return jobs
    first = [
        (algorithm, weights, outcome)
        for (name, algorithm), (weights, outcome) in examples.items()
        if name == tests[0]
    ]
    for index, (algorithm, weights, outcome) in enumerate(first):
        here = scenario._replace(weights=weights)
        if hasattr(outcome, "plans"):
            jobs.append(FigureJob(_checkpoints, (outcome, here, tests[0], algorithm), 1.0))
        if index == 0:
            jobs.append(FigureJob(_flight_3d, (outcome, here, tests[0], algorithm), 0.4))
            if hasattr(outcome, "plans"):
                jobs.append(FigureJob(_animation, (outcome, here, tests[0], algorithm), 1.2))
    return jobs


def _convergence(histories: dict, test: str, directory: Path) -> list[Path]:
    figure = cost_plots.plot_convergence(histories)
    figure.suptitle(f"{test}: best cost per iteration, first run")
    return [plotting.save_figure(figure, directory / f"convergence_{test}.png")]


def _checkpoints(
    outcome, scenario: Scenario, test: str, algorithm: str, directory: Path
) -> list[Path]:
    figure = plotting.plot_checkpoints(outcome, scenario)
    figure.suptitle(f"{test}: {algorithm}, first run")
    return [plotting.save_figure(figure, directory / f"checkpoints_{test}_{algorithm}.png")]


def _flight_3d(
    outcome, scenario: Scenario, test: str, algorithm: str, directory: Path
) -> list[Path]:
    figure = plotting.plot_flight_3d(outcome, scenario)
    return [plotting.save_figure(figure, directory / f"flight_3d_{test}_{algorithm}.png")]


def _animation(
    outcome, scenario: Scenario, test: str, algorithm: str, directory: Path
) -> list[Path]:
    return [
        plotting.animate_flight(outcome, scenario, directory / f"flight_{test}_{algorithm}.gif")
    ]
