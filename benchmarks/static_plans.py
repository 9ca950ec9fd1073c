"""Static SPSO plans on the paper's map: a 10-seed table, and the global-best update compared.

The 10-seed table gives both weight cases' costs and terms; the update comparison plans over many
seeds with each ``update_groups``.

Run: python benchmarks/static_plans.py [--terrain PATH] [--seeds 100] [--groups 1 50 500]
     [--update-only] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import numpy as np

from spso_jax import open_terrain, paper_scenario, spso

SETTINGS = dict(n_nodes=10, population=500, iterations=200)


def plans(scenario, keys, **settings):
    """Best costs and terms of one vmapped call over ``keys``, and its wall time (compile apart)."""
    run = jax.jit(jax.vmap(lambda k: spso(k, scenario, **SETTINGS, **settings)))
    compiled = run.lower(keys).compile()
    started = time.perf_counter()
    result = jax.block_until_ready(compiled(keys))
    return (
        np.asarray(result.best_cost),
        np.asarray(result.best_terms),
        time.perf_counter() - started,
    )


def main() -> None:
    """Prints the 10-seed table (unless ``--update-only``) and the update comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--terrain",
        default="christmas",
        help="christmas (the packaged paper map), synthetic or a GeoTIFF path",
    )
    parser.add_argument("--seeds", type=int, default=100, help="seeds of the update comparison")
    parser.add_argument(
        "--groups",
        type=int,
        nargs="+",
        default=[1, 50, 500],
        help="update_groups values of the update comparison (divisors of 500)",
    )
    parser.add_argument("--update-only", action="store_true", help="skip the 10-seed table")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    terrain = open_terrain(args.terrain)
    report = {}
    if not args.update_only:
        ten_seed_table(terrain, report)
    update_comparison(terrain, args.seeds, args.groups, report)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))


def ten_seed_table(terrain, report: dict) -> None:
    """The 10-seed table of both weight cases, printed and added to ``report``."""
    print(
        "10 seeds (jax.random.split(jax.random.key(0), 10)), 10 free nodes, 500 x 200, "
        "one vmapped call\n"
    )
    print(
        "| weights | mean F | std | best | worst | mean J1 | mean J2 | mean J3 | mean J4 | wall s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    keys = jax.random.split(jax.random.key(0), 10)
    for case in ("reference", "base"):
        costs, terms, wall = plans(paper_scenario(terrain, case), keys)
        report[case] = dict(costs=costs.tolist(), terms=terms.tolist(), wall_s=wall)
        means = terms.mean(axis=0)
        print(
            f"| {case} | {costs.mean():.1f} | {costs.std():.1f} | {costs.min():.1f} | "
            f"{costs.max():.1f} | " + " | ".join(f"{m:.2f}" for m in means) + f" | {wall:.2f} |"
        )


def update_comparison(terrain, seeds: int, groups_to_compare, report: dict) -> None:
    """Plan quality of each ``update_groups`` over ``seeds`` seeds (key 99).

    Printed, and added to ``report``.
    """
    labels = {
        1: "1 (synchronous)",
        10: "10 (the default for 500: groups of 50)",
        500: "500 (reference, particle by particle)",
    }
    print(f"\nGlobal-best update, reference weights, {seeds} seeds (key 99) in groups of 10\n")
    print(
        "| update_groups | mean F | median F | share > 4800 | groups of 10 with mean <= 4800 "
        "| wall s |"
    )
    print("|---|---|---|---|---|---|")
    keys = jax.random.split(jax.random.key(99), seeds)
    scenario = paper_scenario(terrain, "reference")
    for groups in groups_to_compare:
        costs, _, wall = plans(scenario, keys, update_groups=groups)
        of_ten = costs[: seeds // 10 * 10].reshape(-1, 10).mean(axis=1)
        report[f"update_groups={groups}"] = costs.tolist()
        print(
            f"| {labels.get(groups, groups)} | {costs.mean():.1f} | {np.median(costs):.1f} | "
            f"{(costs > 4800).mean():.2f} | {(of_ten <= 4800).sum()} of {of_ten.size} | "
            f"{wall:.2f} |"
        )


if __name__ == "__main__":
    main()
