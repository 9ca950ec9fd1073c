"""Leaderboard figures: performance profiles, anytime curves and a sheet of instance thumbnails."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from matplotlib.ticker import LogFormatter

from .plotting import PATH_COLOR, THREAT_COLOR, method_colors

RELATIVE_ERROR_FLOOR = 1e-4  # anytime curves clip relative errors below this (log axis)
THUMBNAIL_CELLS = 64  # a thumbnail's terrain is down-sampled to at most this many cells a side


def performance_ratios(scores: np.ndarray) -> np.ndarray:
    """(problems, algorithms) each score over its problem's best score: 1 for the best, +inf
    where the score is +inf or no algorithm has a finite positive best on the problem."""
    scores = np.asarray(scores, dtype=float)
    best = scores.min(axis=1, keepdims=True, initial=np.inf)
    usable = np.isfinite(scores) & np.isfinite(best) & (best > 0)
    ratios = np.divide(scores, best, out=np.full(scores.shape, np.inf), where=usable)
    return np.where(np.isfinite(scores) & (scores == best), 1.0, ratios)


def performance_profile(scores: np.ndarray, algorithms: Sequence[str]) -> Figure:
    """Dolan-Moré performance profile: the fraction of problems on which each algorithm's score
    is within a factor tau of the best, against tau (log axis).

    Args:
      scores: (problems, algorithms) each algorithm's median cost over seeds, +inf if infeasible.
      algorithms: the column names.

    Returns:
      A figure with one axes and one step line per algorithm, tau from 1 to 1.1 times the
      largest finite ratio (1.01 when every finite ratio is 1).
    """
    ratios = performance_ratios(scores)
    finite = ratios[np.isfinite(ratios)]
    top = float(finite.max()) * 1.1 if finite.size and finite.max() > 1 else 1.01
    taus = np.unique(np.concatenate([[1.0, top], finite]))
    fig = Figure(figsize=(5.5, 3.6), layout="constrained")
    ax = fig.subplots()
    colors = method_colors(algorithms)
    for j, name in enumerate(algorithms):
        fractions = (ratios[:, j][None, :] <= taus[:, None]).mean(axis=1)
        ax.step(taus, fractions, where="post", color=colors[name], label=name)
    ax.set_xscale("log")
    ax.set_xlim(1.0, top)
    ax.xaxis.set_major_formatter(LogFormatter())  # plain numbers, not 2 x 10^0
    ax.xaxis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.4)))
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("τ (cost / best cost on the problem)")
    ax.set_ylabel("fraction of problems")
    ax.set_title("Performance profile")
    ax.legend(fontsize="small", loc="lower right")
    return fig


def anytime_curves(
    histories: Mapping[str, np.ndarray],
    evaluations: Mapping[str, np.ndarray],
    algorithms: Sequence[str],
    best_per_problem: np.ndarray,
) -> Figure:
    """The median relative error (cost - best) / |best| over problems and seeds against
    evaluations, with a band from the 25th to the 75th percentile (log y axis).

    Quantiles are of run values (no interpolation), so a quantile that falls on an infeasible run
    is +inf and that stretch of the curve is left out; errors are clipped below at
    :data:`RELATIVE_ERROR_FLOOR`.

    Args:
      histories: algorithm -> (problems, seeds, T) best cost after each iteration, +inf before
        the first feasible path.
      evaluations: algorithm -> (T,) cost evaluations spent after each iteration.
      algorithms: the algorithms to draw, in legend order.
      best_per_problem: (problems,) the reference best cost of each problem.

    Returns:
      A figure with one axes and one median line per algorithm.
    """
    best = np.asarray(best_per_problem, dtype=float)[:, None, None]
    solved = np.isfinite(best) & (best != 0)
    fig = Figure(figsize=(5.5, 3.6), layout="constrained")
    ax = fig.subplots()
    colors = method_colors(algorithms)
    for name in algorithms:
        history = np.asarray(histories[name], dtype=float)
        usable = np.isfinite(history) & solved
        safe_best = np.where(solved, best, 1.0)
        errors = np.where(
            usable, (np.where(usable, history, 0.0) - safe_best) / np.abs(safe_best), np.inf
        )
        errors = np.maximum(errors.reshape(-1, errors.shape[-1]), RELATIVE_ERROR_FLOOR)
        low, mid, high = np.quantile(errors, [0.25, 0.5, 0.75], axis=0, method="inverted_cdf")
        x = np.asarray(evaluations[name], dtype=float)
        ax.plot(x, np.ma.masked_where(~np.isfinite(mid), mid), color=colors[name], label=name)
        band = np.isfinite(low) & np.isfinite(high)
        if band.any():
            ax.fill_between(
                x,
                np.where(band, low, RELATIVE_ERROR_FLOOR),
                np.where(band, high, RELATIVE_ERROR_FLOOR),
                where=band,
                color=colors[name],
                alpha=0.2,
                linewidth=0,
            )
    ax.set_yscale("log")
    ax.set_xlabel("cost evaluations")
    ax.set_ylabel("relative error to best")
    ax.set_title("Anytime performance (median, 25-75 %)")
    ax.legend(fontsize="small", loc="upper right")
    return fig


def instance_thumbnails(
    instances: Mapping[str, object],
    best_paths: Mapping[str, np.ndarray | None],
    *,
    columns: int = 8,
) -> Figure:
    """One small top-view panel per instance: terrain, threats, start, goal and best path.

    Args:
      instances: name -> :class:`~spso_jax.Scenario` (terrain heights (H, W) metres; threats
        (K, 4) x, y, z, R in grid units; x the column 1..W, y the row 1..H), in panel order.
      best_paths: name -> (M, 3) x, y, z path points, or None (or missing) for no path.
      columns: panels a row.

    Returns:
      A figure with one axes per instance, titled with its name.
    """
    names = list(instances)
    rows = max(1, math.ceil(len(names) / columns))
    fig = Figure(figsize=(1.5 * columns, 1.5 * rows))
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.97, wspace=0.05, hspace=0.25)
    for k, name in enumerate(names):
        ax = fig.add_subplot(rows, columns, k + 1)
        scenario = instances[name]
        heights = np.asarray(scenario.terrain.heights)
        height, width = heights.shape
        step = max(1, math.ceil(max(height, width) / THUMBNAIL_CELLS))
        ax.imshow(
            heights[::step, ::step],
            origin="lower",
            cmap="terrain",
            extent=(0.5, width + 0.5, 0.5, height + 0.5),
            interpolation="nearest",
        )
        threats = np.asarray(scenario.threats).reshape(-1, 4)
        diameters = 2 * threats[:, 3]
        ax.add_collection(
            EllipseCollection(
                diameters,
                diameters,
                0,
                units="xy",
                offsets=threats[:, :2],
                offset_transform=ax.transData,
                facecolor=THREAT_COLOR,
                edgecolor="none",
                alpha=0.6,
            )
        )
        start, goal = np.asarray(scenario.start), np.asarray(scenario.goal)
        path = best_paths.get(name)
        if path is not None:
            path = np.asarray(path)
            ax.plot(path[:, 0], path[:, 1], color=PATH_COLOR, linewidth=0.8)
        ax.plot(start[0], start[1], "o", color="white", markeredgecolor="black", markersize=3)
        ax.plot(goal[0], goal[1], "*", color="gold", markeredgecolor="black", markersize=5)
        ax.set_xlim(0.5, width + 0.5)
        ax.set_ylim(0.5, height + 0.5)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(name, fontsize=5, pad=1.5)
    return fig
