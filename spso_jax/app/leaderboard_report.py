"""The leaderboard as markdown: per track an overall table, tests, per-instance tables; figures."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..files import write_atomic
from ..suite import statistics

TRACKS = ("static", "dynamic")
REFERENCE = "spso"  # wins / ties / losses are counted against this algorithm


def _number(value, spec: str = "{:.2f}") -> str:
    """``value`` formatted by ``spec``; "—" for None or NaN, "inf" / "-inf" for infinities."""
    if value is None or (isinstance(value, float | np.floating) and math.isnan(value)):
        return "—"
    if math.isinf(float(value)):
        return "inf" if value > 0 else "-inf"
    return spec.format(value)


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A markdown table, first column left-aligned and the others right-aligned."""
    rule = ["---"] + ["---:"] * (len(headers) - 1)
    return [f"| {' | '.join(cells)} |" for cells in (headers, rule, *rows)] + [""]


def _median_of(records: list[dict], algorithm: str, key: str) -> float | None:
    """The median of ``key`` over an algorithm's records that have it, None if none do."""
    values = [
        float(r[key]) for r in records if r["algorithm"] == algorithm and r.get(key) is not None
    ]
    return float(np.median(values)) if values else None


def _rate(records: list[dict], algorithm: str) -> str:
    """An algorithm's evaluations over its runs' wall time, e.g. ``1.23M``."""
    mine = [r for r in records if r["algorithm"] == algorithm]
    wall = sum(float(r["wall_s"]) for r in mine)
    return f"{sum(int(r['evaluations']) for r in mine) / wall / 1e6:.2f}M" if wall > 0 else "—"


def _overall(records, algorithms, costs, problem_keys, best_known) -> list[str]:
    """The overall table, algorithms in order of mean rank (best first)."""
    summary = statistics.instance_summary(costs)
    ranks = statistics.mean_ranks(summary["median"])
    errors = statistics.relative_errors(costs, problem_keys, best_known)
    duels = statistics.wins_ties_losses(costs, algorithms, REFERENCE)
    success = np.isfinite(costs).mean(axis=(0, 2)) if costs.size else np.zeros(len(algorithms))
    headers = ["algorithm", "mean rank", "mean rel. error", "success", "runs infeasible"]
    headers += [f"W/T/L vs {REFERENCE}"] if duels else []
    headers += ["evaluations / run (median)", "wall s / run (median)", "evaluations / s"]
    rows = []
    for j in np.argsort(ranks, kind="stable"):
        name = algorithms[j]
        row = [name, f"{ranks[j]:.2f}", _number(errors["mean"][j], "{:.2%}")]
        row += [f"{success[j]:.0%}", str(int(errors["infeasible"][j]))]
        row += ["/".join(map(str, duels[name])) if name in duels else "—"] if duels else []
        row += [_number(_median_of(records, name, "evaluations"), "{:.0f}")]
        row += [_number(_median_of(records, name, "wall_s"), "{:.3g}")]
        row += [_rate(records, name)]
        rows.append(row)
    legend = (
        "Rank: of the median cost over seeds, per problem. Relative error: (cost - best) / |best| "
        "over the feasible runs, best being the lower of the best-known cost and the best run."
    )
    if duels:
        legend += " W/T/L: a two-sided Mann-Whitney U test over seeds per problem at 0.05."
    legend += (
        " Evaluations / s: the runs' evaluations over their wall time (on the dynamic track, "
        "spso's row is SPSO-DPP's rate)."
    )
    return _table(headers, rows) + [legend, ""]


