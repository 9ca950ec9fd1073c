"""Plotting: panel and artist counts, plotted data equal to the flight's, no NaN, real files."""

import io
import os
import warnings

import matplotlib

matplotlib.use("Agg")

import jax  # noqa: E402
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Annulus, Circle  # noqa: E402
from PIL import Image  # noqa: E402

from spso_jax import DynamicResult, PlanResult, make_scenario, plan_dynamic, synthetic_terrain  # noqa: E402
from spso_jax.app import cost_plots, plotting  # noqa: E402
from spso_jax.problem.terrain import ground_height  # noqa: E402

THREATS = [(30.0, 25.0, 150.0, 7.0), (50.0, 38.0, 150.0, 6.0), (42.0, 12.0, 150.0, 5.0)]
DRONE, DANGER = 1.0, 3.0
BLANK = 1e-4  # pixel variance below which a PNG counts as blank


@pytest.fixture(scope="module")
def scenario():
    """A small synthetic map (60 x 80 cells) with the module's threats."""
    terrain = synthetic_terrain(seed=0, shape=(60, 80))
    return make_scenario(
        terrain, (5, 5, 150), (75, 55, 150), THREATS, drone_size=DRONE, danger_distance=DANGER
    )


@pytest.fixture(scope="module", params=["hand-made", pytest.param("flown", marks=pytest.mark.slow)])
def flight(request, scenario):
    """A flight of 10 way-points, 8 checkpoints: hand-made (fast tier), or one tiny SPSO-DPP flight
    with threats moving by up to 5 cells (slow tier: it compiles a flight program)."""
    if request.param == "hand-made":
        return fake_flight(scenario, 8)
    result = plan_dynamic(
        jax.random.key(0), scenario, motion_radius=5.0, population=8, iterations=3
    )
    return jax.tree_util.tree_map(np.asarray, result)


def fake_flight(scenario, checkpoints, costs=None):
    """A hand-made flight along the straight line, threats shifting by one cell per checkpoint;
    each checkpoint's plan leaves the line after its first node, by a shift of its own."""
    start, goal = np.asarray(scenario.start), np.asarray(scenario.goal)
    waypoints = start + np.linspace(0.0, 1.0, checkpoints + 2)[:, None] * (goal - start)
    plans = np.repeat(waypoints[None], checkpoints, axis=0)
    for k in range(checkpoints):  # the UAV is at way-point k and flies to plans[k, k + 1]
        plans[k, k + 2 : -1, 1] += 2.0 * (k + 1)
    layouts = np.asarray(THREATS)[None] + np.arange(checkpoints + 1)[:, None, None] * [
        1.0,
        0.0,
        0.0,
        0.0,
    ]
    costs = np.linspace(900.0, 100.0, checkpoints) if costs is None else np.asarray(costs, float)
    return DynamicResult(
        checkpoint_costs=costs,
        checkpoint_terms=np.zeros((checkpoints, 4)),
        waypoints=waypoints,
        plans=plans,
        threat_layouts=layouts,
        histories=costs[:, None] + [20.0, 10.0, 0.0],  # falling per iteration
        feasible=np.array(True),
        flown_length=np.array(1.0),
        min_clearance=np.array(1.0),
        collisions=np.array(0),
        flown_terms=np.zeros(4),
        flown_cost=np.array(0.0),
        evaluations=np.array(1),
        fallbacks=np.zeros(checkpoints, np.int32),
    )


def lines(ax):
    """The axes' lines by label."""
    return {line.get_label(): line for line in ax.lines}


def xy(line):
    """(n, 2) x, y data of a line."""
    return np.column_stack(line.get_data())


def png_variance(path):
    """Variance of a PNG's RGB values in [0, 1]: 0 for a blank image."""
    return float(mpimg.imread(path)[..., :3].var())


