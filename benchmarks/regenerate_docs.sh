#!/usr/bin/env bash
# Regenerates every table and figure that docs/ quotes, each from the command named above it there.
#
#   bash benchmarks/regenerate_docs.sh [reproduction] [performance]    (default: both)
#
# reproduction: the settings page, the paper's experiment (10 and 30 runs), the step-floor and
#   azimuth sweeps, the predictive experiment and the static plans, written into docs/ (tables
#   as Markdown, figures as PNG), each file headed by the command, date, commit and machine.
# performance: the commands of docs/performance.md, each output kept in benchmarks/results/
#   (git-ignored) for the page to quote; the scaling figure is redrawn into docs/scaling.png.
#   BASELINE (default HEAD) is the revision compare_revisions.py runs beside the working tree.
# Run on a quiet machine: the figures are wall times. Ends with `git diff --stat -- docs`.
set -euo pipefail
cd "$(dirname "$0")/.."
export JAX_PLATFORMS="${JAX_PLATFORMS:-}"
stages="${*:-reproduction performance}"
work="$(mktemp -d)"
export SPSO_JAX_CACHE="${SPSO_JAX_CACHE:-$work/cache}"  # one cache for the runs below
commit="$(git describe --always --dirty)"
machine="$(nproc) cores $(uname -m)"
if command -v nvidia-smi >/dev/null 2>&1; then
  machine="$machine, $(nvidia-smi -L | head -n 1 | cut -d'(' -f1)"
fi
stamp="$(date -u +%Y-%m-%d), commit $commit, $machine"
started=$(date +%s)

# headed TITLE COMMAND < MARKDOWN > FILE: the command and its provenance under the title, then
# the Markdown as written (a leading "# ..." title line of its own is dropped)
headed() {
  printf '# %s\n\nWritten by `%s` on %s.\n\n' "$1" "$2" "$stamp"
  sed '1{/^# /d}' | sed '1{/^$/d}'
}

if [[ " $stages " == *" reproduction "* ]]; then
  # The optimisers' settings page and configs/algorithm/*.yaml, from their definitions.
  python -m spso_jax.app.config .
  # The paper's three tests, 10 runs (the paper's protocol): tables and the README's figures.
  spso-jax progress=false hydra.run.dir="$work/paper"
  headed "The paper's experiment on its map, 10 runs" "spso-jax" \
    < "$work/paper/tables.md" > docs/paper_tables.md
  cp "$work/paper/checkpoints_fixed_motion_spso.png" docs/paper_checkpoints_spso.png
  cp "$work/paper/mean_costs_averaged.png" docs/paper_mean_costs_averaged.png
  cp "$work/paper/mean_costs_radius_sweep.png" docs/paper_mean_costs_radius_sweep.png

  # The same with 30 runs for Tests 2 and 3.
  spso-jax runs=30 plots=false progress=false hydra.run.dir="$work/paper_30"
  headed "The paper's experiment on its map, 30 runs" "spso-jax runs=30 plots=false" \
    < "$work/paper_30/tables.md" > docs/paper_tables_30_runs.md

  # SPSO-DPP's step floor and warm re-plans, and the reference program's azimuth window.
  sweep="experiment=radius_sweep algorithm=spso runs=30 plots=false progress=false"
  # shellcheck disable=SC2086  # $sweep is a list of overrides
  spso-jax -m $sweep warm_start=true algorithm.settings.step_floor=0,0.25,0.5,0.75,1 \
    hydra.sweep.dir="$work/step_floor/warm"
  # shellcheck disable=SC2086
  spso-jax -m $sweep warm_start=false algorithm.settings.step_floor=0,0.5 \
    hydra.sweep.dir="$work/step_floor/cold"
  # shellcheck disable=SC2086
  spso-jax $sweep algorithm.settings.azimuth_window=reference \
    hydra.run.dir="$work/step_floor/reference"
  python - "$work/step_floor" "$stamp" > docs/paper_step_floor.md <<'EOF'
"""docs/paper_step_floor.md from the results.json files of the sweeps above."""

import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
from spso_jax.app.tables import HOVER_LENGTH, PAPER_RADIUS_SWEEP, summarize_costs

