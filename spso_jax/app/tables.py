"""``tables.md``: the paper's cost-by-checkpoint tables from run records, its numbers beside."""

from __future__ import annotations

import math
from collections import defaultdict
from itertools import pairwise

import numpy as np

from ..problem.terrain import CHRISTMAS_HEIGHTS_SHA256

METHOD_NAMES = {"spso": "SPSO", "pso": "PSO", "ga": "GA"}
# Optimisers the paper did not run, and the published method whose rows follow theirs.
PUBLISHED_BASELINES = {"spso_plus": "spso"}
# The seed paper's published costs 1..8 (Christmas map, 500 x 200 per plan).
PAPER_FIXED_MOTION = {
    ("base", "spso"): (1058, 1013, 790, 655, 492, 410, 346, 184),
    ("base", "pso"): (3269, 2866, 2626, 2512, 1695, 1273, 1038, 789),
    ("base", "ga"): (4424, 3127, 2650, 1861, 2418, 1478, 933, 819),
    ("safer", "spso"): (946, 783, 708, 753, 455, 362, 281, 271),
    ("safer", "pso"): (4173, 2307, 2440, 2223, 1589, 1221, 1029, 843),
    ("safer", "ga"): (3205, 3504, 3405, 2704, 1793, 1135, 800, 787),
    ("shorter", "spso"): (944, 637, 477, 368, 237, 226, 226, 226),
    ("shorter", "pso"): (4016, 3493, 3247, 2697, 1673, 1375, 1098, 937),
    ("shorter", "ga"): (2837, 3612, 2231, 2574, 1839, 1117, 1038, 908),
}
PAPER_RADIUS_SWEEP = {
    (50.0, "spso"): (1032.0, 849.2, 676.6, 562.4, 507.1, 383.9, 343.0, 246.4),
    (50.0, "pso"): (4226.8, 3764.4, 2803.6, 2041.1, 1687.2, 1232.9, 1123.7, 781.3),
    (50.0, "ga"): (2678.4, 3390.1, 2515.0, 2234.9, 2007.5, 1142.3, 1097.7, 889.7),
    (100.0, "spso"): (967.1, 784.4, 665.3, 567.6, 491.9, 411.3, 348.9, 360.0),
    (100.0, "pso"): (3460.0, 2780.0, 2432.5, 2516.3, 1892.4, 1225.2, 1108.7, 889.8),
    (100.0, "ga"): (4266.3, 3573.5, 2468.6, 2336.3, 1695.6, 1263.6, 892.6, 860.6),
    (200.0, "spso"): (952.0, 752.5, 640.6, 612.5, 652.9, 555.2, 375.7, 308.2),
    (200.0, "pso"): (3490.4, 3070.0, 2120.2, 1790.5, 1482.3, 1382.0, 973.9, 883.8),
    (200.0, "ga"): (2796.2, 4227.8, 2946.8, 1814.4, 1758.3, 1918.2, 1484.6, 803.3),
}
# Test 2 (random motion, R = 50, mean of 10 runs): the paper prints only a figure, but its LaTeX
# source keeps this table commented out (tab:randcomp). The values are the source's as written;
# GA's safer cost 7 reads 22613 there, an order above its neighbours, and is kept so.
PAPER_SOURCE_AVERAGED = {
    ("base", "spso"): (1015.5, 809.9, 702.3, 556, 525.4, 417, 322, 285),
    ("base", "pso"): (4080.7, 3916.3, 2293, 1944, 1712, 1337, 1066, 854),
    ("base", "ga"): (3486.6, 2874.9, 2342, 2372, 1700, 1264, 1234, 871.7),
    ("safer", "spso"): (1019, 888.3, 696.5, 675, 638.5, 569, 546.8, 284),
    ("safer", "pso"): (3379, 3401.7, 2758.6, 2291.5, 1671, 1340.7, 1037, 907),
    ("safer", "ga"): (2782, 3454.8, 2878.4, 2234, 1806, 1447.3, 22613, 951),
    ("shorter", "spso"): (1046, 906, 730, 655, 685, 682, 658, 558),
    ("shorter", "pso"): (4010, 4217, 2917, 2217, 2224, 1449.8, 1003, 938),
    ("shorter", "ga"): (3138, 3660, 2501, 2155, 1184, 1194, 1096, 804),
}


def paper_costs(test: str, case: str, radius, algorithm: str):
    """The paper's published costs 1..8 for this row, or None where it publishes none."""
    if test == "fixed_motion" and radius == 50.0:
        return PAPER_FIXED_MOTION.get((case, algorithm))
    if test == "radius_sweep" and case == "base":
        return PAPER_RADIUS_SWEEP.get((radius, algorithm))
    return None


