"""Traced programs kept on disk: a second lowering skips tracing and computes bitwise the same."""

import shutil
from pathlib import Path

import jax
import numpy as np
import pytest

import spso_jax
from spso_jax import paper_scenario, synthetic_terrain
from spso_jax.batching import program_cache, study
from spso_jax.batching.program_cache import library_digest, lower_cached, program_key

SETTINGS = dict(n_nodes=3, population=12, iterations=3)
PLANS = dict(optimizer="spso", **SETTINGS)


@pytest.fixture(scope="module")
def scenario():
    return paper_scenario(synthetic_terrain(), "base")


def _run(batch):
    return jax.tree.map(np.asarray, batch.compile()(*batch.arguments))


def _inputs(scenario, runs=2):
    return (
        jax.random.split(jax.random.key(4), runs),
        np.tile(np.asarray(scenario.weights), (runs, 1)),
        scenario,
    )


def test_second_lowering_reads_the_program_instead_of_tracing(scenario, tmp_path, monkeypatch):
    first = study.lower_plans(*_inputs(scenario), program_cache=tmp_path, **PLANS)
    (kept,) = tmp_path.glob("_plans-*.jaxexport")
    exports = []
    monkeypatch.setattr(
        jax.export, "export", lambda *a, **k: exports.append(a) or pytest.fail("traced again")
    )

    def no_tracing(*args, **kwargs):
        raise AssertionError("the plans were traced again")

    monkeypatch.setitem(study.OPTIMIZERS, "spso", no_tracing)
    again = study.lower_plans(*_inputs(scenario), program_cache=tmp_path, **PLANS)
    monkeypatch.undo()
    assert exports == [] and list(tmp_path.iterdir()) == [kept]
    assert (
        again.lowered.as_text() == first.lowered.as_text()
    )  # the module JAX's compilation cache keeps


@pytest.mark.slow  # two plan programs compiled
def test_a_kept_program_computes_what_the_traced_one_does(scenario, tmp_path):
    study.lower_plans(*_inputs(scenario), program_cache=tmp_path, **PLANS)
    again = study.lower_plans(*_inputs(scenario), program_cache=tmp_path, **PLANS)  # read back
    direct = study.lower_plans(*_inputs(scenario), **PLANS)  # traced, no cache
    kept_result, traced_result = _run(again), _run(direct)
    assert type(kept_result).__name__ == "PlanResult" and kept_result.best_points.shape == (2, 5, 3)
    jax.tree.map(np.testing.assert_array_equal, kept_result, traced_result)  # structure too


def test_other_settings_and_shapes_are_other_programs(scenario, tmp_path):
    keys, weights, _ = _inputs(scenario)
    arguments, static, _ = study._plan_arguments(keys, weights, scenario, "spso", SETTINGS)
    key = program_key("_plans", static, arguments)
    assert key == program_key("_plans", static, arguments)
    assert key != program_key("_plans", {**static, "settings": (("iterations", 4),)}, arguments)
    wider, _, _ = study._plan_arguments(*_inputs(scenario, runs=3)[:2], scenario, "spso", SETTINGS)
    assert program_key("_plans", static, wider) != key
    partitionable = (
        jax.config.jax_threefry_partitionable
    )  # a setting that changes the random bits drawn
    try:
        jax.config.update("jax_threefry_partitionable", not partitionable)
        assert program_key("_plans", static, arguments) != key
    finally:
        jax.config.update("jax_threefry_partitionable", partitionable)
    # a callable among the settings has no stable identity: such a program is never kept
    assert (
        program_key("_plans", {**static, "settings": (("inertia_schedule", abs),)}, arguments)
        is None
    )
    study.lower_plans(
        keys, weights, scenario, program_cache=tmp_path, inertia_schedule=lambda t: 0.5, **PLANS
    )
    assert list(tmp_path.iterdir()) == []


def test_an_unreadable_program_is_traced_and_written_again(scenario, tmp_path):
    first = study.lower_plans(*_inputs(scenario), program_cache=tmp_path, **PLANS)
    (kept,) = tmp_path.glob("_plans-*.jaxexport")
    size = kept.stat().st_size
    kept.write_bytes(b"not a program")
    again = study.lower_plans(*_inputs(scenario), program_cache=tmp_path, **PLANS)
    assert kept.stat().st_size == size and list(tmp_path.iterdir()) == [kept]
    assert again.lowered.as_text() == first.lowered.as_text()


def _copies_of_the_package(tmp_path, *names):
    """Copies of the package's folder (its sources) under ``tmp_path``, one a name."""
    package = Path(spso_jax.__file__).resolve().parent
    ignore = shutil.ignore_patterns("__pycache__", "data")
    return [shutil.copytree(package, tmp_path / name, ignore=ignore) for name in names]


def test_the_library_digest_follows_the_library_sources_not_the_app(tmp_path):
    base, problem, app, added = _copies_of_the_package(tmp_path, "base", "problem", "app", "added")
    with open(problem / "problem" / "cost.py", "a") as source:
        source.write("# one more line\n")
    with open(app / "app" / "cli.py", "a") as source:
        source.write("# one more line\n")
    (added / "problem" / "more.py").write_text("# a new module\n")
    digest = library_digest(base)
    assert len(digest) == 64 and digest == library_digest(tmp_path / "base")  # one copy, one digest
    assert library_digest(problem) != digest
    assert library_digest(added) != digest
    assert library_digest(app) == digest  # the application's sources are not the programs'


def test_a_new_library_digest_is_a_new_key(monkeypatch):
    arguments, static = (np.zeros(3, np.float32),), {"steps": 2}
    keys = []
    for digest in ("0" * 64, "1" * 64):
        monkeypatch.setattr(
            program_cache, "library_digest", lambda root=None, digest=digest: digest
        )
        keys.append(program_key("f", static, arguments))
    assert None not in keys and keys[0] != keys[1]
    assert program_key("f", static, arguments) == keys[1]  # the same digest, the same key


def test_a_changed_library_traces_the_program_anew(tmp_path, monkeypatch):
    @jax.jit
    def double(x):
        return 2 * x

    arguments = (np.arange(3, dtype=np.float32),)
    exports = []
    export = jax.export.export
    monkeypatch.setattr(jax.export, "export", lambda *a, **k: exports.append(1) or export(*a, **k))
    monkeypatch.setattr(program_cache, "library_digest", lambda root=None: "0" * 64)
    first = lower_cached(double, {}, arguments, tmp_path)
    lower_cached(double, {}, arguments, tmp_path)  # read back
    assert len(exports) == 1 and len(list(tmp_path.glob("double-*.jaxexport"))) == 1
    monkeypatch.setattr(program_cache, "library_digest", lambda root=None: "1" * 64)
    again = lower_cached(double, {}, arguments, tmp_path)
    assert len(exports) == 2 and len(list(tmp_path.glob("double-*.jaxexport"))) == 2
    assert again.as_text() == first.as_text()
