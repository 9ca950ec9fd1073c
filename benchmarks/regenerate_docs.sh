#!/usr/bin/env bash
# Regenerates every table and figure that docs/ quotes, each from the command named above it there.
#
#   bash benchmarks/regenerate_docs.sh [reproduction] [performance]    (default: both)
#
# reproduction: the settings page, the paper's experiment (10 and 30 runs), the step-floor and
#   azimuth sweeps, the predictive experiment and the static plans, written into docs/ (tables
#   as Markdown, figures as PNG), each file headed by the command, date, commit and machine.
# performance: runs the benchmarks and writes docs/performance.md whole from their outputs (each
#   command, its stamp and its tables as printed), the full outputs kept in benchmarks/results/
#   (git-ignored); the scaling figure is redrawn into docs/scaling.png. BASELINE (default HEAD)
#   is the revision compare_revisions.py runs beside the working tree. At the end the page gets
#   the time the run took. QUICK=1 (performance only) checks the stage end to end: every command
#   with tiny arguments, the page and figure into a temporary folder, docs/ untouched.
# leaderboard: the default leaderboard (every instance and optimiser, 30 seeds, static plans at
#   the paper's 500 x 200), from an empty cache (terrains generated, every program compiled),
#   written as docs/leaderboard.md with its figures in docs/leaderboard/, headed by the command
#   and its wall time. Not in the default stages.
# Run on a quiet machine: the figures are wall times. Ends with `git diff --stat -- docs`.
set -euo pipefail
cd "$(dirname "$0")/.."
export JAX_PLATFORMS="${JAX_PLATFORMS:-}"
stages="${*:-reproduction performance}"
if [[ -n ${QUICK:-} && " $stages " == *" leaderboard "* ]]; then
  echo "QUICK=1 checks the performance stage only: QUICK=1 bash $0 performance" >&2
  exit 2
fi
if [[ -n ${QUICK:-} && " $stages " == *" reproduction "* ]]; then
  echo "QUICK=1 checks the performance stage only: QUICK=1 bash $0 performance" >&2
  exit 2