def test_checkpoint_panels_show_each_checkpoints_threats_and_path_parts(scenario, flight):
    fig = plotting.plot_checkpoints(flight, scenario)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 8
    assert fig.axes[0].get_subplotspec().get_geometry()[:2] == (2, 4)
    for k, ax in enumerate(fig.axes):
        plan, layout = flight.plans[k], flight.threat_layouts[k]
        assert ax.get_title() == f"Checkpoint {k + 1}: cost {flight.checkpoint_costs[k]:.1f}"
        circles = [p for p in ax.patches if isinstance(p, Circle) and p.get_gid() == "threat"]
        assert len(circles) == len(THREATS)
        np.testing.assert_allclose([c.center for c in circles], layout[:, :2])
        np.testing.assert_allclose([c.radius for c in circles], layout[:, 3])
        bands = [p for p in ax.patches if isinstance(p, Annulus)]
        assert len(bands) == len(THREATS)
        np.testing.assert_allclose([b.get_radii()[0] for b in bands], layout[:, 3] + DRONE + DANGER)
        np.testing.assert_allclose(
            [b.get_radii()[0] - b.get_width() for b in bands], layout[:, 3] + DRONE
        )
        parts = lines(ax)
        assert set(parts) == {"flown", "current segment", "planned", "start", "goal"}
        assert parts["flown"].get_linestyle() == "-."
        assert parts["current segment"].get_linestyle() == "-"
        assert parts["planned"].get_linestyle() == "--"
        np.testing.assert_allclose(xy(parts["flown"]), flight.waypoints[: k + 1, :2])
        np.testing.assert_allclose(xy(parts["current segment"]), flight.waypoints[k : k + 2, :2])
        np.testing.assert_allclose(xy(parts["planned"]), plan[k + 1 :, :2])
        np.testing.assert_allclose(xy(parts["planned"])[-1], np.asarray(scenario.goal)[:2])
        np.testing.assert_allclose(xy(parts["start"])[0], np.asarray(scenario.start)[:2])
        (image,) = ax.images  # the relief, y up: rows are y, columns x
        assert image.get_extent() == [0.5, 80.5, 0.5, 60.5]
        assert image.origin == "lower" and image.get_array().shape[:2] == (60, 80)
    # the threats moved, and each panel shows its own layout
    assert not np.allclose(flight.threat_layouts[0], flight.threat_layouts[7])


@pytest.mark.parametrize("checkpoints, geometry", [(1, (1, 1)), (3, (2, 2)), (5, (2, 3))])
def test_checkpoint_panels_for_any_count(scenario, checkpoints, geometry):
    fig = plotting.plot_checkpoints(fake_flight(scenario, checkpoints), scenario)
    assert len(fig.axes) == checkpoints
    assert fig.axes[0].get_subplotspec().get_geometry()[:2] == geometry
    last = fig.axes[-1]
    assert last.get_title().startswith(f"Checkpoint {checkpoints}:")
    centres = [p.center for p in last.patches if isinstance(p, Circle)]
    np.testing.assert_allclose(
        np.asarray(centres)[:, 0], np.asarray(THREATS)[:, 0] + checkpoints - 1
    )


@pytest.mark.parametrize("checkpoints", [1, 3, 5, 8])
def test_checkpoint_panels_labels_titles_and_legend_fit_without_overlapping(scenario, checkpoints):
    fig = plotting.plot_checkpoints(fake_flight(scenario, checkpoints), scenario)
    fig.suptitle("a test: spso, first run")
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw_without_rendering()
    boxes = [ax.get_tightbbox(renderer) for ax in fig.axes]  # each panel with its ticks and title
    boxes += [fig.legends[0].get_window_extent(renderer)] + [
        text.get_window_extent(renderer) for text in fig.texts
    ]
    assert len(boxes) == checkpoints + 2  # the suptitle is the figure's one text
    _boxes_fit_apart(fig, boxes, renderer)


def _boxes_fit_apart(fig, boxes, renderer):
    """Every box inside the page (to the pixel), no two overlapping."""
    page = fig.bbox
    for box in boxes:
        assert (
            box.x0 >= page.x0 - 1
            and box.y0 >= page.y0 - 1
            and box.x1 <= page.x1 + 1
            and box.y1 <= page.y1 + 1
        )
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            overlap = min(a.x1, b.x1) - max(a.x0, b.x0), min(a.y1, b.y1) - max(a.y0, b.y0)
            assert min(overlap) <= 0, (a, b)


