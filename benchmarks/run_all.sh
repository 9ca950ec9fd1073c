#!/usr/bin/env bash
# Every benchmark, one after another, on a quiet machine: JSON in benchmarks/results/, tables on stdout.
# Run from the repository root: bash benchmarks/run_all.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results
mkdir -p "$out"
export JAX_PLATFORMS="${JAX_PLATFORMS:-}"
python benchmarks/bench_cost.py --json "$out/bench_cost.json"
python benchmarks/bench_limit.py --json "$out/bench_limit.json"
python benchmarks/bench_dynamic.py --runs 1 10 30 100 --iterations 20 --json "$out/bench_dynamic.json" \
  --figure "$out/scaling.png"
XLA_FLAGS=--xla_force_host_platform_device_count=2 \
  python benchmarks/bench_dynamic.py --runs 30 --iterations 20 --json "$out/bench_dynamic_2_devices.json"
python benchmarks/bench_progress.py --json "$out/bench_progress.json"
python benchmarks/compare_peers.py --json "$out/compare_peers.json"
SPSO_JAX_CACHE="$(mktemp -d)" /usr/bin/time -f "spso-jax experiment=paper: %e s wall" spso-jax terrain=christmas \
  hydra.run.dir="$out/paper"
