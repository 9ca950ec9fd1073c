"""The README's examples run as written (the slow tier: they compile programs of their own)."""

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _examples() -> list[str]:
    """The python blocks that follow a ``<!-- readme-example -->`` marker, in order."""
    return re.findall(
        r"<!-- readme-example -->\n```python\n(.*?)```", README.read_text(), flags=re.S
    )


def test_the_readme_marks_its_examples():
    first, second = _examples()  # exactly two
    # the library's API: a plan, a vmapped batch, a warm start and a dynamic flight
    assert all(name in first for name in ("spso(", "jax.vmap", "warm_start=", "plan_dynamic("))
    assert len([line for line in first.splitlines() if line.strip()]) <= 10
    # init and step by hand, a warm start, the generic driver under vmap, the gradient
    for name in ("swarm_init", "swarm_step", "warm_start=", "run_algorithm", "jax.grad"):
        assert name in second


@pytest.mark.slow
def test_the_readme_examples_run_and_do_what_they_say():
    namespace: dict = {}
    for example in _examples():  # one namespace: the second example uses the first's scenario
        exec(compile(example, str(README), "exec"), namespace)
    plan, warm, flight = namespace["plan"], namespace["warm"], namespace["flight"]
    assert np.isfinite(float(plan.best_cost))
    # the warm start is never worse than its path (the path's cost within float32 rounding)
    assert float(warm.best_cost) <= float(plan.best_cost) * (1 + 1e-4)
    costs = np.asarray(namespace["costs"])
    assert costs.shape == (10,) and np.isfinite(costs).all() and len(np.unique(costs)) > 1
    assert np.asarray(flight.checkpoint_costs).shape == (8,)
    # a feasible flight flew finite plans only
    assert not bool(flight.feasible) or np.isfinite(flight.checkpoint_costs).all()
    history = np.asarray(namespace["history"])
    assert np.array_equal(np.minimum.accumulate(history), history) and np.isfinite(history[-1])
    assert float(namespace["stepped"].best_cost) == history[-1]
    c1_costs = np.asarray(namespace["c1_costs"])
    assert c1_costs.shape == (5,) and np.isfinite(c1_costs).all() and len(np.unique(c1_costs)) > 1
    gradient = np.asarray(namespace["gradient"])
    assert gradient.shape == np.shape(namespace["stepped"].best_omega)
    assert np.isfinite(gradient).all()
