"""tables.md's statistics and rows on hand-made run records: means, standard errors, counts."""

import math

import numpy as np
import pytest
from scipy import stats

from spso_jax.app.tables import (
    HOVER_LENGTH,
    METHOD_NAMES,
    PAPER_FIXED_MOTION,
    PAPER_RADIUS_SWEEP,
    PAPER_SOURCE_AVERAGED,
    render_tables,
    summarize_costs,
)
from spso_jax.flight.dynamic import FALLBACKS
from spso_jax.problem.terrain import CHRISTMAS_HEIGHTS_SHA256

INF = math.inf


def _record(
    costs,
    *,
    test="averaged",
    case="base",
    radius=50.0,
    algorithm="spso",
    steps=None,
    fallbacks=None,
    collided=False,
    flown_cost=100.0,
    min_clearance=5.0,
):
    """A dynamic flight's run record with the keys tables.py reads (see results_file.RUN_KEYS)."""
    steps = [10.0] * (len(costs) + 1) if steps is None else list(steps)
    return dict(
        test=test,
        case=case,
        motion_radius=radius,
        algorithm=algorithm,
        motion_model="random_walk",
        planner="reactive",
        checkpoint_costs=list(costs),
        feasible=all(math.isfinite(cost) for cost in costs),
        min_clearance=min_clearance,
        waypoints=[[float(k), 0.0, 1.0] for k in range(len(steps) + 1)],
        collisions=int(collided),
        collided=collided,
        flown_length=float(sum(steps)),
        flown_cost=flown_cost,
        step_lengths=steps,
        fallbacks=[0] * len(costs) if fallbacks is None else list(fallbacks),
    )


def _cells(line: str) -> list[str]:
    """A markdown table row's cells, stripped."""
    return [cell.strip() for cell in line.strip("|").split("|")]


def _row(markdown: str, start: str) -> list[str]:
    """The cells of the one table row that starts with ``start``."""
    (line,) = [line for line in markdown.splitlines() if line.startswith(start)]
    return _cells(line)


def _section(markdown: str, title: str) -> str:
    """The text of section ``## title`` up to the next section."""
    start = markdown.index(f"## {title}\n")
    end = markdown.find("\n## ", start + 1)
    return markdown[start : None if end < 0 else end]


def test_the_mean_leaves_infinite_costs_out_and_is_inf_when_none_is_finite():
    costs = np.array([[1.0, INF, 7.0], [3.0, INF, INF], [INF, INF, INF], [8.0, INF, INF]])
    (mean0, std0, bad0), (mean1, std1, bad1), (mean2, std2, bad2) = summarize_costs(costs)
    assert mean0 == pytest.approx(4.0, rel=1e-12) and bad0 == 1
    assert std0 == pytest.approx(np.std([1.0, 3.0, 8.0], ddof=1), rel=1e-12)
    assert mean1 == INF and std1 == 0.0 and bad1 == 4
    assert mean2 == 7.0 and std2 == 0.0 and bad2 == 3  # one finite run: no spread
    # the table shows inf where no run is finite, and how many were left out elsewhere
    records = [_record(row, algorithm="pso") for row in costs.tolist()]
    cells = _row(render_tables(records, terrain_sha256=None), "| base | 50 | PSO |")[6:]
    assert cells[1] == "inf"
    assert cells[2] == "7.0 (3 inf)"
    assert cells[0].endswith(" (1 inf)")


@pytest.mark.parametrize("sample", [[3.0, 5.0], [1.5, 2.0, 9.25, 4.0, 4.0, 0.5]])
def test_each_cell_is_the_mean_and_its_standard_error_with_one_degree_of_freedom_removed(sample):
    records = [_record([value, 2 * value]) for value in sample]
    cells = _row(render_tables(records, terrain_sha256=None), "| base | 50 | SPSO |")[6:]
    for column, cell in zip((np.asarray(sample), 2 * np.asarray(sample)), cells, strict=True):
        error = stats.sem(column, ddof=1)
        assert error == pytest.approx(column.std(ddof=1) / math.sqrt(column.size), rel=1e-12)
        assert cell == f"{column.mean():.1f} ± {error:.1f}"


def test_a_single_run_or_single_finite_run_shows_the_mean_alone():
    cells = _row(render_tables([_record([12.34, INF])], terrain_sha256=None), "| base |")[6:]
    assert cells == ["12.3", "inf"]
    records = [_record([12.34]), _record([INF])]
    assert _row(render_tables(records, terrain_sha256=None), "| base |")[6:] == ["12.3 (1 inf)"]


