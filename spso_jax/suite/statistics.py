"""Leaderboard statistics: cost arrays, summaries, ranks, Friedman, Holm, Wilcoxon, Mann-Whitney."""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

ALPHA = 0.05
BEATS_TOLERANCE = 1e-9  # relative margin by which a run must undercut a best-known cost


def record_cost(record: dict) -> float:
    """A run's cost: ``best_cost`` (static track) or ``flown_cost`` (``track == "dynamic"``); +inf
    when the run did not succeed or the cost is missing or not finite (never NaN)."""
    cost = record.get("flown_cost" if record.get("track") == "dynamic" else "best_cost")
    if not record.get("success", True) or cost is None or not math.isfinite(float(cost)):
        return math.inf
    return float(cost)


def problem_key(record: dict) -> str:
    """The instance name (static track) or ``"{instance} R={motion_radius:g}"`` (dynamic)."""
    if record["track"] == "dynamic":
        return f"{record['instance']} R={float(record['motion_radius']):g}"
    return str(record["instance"])


def problems(records: list[dict], track: str) -> list[str]:
    """The problem keys of ``track`` ("static" or "dynamic") in first-appearance order."""
    return list(dict.fromkeys(problem_key(r) for r in records if r["track"] == track))


def cost_matrix(records: list[dict], track: str) -> tuple[list[str], list[str], np.ndarray]:
    """The runs of one track as a cost array.

    Returns:
      (problems, algorithms, costs): problem keys and algorithm names in first-appearance order,
      and costs (problems, algorithms, seeds), seeds in sorted order over the track's seeds. A
      (problem, algorithm, seed) with no record counts as failed (+inf).

    Raises:
      ValueError: two records of the same (problem, algorithm, seed).
    """
    chosen = [r for r in records if r["track"] == track]
    keys = problems(records, track)
    algorithms = list(dict.fromkeys(str(r["algorithm"]) for r in chosen))
    seeds = sorted({int(r["seed"]) for r in chosen})
    costs = np.full((len(keys), len(algorithms), len(seeds)), np.inf)
    seen = set()
    for r in chosen:
        index = (keys.index(problem_key(r)), algorithms.index(str(r["algorithm"])))
        index += (seeds.index(int(r["seed"])),)
        if index in seen:
            raise ValueError(
                f"two {track} records of {problem_key(r)}, {r['algorithm']}, seed {r['seed']}"
            )
        seen.add(index)
        costs[index] = record_cost(r)
    return keys, algorithms, costs


def instance_summary(costs: np.ndarray) -> dict[str, np.ndarray]:
    """Per problem and algorithm statistics of costs (problems, algorithms, seeds).

    Returns:
      A dict of (problems, algorithms) arrays: ``mean`` and ``se`` (standard error of the mean,
      ddof 1) over the successful (finite) seeds, +inf when no seed succeeded (``se`` also when
      only one did); ``median`` over all seeds (+inf counts as the worst); ``best`` (min, +inf
      if none succeeded); ``success_rate`` in [0, 1]; ``successes`` (int counts). No NaN.
    """
    finite = np.isfinite(costs)
    successes = finite.sum(axis=-1)
    zeroed = np.where(finite, costs, 0.0)
    mean = np.divide(
        zeroed.sum(-1), successes, out=np.full(successes.shape, np.inf), where=successes > 0
    )
    squares = np.where(finite, (zeroed - np.where(successes > 0, mean, 0.0)[..., None]) ** 2, 0.0)
    variance = np.divide(
        squares.sum(-1), successes - 1, out=np.full(successes.shape, np.inf), where=successes > 1
    )
    se = np.where(successes > 1, np.sqrt(variance / np.maximum(successes, 1)), np.inf)
    return {
        "mean": mean,
        "median": np.median(costs, axis=-1) if costs.shape[-1] else np.full(mean.shape, np.inf),
        "best": costs.min(axis=-1, initial=np.inf),
        "se": se,
        "success_rate": successes / max(costs.shape[-1], 1),
        "successes": successes,
    }