folder, stamp = Path(sys.argv[1]), sys.argv[2]
groups = defaultdict(list)  # (azimuth window, warm start, step floor, R) -> records
for path in sorted(folder.rglob("results.json")):
    document = json.loads(path.read_text())
    spso = document["algorithms"]["spso"]  # the settings as flown
    for record in document["runs"]:
        key = (spso["azimuth_window"], document["config"]["warm_start"], spso["step_floor"])
        groups[key + (record["motion_radius"],)].append(record)


def row(records, radius, leading):
    costs = np.asarray([record["checkpoint_costs"] for record in records], float)
    paper = PAPER_RADIUS_SWEEP[(radius, "spso")]
    cells = []
    for (mean, std, infeasible), published in zip(summarize_costs(costs), paper, strict=True):
        finite = len(records) - infeasible
        error = std / math.sqrt(finite) if finite > 1 else 0.0
        cells.append(f"{mean:.0f} ± {error:.0f} ({mean / published:.0%})")
    steps = [np.asarray(record["step_lengths"], float) for record in records]
    hovering = np.mean([np.sum(step[:-1] < HOVER_LENGTH) for step in steps])
    final = max(step[-1] for step in steps)
    collided = sum(record["collided"] for record in records)
    return (
        f"| {leading}{radius:g} | "
        + " | ".join(cells)
        + f" | {hovering:.2f} | {final:.0f} | {collided}/{len(records)} |"
    )


columns = " | ".join(str(k) for k in range(1, 9)) + " | hovering | longest final | collided |"


def rule(count):
    return "|---" * count + "|"


sweep = "experiment=radius_sweep algorithm=spso runs=30 plots=false progress=false"
print("# SPSO-DPP: step floor and warm re-plans on the paper's map\n")
print(
    f"Written on {stamp}, by `spso-jax -m {sweep} warm_start=WARM "
    "algorithm.settings.step_floor=FLOOR` for each pair of the table (two multiruns: warm "
    "start on with floors 0, 0.25, 0.5, 0.75 and 1; off with 0 and 0.5). Base weights, 500 x "
    "200 a plan, the threats moving at every way-point, the first included; 30 flights a "
    "radius, seeds 0-29, motion seeds 100000-100029: every configuration flies the same "
    "motion keys. Each cell is the mean cost k ± its standard error, then ours as a "
    "percentage of the paper's 10-run mean. Hovering: planned steps shorter than "
    f"{HOVER_LENGTH:g} grid unit a flight; longest final: the longest segment flown to the "
    "goal without a plan.\n"
)
print(f"| warm start | step floor | R | {columns}\n{rule(14)}")
# by floor, warm start on before off, then by radius
for (window, warm, floor, radius), records in sorted(
    groups.items(), key=lambda item: (item[0][2], not item[0][1], item[0][3])
):
    if window == "bearing":
        print(row(records, radius, f"{'on' if warm else 'off'} | {floor:g} | "))
print("\nThe paper's 10-run means:\n")
print("| R | " + " | ".join(str(k) for k in range(1, 9)) + " |\n" + rule(9))
for radius in (50.0, 100.0, 200.0):
    costs = PAPER_RADIUS_SWEEP[(radius, "spso")]
    print(f"| {radius:g} | " + " | ".join(f"{value:g}" for value in costs) + " |")
print("\n## The reference program's azimuth window\n")
print(
    f"The same 30 flights a radius, warm start on and step floor 0.5, SPSO's azimuth window "
    f"centred as the reference program centres it instead of on the goal's bearing: "
    f"`spso-jax {sweep} algorithm.settings.azimuth_window=reference`.\n"
)
print(f"| R | {columns}\n{rule(12)}")
for (window, _, _, radius), records in sorted(groups.items()):
    if window == "reference":
        print(row(records, radius, ""))
