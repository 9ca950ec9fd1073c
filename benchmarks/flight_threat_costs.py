"""Where SPSO-DPP flights' threat cost comes from: each flown segment's, and the part forced on it.

python benchmarks/flight_threat_costs.py --case safer --flights 30 --optimizers spso spso_plus
python benchmarks/flight_threat_costs.py --optimizers spso_plus:risk_nodes=3   # with settings

The flights are those of `spso-jax experiment=averaged runs=30` on the paper's map (seed r and
motion seed 100000 + r, R = 50, 10 way-points, 500 x 200 a plan, step floor 0.5). A segment is
costed against the threats as they stood while it was flown. The forced part is what no plan
from the segment's start could avoid: the sum over threats of how far inside its danger band the
UAV already was when the segment began (the band's cost falls with distance, and a segment
that starts at a distance from a threat passes no farther from it than that).
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np

from spso_jax import OPTIMIZERS, christmas_terrain, paper_scenario, plan_dynamic
from spso_jax.app.experiment import MOTION_SEED_OFFSET
from spso_jax.flight.dynamic import flown_path_terms


def parsed(entrant: str) -> tuple[str, dict]:
    """``name`` or ``name:setting=value,...`` -> the optimiser's name and its settings (numbers
    where they read as numbers, names otherwise)."""
    name, _, given = entrant.partition(":")
    settings = {}
    for pair in filter(None, given.split(",")):
        setting, _, value = pair.partition("=")
        try:
            settings[setting] = int(value) if value.lstrip("-").isdigit() else float(value)
        except ValueError:
            settings[setting] = value
    return name, settings


def flights(scenario, optimizer: str, count: int, settings: dict | None = None):
    """Flown costs (F,), each segment's J2 (F, W - 1) and the part forced at its start."""

    def flight(run):
        result = plan_dynamic(
            jax.random.key(run),
            scenario,
            optimizer=OPTIMIZERS[optimizer],
            motion_radius=50.0,
            motion_key=jax.random.key(MOTION_SEED_OFFSET + run),
            n_waypoints=10,
            population=500,
            iterations=200,
            step_floor=0.5,
            **(settings or {}),
        )
        _, segment_costs = flown_path_terms(result.waypoints, result.threat_layouts, scenario)
        return result.flown_cost, segment_costs, result.waypoints, result.threat_layouts

    cost, segments, waypoints, layouts = (
        np.asarray(a) for a in jax.jit(jax.vmap(flight))(jnp.arange(count))
    )
    outer = layouts[..., 3] + float(scenario.drone_size) + float(scenario.danger_distance)
    starts = waypoints[:, :-1, None, :2]  # (F, W - 1, 1, 2): each segment's first point
    distance = np.hypot(*np.moveaxis(layouts[..., :2] - starts, -1, 0))
    forced = np.maximum(outer - distance, 0.0).sum(axis=-1)
    return cost, segments, np.minimum(forced, segments)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="safer")
    parser.add_argument("--flights", type=int, default=30)
    parser.add_argument("--optimizers", nargs="+", default=["spso", "spso_plus"])
    arguments = parser.parse_args()
    scenario = paper_scenario(christmas_terrain(), arguments.case)
    weight = float(scenario.weights[1])
    segments = None
    rows = []
    for name in arguments.optimizers:
        optimizer, settings = parsed(name)
        cost, per_segment, forced = flights(scenario, optimizer, arguments.flights, settings)
        segments = per_segment.shape[1]
        threat = weight * per_segment.sum(axis=1)
        rows.append(
            f"| {name} | {cost.mean():.1f} | {threat.mean():.1f} | "
            f"{weight * forced.sum(axis=1).mean():.1f} | "
            + " | ".join(f"{weight * value:.1f}" for value in per_segment.mean(axis=0))
            + f" | {np.sum(threat > 300)} |"
        )
    print(
        f"Case {arguments.case} (b2 = {weight:g}), {arguments.flights} flights, means over them; "
        "b2 J2 of each flown segment, the last one to the goal.\n"
    )
    columns = " | ".join(f"segment {j + 1}" for j in range(segments))
    print(f"| optimizer | flown cost | b2 J2 | forced | {columns} | flights with b2 J2 > 300 |")
    print("|---|" + "---:|" * (segments + 4))
    print("\n".join(rows))


if __name__ == "__main__":
    main()
