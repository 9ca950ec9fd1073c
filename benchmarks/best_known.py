"""Writes spso_jax/data/best_known.json: each suite instance's best static cost from long runs.

    python benchmarks/best_known.py [--population 500] [--iterations 400] [--seeds 4]
        [--entrants spso,evosax.CMA_ES] [--suite default]

The entrants (default SPSO) plan every instance of the suite at the given budget, by default
twice the paper's per plan; an instance's best-known cost is the lowest of their runs and of the
file's earlier value, so rerunning never raises one. The file lists every run that made it.
"""

import argparse
import json
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from spso_jax.app.cli import use_every_core

FILE = Path(__file__).resolve().parents[1] / "spso_jax" / "data" / "best_known.json"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=500)
    parser.add_argument("--iterations", type=int, default=400)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--entrants", default="spso")
    parser.add_argument("--suite", default="default")
    arguments = parser.parse_args()
    use_every_core()
    from spso_jax import suite_instances
    from spso_jax.suite.leaderboard import entrant, run_leaderboard

    started = time.perf_counter()
    instances = suite_instances(arguments.suite)
    budget = dict(n_nodes=10, population=arguments.population, iterations=arguments.iterations)
    board = run_leaderboard(
        instances,
        [entrant(name) for name in arguments.entrants.split(",")],
        seeds=arguments.seeds,
        budget=budget,
        seed=1_000_000,  # apart from the leaderboard's seeds
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )
    if board.failures:
        raise SystemExit(f"best_known.py: {board.failures}")
    previous = json.loads(FILE.read_text()) if FILE.exists() else {}
    old = previous.get("costs", {})
    costs = dict(old)
    for record in board.records:
        cost = record["best_cost"]
        if cost is not None and cost < costs.get(record["instance"], float("inf")):
            costs[record["instance"]] = cost
    run = {
        "command": " ".join(["python benchmarks/best_known.py", *sys.argv[1:]]),
        "made": datetime.now(timezone.utc).strftime("%Y-%m-%d"),
        "budget": f"{arguments.entrants}, {arguments.seeds} seeds, "
        f"{arguments.population} x {arguments.iterations} per plan",
    }
    earlier = previous.get("runs", [])
    document = {
        "runs": [*earlier, run],  # every run that made the file, oldest first
        "costs": {name: costs[name] for name in instances if name in costs},
    }
    FILE.write_text(json.dumps(document, indent=1) + "\n")
    lowered = sum(costs.get(n) != old.get(n) for n in costs)
    print(
        f"wrote {FILE}: {len(document['costs'])} instances ({lowered} new or lower) "
        f"in {time.perf_counter() - started:.0f} s"
    )


if __name__ == "__main__":
    main()