def mean_ranks(scores: np.ndarray) -> np.ndarray:
    """Mean over problems of each algorithm's rank (1 = lowest cost, ties averaged).

    Args:
      scores: (problems, algorithms) a score per problem, usually the median cost over seeds;
        +inf allowed (ranks last, tied with other +inf).

    Returns:
      (algorithms,) mean ranks in [1, algorithms]; all (algorithms + 1) / 2 without problems.
    """
    if not len(scores):
        return np.full(np.shape(scores)[1], (np.shape(scores)[1] + 1) / 2)
    return stats.rankdata(scores, axis=1).mean(axis=0)


def friedman(scores: np.ndarray) -> tuple[float, float] | None:
    """Friedman's test that all algorithms rank alike over problems.

    Args:
      scores: (problems, algorithms), as for :func:`mean_ranks`.

    Returns:
      (chi-square statistic, p-value); (0.0, 1.0) when every problem ties all algorithms; None
      with fewer than 3 algorithms or 2 problems.
    """
    count, width = scores.shape
    if width < 3 or count < 2:
        return None
    if all(np.all(row == row[0]) for row in scores):
        return 0.0, 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = stats.friedmanchisquare(*scores.T)
    statistic, p_value = float(result.statistic), float(result.pvalue)
    return (statistic, p_value) if math.isfinite(p_value) else (0.0, 1.0)


def holm(p_values) -> np.ndarray:
    """Holm's step-down adjusted p-values: the k-th smallest of m is multiplied by m - k + 1, made
    non-decreasing in that order and capped at 1. (m,) -> (m,), in the input's order."""
    p = np.asarray(p_values, dtype=float)
    order = np.argsort(p, kind="stable")
    scaled = p[order] * (len(p) - np.arange(len(p)))
    adjusted = np.empty_like(p)
    adjusted[order] = np.minimum(np.maximum.accumulate(scaled), 1.0)
    return adjusted


def posthoc_against_best(scores: np.ndarray, algorithms: list[str], *, alpha: float = ALPHA):
    """Each algorithm against the best-ranked one (the control), Wilcoxon signed-rank over problems.

    The paired differences are of per-problem ranks (:func:`mean_ranks`' ranks), not of raw
    costs: ranks keep each problem's order, are finite where costs are +inf, and put problems of
    different cost scales on one scale. Zero differences are split (``zero_method="zsplit"``);
    the p-value is scipy's default (exact or, with ties, an exact permutation test for few
    problems; the normal approximation for many). Tied mean ranks: the first column is the control.

    Args:
      scores: (problems, algorithms), as for :func:`mean_ranks`.
      algorithms: the names of the columns.

    Returns:
      One dict per non-control algorithm: ``algorithm``, ``control``, ``p_value``, ``p_holm``
      (Holm-adjusted over the comparisons) and ``significant`` (p_holm < alpha). p = 1 with fewer
      than 2 problems or when every difference is 0.
    """
    if not algorithms or len(algorithms) < 2:
        return []
    ranks = stats.rankdata(scores, axis=1)
    control = int(np.argmin(mean_ranks(scores)))
    others = [j for j in range(len(algorithms)) if j != control]
    p_values = []
    for j in others:
        differences = ranks[:, j] - ranks[:, control]
        p = 1.0
        if len(differences) >= 2 and np.any(differences != 0):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                p = float(stats.wilcoxon(differences, zero_method="zsplit").pvalue)
        p_values.append(p if math.isfinite(p) else 1.0)
    adjusted = holm(p_values)
    return [
        {
            "algorithm": algorithms[j],
            "control": algorithms[control],
            "p_value": p,
            "p_holm": float(q),
            "significant": bool(q < alpha),
        }
        for j, p, q in zip(others, p_values, adjusted, strict=True)
    ]


