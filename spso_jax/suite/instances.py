"""The suite's instances by name: the paper's, the generated, a quick set, a yaml file's."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..files import write_atomic_with
from ..problem.cost import NULL_RADIUS
from ..problem.scenario import WEIGHT_CASES, Scenario, make_scenario, paper_scenario
from ..problem.terrain import christmas_terrain, default_cache_dir, open_terrain, terrain_from_array
from . import generator

SUITES = ("default", "paper", "generated", "quick")
PAPER_CASES = ("base", "safer", "shorter", "safest")
GENERATED_COUNT = 2 * generator.TERRAINS
# The quick set: two of the paper's cases and six generated instances on three terrains, both
# threat counts (instances i and i + 28 share terrain i).
QUICK = ("paper-base", "paper-safest", "gen01", "gen02", "gen03", "gen29", "gen30", "gen31")
# Bumped whenever the generator's output changes, so that a cache never serves stale terrains.
GENERATOR_VERSION = 1
# An inert threat, padding a smaller threat list when instances are stacked: far off every map
# with a radius of 1, it never moves (no valid centre is near it) and adds exactly 0 to J2.
NULL_THREAT = (-1.0e6, -1.0e6, 0.0, NULL_RADIUS)  # off the map, of null zone: costs nothing


def generated_name(index: int) -> str:
    """``gen01`` .. ``gen56``."""
    return f"gen{index:02d}"


def terrain_of(index: int) -> int:
    """The terrain (1..28) of generated instance ``index`` (1..56): i and i + 28 share one."""
    return (index - 1) % generator.TERRAINS + 1


def _generated_indices(names) -> list[int]:
    """The indices of the generated instances among instance ``names`` (``gen01`` -> 1)."""
    return [int(part[3:]) for part in names if part.startswith("gen")]


def paper_instances() -> dict[str, Scenario]:
    """The paper's Christmas map in its four weight cases, ``paper-base`` .. ``paper-safest``."""
    terrain = christmas_terrain()
    return {f"paper-{case}": paper_scenario(terrain, case) for case in PAPER_CASES}


def generated_instances(
    indices: Sequence[int] | None = None, *, flat: bool = False
) -> dict[str, Scenario]:
    """Generated instances (:mod:`~spso_jax.suite.generator`) by index, 1..56 (default: all).

    A terrain takes seconds to generate: each is kept in the user's cache folder
    (:func:`~spso_jax.problem.terrain.default_cache_dir`) after its first use. ``flat``: their
    terrains left flat, not made (stand-ins of the instances' shapes and dtypes, to compile
    against; :class:`InstancesInTheMaking`).
    """
    indices = range(1, GENERATED_COUNT + 1) if indices is None else indices
    for index in indices:
        if not 1 <= index <= GENERATED_COUNT:
            raise ValueError(f"generated instance must be in 1..{GENERATED_COUNT}, got {index}")
    wanted = sorted({terrain_of(index) for index in indices})
    terrains = _flat_heights(wanted) if flat else cached_terrain_heights(wanted)
    return {
        generated_name(index): generator.generated_scenario(index, terrains[terrain_of(index)])
        for index in indices
    }


def _terrain_path(index: int) -> Path:
    return default_cache_dir() / "suite" / f"terrain-v{GENERATOR_VERSION}-{index:02d}.npy"


def _cached(index: int) -> np.ndarray | None:
    try:
        return np.load(_terrain_path(index))
    except (OSError, ValueError):
        return None  # missing or damaged: made again


def _flat_heights(indices: Sequence[int]) -> dict[int, np.ndarray]:
    return {index: np.zeros((generator.GRID, generator.GRID), np.float32) for index in indices}


def missing_terrains(indices: Sequence[int]) -> list[int]:
    """The generated terrains among ``indices`` (1..28) that the cache does not hold."""
    return [index for index in indices if not _terrain_path(index).is_file()]


def cached_terrain_heights(indices: Sequence[int]) -> dict[int, np.ndarray]:
    """:func:`~spso_jax.suite.generator.terrain_heights` of each index, read from the cache where
    it is there, else made and cached (one after another: two at once on two cores each took
    twenty times as long)."""
    terrains = {}
    for index in indices:
        heights = _cached(index)
        if heights is None:
            heights = generator.terrain_heights(index)
            path = _terrain_path(index)
            path.parent.mkdir(parents=True, exist_ok=True)
            write_atomic_with(path, lambda handle, heights=heights: np.save(handle, heights))
        terrains[index] = heights
    return terrains