def test_claims_count_checkpoints_where_spso_is_below_each_rival_and_where_it_rises():
    # two runs per method; the means per checkpoint are set by construction
    spso = np.array([[500.0, 400.0, 450.0, 100.0, INF], [700.0, 600.0, 650.0, 300.0, INF]])
    pso = spso + np.array([10.0, -10.0, 10.0, 10.0, 0.0])  # above at checkpoints 1, 3, 4
    ga = spso - 1.0  # below everywhere: SPSO is never lower
    records = [
        *(_record(row, algorithm="spso") for row in spso.tolist()),
        *(_record(row, algorithm="pso") for row in pso.tolist()),
        *(_record(row, algorithm="ga") for row in ga.tolist()),
        # another radius: SPSO alone, non-increasing (an infinite checkpoint included)
        *(_record([9.0, 9.0, 5.0, 1.0, 1.0], radius=100.0) for _ in range(2)),
        # SPSO's mean rises into an infinite checkpoint
        _record([9.0, INF, 1.0, 1.0, 1.0], radius=200.0),
    ]
    claims = _section(
        render_tables(records, terrain_sha256=None), "The paper's claims on these runs"
    )
    assert _row(claims, "| averaged | base | 50 |")[3:] == ["3/5", "0/5", "no: rises at 3, 5"]
    assert _row(claims, "| averaged | base | 100 |")[3:] == ["-", "-", "yes"]
    assert _row(claims, "| averaged | base | 200 |")[3:] == ["-", "-", "no: rises at 2"]
    # no SPSO flight, no claims
    without = render_tables([_record([1.0, 2.0], algorithm="pso")], terrain_sha256=None)
    assert "## The paper's claims" not in without


def test_hovering_steps_final_segments_and_fallbacks_are_counted_per_method():
    short = HOVER_LENGTH / 2
    records = [
        # 2 hovering steps; the final one is short too but is the final segment, not hovering
        _record(
            [5.0, 4.0, 3.0, 2.0], steps=[short, 10.0, short, 20.0, short], fallbacks=[1, 0, 3, 0]
        ),
        # 1 hovering step (a step of exactly HOVER_LENGTH is not one)
        _record(
            [5.0, 4.0, 3.0, 2.0],
            steps=[short, HOVER_LENGTH, 10.0, 10.0, 6.0],
            fallbacks=[1, 2, 1, 0],
        ),
        _record([5.0, 4.0, 3.0, 2.0], algorithm="ga"),
    ]
    steps = _section(render_tables(records, terrain_sha256=None), "Flown steps and fallbacks")
    header = _row(steps, "| test |")
    assert header[-3:] == [f"{name} fallbacks" for name in FALLBACKS[1:]]
    spso = dict(zip(header, _row(steps, "| averaged | base | 50 | SPSO |"), strict=True))
    assert spso["flights"] == "2" and spso["hovering steps"] == "1.50"
    assert spso["mean final segment"] == f"{(short + 6.0) / 2:.1f}"
    assert spso["longest final segment"] == "6.0"
    assert [spso[f"{name} fallbacks"] for name in FALLBACKS[1:]] == ["3", "1", "1"]
    ga = dict(zip(header, _row(steps, "| averaged | base | 50 | GA |"), strict=True))
    assert ga["hovering steps"] == "0.00"
    assert [ga[f"{name} fallbacks"] for name in FALLBACKS[1:]] == ["0", "0", "0"]


def test_the_flown_cost_is_over_flights_without_a_collision_and_inf_without_any():
    records = [
        _record([5.0], collided=True, flown_cost=1e6, min_clearance=-1.0),
        _record([5.0], flown_cost=100.0, min_clearance=3.0),
        _record([5.0], flown_cost=300.0, min_clearance=4.0),
        _record([5.0], algorithm="pso", collided=True, flown_cost=50.0),
    ]
    flown = _section(render_tables(records, terrain_sha256=None), "Flown paths")
    header = _row(flown, "| test |")
    spso = dict(
        zip(
            header,
            _row(flown, "| averaged | base | 50 | random_walk | reactive | SPSO |"),
            strict=True,
        )
    )
    assert spso["collided"] == "1" and spso["mean flown cost"] == "200.0"
    assert spso["mean min clearance"] == "2.0" and spso["collision rate"] == f"{1 / 6:.1%}"
    pso = dict(
        zip(
            header,
            _row(flown, "| averaged | base | 50 | random_walk | reactive | PSO |"),
            strict=True,
        )
    )
    assert pso["mean flown cost"] == "inf"