# Row labels: the paper's printed tables, and the table its source keeps commented out.
PAPER_LABELS = ("paper", "ours / paper")
PAPER_SOURCE_LABELS = ("paper source, commented out", "ours / paper source")


def paper_source_costs(test: str, case: str, radius, algorithm: str):
    """Costs 1..8 of the table the paper's source keeps commented out for this row, or None.

    Only Test 2 (``averaged``) at R = 50 has one (:data:`PAPER_SOURCE_AVERAGED`); kept apart
    from :func:`paper_costs`, which gives only what the paper prints.
    """
    if test == "averaged" and radius == 50.0:
        return PAPER_SOURCE_AVERAGED.get((case, algorithm))
    return None


def summarize_costs(costs: np.ndarray) -> list[tuple[float, float, int]]:
    """(mean, standard deviation, infeasible count) per checkpoint over runs, finite runs only.

    Args:
      costs: (runs, C), +inf for infeasible plans.

    Returns:
      C triples; the mean is +inf where no run is finite, the deviation 0 for a single finite run.
    """
    columns = []
    for column in np.asarray(costs, float).T:
        finite = column[np.isfinite(column)]
        mean = float(finite.mean()) if finite.size else math.inf
        std = float(finite.std(ddof=1)) if finite.size > 1 else 0.0
        columns.append((mean, std, int(column.size - finite.size)))
    return columns


def cost_cell(mean: float, std: float, runs: int, infeasible: int) -> str:
    """A table cell of ``runs`` costs: the mean ± standard error of the finite ones (from their
    ``mean`` and standard deviation ``std``), and how many (``infeasible``) were infinite."""
    if not math.isfinite(mean):
        return "inf"
    finite = runs - infeasible
    text = f"{mean:.1f}" if finite <= 1 else f"{mean:.1f} ± {std / math.sqrt(finite):.1f}"
    return text + (f" ({infeasible} inf)" if infeasible else "")


def _published_rows(
    prefix: str, methods: tuple[str, str], labels: tuple[str, str], means: list[float], published
) -> list[str]:
    """Two table rows: the paper's costs ("METHOD (LABEL)") and ours as a percentage of them.

    Args:
      prefix: the row's case and radius cells, "| case | R |".
      methods: the published method's name and ours (the same, but for
        :data:`PUBLISHED_BASELINES`).
      labels: the paper's row's label and the percentage row's label.
      means: our mean cost per checkpoint (+inf where no run is finite).
      published: the paper's costs 1..8.
    """
    # published has 8 values, ours the scenario's checkpoint count: zip compares what both have.
    ratios = [mean / value for mean, value in zip(means, published, strict=False)]
    return [
        f"{prefix} {methods[0]} ({labels[0]}) | | | | "
        + " | ".join(f"{value:g}" for value in published)
        + " |",
        f"{prefix} {methods[1]} ({labels[1]}) | | | | "
        + " | ".join(f"{ratio:.0%}" if math.isfinite(ratio) else "inf" for ratio in ratios)
        + " |",
    ]


def _order(value, order):
    return (order.index(value), "") if value in order else (len(order), str(value))


