"""The spso-jax command line (Hydra): plans a path and prints its cost terms."""

from __future__ import annotations

import time

import hydra
from omegaconf import DictConfig


def load_terrain(terrain_config):
    """The terrain a config names: ``synthetic`` (seeded), ``christmas`` or ``file`` (path)."""
    from .terrain import fetch_christmas, load_geotiff, synthetic_terrain

    source = terrain_config.source
    if source == "synthetic":
        return synthetic_terrain(seed=int(terrain_config.seed or 0))
    if source == "christmas":
        return fetch_christmas()
    if source == "file":
        return load_geotiff(hydra.utils.to_absolute_path(str(terrain_config.path)))
    raise ValueError(f"terrain.source must be synthetic, christmas or file, got {source!r}")


def run_plan(config: DictConfig) -> str:
    """Runs one static SPSO plan as configured and returns the printed summary."""
    import jax

    from .scenario import paper_scenario
    from .spso import spso

    terrain = load_terrain(config.terrain)
    scenario = paper_scenario(terrain, config.case.name, weights=list(config.case.weights))
    settings = dict(n_nodes=config.n_nodes, population=config.population, iterations=config.iterations,
                    update_groups=config.update_groups)
    started = time.perf_counter()
    result = spso(jax.random.key(config.seed), scenario, **settings)
    cost = float(result.best_cost)
    elapsed = time.perf_counter() - started
    j1, j2, j3, j4 = (float(v) for v in result.best_terms)
    lines = [
        f"SPSO plan on {config.terrain.source} terrain {tuple(terrain.heights.shape)}, case {config.case.name} "
        f"weights {list(config.case.weights)}, seed {config.seed}",
        f"  {config.population} particles x {config.iterations} iterations, {config.n_nodes} free nodes: "
        f"{int(result.evaluations)} evaluations in {elapsed:.2f} s (compile included)",
        f"  cost F = {cost:.2f}   J1 length {j1:.2f}   J2 threats {j2:.2f}   J3 altitude {j3:.2f}   "
        f"J4 smoothness {j4:.2f}",
    ]
    return "\n".join(lines)


@hydra.main(version_base="1.3", config_path="pkg://spso_jax.configs", config_name="config")
def main(config: DictConfig) -> None:
    """Entry point of the ``spso-jax`` console script."""
    print(run_plan(config))


if __name__ == "__main__":
    main()
