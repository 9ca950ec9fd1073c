"""Wall time of the experiment's flight figures on the paper's map, maybe beside a git revision.

One SPSO-DPP flight (small budget: the figures do not depend on it) is drawn as the experiment
draws it: the checkpoint panels (``plot_checkpoints`` and ``save_figure``), the animation
(``animate_flight``), the 3-D view (``plot_flight_3d``) and the convergence panels. With
``--against REV`` the package at ``REV`` draws the same flight, the two versions' calls
alternating so that the machine's drift falls on both alike. Prints the median of ``--repeats``
calls of each (the first call, which warms the caches, apart).

Run: PYTHONPATH=. python benchmarks/bench_figures.py [--against REV] [--repeats 5] [--json OUT]
"""

from __future__ import annotations

import argparse
import importlib
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

from spso_jax import christmas_terrain, paper_scenario, plan_dynamic

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_revisions import import_revision  # noqa: E402

FIGURES = ("checkpoint panels", "animation (GIF)", "3-D view", "convergence")


def draw_all(package_app, flight, scenario, folder: Path) -> dict[str, float]:
    """Seconds each figure took to draw and write with one version's plotting modules."""
    plotting, cost_plots = package_app
    draws = {
        "checkpoint panels": lambda: plotting.save_figure(
            plotting.plot_checkpoints(flight, scenario), folder / "checkpoints.png"
        ),
        "animation (GIF)": lambda: plotting.animate_flight(flight, scenario, folder / "flight.gif"),
        "3-D view": lambda: plotting.save_figure(
            plotting.plot_flight_3d(flight, scenario), folder / "flight_3d.png"
        ),
        "convergence": lambda: plotting.save_figure(
            cost_plots.plot_convergence({"spso": flight.histories}), folder / "convergence.png"
        ),
    }
    seconds = {}
    for name in FIGURES:
        started = time.perf_counter()
        draws[name]()
        seconds[name] = time.perf_counter() - started
    return seconds


def main(argv=None) -> dict:
    """Times each figure (beside ``--against`` where given); prints and returns the medians."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--against", help="a git revision to draw the same figures beside this checkout"
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    scenario = paper_scenario(christmas_terrain())
    flight = jax.tree.map(
        np.asarray, plan_dynamic(jax.random.key(0), scenario, population=30, iterations=5)
    )
    from spso_jax.app import cost_plots, plotting

    with tempfile.TemporaryDirectory() as folder:
        versions = {"checkout": (plotting, cost_plots)}
        if args.against:
            revision = import_revision(args.against, Path(folder))
            versions[args.against] = tuple(
                importlib.import_module(f"{revision.__name__}.app.{module}")
                for module in ("plotting", "cost_plots")
            )
        samples = {version: {name: [] for name in FIGURES} for version in versions}
        for repeat in range(args.repeats + 1):
            for version, modules in versions.items():
                out = Path(folder) / version.replace("/", "_")
                out.mkdir(exist_ok=True)
                seconds = draw_all(modules, flight, scenario, out)
                if repeat:  # the first call warms the relief's cache and matplotlib's fonts
                    for name, value in seconds.items():
                        samples[version][name].append(value)
    medians = {
        version: {name: statistics.median(values) for name, values in by_figure.items()}
        for version, by_figure in samples.items()
    }
    names = list(versions)
    print(f"Figures of one flight on the paper's map, median of {args.repeats} (seconds)\n")
    print("| figure | " + " | ".join(names) + (" | ratio |" if len(names) > 1 else ""))
    print("|---|" + "---|" * (len(names) + (len(names) > 1)))
    for name in FIGURES + ("all",):
        row = [sum(medians[v].values()) if name == "all" else medians[v][name] for v in names]
        ratio = f" {row[1] / row[0]:.2f}x |" if len(row) > 1 else ""
        print(f"| {name} | " + " | ".join(f"{value:.3f}" for value in row) + f" |{ratio}")
    result = {"repeats": args.repeats, "medians_s": medians}
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
