"""The README's "In your own JAX code" examples run as written (the slow tier: they compile programs of their own)."""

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
    examples = _examples()
    assert len(examples) == 2
    assert (
        "swarm_step" in examples[0]
        and "known_particle" in examples[0]
        and "jax.vmap" in examples[0]
    )
    assert "jax.grad" in examples[1]


@pytest.mark.slow
def test_the_readme_examples_run_and_do_what_they_say():
    namespace: dict = {}
    for example in _examples():  # one namespace: the second example uses the first one's plan
        exec(compile(example, str(README), "exec"), namespace)
    history = np.asarray(namespace["history"])
    assert np.array_equal(np.minimum.accumulate(history), history) and np.isfinite(
        history[-1]
    )  # never rises
    assert float(namespace["plan"].best_cost) == history[-1]
    costs = np.asarray(namespace["costs"])
    assert costs.shape == (5,) and np.isfinite(costs).all() and len(np.unique(costs)) > 1