@pytest.mark.parametrize("panels", [1, 3])
def test_cost_panels_labels_titles_fit_without_overlapping(panels):
    costs = np.random.default_rng(2).uniform(100.0, 40000.0, size=(panels, 3, 8))  # 5-digit ticks
    figures = [
        cost_plots.plot_mean_costs(
            {"spso": costs, "pso": costs / 2}, list(range(panels)), title_prefix="radius"
        ),
        cost_plots.plot_convergence({f"m{i}": costs[0] for i in range(panels)}),
    ]
    for fig in figures:
        fig.suptitle("a test: mean cost per checkpoint")
        renderer = FigureCanvasAgg(fig).get_renderer()
        fig.draw_without_rendering()
        boxes = [ax.get_tightbbox(renderer) for ax in fig.axes] + [
            text.get_window_extent(renderer) for text in fig.texts
        ]
        assert len(boxes) == panels + 1
        _boxes_fit_apart(fig, boxes, renderer)


def test_infeasible_checkpoint_is_titled_so(scenario):
    fig = plotting.plot_checkpoints(fake_flight(scenario, 2, costs=[np.inf, 250.0]), scenario)
    assert fig.axes[0].get_title() == "Checkpoint 1: cost inf (infeasible)"
    assert fig.axes[1].get_title() == "Checkpoint 2: cost 250.0"


def test_a_batched_result_is_refused_with_a_hint(scenario, flight):
    batched = jax.tree_util.tree_map(lambda a: np.stack([a, a]), flight)
    with pytest.raises(ValueError, match="one flight"):
        plotting.plot_checkpoints(batched, scenario)
    with pytest.raises(ValueError, match="one flight"):
        plotting.plot_flight_3d(batched, scenario)


def test_flight_3d_draws_terrain_cylinders_and_the_path_at_absolute_altitude(scenario, flight):
    fig = plotting.plot_flight_3d(flight, scenario)
    (ax,) = fig.axes
    assert ax.name == "3d" and ax.computed_zorder is False
    cylinders = [c for c in ax.collections if c.get_gid() == "threat"]
    (terrain,) = [c for c in ax.collections if c.get_gid() == "terrain"]
    assert len(cylinders) == len(THREATS)
    path = lines(ax)["path"]
    x, y, z = path.get_data_3d()
    points = flight.waypoints
    ground = np.asarray(ground_height(scenario.terrain, points[:, 0], points[:, 1]))
    np.testing.assert_allclose(np.column_stack([x, y]), points[:, :2])
    np.testing.assert_allclose(z, points[:, 2] + ground, rtol=1e-6)
    assert terrain.get_zorder() < min(c.get_zorder() for c in cylinders) < path.get_zorder()
    heights = np.asarray(scenario.terrain.heights)
    np.testing.assert_allclose(ax.get_zlim(), (heights.min(), heights.max() + 200.0), rtol=1e-6)


def test_flight_3d_accepts_plan_results_and_points_and_subsamples_large_maps(scenario, flight):
    points = flight.waypoints
    plan = PlanResult(
        np.zeros((8, 3)), points, np.array(1.0), np.zeros(4), np.zeros(3), np.array(1)
    )
    from_plan = plotting.plot_flight_3d(plan, scenario)
    from_points = plotting.plot_flight_3d(points, scenario, threats=np.asarray(THREATS)[:1])
    for fig, threats in ((from_plan, len(THREATS)), (from_points, 1)):
        (ax,) = fig.axes
        assert len([c for c in ax.collections if c.get_gid() == "threat"]) == threats
        np.testing.assert_allclose(
            np.column_stack(lines(ax)["path"].get_data_3d()[:2]), points[:, :2]
        )
    big = make_scenario(synthetic_terrain(seed=1, shape=(300, 250)), (5, 5, 150), (240, 290, 150))
    fig = plotting.plot_flight_3d(
        np.asarray([[5.0, 5.0, 150.0], [240.0, 290.0, 150.0]]), big, max_cells=50
    )
    fig.savefig(io.BytesIO(), format="png")  # projects the surface into 2-D polygons
    (terrain,) = [c for c in fig.axes[0].collections if c.get_gid() == "terrain"]
    assert 40 * 40 <= len(terrain.get_paths()) <= 50 * 50