def render_tables(records: list[dict], *, terrain_sha256: str | None, header: str = "") -> str:
    """The markdown tables of every test in ``records``: one row per case, radius and method.

    Each cell is the mean ± standard error over runs of cost k (k = 1..C). On the paper's
    Christmas map the paper's published rows follow ours, marked "(paper)", and in the
    ``averaged`` test the rows of the table its source keeps commented out, marked "(paper
    source, commented out)"; each is followed by ours as a percentage of it. An optimiser the
    paper did not run is set beside the method it is measured against
    (:data:`PUBLISHED_BASELINES`: spso_plus beside SPSO-DPP).

    Args:
      records: run records (see :mod:`spso_jax.app.results_file`), from one or several jobs.
      terrain_sha256: sha256 of the heights the records were computed on.
      header: a paragraph placed under the title.
    """
    on_paper_map = terrain_sha256 == CHRISTMAS_HEIGHTS_SHA256
    groups = defaultdict(list)
    for record in records:
        groups[record.get("test", "runs")].append(record)
    lines = ["# spso_jax results", ""]
    if header:
        lines += [header, ""]
    for test in sorted(
        groups,
        key=lambda name: _order(
            name, ["fixed_motion", "averaged", "radius_sweep", "dynamic", "plan"]
        ),
    ):
        rows = defaultdict(list)
        for record in groups[test]:
            rows[(record["case"], record["motion_radius"], record["algorithm"])].append(record)
        width = max(len(record["checkpoint_costs"]) for record in groups[test])
        lines += [
            f"## {test}",
            "",
            "Cost k: the cost of the plan made at way-point k, from there to the goal; mean ± "
            "standard error over the runs, infeasible runs (inf) left out of the mean. On the "
            "paper's map the published row follows ours (for spso_plus: SPSO-DPP's), then ours "
            "as a percentage of it.",
            "",
        ]
        if on_paper_map and any(
            paper_source_costs(test, case, radius, _baseline(algorithm)) is not None
            for case, radius, algorithm in rows
        ):
            lines += [
                "The paper prints Test 2 only as a figure. Its LaTeX source keeps the table "
                "commented out (tab:randcomp, mean of 10 runs at R = 50): its rows follow ours, "
                f"marked ({PAPER_SOURCE_LABELS[0]}), then ours as a percentage of them "
                f"({PAPER_SOURCE_LABELS[1]}). The values are the source's as written (GA's safer "
                "cost 7 reads 22613).",
                "",
            ]
        lines += [
            "| case | R | method | runs | feasible | min clearance | "
            + " | ".join(str(k) for k in range(1, width + 1))
            + " |",
            "|---|---|---|---|---|---|" + "---|" * width,
        ]
        order = sorted(
            rows,
            key=lambda row: (
                _order(row[0], ["base", "safer", "shorter", "safest", "reference"]),
                -1 if row[1] is None else row[1],
                _order(row[2], list(METHOD_NAMES)),
            ),
        )
        for case, radius, algorithm in order:
            runs = rows[(case, radius, algorithm)]
            costs = np.asarray([record["checkpoint_costs"] for record in runs], float)
            summaries = summarize_costs(costs)
            cells = [cost_cell(mean, std, len(runs), bad) for mean, std, bad in summaries]
            feasible = sum(record["feasible"] for record in runs)
            clearance = min(record["min_clearance"] for record in runs)
            radius_text = "-" if radius is None else f"{radius:g}"
            method = METHOD_NAMES.get(algorithm, algorithm)
            lines.append(
                f"| {case} | {radius_text} | {method} | {len(runs)} | {feasible}/{len(runs)} | "
                f"{clearance:.1f} | " + " | ".join(cells) + " |"
            )
            if not on_paper_map:
                continue
            means = [mean for mean, _, _ in summarize_costs(costs)]
            prefix = f"| {case} | {radius_text} |"
            baseline = _baseline(algorithm)
            methods = (METHOD_NAMES.get(baseline, baseline), method)
            published = paper_costs(test, case, radius, baseline)
            if published is not None:
                lines += _published_rows(prefix, methods, PAPER_LABELS, means, published)
            source = paper_source_costs(test, case, radius, baseline)
            if source is not None:
                lines += _published_rows(prefix, methods, PAPER_SOURCE_LABELS, means, source)
        lines.append("")
    return "\n".join(lines + claims_table(records) + flown_table(records) + steps_table(records))


def _baseline(algorithm: str) -> str:
    """The published method whose rows follow ``algorithm``'s: its own, or its baseline's."""
    return PUBLISHED_BASELINES.get(algorithm, algorithm)


def _mean(values) -> float:
    """Mean of the finite values, +inf if there are none."""
    finite = [value for value in values if math.isfinite(value)]
    return float(np.mean(finite)) if finite else math.inf