fi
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
  performance_started=$(date +%s)
  baseline="${BASELINE:-HEAD}"
  baseline_commit="$(git rev-parse --short "$baseline")"
  # the page's line that the end of the script replaces with the time the run took
  placeholder="Regenerating every table (both stages) took N s on this machine: \
\`bash benchmarks/regenerate_docs.sh\`."
  devices="XLA_FLAGS=--xla_force_host_platform_device_count=$(nproc)"
  if [[ -n ${QUICK:-} ]]; then
    # a check of the stage end to end: every command with tiny arguments, docs/ left alone
    results="$work/results"
    page="$work/performance.md"
    figure="$work/scaling.png"
    kernel=(--batch 2000 --repeats 1)
    single=(--population 20 --iterations 3 --repeats 1)
    many=4
    few=2
    flights=(--population 20 --iterations 2)
    many_repeats=1
    few_repeats=1
    scaling=(--runs 1 4 --population 20 --iterations 2 --repeats 1)
    sharded=(--runs 4 --population 20 --iterations 2 --repeats 1)
    sharding=(--runs 4 --iterations 2 --repeats 1)
    workarounds=(--runs 2 --repeats 1)
    paper=(population=20 iterations=3 runs=2)
    pairs=1
    chunked=(--flights 8 --chunks 4 8 --population 20 --iterations 2 --repeats 1)
    studies=(--runs 4 8 --iterations 2 --extra population=20)
    curve=(--runs 8 16 --iterations 1 --extra population=20)
    large=(--runs 16 --iterations 2 --extra population=20)
  else
    results="benchmarks/results/regenerated-$(date -u +%Y%m%d-%H%M%S)"
    page=docs/performance.md
    figure=docs/scaling.png
    kernel=(--repeats 7)
    single=(--iterations 200 --repeats 7)
    many=50
    few=30
    flights=(--iterations 50)
    many_repeats=5
    few_repeats=7
    scaling=(--runs 1 10 30 100 --iterations 20)
    sharded=(--runs 30 --iterations 20 --repeats 5)
    sharding=()
    workarounds=(--repeats 7)
    paper=()
    pairs=3
    chunked=()
    studies=(--runs 50 200 800 2000 --iterations 20)
    curve=(--runs 2000 20000 100000 --iterations 1)
    large=(--runs 20000 --iterations 5)
  fi
  mkdir -p "$results"
  echo "$stamp" > "$results/machine.txt"
  # measure NAME COMMAND...: runs the command (its VAR=value words first), its output in
  # $results/NAME.txt and on stdout; the command in NAME.command, its start in NAME.start
  measure() {
    local name="$1"
    shift
    echo "$*" > "$results/$name.command"
    date -u +%H:%M > "$results/$name.start"
    env "$@" 2>&1 | tee "$results/$name.txt"
  }
  # revisions NAME [VAR=value...] ARGUMENTS...: compare_revisions.py beside $baseline, with
  # those variables, its JSON as NAME.json
  revisions() {
    local name="$1" variables=()
    shift
    while [[ ${1:-} == *=* && ${1:-} != -* ]]; do
      variables+=("$1")
      shift
    done
    measure "$name" "${variables[@]}" PYTHONPATH=. python benchmarks/compare_revisions.py \
      "$baseline" "$@" --json "$results/$name.json"
  }
  revisions decode_cost --kernel "${kernel[@]}"
  revisions spherical_cost --spherical "${kernel[@]}"
  revisions one_plan --single "${single[@]}"
  for optimizer in spso pso ga; do
    revisions "flights_$optimizer" "$devices" --flights --optimizer "$optimizer" --runs "$many" \
      "${flights[@]}" --repeats "$many_repeats"
  done
  revisions flights_spso_few "$devices" --flights --runs "$few" "${flights[@]}" \
    --repeats "$few_repeats"
  measure scaling python benchmarks/bench_dynamic.py "${scaling[@]}" \
    --json "$results/scaling.json" --figure "$figure"
  measure sharded "$devices" python benchmarks/bench_dynamic.py "${sharded[@]}" \
    --json "$results/sharded.json"
  measure sharding "$devices" python benchmarks/bench_sharding.py "${sharding[@]}" \
    --json "$results/sharding.json"
  measure xla_workarounds python benchmarks/bench_xla_workarounds.py "${workarounds[@]}" \
    --json "$results/xla_workarounds.json"
  # The baseline revision as a package of its own (its configs where the package looks for
  # them), for the command-line runs beside it.
  baseline_package="$work/baseline"
  mkdir -p "$baseline_package"
  git archive "$baseline" | tar -x -C "$baseline_package"
  ln -s ../configs "$baseline_package/spso_jax/configs"
  # Studies of any size: the chunk size, the command line at growing sizes beside the baseline,
  # and the peak memory against flights.
  measure chunks "$devices" python benchmarks/bench_chunks.py "${chunked[@]}" \
    --json "$results/chunks.json"
  measure studies python benchmarks/study_scaling.py "${studies[@]}" --json "$results/studies.json"
  measure studies_baseline python benchmarks/study_scaling.py "${studies[@]}" \
    --package "$baseline_package" --json "$results/studies_baseline.json"
  measure memory_curve python benchmarks/study_scaling.py "${curve[@]}" \
    --json "$results/memory_curve.json"
  measure large_study python benchmarks/study_scaling.py "${large[@]}" \
    --json "$results/large_study.json"
  # The paper experiment: pairs of a run with an empty cache and one with it warm, for the
  # checkout (paper_experiment) and the baseline (paper_experiment_baseline), pairs alternating.
  for name in paper_experiment paper_experiment_baseline; do
    echo "SPSO_JAX_CACHE=DIR spso-jax hydra.run.dir=OUT ${paper[*]}" | sed 's/ $//' \
      > "$results/$name.command"
    date -u +%H:%M > "$results/$name.start"
    printf '%s\n' "| pair | cache | wall s | compile s | run s | tables.md as docs/paper_tables.md |" \
      "|---|---|---|---|---|---|" > "$results/$name.txt"
  done
  for pair in $(seq "$pairs"); do
    for name in paper_experiment paper_experiment_baseline; do
      package=""
      [[ $name == paper_experiment_baseline ]] && package="$baseline_package"
      cache="$work/timed_cache_${name}_$pair"
      mkdir -p "$cache"
      for state in empty warm; do
        out="$work/timed_${name}_${pair}_$state"
        begin=$(date +%s.%N)
        # from $work: in the checkout, `python -m` would import its package before PYTHONPATH's
        (cd "$work" && SPSO_JAX_CACHE="$cache" PYTHONPATH="$package" python -m spso_jax \
          hydra.run.dir="$out" "${paper[@]}" > /dev/null 2>&1)
        end=$(date +%s.%N)
        timing=$(python -c "import json, sys; t = json.load(open(sys.argv[1]))['timing']; \
print(t['compile_s'], '|', t['run_s'])" "$out/results.json")
        # the regenerated tables carry a provenance header: compare from their first table on
        same=$(cmp -s <(sed -n '/^## /,$p' "$out/tables.md") \
          <(sed -n '/^## /,$p' docs/paper_tables.md) && echo yes || echo no)
        echo "| $pair | $state | $(python -c "print(f'{$end - $begin:.1f}')") | $timing | $same |" \
          | tee -a "$results/$name.txt"
      done
    done
  done

  # The page, from the outputs above.
  read -r jax_version backend dtype < <(python -c 'import jax, jax.numpy as jnp
print(jax.__version__, jax.default_backend(), jnp.zeros(()).dtype)')
  memory="$(awk '/^MemTotal:/ { printf ", %.0f GiB of memory", $2 / 1048576 }' /proc/meminfo \
    2>/dev/null || true)"
  # shown NAME: a measurement as the page shows it: its command, when and where it ran, its work
  # (compare_revisions.py's JSON), then its tables and summary line as printed, progress left out
  shown() {
    printf '```bash\n%s\n```\n\n' "$(cat "$results/$1.command")"
    printf 'Measured on %s, from %s UTC.\n\n' "$stamp" "$(cat "$results/$1.start")"
    if [[ -f "$results/$1.json" ]]; then
      python -c 'import json, sys
document = json.load(open(sys.argv[1]))
if isinstance(document, dict) and "what" in document:
    print("Work: " + document["what"] + ".\n")' "$results/$1.json"
    fi
    awk '/^\|/ { print; table = 1; next }
      /^checkout [0-9.]+x as fast as / { if (table) print ""; print; table = 0 }' \
      "$results/$1.txt"
    echo
  }
  {
    echo "# Performance"
    echo
    if [[ -n ${QUICK:-} ]]; then
      printf '%s\n\n' "> A check of the script (\`QUICK=1\`): every command with tiny arguments; \
these figures say nothing about the code's speed."
    fi
    cat <<'EOF'
Written whole by `bash benchmarks/regenerate_docs.sh performance` from the outputs of the
commands it shows: edit the script, not this page. How the figures came to be is in
[CHANGELOG.md](../CHANGELOG.md) and git; the scripts are described in
[benchmarks/README.md](../benchmarks/README.md).

EOF
    printf '%s\n' "Every figure below was measured in one run of the script, on $stamp\
$memory; jax $jax_version, backend $backend, $dtype. Wall times are medians over \
repeated calls after a warm-up, compile time reported apart, unless a table says otherwise. \
A machine's speed drifts within an hour, so compare only figures measured side by side: the \
rows of one table, whose calls alternate in one process."
    if [[ $backend == gpu || $backend == cuda || $backend == rocm ]]; then
      echo "These are the figures of JAX's $backend backend, on the GPU of the machine above."
    else
      echo "JAX ran on the CPU: there are no GPU figures here; the scripts run unchanged on a GPU."
    fi
    echo
    echo "$placeholder"
    echo
    printf '%s\n\n' "\`compare_revisions.py\` runs the checkout beside the git revision \
\`BASELINE\` (here \`$baseline\`, commit $baseline_commit when the run began) in one process: \
its tables have a row for each, then their ratio and whether every output is bitwise the same. \
The outputs in full are in \`$results/\` (git-ignored)."

    cat <<'EOF'
## The main job: the paper's experiment

`spso-jax` with its defaults: Tests 1, 2 and 3, SPSO-DPP, PSO and GA, figures included. Wall
time is the whole command; compile and run are `results.json`'s `timing` (compile until the last
program is compiled, overlapping the flying of the earlier ones; run the programs' flying
summed). Each pair runs once with a fresh cache folder (empty cache), then again with it warm:
with an empty cache the programs are traced and compiled while the earlier ones fly; with it
warm they are read back ([cli.md](cli.md#caching)). The last column says whether the run wrote
`docs/paper_tables.md` exactly (from its first table on: the header names the command).

EOF
    shown paper_experiment
    printf '%s\n\n' "The same pairs with the baseline revision \`$baseline\` (commit \
$baseline_commit, run as \`PYTHONPATH=BASELINE python -m spso_jax ...\`), each of its pairs right \
after the checkout's:"
    shown paper_experiment_baseline
    python - "$results/paper_experiment.txt" "$results/paper_experiment_baseline.txt" \
      "$work/timed_paper_experiment_1_empty/results.json" <<'EOF'
"""The medians of the pairs' wall times, and what one run of the experiment computes."""

import json
import statistics
import sys


def medians(table: str) -> tuple[dict, int]:
    """Cache state -> the median wall time of a pairs table, and its number of pairs."""
    walls = {}
    for line in open(table):
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[1] in ("empty", "warm"):
            walls.setdefault(cells[1], []).append(float(cells[2]))
    return {state: statistics.median(times) for state, times in walls.items()}, len(walls["empty"])


checkout, pairs = medians(sys.argv[1])
baseline, _ = medians(sys.argv[2])
print(
    f"Median wall time over {'the pair' if pairs == 1 else f'the {pairs} pairs'}: "
    + ", ".join(
        f"{checkout[state]:.1f} s with the cache {state} (baseline {baseline[state]:.1f} s, "
        f"{baseline[state] / checkout[state]:.2f}x)"
        for state in checkout
    )
    + "."
)
document = json.load(open(sys.argv[3]))
config, timing = document["config"], document["timing"]
print(
    f"Each command records {len(document['runs'])} runs (every test, case, radius and "
    f"optimiser), {config['population']} x {config['iterations']} a plan, "
    f"{timing['evaluations']:,} cost evaluations.\n"
)
EOF

    cat <<'EOF'
## Studies of any size

A study runs its flights in chunks through one compiled program (`chunk_size`, default 8
flights a CPU device; [cli.md](cli.md#studies-of-any-size)). First the chunk size itself: the
same 400 flights (paper's map, 500 x 20, radii 50, 100 and 200) through `run_flights` on one CPU
device per core at each chunk size, compile apart (`bench_chunks.py`); every chunk size gives the
same flights bitwise (last column). Small chunks stay in the caches and rarely wait for a
fallback search that only one flight of the chunk needs (under `vmap` a fallback search, and an
initial population's redraw, runs for the whole chunk while any member needs it).

EOF
    shown chunks
    cat <<'EOF'
Then the command line as a user runs it, `spso-jax experiment=dynamic runs=N iterations=20
plots=false`, one run at each size in a fresh directory under `/usr/bin/time -v`: the run
phase's evaluations a second (`results.json`'s timing, compile apart) and the peak resident
memory of the whole process (`study_scaling.py`). First the checkout, then the baseline
revision, which flew every study as one batch:

EOF
    shown studies
    shown studies_baseline
    cat <<'EOF'
Peak memory against the size of the study, at one iteration a plan (the memory of a chunk does
not depend on the study; what grows is the records kept for `results.json`):

EOF
    shown memory_curve
    cat <<'EOF'
And a large study, `runs=20000 iterations=5`:

EOF
    shown large_study

    cat <<'EOF'
## SPSO-DPP flights

Batched SPSO-DPP flights in one call, and the same with PSO and GA as the planner: base weights,
one motion radius, `compare_revisions.py`'s default population and the iterations of the
command, on one CPU device per core (`XLA_FLAGS`), compile apart. SPSO and PSO fly one compiled
program (the encoding is its argument).

EOF
    for optimizer in spso pso ga; do
      printf '### %s flights, %s\n\n' "$many" "${optimizer^^}"
      shown "flights_$optimizer"
    done
    printf '### %s flights, SPSO\n\n' "$few"
    shown flights_spso_few

    cat <<'EOF'
## One plan

One unbatched SPSO plan (`--single`) on the paper's map with its base weights, the population
and iterations as the command sets them.

EOF
    shown one_plan

    cat <<'EOF'
## The cost kernel

Decode + cost, `jax.jit(lambda o: path_cost(decode_spherical(o, scenario), scenario))`, on a
batch of random spherical paths on the paper's map (`--kernel`), then `spherical_path_cost`,
which reads the decoder's rows straight into the kernel (`--spherical`; a revision without it
runs decode + cost in its row). The evaluation rate is paths a second. `bench_cost.py` and
`bench_limit.py` give the kernel at other batch sizes and against the machine's peak flop rate
and bandwidth; this page does not run them.

### Decode + cost

EOF
    shown decode_cost
    printf '### spherical_path_cost\n\n'
    shown spherical_cost

    cat <<'EOF'
## Scaling

Batched SPSO-DPP flights (`run_flights`) on one CPU device against the number of flights in one
call (`bench_dynamic.py`): compile time, the median wall time of a call, that time over a
flight's plans and their iterations (ms / iteration), and the cost evaluations a second. One XLA
CPU device runs its program on about one core. The figure is drawn from the same run.

EOF
    shown scaling
    printf '![Batched SPSO-DPP flights against the number of flights in one call, %s](%s)\n\n' \
      "one CPU device" "$(basename "$figure")"

    cat <<'EOF'
## Sharding

The same flights on one CPU device per core, as `spso-jax` makes them: each device flies its
share of the batch. Compare with the row of as many flights on one device above (the same run,
not side by side).

EOF
    shown sharded
    cat <<'EOF'
Each device vmaps its own share inside `jax.shard_map` (as `run_flights` does);
`bench_sharding.py` times that against leaving the same flights to XLA's automatic partitioner,
calls alternating, and stops if their checkpoint costs differ.

EOF
    shown sharding

    cat <<'EOF'
## XLA workarounds

`spso_jax/_xla.py`'s `stored` (a division by a 1 XLA cannot fold) and `kept_apart` (a
conditional XLA cannot decide) keep XLA:CPU from copying cheap producers into each loop that
reads them. `bench_xla_workarounds.py` builds each work twice in one process, once as the
package has it and once with the swarm's two helpers replaced by `jax.lax.optimization_barrier`,
checks whether their outputs are bitwise the same and times their calls alternating: SPSO-DPP
flights, one unbatched plan, and one `update_groups=1` plan, where the conditional serves. The
rule: a workaround is kept only where it is faster than the barrier in this table.

EOF
    shown xla_workarounds
  } > "$page"
  echo "performance outputs in $results; the page: $page"
fi

if [[ " $stages " == *" leaderboard "* ]]; then
  leaderboard_started=$(date +%s)
  board="experiment=leaderboard"
  # shellcheck disable=SC2086  # $board is a list of overrides
  spso-jax $board hydra.run.dir="$work/leaderboard" 2> "$work/leaderboard.log"
  leaderboard_elapsed=$(($(date +%s) - leaderboard_started))
  rm -rf docs/leaderboard && mkdir -p docs/leaderboard
  cp "$work"/leaderboard/*.png docs/leaderboard/
  {
    printf '# The leaderboard\n\nWritten by `spso-jax %s` on %s, from an empty cache: ' "$board" "$stamp"
    printf 'the command took %s s of wall time (`bash benchmarks/regenerate_docs.sh leaderboard`). ' "$leaderboard_elapsed"
    printf 'What the tables mean, and how to add a planner: [suite.md](suite.md).\n\n'
    sed '1{/^# /d}' "$work/leaderboard/leaderboard.md" | sed '1{/^$/d}' \
      | sed -E 's#\]\(([a-z_]+\.png)\)#](leaderboard/\1)#'
  } > docs/leaderboard.md
  echo "leaderboard in $leaderboard_elapsed s: docs/leaderboard.md"
fi

elapsed=$(($(date +%s) - started))
if [[ " $stages " == *" performance "* ]]; then
  # the page's placeholder line becomes the time this run took
  if [[ " $stages " == *" reproduction "* ]]; then
    line="Regenerating every table (both stages) took $elapsed s on this machine: \
\`bash benchmarks/regenerate_docs.sh\`."
  else
    line="This page alone (the \`performance\` stage, without the reproduction pages) took \
$(($(date +%s) - performance_started)) s on this machine: \
\`bash benchmarks/regenerate_docs.sh performance\`."
  fi
  python - "$page" "$placeholder" "$line" <<'EOF'
"""Replaces the page's placeholder line, which must be there once."""

import sys
from pathlib import Path

page, placeholder, line = Path(sys.argv[1]), sys.argv[2], sys.argv[3]
text = page.read_text()
assert text.count(placeholder + "\n") == 1, f"{page}: no placeholder line to replace"
page.write_text(text.replace(placeholder + "\n", line + "\n"))
EOF
fi
echo "regenerated ($stages) in $elapsed s; the runs' folders are in $work"
if [[ -n ${QUICK:-} ]]; then
  echo "QUICK: the page is $page"
fi
git diff --stat -- docs