def test_convergence_masks_infinite_costs_and_colours_checkpoints_alike():
    late = np.array([[np.inf, np.inf, 900.0, 800.0], [700.0, 650.0, 650.0, 600.0], [np.inf] * 4])
    fig = cost_plots.plot_convergence({"spso": late, "pso": late * 2, "ga": late[1]})
    assert [ax.get_title() for ax in fig.axes] == ["spso", "pso", "ga"]
    assert [len(ax.lines) for ax in fig.axes] == [3, 3, 1]
    first = fig.axes[0].lines
    for ax in fig.axes:
        for line in ax.lines:
            assert np.isfinite(np.asarray(line.get_ydata(), float)).all()
    np.testing.assert_array_equal(first[0].get_xdata(), [3, 4])
    np.testing.assert_array_equal(first[0].get_ydata(), [900.0, 800.0])
    assert len(first[2].get_xdata()) == 0 and "never feasible" in first[2].get_label()
    colors = [line.get_color() for line in first]
    assert (
        colors == [line.get_color() for line in fig.axes[1].lines] == plotting.checkpoint_colors(3)
    )
    assert len(set(colors)) == 3
    with pytest.raises(ValueError, match="histories"):
        cost_plots.plot_convergence({"spso": np.zeros((2, 3, 4))})


def test_mean_costs_exclude_infeasible_runs_without_nan_or_warnings():
    rng = np.random.default_rng(0)
    costs = rng.uniform(200.0, 1000.0, size=(2, 4, 3))  # groups, runs, checkpoints
    costs[0, 1, 0] = np.inf  # one infeasible run at checkpoint 1 of group 1
    costs[1, :, 2] = np.inf  # no feasible run at checkpoint 3 of group 2
    single = costs[:, :1]  # a method with one run: no spread
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = cost_plots.plot_mean_costs(
            {"spso": costs, "GA": costs * 3, "mine": single}, [50, 100], title_prefix="radius"
        )
        fig.savefig(io.BytesIO(), format="png")
    assert [ax.get_title() for ax in fig.axes] == ["radius 50", "radius 100"]
    for g, ax in enumerate(fig.axes):
        assert len(ax.lines) == 3 and len(ax.collections) == 3
        spso = ax.lines[0]
        assert spso.get_color() == plotting.METHOD_COLORS["spso"]
        assert ax.lines[1].get_color() == plotting.METHOD_COLORS["ga"]
        assert ax.lines[2].get_color() not in plotting.METHOD_COLORS.values()
        for line in ax.lines:
            assert np.isfinite(np.asarray(line.get_ydata(), float)).all()
        for band in ax.collections:
            assert np.isfinite(np.concatenate([p.vertices for p in band.get_paths()])).all()
        finite = [costs[g, np.isfinite(costs[g, :, k]), k] for k in range(3)]
        kept = [k for k in range(3) if finite[k].size]
        np.testing.assert_array_equal(spso.get_xdata(), np.asarray(kept) + 1)
        np.testing.assert_allclose(spso.get_ydata(), [finite[k].mean() for k in kept])
        spread = np.array([finite[k].std(ddof=1) for k in kept])
        vertices = np.concatenate([p.vertices for p in ax.collections[0].get_paths()])
        np.testing.assert_allclose(vertices[:, 1].min(), (spso.get_ydata() - spread).min())
        np.testing.assert_allclose(vertices[:, 1].max(), (spso.get_ydata() + spread).max())
        single_band = np.concatenate([p.vertices for p in ax.collections[2].get_paths()])
        np.testing.assert_allclose(np.ptp(single_band[:, 1]), np.ptp(ax.lines[2].get_ydata()))
    notes = [[t.get_text() for t in ax.texts if t.get_gid() == "excluded-note"] for ax in fig.axes]
    assert notes == [
        ["infeasible excluded: spso 1/12, GA 1/12"],
        ["infeasible excluded: spso 4/12, GA 4/12, mine 1/3"],
    ]
    with pytest.raises(ValueError, match="shape"):
        cost_plots.plot_mean_costs({"spso": costs}, ["only one label"])


