"""Shared fixtures: the paper's map from ../shared and the reference cost cases."""

import csv
from pathlib import Path

import jax
import numpy as np
import pytest

jax.config.update("jax_numpy_rank_promotion", "raise")

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared"
CHRISTMAS_PATH = SHARED / "ChrismasTerrain.tif"
REFERENCE_CSV = SHARED / "reference" / "cost_cases.csv"


def _require(path: Path) -> Path:
    if not path.is_file():
        pytest.skip(f"{path} is absent: the shared reference data sits beside the checkout")
    return path


@pytest.fixture(scope="session")
def christmas():
    """The paper's map read from the shared copy."""
    from spso_jax import load_geotiff

    return load_geotiff(_require(CHRISTMAS_PATH))


@pytest.fixture(scope="session")
def christmas_heights(christmas):
    return np.asarray(christmas.heights)


@pytest.fixture(scope="session")
def reference_rows():
    """Rows of cost_cases.csv as dicts of float64 arrays, padding threats dropped."""
    rows = []
    with open(_require(REFERENCE_CSV)) as handle:
        for raw in csv.reader(handle):
            values = np.array([float(v) for v in raw])
            n = int(values[0])
            threats = values[8:32].reshape(6, 4)
            rows.append(
                dict(
                    n=n,
                    kind=int(values[1]),
                    start=values[2:5],
                    goal=values[5:8],
                    threats=threats[threats[:, 3] != -1],
                    omega=values[32 : 32 + 3 * n].reshape(n, 3),
                    nodes=values[32 + 3 * n : 32 + 6 * n].reshape(n, 3),
                    terms=values[32 + 6 * n :],
                )
            )
    assert len(rows) == 79
    return rows
