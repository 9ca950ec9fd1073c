"""Figures of flights: checkpoint panels, 3-D views and GIFs, and the colours every figure shares.

One module: the three flight figures share the map relief, the threat drawing, the legend and the
input checks, which stay beside them.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
from collections.abc import Sequence
from pathlib import Path

import jax.numpy as jnp
import numpy as np
from matplotlib import colormaps
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.colors import LightSource, to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Annulus, Circle, Patch

from ..files import write_atomic_with
from ..problem.scenario import Scenario
from ..problem.terrain import Terrain, ground_height

# One colour per method, the same in every figure; other names take the next tab10 colours.
METHOD_COLORS = {"spso": "#1f77b4", "pso": "#ff7f0e", "ga": "#2ca02c"}
PATH_COLOR = "crimson"
THREAT_COLOR = "#2e8b57"
TERRAIN_CMAP = "bone"
CHECKPOINT_CMAP = "plasma"
DPI = 110
# axes titles at the top edge, given: placed automatically, matplotlib measures the axes' ticks
# again at every draw to clear them
TITLE_Y = 1.0


def method_colors(names: Sequence[str]) -> dict[str, str]:
    """Colour of each method: :data:`METHOD_COLORS` (case-insensitive), then spare tab10 ones."""
    spare = itertools.cycle(
        [to_hex(c) for c in colormaps["tab10"].colors if to_hex(c) not in METHOD_COLORS.values()]
    )
    return {name: METHOD_COLORS.get(str(name).lower()) or next(spare) for name in names}


def checkpoint_colors(count: int) -> list[str]:
    """``count`` colours, checkpoint 1 first, from :data:`CHECKPOINT_CMAP` (dark to light)."""
    cmap = colormaps[CHECKPOINT_CMAP]
    return [to_hex(cmap(v)) for v in np.linspace(0.0, 0.85, max(count, 1))][:count]


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: int = DPI) -> Path:
    """Writes ``fig`` as a PNG atomically (a temporary file in the same folder, then a rename).

    The figure stays open and unchanged. Missing parent folders are created.

    Returns:
      The path written.
    """
    # zlib level 3 rather than PIL's default 6: a map figure compresses much faster for a file
    # only slightly larger (see benchmarks/bench_figures.py)
    return write_atomic_with(
        path,
        lambda temporary: fig.savefig(
            temporary, dpi=dpi, format="png", pil_kwargs={"compress_level": 3}
        ),
    )


def plot_checkpoints(result, scenario: Scenario) -> Figure:
    """The paper's per-checkpoint panels of one dynamic flight, top view.

    Panel k (1-based) shows the terrain's shaded relief, the threats as they stood at checkpoint
    k (``threat_layouts[k - 1]``: filled circles of radius R, and the danger band from R + D to
    R + D + S as a ring), the path flown so far (dash-dotted), the segment being flown from
    way-point k to k + 1 (solid), the planned remainder from way-point k + 1 to the goal (dashed),
    and the start and goal. Panels sit on 2 rows of ceil(C / 2) columns (2 x 4 for the paper's
    8 checkpoints).

    Args:
      result: one flight's :class:`~spso_jax.DynamicResult` (plans (C, W, 3), threat_layouts
        (C + 1, K, 4), checkpoint_costs (C,)); index a study's result down to one flight first.
      scenario: the flight's scenario (terrain heights (H, W) in metres, rows = y, columns = x;
        drone_size D and danger_distance S in grid units).

    Returns:
      A figure with C axes, titled "Checkpoint k: cost ...".
    """
    plans, layouts, costs = _one_flight(result)
    count = plans.shape[0]
    rows = min(2, count)
    cols = math.ceil(count / rows)
    legend = _legend_handles()
    legend_columns = {1: 1, 2: 3}.get(cols, 7)  # as many as the figure's width holds
    bottom = 0.42 + 0.2 * math.ceil(len(legend) / legend_columns)  # the x ticks, then the legend
    fig = Figure(figsize=(3.1 * cols, 3.1 * rows * _map_ratio(scenario) + bottom + 0.1))
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    fixed_margins(fig, left=0.36, right=0.06, bottom=bottom, top=0.48, between=(0.40, 0.50))
    for ax in axes[count:]:
        fig.delaxes(ax)
    relief = _relief(scenario)
    for k, ax in enumerate(axes[:count]):
        _draw_map(ax, relief, scenario)
        _draw_checkpoint(ax, k, plans[k], layouts[k], costs[k], scenario)
    fig.legend(
        handles=legend, loc="lower center", ncol=legend_columns, fontsize="small", borderaxespad=0.2
    )
    return fig


def animate_flight(
    result, scenario: Scenario, path: str | os.PathLike, *, fps: float = 1.0, dpi: int = 80
) -> Path:
    """Saves one dynamic flight as a GIF, one frame per checkpoint (same drawing as a panel of
    :func:`plot_checkpoints`: threats moving, path re-planned), written atomically.

    Args:
      result: one flight's :class:`~spso_jax.DynamicResult`.
      scenario: its scenario.
      path: where to write the GIF.
      fps: frames per second.
      dpi: resolution of the frames.

    Returns:
      The path written; the GIF has C frames.
    """
    plans, layouts, costs = _one_flight(result)
    fig = Figure(figsize=(5.0, 5.0 * _map_ratio(scenario) + 0.6))
    ax = fig.add_subplot()
    fixed_margins(fig, left=0.42, right=0.08, bottom=0.64, top=0.28)
    _draw_map(ax, _relief(scenario), scenario)
    fig.legend(
        handles=_legend_handles(), loc="lower center", ncol=4, fontsize="x-small", borderaxespad=0.2
    )
    drawn: list = []

    def frame(k):
        while drawn:
            drawn.pop().remove()
        drawn.extend(_draw_checkpoint(ax, k, plans[k], layouts[k], costs[k], scenario))
        return drawn

    animation = FuncAnimation(
        fig, frame, frames=plans.shape[0], init_func=lambda: [], blit=False, cache_frame_data=False
    )
    writer = PillowWriter(fps=fps)
    return write_atomic_with(
        path, lambda temporary: animation.save(temporary, writer=writer, dpi=dpi)
    )


def plot_flight_3d(flight, scenario: Scenario, *, threats=None, max_cells: int = 100) -> Figure:
    """3-D view: the terrain surface, the threats as translucent cylinders, and the path.

    Args:
      flight: a :class:`~spso_jax.DynamicResult` (its flown ``waypoints``), a
        :class:`~spso_jax.PlanResult` (its ``best_points``), or (M, 3) points x, y, z with z
        above ground (metres); drawn at absolute altitude z + ground.
      scenario: the terrain, bounds and threats.
      threats: (K, 4) cylinders to draw; default the layout of a DynamicResult's first checkpoint,
        otherwise the scenario's threats. Cylinders rise from the lowest ground to the highest
        flyable altitude, max ground + zmax.
      max_cells: the surface is subsampled to at most about max_cells x max_cells cells.

    Returns:
      A figure with one 3-D axes.
    """
    points, default_threats = _flight_points(flight)
    if threats is None:
        threats = scenario.threats if default_threats is None else default_threats
    threats = checked_array(threats, "threats", (None, 4))
    heights = np.asarray(scenario.terrain.heights, np.float64)
    height, width = heights.shape
    step = max(1, math.ceil(max(height, width) / max_cells))
    rows = np.unique(np.r_[np.arange(0, height, step), height - 1])
    cols = np.unique(np.r_[np.arange(0, width, step), width - 1])
    fig = Figure(figsize=(7.0, 5.5), layout="constrained")
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    x, y = np.meshgrid(cols + 1.0, rows + 1.0)
    ax.plot_surface(
        x,
        y,
        heights[np.ix_(rows, cols)],
        cmap=TERRAIN_CMAP,
        rstride=1,
        cstride=1,
        linewidth=0,
        antialiased=False,
        zorder=0,
        gid="terrain",
    )
    bottom, top = heights.min(), heights.max() + float(scenario.upper[2])
    theta = np.linspace(0.0, 2.0 * np.pi, 33)
    for cx, cy, _, radius in threats:
        ring_x, ring_y = cx + radius * np.cos(theta), cy + radius * np.sin(theta)
        ax.plot_surface(
            np.stack([ring_x, ring_x]),
            np.stack([ring_y, ring_y]),
            np.stack([np.full_like(theta, bottom), np.full_like(theta, top)]),
            color=THREAT_COLOR,
            alpha=0.3,
            linewidth=0,
            zorder=2,
            gid="threat",
        )
    altitude = points[:, 2] + np.asarray(
        ground_height(Terrain(jnp.asarray(heights)), points[:, 0], points[:, 1])
    )
    ax.plot(
        points[:, 0],
        points[:, 1],
        altitude,
        color=PATH_COLOR,
        lw=2.0,
        marker="o",
        ms=3,
        zorder=4,
        label="path",
    )
    ax.plot(
        *points[0, :2], altitude[0], "o", color="white", mec="black", ms=7, zorder=5, label="start"
    )
    ax.plot(
        *points[-1, :2], altitude[-1], "*", color="gold", mec="black", ms=12, zorder=5, label="goal"
    )
    ax.set(
        xlim=(0.5, width + 0.5),
        ylim=(0.5, height + 0.5),
        zlim=(bottom, top),
        xlabel="x (column)",
        ylabel="y (row)",
        zlabel="altitude (m)",
    )
    ax.set_box_aspect((width, height, 0.35 * max(width, height)))
    ax.legend(loc="upper left", fontsize="small")
    return fig


# ----------------------------------------------------------------------------- helpers


def checked_array(values, name: str, shape: tuple) -> np.ndarray:
    """``values`` as float64, checked against ``shape`` (None: any size)."""
    array = np.asarray(values, np.float64)
    if array.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, array.shape, strict=True)
    ):
        wanted = "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name} must have shape {wanted}, got {array.shape}")
    return array


def _one_flight(result):
    """plans (C, W, 3), layouts (C + 1, K, 4) and costs (C,) of one flight, as float64."""
    plans = np.asarray(result.plans, np.float64)
    if plans.ndim != 3 or plans.shape[-1] != 3:
        raise ValueError(
            f"result must be one flight with plans of shape (C, W, 3), got {plans.shape}; index a "
            "study result first, "
            "e.g. jax.tree_util.tree_map(lambda a: a[case, radius, run], result)"
        )
    layouts = np.asarray(result.threat_layouts, np.float64)
    costs = np.asarray(result.checkpoint_costs, np.float64)
    count = plans.shape[0]
    if layouts.ndim != 3 or layouts.shape[0] != count + 1 or costs.shape != (count,):
        raise ValueError(
            f"threat_layouts (C + 1, K, 4) and checkpoint_costs (C,) must match C = {count}"
        )
    return plans, layouts, costs


def _flight_points(flight):
    """(M, 3) points of a DynamicResult, PlanResult or array, and its default threats (or None)."""
    if hasattr(flight, "waypoints"):
        points, threats = flight.waypoints, np.asarray(flight.threat_layouts)[0]
    elif hasattr(flight, "best_points"):
        points, threats = flight.best_points, None
    else:
        points, threats = flight, None
    points = np.asarray(points, np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 2:
        raise ValueError(
            f"the path must be (M, 3) points with M >= 2 (one flight), got shape {points.shape}"
        )
    return points, threats


def fixed_margins(
    fig: Figure,
    *,
    left: float,
    right: float,
    bottom: float,
    top: float,
    between: tuple[float, float] = (0.0, 0.0),
) -> None:
    """Places the figure's subplot grid with margins and gaps (width, height) given in inches.

    The figures are laid out once, by hand: a layout engine measures every tick label again at
    each draw (each GIF frame, and twice when a figure is saved), which slows the checkpoint
    panels and, most, the GIF (see benchmarks/bench_figures.py).
    """
    width, height = fig.get_size_inches()
    rows, cols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
    cell_width = (width - left - right - (cols - 1) * between[0]) / cols
    cell_height = (height - bottom - top - (rows - 1) * between[1]) / rows
    fig.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        bottom=bottom / height,
        top=1 - top / height,
        wspace=between[0] / cell_width,
        hspace=between[1] / cell_height,
    )


def _map_ratio(scenario: Scenario) -> float:
    height, width = np.shape(scenario.terrain.heights)
    return height / width


def _relief(scenario: Scenario) -> np.ndarray:
    """(H, W, 4) uint8 RGBA shaded relief of the terrain, computed once per map.

    Shading takes about half a second on the paper's map, and an experiment draws the map in
    several figures; 8-bit channels hold an eighth of the float64 image's memory.
    """
    heights = np.asarray(scenario.terrain.heights, np.float64)
    key = hashlib.sha256(heights.tobytes()).hexdigest()
    if key not in _RELIEFS:
        shaded = LightSource(azdeg=315, altdeg=45).shade(
            heights, cmap=colormaps[TERRAIN_CMAP], blend_mode="soft"
        )
        _RELIEFS.clear()  # one map at a time: an experiment has one
        _RELIEFS[key] = np.round(np.clip(shaded, 0.0, 1.0) * 255).astype(np.uint8)
    return _RELIEFS[key]


_RELIEFS: dict[str, np.ndarray] = {}


def _draw_map(ax, relief: np.ndarray, scenario: Scenario) -> None:
    height, width = relief.shape[:2]
    extent = (0.5, width + 0.5, 0.5, height + 0.5)
    ax.imshow(
        relief, origin="lower", extent=extent, interpolation="bilinear", zorder=0, gid="terrain"
    )
    start, goal = np.asarray(scenario.start), np.asarray(scenario.goal)
    ax.plot(*start[:2], "o", color="white", mec="black", ms=6, zorder=5, label="start")
    ax.plot(*goal[:2], "*", color="gold", mec="black", ms=11, zorder=5, label="goal")
    ax.set(xlim=(0.5, width + 0.5), ylim=(0.5, height + 0.5), aspect="equal")
    ax.tick_params(labelsize="x-small")


def _draw_checkpoint(ax, k: int, plan, threats, cost, scenario: Scenario) -> list:
    """Threats and the three path parts of checkpoint k (0-based) on a map axes.

    Returns:
      The artists drawn.
    """
    drone, danger = float(scenario.drone_size), float(scenario.danger_distance)
    # add_artist, not add_patch: the map fixes the limits, and add_patch would measure each
    # circle's Bezier curves to widen them (a large share of the panels' drawing time)
    artists = []
    for x, y, _, radius in threats:
        if danger > 0:
            band = Annulus(
                (x, y),
                radius + drone + danger,
                danger,
                facecolor=THREAT_COLOR,
                edgecolor=THREAT_COLOR,
                alpha=0.3,
                lw=0.6,
                zorder=2,
                gid="danger",
            )
            artists.append(ax.add_artist(band))
        threat = Circle(
            (x, y),
            radius,
            facecolor=THREAT_COLOR,
            edgecolor="black",
            alpha=0.75,
            lw=0.6,
            zorder=2,
            gid="threat",
        )
        artists.append(ax.add_artist(threat))
    parts = (
        ("flown", "-.", plan[: k + 1]),
        ("current segment", "-", plan[k : k + 2]),
        ("planned", "--", plan[k + 1 :]),
    )
    for label, style, points in parts:
        artists += ax.plot(
            points[:, 0],
            points[:, 1],
            style,
            color=PATH_COLOR,
            lw=2.0 if style == "-" else 1.3,
            marker=".",
            ms=4,
            zorder=4,
            label=label,
        )
    text = f"{cost:.1f}" if np.isfinite(cost) else "inf (infeasible)"
    ax.set_title(f"Checkpoint {k + 1}: cost {text}", fontsize="small", y=TITLE_Y)
    return artists


def _legend_handles() -> list:
    line = dict(color=PATH_COLOR, lw=1.5)
    return [
        Line2D([], [], ls="-.", label="flown", **line),
        Line2D([], [], ls="-", label="current segment", **line),
        Line2D([], [], ls="--", label="planned", **line),
        Patch(facecolor=THREAT_COLOR, edgecolor="black", alpha=0.75, label="threat (R)"),
        Patch(facecolor=THREAT_COLOR, alpha=0.3, label="danger band (to R + D + S)"),
        Line2D([], [], ls="", marker="o", color="white", mec="black", label="start"),
        Line2D([], [], ls="", marker="*", color="gold", mec="black", ms=10, label="goal"),
    ]