def _make_terrains(indices: Sequence[int]) -> None:
    """Makes and caches the terrains (in the second process of :class:`InstancesInTheMaking`)."""
    cached_terrain_heights(indices)


class InstancesInTheMaking(Mapping):
    """A suite's instances whose missing terrains a second process makes while this one works.

    ``stand_ins`` holds every instance at once, its generated terrain flat: the instances'
    shapes and dtypes, which is all that compiling needs (:func:`~spso_jax.run_leaderboard`
    compiles against them). Reading an instance waits for the terrains and reads them from the
    cache; where the second process failed, this one makes them. Where the cache holds every
    terrain, nothing is made: the instances are read at once and ``stand_ins`` is None. The
    process is spawned, so a script that makes one needs the usual
    ``if __name__ == "__main__":`` guard.

    Args:
      name: as for :func:`suite_instances` (checked here, before any process starts).
    """

    def __init__(self, name: str | os.PathLike):
        self.name = name
        stand_ins = suite_instances(name, flat=True)
        self._names = tuple(stand_ins)
        generated = () if os.fspath(name).endswith((".yaml", ".yml")) else self._names
        indices = sorted({terrain_of(index) for index in _generated_indices(generated)})
        missing = missing_terrains(indices)
        self.stand_ins: dict[str, Scenario] | None = stand_ins if missing else None
        self._made = None if missing else suite_instances(name)
        self._maker = None
        if missing:
            # spawned, not forked: JAX's threads run here; a daemon: it ends with this process
            context = multiprocessing.get_context("spawn")
            self._maker = context.Process(target=_make_terrains, args=(missing,), daemon=True)
            self._maker.start()

    def instances(self) -> dict[str, Scenario]:
        """The instances, once their terrains are made (here, for any the process did not make)."""
        if self._made is None:
            if self._maker is not None:
                self._maker.join()
            self._made = suite_instances(self.name)
        return self._made

    def __getitem__(self, key: str) -> Scenario:
        return self.instances()[key]

    def __contains__(self, key) -> bool:
        return key in self._names

    def __iter__(self):
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)


def suite_instances(name: str | os.PathLike, *, flat: bool = False) -> dict[str, Scenario]:
    """The instances of a suite, in order, by name.

    Args:
      name: ``"paper"`` (the Christmas map in the paper's four weight cases), ``"generated"``
        (56 instances in the manner of Kudela's suite: 28 fractal terrains, 15 threats on
        ``gen01``..``gen28`` and 30 on ``gen29``..``gen56``), ``"default"`` (both),
        ``"quick"`` (:data:`QUICK`: eight of them, both threat counts and both maps), a comma
        list of instance names of these, or the path of a yaml file of one's own
        (:func:`yaml_instances`).
      flat: the generated instances' terrains left flat, not made (see
        :func:`generated_instances`).

    Returns:
      An ordered mapping from instance name to :class:`~spso_jax.Scenario`; every scenario has
      the same tree structure (shapes differ: :func:`stack_instances` pads them to one).

    Raises:
      ValueError: an unknown suite or instance name, or an invalid yaml instance.
    """
    name = os.fspath(name)
    if name.endswith((".yaml", ".yml")):
        return yaml_instances(name)
    if name == "paper":
        return paper_instances()
    if name == "generated":
        return generated_instances(flat=flat)
    if name == "default":
        return {**paper_instances(), **generated_instances(flat=flat)}
    names = QUICK if name == "quick" else tuple(part.strip() for part in name.split(","))
    return _named_instances(names, name, flat)


def _named_instances(names: Sequence[str], setting: str, flat: bool) -> dict[str, Scenario]:
    known = {f"paper-{case}" for case in PAPER_CASES}
    known |= {generated_name(index) for index in range(1, GENERATED_COUNT + 1)}
    unknown = [part for part in names if part not in known]
    if unknown or not names:
        raise ValueError(
            f"suite must be one of {', '.join(SUITES)}, a yaml file, or instance names "
            f"(paper-base..paper-safest, gen01..gen{GENERATED_COUNT}), got {setting!r}"
        )
    paper = paper_instances() if any(part.startswith("paper-") for part in names) else {}
    generated = generated_instances(_generated_indices(names), flat=flat)
    found = {**paper, **generated}
    return {part: found[part] for part in names}


