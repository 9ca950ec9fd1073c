"""The ``results.json`` document (schema ``spso_jax.results/3``): build, check, read, write."""

from __future__ import annotations

import json
import math
from pathlib import Path

import jax

from ..files import write_atomic

SCHEMA = "spso_jax.results/3"
TOP_LEVEL = ("schema", "experiment", "config", "terrain", "environment", "timing", "runs")
TERRAIN_KEYS = ("source", "path", "shape", "sha256")
ENVIRONMENT_KEYS = ("jax", "backend", "devices", "x64")
TIMING_KEYS = ("compile_s", "run_s", "evaluations", "evaluations_per_s")
RUN_KEYS = (
    "algorithm",
    "case",
    "weights",
    "motion_radius",
    "motion_model",
    "planner",
    "run",
    "seed",
    "motion_seed",
    "checkpoint_costs",
    "checkpoint_terms",
    "waypoints",
    "feasible",
    "min_clearance",
    "collided",
    "collisions",
    "flown_length",
    "flown_cost",
    "fallbacks",
    "step_lengths",
)


def environment() -> dict:
    """The JAX version, default backend, devices and x64 flag of this process."""
    return dict(
        jax=jax.__version__,
        backend=jax.default_backend(),
        devices=[str(d) for d in jax.devices()],
        x64=bool(jax.config.jax_enable_x64),
    )


def _numbers(value):
    """Every number nested in ``value`` (lists and dicts)."""
    if isinstance(value, dict):
        for item in value.values():
            yield from _numbers(item)
    elif isinstance(value, list):
        for item in value:
            yield from _numbers(item)
    elif isinstance(value, float):
        yield value


def check_results(document: dict) -> None:
    """Checks a results document against the schema.

    Raises:
      ValueError: naming the first missing key, wrong type or NaN found.
    """
    if not isinstance(document, dict) or document.get("schema") != SCHEMA:
        raise ValueError(
            f"not a {SCHEMA} document "
            f"(schema: {document.get('schema') if isinstance(document, dict) else None!r})"
        )
    for section, keys in (
        ("", TOP_LEVEL),
        ("terrain", TERRAIN_KEYS),
        ("environment", ENVIRONMENT_KEYS),
        ("timing", TIMING_KEYS),
    ):
        block = document[section] if section else document
        missing = [key for key in keys if key not in block]
        if missing:
            raise ValueError(
                f"results{'.' + section if section else ''} lacks {', '.join(missing)}"
            )
    if not isinstance(document["runs"], list):
        raise ValueError("results.runs must be a list")
    for index, record in enumerate(document["runs"]):
        missing = [key for key in RUN_KEYS if key not in record]
        if missing:
            raise ValueError(f"results.runs[{index}] lacks {', '.join(missing)}")
        costs, terms = record["checkpoint_costs"], record["checkpoint_terms"]
        if not costs or len(terms) != len(costs) or any(len(row) != 4 for row in terms):
            raise ValueError(
                f"results.runs[{index}]: checkpoint_costs and checkpoint_terms (C, 4) disagree"
            )
        for flag in ("feasible", "collided"):
            if not isinstance(record[flag], bool):
                raise ValueError(f"results.runs[{index}].{flag} must be true or false")
    if any(math.isnan(v) for v in _numbers(document)):
        raise ValueError("results contain NaN")


def write_results(path: str | Path, document: dict) -> Path:
    """Checks ``document`` and writes it as JSON atomically (``Infinity`` for +inf)."""
    check_results(document)
    return write_atomic(path, json.dumps(document, indent=1, allow_nan=True) + "\n")


def read_results(path: str | Path) -> dict:
    """Reads and checks a ``results.json``.

    Raises:
      ValueError: the file is incomplete, not JSON or not of the schema.
    """
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not valid JSON: {error}") from None
    check_results(document)
    return document
