"""Shared fixtures (the paper's packaged map, the reference cost cases), the skip policy, and
quicker XLA compilation for the tests."""

import csv
import os
from pathlib import Path

import pytest
from skip_policy import pytest_make_collect_report, pytest_runtest_makereport  # noqa: F401  (hooks)

# Nearly all of the tests' time is XLA compiling small programs: less LLVM optimisation of the CPU
# code compiles them faster and computes the same thing. Set before JAX starts its backend, and
# inherited by the command lines the tests start; the caller's XLA_FLAGS come last, so they win.
# The main `spso-jax` job (as .ci/run runs it) and the benchmarks keep the default.
FAST_COMPILE = "--xla_backend_optimization_level=0 --xla_llvm_disable_expensive_passes=true"
os.environ["XLA_FLAGS"] = " ".join(filter(None, [FAST_COMPILE, os.environ.get("XLA_FLAGS")]))

import jax  # noqa: E402
import numpy as np  # noqa: E402

pytest_plugins = ["pytester"]  # tests/test_skip_policy.py runs the policy in an inner session

jax.config.update("jax_numpy_rank_promotion", "raise")

DATA = Path(__file__).resolve().parent / "data"
REFERENCE_CSV = DATA / "cost_cases.csv"  # see data/README.md

# One small budget and scenario for the optimiser tests (test_optimizers, test_spso, test_polish):
# an optimiser compiled for them in one test is reused by the others.
SMALL = dict(n_nodes=5, population=20, iterations=12)


@pytest.fixture(scope="session")
def small_scenario():
    """The paper's scenario on the synthetic map with two threats only, so that uniform Cartesian
    draws are feasible and budgets are nominal."""
    from spso_jax import paper_scenario, synthetic_terrain

    return paper_scenario(
        synthetic_terrain(), "base", threats=[(400, 500, 100, 80), (650, 750, 150, 80)]
    )


@pytest.fixture(scope="session")
def christmas():
    """The paper's map, as packaged (bitwise the reference program's heights)."""
    from spso_jax import christmas_terrain

    return christmas_terrain()


@pytest.fixture(scope="session")
def christmas_heights(christmas):
    """The paper's map's (H, W) heights in metres, as a NumPy array."""
    return np.asarray(christmas.heights)


@pytest.fixture(scope="session")
def reference_rows():
    """Rows of tests/data/cost_cases.csv as dicts of float64 arrays, padding threats dropped."""
    rows = []
    with open(REFERENCE_CSV) as handle:  # a missing file fails the tests that need it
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


# Test files whose compiled programs are shared run in the same pytest-xdist worker
# (`--dist loadgroup`): the flight program of tests/flights.py, and the SMALL optimiser programs.
SHARED_PROGRAMS = {
    "test_study.py": "test_dynamic.py",
    "test_spso.py": "test_optimizers.py",
    "test_swarm_api.py": "test_optimizers.py",
}


def pytest_collection_modifyitems(config, items):
    """Puts each test in its file's xdist group (:data:`SHARED_PROGRAMS`) when xdist runs."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        name = item.path.name
        item.add_marker(pytest.mark.xdist_group(SHARED_PROGRAMS.get(name, name)))