EOF

  # Reactive against predictive SPSO-DPP on both motion models.
  spso-jax experiment=predictive plots=false progress=false hydra.run.dir="$work/predictive"
  headed "Reactive and predictive SPSO-DPP" "spso-jax experiment=predictive plots=false" \
    < "$work/predictive/tables.md" > docs/predictive_tables.md

  # Static plans: the reference program's weights, the global-best update, the optimisers.
  python benchmarks/static_plans.py --groups 50 25 10 1 > "$work/static_plans.md"
  headed "Static SPSO plans on the paper's map" \
    "python benchmarks/static_plans.py --groups 50 25 10 1" \
    < "$work/static_plans.md" > docs/static_plans.md
  python benchmarks/compare_optimizers.py > "$work/static_optimizers.md"
  headed "SPSO against PSO, GA and evosax's strategies: static plans" \
    "python benchmarks/compare_optimizers.py" \
    < "$work/static_optimizers.md" > docs/static_optimizers.md
fi

if [[ " $stages " == *" performance "* ]]; then
  results="benchmarks/results/regenerated-$(date -u +%Y%m%d-%H%M%S)"
  mkdir -p "$results"
  baseline="${BASELINE:-HEAD}"
  devices="XLA_FLAGS=--xla_force_host_platform_device_count=$(nproc)"
  echo "$stamp" > "$results/machine.txt"
  # measure NAME COMMAND...: runs the command, its output in $results/NAME.md and on stdout
  measure() {
    local name="$1"
    shift
    { echo "\`$*\` on $stamp"; echo; env "$@"; } 2>&1 | tee "$results/$name.md"
  }
  measure decode_cost PYTHONPATH=. python benchmarks/compare_revisions.py "$baseline" \
    --kernel --repeats 7
  measure spherical_cost PYTHONPATH=. python benchmarks/compare_revisions.py "$baseline" \
    --spherical --repeats 7
  measure one_plan PYTHONPATH=. python benchmarks/compare_revisions.py "$baseline" \
    --single --iterations 200 --repeats 7
  for optimizer in spso pso ga; do
    measure "flights_$optimizer" "$devices" PYTHONPATH=. python benchmarks/compare_revisions.py \
      "$baseline" --flights --optimizer "$optimizer" --runs 50 --iterations 50 --repeats 5
  done
  measure flights_spso_30 "$devices" PYTHONPATH=. python benchmarks/compare_revisions.py \
    "$baseline" --flights --runs 30 --iterations 50 --repeats 7
  measure scaling python benchmarks/bench_dynamic.py --runs 1 10 30 100 --iterations 20 \
    --json "$results/scaling.json" --figure docs/scaling.png
  measure sharded "$devices" python benchmarks/bench_dynamic.py --runs 30 --iterations 20 \
    --repeats 5 --json "$results/sharded.json"
  measure sharding "$devices" python benchmarks/bench_sharding.py --json "$results/sharding.json"
  # The paper experiment: three pairs of a run with an empty cache and one with it warm.
  {
    echo "spso-jax hydra.run.dir=OUT, SPSO_JAX_CACHE a fresh folder a pair, on $stamp"
    echo
    echo "| pair | cache | wall s | compile s | run s | tables.md as docs/paper_tables.md |"
    echo "|---|---|---|---|---|---|"
    for pair in 1 2 3; do
      cache="$(mktemp -d)"
      for state in empty warm; do
        out="$work/timed_${pair}_$state"
        begin=$(date +%s.%N)
        SPSO_JAX_CACHE="$cache" spso-jax hydra.run.dir="$out" > /dev/null
        end=$(date +%s.%N)
        timing=$(python -c "import json, sys; t = json.load(open(sys.argv[1]))['timing']; \
print(t['compile_s'], '|', t['run_s'])" "$out/results.json")
        # the regenerated tables carry a provenance header: compare from their first table on
        same=$(cmp -s <(sed -n '/^## /,$p' "$out/tables.md") \
          <(sed -n '/^## /,$p' docs/paper_tables.md) && echo yes || echo no)
        echo "| $pair | $state | $(python -c "print(f'{$end - $begin:.1f}')") | $timing | $same |"
      done
    done
  } | tee "$results/paper_experiment.md"
  echo "performance outputs in $results"
fi

echo "regenerated ($stages) in $(($(date +%s) - started)) s; the runs' folders are in $work"
git diff --stat -- docs