def best_costs(costs: np.ndarray, problems: list[str], best_known: dict[str, float]) -> np.ndarray:
    """(problems,) the lower of each problem's best-known cost and its best run in costs
    (problems, algorithms, seeds); +inf where neither exists."""
    seen = costs.min(axis=(1, 2), initial=np.inf)
    known = np.array([float(best_known.get(p, np.inf)) for p in problems])
    return np.minimum(seen, np.where(np.isfinite(known), known, np.inf))


def relative_errors(costs: np.ndarray, problems: list[str], best_known: dict[str, float]) -> dict:
    """Relative errors (cost - best) / |best| to each problem's best cost (:func:`best_costs`).

    Args:
      costs: (problems, algorithms, seeds).
      problems: the problem keys of the rows (best_known is keyed by them).
      best_known: problem key -> the shipped best-known cost.

    Returns:
      A dict: ``mean`` (algorithms,) the mean over problems and feasible seeds, +inf for an
      algorithm with no feasible run; ``infeasible`` (algorithms,) the count of +inf runs
      (excluded from the mean); ``best`` (problems,) the best cost used.
    """
    best = best_costs(costs, problems, best_known)
    solved = np.isfinite(best)
    reference = np.where(solved, best, 0.0)[:, None, None]
    scale = np.maximum(np.abs(reference), 1e-12)
    feasible = np.isfinite(costs) & solved[:, None, None]
    errors = np.where(feasible, (np.where(feasible, costs, 0.0) - reference) / scale, 0.0)
    counts = feasible.sum(axis=(0, 2))
    mean = np.divide(
        errors.sum(axis=(0, 2)), counts, out=np.full(counts.shape, np.inf), where=counts > 0
    )
    return {"mean": mean, "infeasible": (~np.isfinite(costs)).sum(axis=(0, 2)), "best": best}


def wins_ties_losses(
    costs: np.ndarray, algorithms: list[str], reference: str = "spso", *, alpha: float = ALPHA
) -> dict[str, tuple[int, int, int]]:
    """Each algorithm's (wins, ties, losses) over problems against ``reference``.

    Per problem, a two-sided Mann-Whitney U test of the algorithm's seeds against the
    reference's: a win if p < alpha and the algorithm's median cost is lower, a loss if p < alpha
    and it is higher, else a tie (identical samples tie). +inf costs rank as the worst.

    Args:
      costs: (problems, algorithms, seeds).
      algorithms: the names of the columns.

    Returns:
      algorithm -> (wins, ties, losses) for every algorithm but the reference; {} when the
      reference is absent.
    """
    if reference not in algorithms:
        return {}
    ref = algorithms.index(reference)
    tally = {}
    for j, name in enumerate(algorithms):
        if j == ref:
            continue
        counts = [0, 0, 0]  # wins, ties, losses
        for ours, theirs in zip(costs[:, j], costs[:, ref], strict=True):
            p = 1.0
            if np.unique(np.concatenate([ours, theirs])).size > 1:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    p = float(stats.mannwhitneyu(ours, theirs, alternative="two-sided").pvalue)
            lower, higher = np.median(ours) < np.median(theirs), np.median(ours) > np.median(theirs)
            significant = math.isfinite(p) and p < alpha
            counts[1 + significant * (int(higher) - int(lower))] += 1
        tally[name] = tuple(counts)
    return tally


def beats_best_known(
    costs: np.ndarray, problems: list[str], algorithms: list[str], best_known: dict[str, float]
) -> list[tuple[str, str, float, float]]:
    """(problem, algorithm, cost, best_known) where the algorithm's best run on the problem is
    below the problem's best-known cost by more than :data:`BEATS_TOLERANCE` relative; one entry
    per (problem, algorithm), problems and algorithms in the input order."""
    found = []
    for i, problem in enumerate(problems):
        known = best_known.get(problem)
        if known is None or not math.isfinite(float(known)):
            continue
        for j, name in enumerate(algorithms):
            cost = float(costs[i, j].min(initial=np.inf))
            if cost < float(known) - BEATS_TOLERANCE * abs(float(known)):
                found.append((problem, name, cost, float(known)))
    return found