def yaml_instances(path: str | os.PathLike) -> dict[str, Scenario]:
    """Instances from a yaml file: one mapping, or ``instances:`` a list of them.

    Each instance has ``terrain`` (a GeoTIFF's or ``.npy`` height grid's path, relative to the
    file), ``start`` and ``goal`` ([x, y, z], grid units and metres above ground), ``threats``
    ([[x, y, z, R], ...]) and optionally ``name`` (default: the file's stem, numbered),
    ``weights`` ([b1..b4]) or ``case`` (a name of :data:`~spso_jax.WEIGHT_CASES`; default base),
    ``altitude`` ([zmin, zmax]), ``drone_size`` and ``danger_distance``.

    Raises:
      ValueError: a missing file or key, or an invalid instance (a start inside a threat, ...),
        naming the file and the instance.
    """
    from omegaconf import OmegaConf

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"suite: no yaml file {path}")
    content = OmegaConf.to_container(OmegaConf.load(path))
    entries = content.get("instances", [content]) if isinstance(content, dict) else None
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"suite: {path} must hold an instance mapping or 'instances: [...]'")
    instances = {}
    for number, entry in enumerate(entries, start=1):
        name = str(entry.get("name", path.stem if len(entries) == 1 else f"{path.stem}-{number}"))
        try:
            instances[name] = _yaml_instance(entry, path.parent)
        except (ValueError, KeyError, TypeError, OSError) as error:
            message = f"missing key {error}" if isinstance(error, KeyError) else str(error)
            raise ValueError(f"suite: {path} instance {name!r}: {message}") from None
    return instances


def _yaml_instance(entry: Mapping, folder: Path) -> Scenario:
    source = folder / str(entry["terrain"])
    if source.suffix == ".npy":
        terrain = terrain_from_array(np.load(source), name=str(source))
    else:
        terrain = open_terrain(source)
    weights = entry.get("weights") or WEIGHT_CASES[entry.get("case", "base")]
    return make_scenario(
        terrain,
        entry["start"],
        entry["goal"],
        entry.get("threats") or (),
        weights=weights,
        altitude=tuple(entry.get("altitude", (100.0, 200.0))),
        drone_size=float(entry.get("drone_size", 1.0)),
        danger_distance=float(entry.get("danger_distance", 10.0)),
    )


def stack_instances(instances: Sequence[Scenario]) -> Scenario:
    """The instances as one scenario whose leaves lead with (I,), padded to one shape.

    Terrains are padded at their far edges with their edge cells (a path never leaves its map
    bounds, and off-map points read the nearest edge cell either way) and threat lists with
    :data:`NULL_THREAT`, so each instance's costs are unchanged, bitwise (the cost kernel's loop
    over threats stops after an instance's last real threat).

    Raises:
      ValueError: no instances, or instances with moving-threat velocities.
    """
    if not instances:
        raise ValueError("stack_instances needs at least one instance")
    if any(np.shape(scenario.threat_velocities)[0] for scenario in instances):
        raise ValueError("stack_instances takes standing threats only")
    rows = max(np.shape(scenario.terrain.heights)[0] for scenario in instances)
    cols = max(np.shape(scenario.terrain.heights)[1] for scenario in instances)
    count = max(np.shape(scenario.threats)[0] for scenario in instances)

    def padded(scenario: Scenario) -> Scenario:
        heights = np.asarray(scenario.terrain.heights)
        heights = np.pad(
            heights, ((0, rows - heights.shape[0]), (0, cols - heights.shape[1])), "edge"
        )
        threats = np.asarray(scenario.threats)
        null = np.tile(np.asarray(NULL_THREAT, threats.dtype), (count - len(threats), 1))
        return scenario._replace(
            terrain=scenario.terrain._replace(heights=jnp.asarray(heights)),
            threats=jnp.asarray(np.concatenate([threats, null])),
            threat_velocities=jnp.zeros((0, 2), scenario.threat_velocities.dtype),
        )

    return jax.tree_util.tree_map(lambda *leaves: jnp.stack(leaves), *map(padded, instances))