def flown_table(records: list[dict]) -> list[str]:
    """Markdown lines comparing the flown paths of every dynamic test (none without flights).

    One row per test, case, radius and method: flights with a collision, the collision rate
    (flown segments inside a threat's collision zone while they were flown, over all flown
    segments), the mean of each flight's minimum clearance, the mean flown length and the mean
    flown cost (each segment's threat cost against the threats of its flight) over the flights
    without a collision.
    """
    rows = _dynamic_groups(records)
    if not rows:
        return []
    lines = [
        "## Flown paths",
        "",
        "Collision rate: flown segments inside a threat's collision zone (R + D) while they were "
        "flown. Clearance: each flight's smallest horizontal distance to a collision zone, "
        "averaged. Flown cost: the flown path's cost, each segment against the threats of its "
        "flight, over the flights without a collision.",
        "",
        "| test | case | R | motion | planner | method | flights | collided | collision rate "
        "| mean min clearance | mean flown length | mean flown cost |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (test, case, radius, algorithm), runs in rows.items():
        segments = sum(len(record["waypoints"]) - 1 for record in runs)
        collisions = sum(record["collisions"] for record in runs)
        collided = sum(record["collided"] for record in runs)
        clearance = _mean(record["min_clearance"] for record in runs)
        length = _mean(record["flown_length"] for record in runs)
        cost = _mean(record["flown_cost"] for record in runs if not record["collided"])
        lines.append(
            f"| {test} | {case} | {radius:g} | {runs[0]['motion_model']} | {runs[0]['planner']} | "
            f"{METHOD_NAMES.get(algorithm, algorithm)} | {len(runs)} | {collided} | "
            f"{collisions / segments:.1%} | {clearance:.1f} | {length:.1f} | {cost:.1f} |"
        )
    return lines + [""]


# A flown step shorter than this (grid units, 3-D with z above ground) counts as hovering.
HOVER_LENGTH = 1.0


def _dynamic_groups(records: list[dict]) -> dict:
    """(test, case, radius, algorithm) -> the dynamic flights' records, in first-seen order."""
    rows = defaultdict(list)
    for record in records:
        if record.get("planner") is not None:
            rows[
                (
                    record.get("test", "runs"),
                    record["case"],
                    record["motion_radius"],
                    record["algorithm"],
                )
            ].append(record)
    return rows


def claims_table(records: list[dict]) -> list[str]:
    """Markdown lines checking the paper's claims on our runs (none without SPSO flights).

    For each test, case and radius flown by SPSO: at how many checkpoints SPSO's mean cost is
    below PSO's and below GA's (where those ran), and whether SPSO's mean cost never rises from
    one checkpoint to the next (the checkpoints where it does are listed).
    """
    groups = _dynamic_groups(records)
    means = {
        key: [
            mean
            for mean, _, _ in summarize_costs(
                np.asarray([r["checkpoint_costs"] for r in runs], float)
            )
        ]
        for key, runs in groups.items()
    }
    lines = []
    for (test, case, radius, algorithm), spso in means.items():
        if algorithm != "spso":
            continue
        below = []
        for rival in ("pso", "ga"):
            other = means.get((test, case, radius, rival))
            if other is not None:
                # the same scenario gives both the same checkpoints; records merged from jobs
                # of different scenarios compare the checkpoints both have.
                count = sum(ours < theirs for ours, theirs in zip(spso, other, strict=False))
                below.append(f"{count}/{len(spso)}")
            else:
                below.append("-")
        rises = [str(k + 2) for k, (a, b) in enumerate(pairwise(spso)) if b > a]
        lines.append(
            f"| {test} | {case} | {radius:g} | {below[0]} | {below[1]} | "
            f"{'yes' if not rises else 'no: rises at ' + ', '.join(rises)} |"
        )
    if not lines:
        return []
    return [
        "## The paper's claims on these runs",
        "",
        "Checkpoints where SPSO's mean cost is below PSO's and GA's, and whether SPSO's mean cost "
        "never rises from one checkpoint to the next.",
        "",
        "| test | case | R | SPSO < PSO | SPSO < GA | SPSO non-increasing |",
        "|---|---|---|---|---|---|",
        *lines,
        "",
    ]


def steps_table(records: list[dict]) -> list[str]:
    """Markdown lines on the flown steps and the planners' fallbacks (none without flights).

    One row per test, case, radius and method: the mean number of hovering steps a flight
    (planned steps shorter than :data:`HOVER_LENGTH`, the final segment excluded), the mean and
    the longest final segment (flown to the goal without a plan), and how many plans needed a
    fresh search with a wider window ("wide", "full") or found no finite plan and held position.
    """
    from ..flight.dynamic import FALLBACKS

    groups = _dynamic_groups(records)
    if not groups:
        return []
    lines = [
        "## Flown steps and fallbacks",
        "",
        f"Hovering: planned steps shorter than {HOVER_LENGTH:g} grid unit, per flight (the final "
        "segment excluded). Final segment: the one flown to the goal without a plan. Fallbacks: "
        "plans that needed a fresh search (SPSO: azimuth window +-90 degrees, then +-180) or, with "
        "no finite plan, held position for one segment.",
        "",
        "| test | case | R | method | flights | hovering steps | mean final segment "
        "| longest final segment | "
        + " | ".join(f"{name} fallbacks" for name in FALLBACKS[1:])
        + " |",
        "|---|---|---|---|---|---|---|---|" + "---|" * (len(FALLBACKS) - 1),
    ]
    for (test, case, radius, algorithm), runs in groups.items():
        steps = [np.asarray(record["step_lengths"], float) for record in runs]
        hovering = np.mean([np.sum(step[:-1] < HOVER_LENGTH) for step in steps])
        final = [step[-1] for step in steps]
        counts = [
            sum(code == index for record in runs for code in record["fallbacks"])
            for index in range(1, len(FALLBACKS))
        ]
        lines.append(
            f"| {test} | {case} | {radius:g} | {METHOD_NAMES.get(algorithm, algorithm)} | "
            f"{len(runs)} | {hovering:.2f} | {np.mean(final):.1f} | {np.max(final):.1f} | "
            + " | ".join(str(count) for count in counts)
            + " |"
        )
    return lines + [""]