def _averaged_and_fixed_records() -> list[dict]:
    records = []
    for case, algorithm in PAPER_SOURCE_AVERAGED:
        for test in ("averaged", "fixed_motion"):
            for run in range(2):
                costs = [100.0 * (k + 1) + run for k in range(8)]
                records.append(_record(costs, test=test, case=case, algorithm=algorithm))
    # a radius the commented-out table does not cover
    records.append(_record([1.0] * 8, radius=100.0))
    return records


def test_the_commented_out_test_2_table_follows_our_averaged_rows_on_the_paper_map():
    # spot checks against the paper's LaTeX source (tab:randcomp), independent of the module
    base_spso = (1015.5, 809.9, 702.3, 556, 525.4, 417, 322, 285)
    assert PAPER_SOURCE_AVERAGED[("base", "spso")] == base_spso
    assert PAPER_SOURCE_AVERAGED[("safer", "ga")][6] == 22613
    assert PAPER_SOURCE_AVERAGED[("shorter", "pso")][0] == 4010
    markdown = render_tables(_averaged_and_fixed_records(), terrain_sha256=CHRISTMAS_HEIGHTS_SHA256)
    averaged = _section(markdown, "averaged").splitlines()
    ours = [100.0 * (k + 1) + 0.5 for k in range(8)]  # the mean of runs 0 and 1
    for (case, algorithm), published in PAPER_SOURCE_AVERAGED.items():
        method = METHOD_NAMES[algorithm]
        cells = [_cells(line) for line in averaged if line.startswith(f"| {case} | 50 | ")]
        (index,) = [k for k, row in enumerate(cells) if row[2] == method]
        # ours, then the source's row, then ours as a percentage of it
        source, ratio = cells[index + 1], cells[index + 2]
        assert source[:6] == [case, "50", f"{method} (paper source, commented out)", "", "", ""]
        assert [float(cell) for cell in source[6:]] == list(published)
        assert ratio[:6] == [case, "50", f"{method} (ours / paper source)", "", "", ""]
        assert ratio[6:] == [
            f"{mean / value:.0%}" for mean, value in zip(ours, published, strict=True)
        ]
    assert "tab:randcomp" in "\n".join(averaged)
    # R = 100 has no such row; Test 1 keeps only the printed table's rows
    assert not any(line.startswith("| base | 100 | SPSO (") for line in averaged)
    fixed = _section(markdown, "fixed_motion")
    assert "paper source" not in fixed and "tab:randcomp" not in fixed
    assert sum("(paper) |" in line for line in fixed.splitlines()) == len(PAPER_FIXED_MOTION)
    # off the paper's map no published numbers are shown
    elsewhere = render_tables(_averaged_and_fixed_records(), terrain_sha256="0" * 64)
    assert "tab:randcomp" not in elsewhere
    assert not any("| SPSO (" in line or "| GA (" in line for line in elsewhere.splitlines())


def test_spso_plus_rows_are_set_beside_the_published_spso_dpp_rows():
    records = [
        _record(
            [900.0 - 10 * k + run for k in range(8)],
            test="radius_sweep",
            radius=radius,
            algorithm="spso_plus",
        )
        for radius in (50.0, 100.0, 200.0)
        for run in range(2)
    ]
    markdown = render_tables(records, terrain_sha256=CHRISTMAS_HEIGHTS_SHA256)
    sweep = _section(markdown, "radius_sweep").splitlines()
    for radius in ("50", "100", "200"):
        cells = [_cells(line) for line in sweep if line.startswith(f"| base | {radius} | ")]
        assert [row[2] for row in cells] == [
            "spso_plus",
            "SPSO (paper)",
            "spso_plus (ours / paper)",
        ]
        published = PAPER_RADIUS_SWEEP[(float(radius), "spso")]
        assert [float(cell) for cell in cells[1][6:]] == list(published)
        ours = [900.0 - 10 * k + 0.5 for k in range(8)]
        assert cells[2][6:] == [f"{m / p:.0%}" for m, p in zip(ours, published, strict=True)]