def _tests(scores: np.ndarray, algorithms: list[str]) -> list[str]:
    """The Friedman line and the post-hoc table against the best-ranked algorithm."""
    count, width = scores.shape
    result = statistics.friedman(scores)
    if result is None:
        lines = [
            f"Friedman test: not run ({width} algorithms, {count} problems; it needs at "
            "least 3 algorithms and 2 problems).",
            "",
        ]
    else:
        lines = [
            f"Friedman test over {count} problems and {width} algorithms (median costs): "
            f"chi-square = {result[0]:.3f}, p = {result[1]:.3g}.",
            "",
        ]
    comparisons = statistics.posthoc_against_best(scores, algorithms)
    if not comparisons:
        return lines
    lines += [
        f"Post-hoc: each algorithm against {comparisons[0]['control']} (best mean rank), "
        "Wilcoxon signed-rank test on per-problem ranks, Holm-adjusted:",
        "",
    ]
    rows = [
        [
            c["algorithm"],
            f"{c['p_value']:.3g}",
            f"{c['p_holm']:.3g}",
            "yes" if c["significant"] else "no",
        ]
        for c in comparisons
    ]
    return lines + _table(["algorithm", "p", "p (Holm)", "significant (0.05)"], rows)


def _per_instance(algorithms, costs, problem_keys, best_known) -> list[str]:
    """One table per problem: mean, median, best, standard error and success of each algorithm
    (the standard error is "—" below two successful seeds)."""
    summary = statistics.instance_summary(costs)
    lines = []
    for i, problem in enumerate(problem_keys):
        known = best_known.get(problem)
        lines += [f"#### {problem}", "", f"Best known: {_number(known)}.", ""]
        rows = [
            [name]
            + [_number(summary[key][i, j]) for key in ("mean", "median", "best")]
            + [_number(summary["se"][i, j] if summary["successes"][i, j] > 1 else None)]
            + [f"{summary['success_rate'][i, j]:.0%}"]
            for j, name in enumerate(algorithms)
        ]
        lines += _table(["algorithm", "mean", "median", "best", "SE", "success"], rows)
    return lines


def leaderboard_markdown(
    records: list[dict],
    *,
    best_known: Mapping[str, float],
    figures: Mapping[str, str] | None = None,
    failures: Mapping[str, str] | None = None,
    title: str = "Leaderboard",
    notes: Sequence[str] = (),
) -> str:
    """The leaderboard document.

    Args:
      records: one dict per run (see :func:`spso_jax.suite.statistics.cost_matrix`).
      best_known: problem key (instance, or "instance R=r" on the dynamic track) -> cost.
      figures: label -> relative path of a PNG, embedded in this order.
      failures: algorithm -> a one-line error, for algorithms that could not run.
      title: the document's heading.
      notes: lines put as a bullet list under the heading.

    Returns:
      Markdown: per track present (static, then dynamic) the overall table (rows by mean rank),
      the Friedman test, the post-hoc table and per-instance tables; the runs beating a
      best-known cost; the failures; the figures.
    """
    lines = [f"# {title}", ""]
    lines += [f"- {note}" for note in notes] + ([""] if notes else [])
    beaten = []
    for track in TRACKS:
        problem_keys, algorithms, costs = statistics.cost_matrix(records, track)
        if not problem_keys:
            continue
        chosen = [r for r in records if r["track"] == track]
        scores = statistics.instance_summary(costs)["median"]
        lines += [f"## {track.capitalize()} track", "", "### Overall", ""]
        lines += _overall(chosen, algorithms, costs, problem_keys, best_known)
        lines += _tests(scores, algorithms)
        lines += ["### Per instance", ""]
        lines += _per_instance(algorithms, costs, problem_keys, best_known)
        found = statistics.beats_best_known(costs, problem_keys, algorithms, best_known)
        beaten += [(track, *entry) for entry in found]
    lines += ["## Below the best-known costs", ""]
    lines += [
        f"- {problem} ({track}): {name} {cost:.4f} < {known:.4f}"
        for track, problem, name, cost, known in beaten
    ] or ["No run beat a best-known cost."]
    lines += [""]
    if failures:
        lines += ["## Failed", ""]
        first_lines = {
            name: (str(m).strip().splitlines() or [""])[0] for name, m in failures.items()
        }
        lines += [f"- {name}: {message}" for name, message in first_lines.items()] + [""]
    if figures:
        lines += ["## Figures", ""]
        lines += [line for label, path in figures.items() for line in (f"![{label}]({path})", "")]
    return "\n".join(lines).rstrip("\n") + "\n"


def write_leaderboard(path: str | os.PathLike, markdown: str) -> Path:
    """Writes the markdown to ``path`` atomically (UTF-8); returns the path written."""
    return write_atomic(path, markdown)