def test_mean_costs_draw_the_published_means_dashed_beside_ours():
    costs = np.random.default_rng(1).uniform(200.0, 1000.0, size=(2, 3, 8))
    paper = np.array(
        [
            [1032.0, 849.2, 676.6, 562.4, 507.1, 383.9, 343.0, 246.4],
            [967.1, 784.4, 665.3, 567.6, 491.9, 411.3, 348.9, 360.0],
        ]
    )
    fig = cost_plots.plot_mean_costs(
        {"spso": costs, "pso": costs * 2},
        [50, 100],
        title_prefix="radius",
        published={"spso": paper},
    )
    for g, ax in enumerate(fig.axes):
        (line,) = [line for line in ax.lines if line.get_gid() == "published"]  # PSO has none
        assert line.get_label() == "spso (paper)" and line.get_linestyle() == "--"
        assert line.get_color() == plotting.METHOD_COLORS["spso"]
        np.testing.assert_array_equal(line.get_xdata(), np.arange(1, 9))
        np.testing.assert_array_equal(line.get_ydata(), paper[g])
    with pytest.raises(ValueError, match="published"):
        cost_plots.plot_mean_costs({"spso": costs}, [50, 100], published={"spso": paper[:1]})


def test_save_figure_writes_a_non_blank_png_atomically(tmp_path, scenario, flight):
    fig = plotting.plot_checkpoints(flight, scenario)
    target = tmp_path / "figures" / "checkpoints.png"
    assert plotting.save_figure(fig, target) == target
    assert os.listdir(target.parent) == ["checkpoints.png"]
    image = mpimg.imread(target)
    assert image.shape[0] > 300 and image.shape[1] > 600
    assert png_variance(target) > BLANK
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
    assert len(fig.axes) == 8  # the caller's figure is untouched and still usable
    blank = tmp_path / "blank.png"
    plotting.save_figure(Figure(), blank)
    assert png_variance(blank) < BLANK  # the threshold tells a blank figure apart


def test_a_failed_save_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    fig = cost_plots.plot_convergence({"spso": np.array([3.0, 2.0, 1.0])})
    target = plotting.save_figure(fig, tmp_path / "convergence.png")
    before = target.read_bytes()

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        plotting.save_figure(fig, target)
    assert target.read_bytes() == before
    assert os.listdir(tmp_path) == ["convergence.png"]


def test_every_figure_saves_non_blank(tmp_path, scenario, flight):
    figures = {
        "flight_3d": plotting.plot_flight_3d(flight, scenario),
        "convergence": cost_plots.plot_convergence({"spso": flight.histories}),
        "mean": cost_plots.plot_mean_costs({"spso": flight.checkpoint_costs[None, None]}, ["base"]),
    }
    for name, fig in figures.items():
        assert png_variance(plotting.save_figure(fig, tmp_path / f"{name}.png")) > BLANK, name


def test_animation_has_one_frame_per_checkpoint(tmp_path, scenario, flight):
    target = tmp_path / "flight.gif"
    assert plotting.animate_flight(flight, scenario, target) == target
    assert os.listdir(tmp_path) == ["flight.gif"]
    with Image.open(target) as gif:
        assert gif.format == "GIF" and gif.n_frames == 8
        frames = []
        for index in (0, 7):
            gif.seek(index)
            frames.append(np.asarray(gif.convert("RGB"), float))
    assert frames[0].var() > 10.0
    assert np.abs(frames[0] - frames[1]).mean() > 0.1  # threats moved, path re-planned
