"""Studies of growing size from the command line: run-phase rate and peak memory against flights.

Each size runs ``spso-jax experiment=dynamic runs=N iterations=T plots=false`` once in a fresh
run directory under ``/usr/bin/time -v``; the run phase's evaluations a second come from its
``results.json`` (compile time apart), the peak resident memory from ``time``. ``--package``
runs another checkout of the package instead (``PYTHONPATH``), for a before-and-after table.

Run: python benchmarks/study_scaling.py [--runs 50 200 800 2000] [--iterations 20]
     [--package PATH] [--extra chunk_size=16 ...] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_study(runs: int, iterations: int, package: str | None, extra: list[str]) -> dict:
    """Runs one study; its flights, rate, times and peak memory."""
    environment = dict(os.environ, JAX_PLATFORMS=os.environ.get("JAX_PLATFORMS", "cpu"))
    if package:
        environment["PYTHONPATH"] = package
    with tempfile.TemporaryDirectory() as folder:
        command = [
            "/usr/bin/time",
            "-v",
            sys.executable,
            "-m",
            "spso_jax",
            "experiment=dynamic",
            f"runs={runs}",
            f"iterations={iterations}",
            "plots=false",
            f"hydra.run.dir={folder}",
            *extra,
        ]
        started = time.perf_counter()
        # run in the empty folder: from a checkout, `python -m` would import the checkout's
        # package before the one on PYTHONPATH
        done = subprocess.run(command, capture_output=True, text=True, env=environment, cwd=folder)
        wall = time.perf_counter() - started
        if done.returncode:
            raise SystemExit(f"runs={runs} failed:\n{done.stderr[-3000:]}")
        timing = json.loads((Path(folder) / "results.json").read_text())["timing"]
    peak_kib = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr)[1])
    return dict(
        runs=runs,
        iterations=iterations,
        compile_s=timing["compile_s"],
        run_s=timing["run_s"],
        wall_s=wall,
        evaluations=timing["evaluations"],
        evaluations_per_s=timing["evaluations_per_s"],
        peak_rss_gib=peak_kib / 2**20,
    )


def main(argv=None) -> list[dict]:
    """Runs every size; prints a Markdown table and returns its rows."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, nargs="+", default=[50, 200, 800, 2000])
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--package", default=None, help="PYTHONPATH of another checkout")
    parser.add_argument("--extra", nargs="*", default=[], help="more overrides")
    parser.add_argument("--json", default=None, help="write the rows here as JSON")
    args = parser.parse_args(argv)
    print(
        f"spso-jax experiment=dynamic iterations={args.iterations} plots=false "
        f"{' '.join(args.extra)}, {os.cpu_count()} CPUs, {time.strftime('%Y-%m-%d %H:%M')}"
        + (f", package {args.package}" if args.package else "")
    )
    print(
        "\n| flights | compile s | run s | evaluations | evaluations / s (run) | peak RSS GiB |"
        "\n|---|---|---|---|---|---|"
    )
    rows = []
    for runs in args.runs:
        row = one_study(runs, args.iterations, args.package, args.extra)
        rows.append(row)
        print(
            f"| {runs:,} | {row['compile_s']:.1f} | {row['run_s']:.1f} | "
            f"{row['evaluations']:,} | {row['evaluations_per_s'] / 1e6:.2f} M | "
            f"{row['peak_rss_gib']:.2f} |",
            flush=True,
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return rows


if __name__ == "__main__":
    main()
