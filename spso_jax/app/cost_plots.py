"""Figures of costs: convergence over iterations, and mean cost by checkpoint beside the paper's."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .plotting import TITLE_Y, checked_array, checkpoint_colors, fixed_margins, method_colors
from .tables import summarize_costs

# inches around a row of cost panels: tick labels and axis label on the left (costs up to 5
# digits), panel titles and a suptitle on top
PANEL_MARGINS = dict(left=0.80, right=0.12, bottom=0.52, top=0.66, between=(0.86, 0.0))


def plot_convergence(histories: Mapping[str, object]) -> Figure:
    """Best cost against iteration: one panel per method, one line per checkpoint's plan.

    Infinite costs (no feasible path yet) are left out of the lines, so a plan that was never
    feasible gives an empty line whose label says so.

    Args:
      histories: method name -> (C, T) best cost of each checkpoint's plan after each iteration
        (``DynamicResult.histories``), or (T,) for a single plan.

    Returns:
      A figure with one axes per method, each with C lines coloured by :func:`checkpoint_colors`.
    """
    if not histories:
        raise ValueError("histories must name at least one method")
    arrays = {
        name: checked_array(
            np.atleast_2d(np.asarray(h, np.float64)), f"histories[{name!r}]", (None, None)
        )
        for name, h in histories.items()
    }
    fig = Figure(figsize=(4.2 * len(arrays), 3.6))
    axes = fig.subplots(1, len(arrays), squeeze=False)[0]
    fixed_margins(fig, **PANEL_MARGINS)
    for ax, (name, curves) in zip(axes, arrays.items(), strict=True):
        colors = checkpoint_colors(curves.shape[0])
        iterations = np.arange(1, curves.shape[1] + 1)
        for k, (curve, color) in enumerate(zip(curves, colors, strict=True)):
            finite = np.isfinite(curve)
            label = f"checkpoint {k + 1}" + ("" if finite.any() else " (never feasible)")
            ax.plot(iterations[finite], curve[finite], color=color, lw=1.3, label=label)
        ax.set_title(str(name), y=TITLE_Y)
        ax.set(xlabel="iteration", ylabel="best cost")
        ax.legend(fontsize="x-small", ncol=2)
    return fig


def plot_mean_costs(
    costs: Mapping[str, object],
    group_labels: Sequence,
    *,
    title_prefix: str = "case",
    published: Mapping[str, object] | None = None,
) -> Figure:
    """Mean cost per checkpoint, with a band of one standard deviation: one panel per group.

    Groups are weight cases or motion radii: from a study result ``r`` (fields leading with
    (cases, radii, runs)), ``r.checkpoint_costs[:, i]`` gives (cases, runs, C) at radius i and
    ``r.checkpoint_costs[j]`` gives (radii, runs, C) for case j. Infinite (infeasible) costs are
    left out of the statistics and counted in a note on the panel; a checkpoint with no finite
    run has no point. The standard deviation is the sample one (0 with a single finite run).

    Args:
      costs: method name -> (G, runs, C) checkpoint costs.
      group_labels: G labels; panel g is titled f"{title_prefix} {group_labels[g]}".
      title_prefix: e.g. "case" or "radius".
      published: method name -> (G, C) published mean costs (the seed paper's), drawn dashed
        in the method's colour, labelled "NAME (paper)"; methods without them are left out.

    Returns:
      A figure with G axes, each with one line and one band per method (and one dashed line per
      published method).
    """
    if not costs:
        raise ValueError("costs must name at least one method")
    shape = (len(group_labels), None, None)
    arrays = {name: checked_array(c, f"costs[{name!r}]", shape) for name, c in costs.items()}
    colors = method_colors(list(arrays))
    stats = {name: _finite_stats(c) for name, c in arrays.items()}
    groups = len(group_labels)
    fig = Figure(figsize=(4.2 * groups, 3.6))
    axes = fig.subplots(1, groups, squeeze=False)[0]
    fixed_margins(fig, **PANEL_MARGINS)
    for g, ax in enumerate(axes):
        excluded = []
        for name, (mean, std, count) in stats.items():
            valid = count[g] > 0
            checkpoints = np.arange(1, mean.shape[1] + 1)[valid]
            low, high = mean[g, valid] - std[g, valid], mean[g, valid] + std[g, valid]
            ax.fill_between(checkpoints, low, high, color=colors[name], alpha=0.2, lw=0)
            ax.plot(
                checkpoints, mean[g, valid], color=colors[name], marker="o", ms=3, label=str(name)
            )
            if published is not None and name in published:
                paper = checked_array(
                    published[name], f"published[{name!r}]", (groups, mean.shape[1])
                )[g]
                ax.plot(
                    np.arange(1, paper.size + 1),
                    paper,
                    color=colors[name],
                    ls="--",
                    marker="s",
                    ms=3,
                    label=f"{name} (paper)",
                    gid="published",
                )
            infinite = arrays[name][g].size - int(count[g].sum())
            if infinite:
                excluded.append(f"{name} {infinite}/{arrays[name][g].size}")
        if excluded:
            ax.text(
                0.02,
                0.02,
                "infeasible excluded: " + ", ".join(excluded),
                transform=ax.transAxes,
                fontsize="x-small",
                va="bottom",
                gid="excluded-note",
            )
        title = f"{title_prefix} {group_labels[g]}".strip()
        ax.set_title(title, y=TITLE_Y)
        ax.set(xlabel="checkpoint", ylabel="mean cost")
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.legend(fontsize="small")
    return fig


def _finite_stats(costs: np.ndarray):
    """Mean, sample std and count of the finite values over runs.

    The same statistics as :func:`~spso_jax.app.tables.summarize_costs`.

    Args:
      costs: (G, runs, C).

    Returns:
      mean, std (G, C), NaN where no run is finite; count (G, C) ints.
    """
    summary = np.asarray([summarize_costs(group) for group in costs], float).reshape(
        costs.shape[0], -1, 3
    )
    count = costs.shape[1] - summary[..., 2].astype(int)
    mean = np.where(count > 0, summary[..., 0], np.nan)
    return mean, np.where(count > 0, summary[..., 1], np.nan), count
