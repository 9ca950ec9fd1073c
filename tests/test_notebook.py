"""The quick-start notebook: it runs top to bottom, draws its figures, and stays clean and in sync.

The notebook is executed once per session with nbclient on its smoke-test budgets (the slow
tier, ``-m slow``): the kernel gets ``SPSO_JAX_QUICK=1`` in its environment, which the notebook's
budget cell reads. The kernel is the ``python3`` kernel of this interpreter (ipykernel's
kernelspec runs ``python``, which jupyter_client replaces by ``sys.executable``; a test checks
it).

Nearly all of the run time is XLA compiling the notebook's four programs (static plan, dynamic
flight, study, weight sweep), so the kernel also gets :data:`FAST_COMPILE` in ``XLA_FLAGS``: less
LLVM optimisation of the CPU code, which compiles faster and computes the same thing.
"""

import ast
import base64
import io
import os
import re
import sys
from pathlib import Path

import ipykernel  # noqa: F401  (the kernel nbclient starts; these four come with the [test] extra)
import jupytext
import nbclient
import nbformat
import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
NOTEBOOK = NOTEBOOKS / "quickstart.ipynb"
TWIN = NOTEBOOKS / "quickstart.py"
CELL_TIMEOUT = 300  # seconds per cell: ample, so that a busy machine's slow compiles still pass
QUICK_WEIGHTS = 4  # N_WEIGHTS under SPSO_JAX_QUICK=1 (the notebook's budget cell)
FIGURES = 5  # 3-D path, checkpoint panels, convergence, mean costs, weight sweep
FAST_COMPILE = "--xla_backend_optimization_level=0 --xla_llvm_disable_expensive_passes=true"
INTERPRETER_PROBE = "import sys; print('interpreter:', sys.executable)"


def code_cells(notebook):
    """The notebook's code cells, in order."""
    return [cell for cell in notebook.cells if cell.cell_type == "code"]


def stream_text(cell) -> str:
    """Everything the cell printed (its stream outputs), joined."""
    return "".join(out.get("text", "") for out in cell.outputs if out.output_type == "stream")


def shows_figure(cell) -> bool:
    """Whether the cell ends in an expression that is a figure: a plot_* call or ``fig``."""
    code = "\n".join(line for line in cell.source.splitlines() if not line.lstrip().startswith("%"))
    body = ast.parse(code).body
    if not body or not isinstance(body[-1], ast.Expr):
        return False
    value = body[-1].value
    if isinstance(value, ast.Call) and isinstance(value.func, ast.Name):
        return value.func.id.startswith("plot_")
    return isinstance(value, ast.Name) and value.id == "fig"


@pytest.fixture(scope="module")
def executed():
    """The notebook executed top to bottom with the smoke-test budgets, and what its kernel's
    interpreter is (printed by a probe cell appended to the run, then removed)."""
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    notebook.cells.append(nbformat.v4.new_code_cell(INTERPRETER_PROBE))
    env = dict(os.environ, SPSO_JAX_QUICK="1")
    # the caller's XLA_FLAGS come last, so they win
    env["XLA_FLAGS"] = " ".join(filter(None, [FAST_COMPILE, os.environ.get("XLA_FLAGS")]))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    client = nbclient.NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    client.execute(env=env)  # raises CellExecutionError, naming the cell, if any cell fails
    probe = notebook.cells.pop()
    return notebook, stream_text(probe).split("interpreter:", 1)[1].strip()


@pytest.mark.slow
def test_notebook_runs_without_errors(executed):
    notebook, _ = executed
    for cell in code_cells(notebook):
        assert not [out for out in cell.outputs if out.output_type == "error"], cell.source
        assert "Traceback" not in stream_text(cell), cell.source


@pytest.mark.slow
def test_kernel_runs_this_interpreter(executed):
    _, interpreter = executed
    assert Path(interpreter).resolve() == Path(sys.executable).resolve()


@pytest.mark.slow
def test_every_figure_is_displayed_once_as_an_image(executed):
    notebook, _ = executed
    figure_cells = [cell for cell in code_cells(notebook) if shows_figure(cell)]
    assert len(figure_cells) == FIGURES
    images = 0
    for cell in code_cells(notebook):
        pngs = [
            out["data"]["image/png"] for out in cell.outputs if "image/png" in out.get("data", {})
        ]
        assert len(pngs) == (1 if cell in figure_cells else 0), cell.source
        for png in pngs:
            image = Image.open(io.BytesIO(base64.b64decode(png))).convert("L")
            image = np.asarray(image, np.float64)
            assert min(image.shape) > 200 and image.std() > 1.0, "a blank or tiny figure"
            images += 1
    assert images == FIGURES


def sweep_rows(notebook):
    """Rows (b2, F, J1, J2, J3, J4) of the weight-sweep table printed in step 5."""
    for cell in code_cells(notebook):
        text = stream_text(cell)
        if re.search(r"^\s*b2\s+best F", text, re.M):
            lines = text.split("best F", 1)[1].splitlines()[1:]
            return np.array([[float(v) for v in line.split()] for line in lines if line.strip()])
    pytest.fail("the weight-sweep table was not printed")


@pytest.mark.slow
def test_weight_sweep_table_is_complete_and_consistent(executed):
    notebook, _ = executed
    rows = sweep_rows(notebook)
    assert rows.shape == (QUICK_WEIGHTS, 6)
    b2, cost, terms = rows[:, 0], rows[:, 1], rows[:, 2:]
    np.testing.assert_allclose(b2, np.geomspace(0.1, 1000.0, QUICK_WEIGHTS), atol=0.006)
    assert np.isfinite(cost).all() and np.isfinite(terms).all()
    # each row's cost uses its own b2 (the vmapped weight reached the solver): base weights
    # (1, b2, 10, 1); rows are means over runs, and F is linear in the terms; the tolerance
    # covers the table's rounding
    weights = np.stack([np.ones_like(b2), b2, np.full_like(b2, 10.0), np.ones_like(b2)], axis=1)
    np.testing.assert_allclose(cost, np.sum(weights * terms, axis=1), rtol=1e-4, atol=0.1)


@pytest.mark.slow
def test_study_table_has_one_row_per_case_and_radius(executed):
    notebook, _ = executed
    text = next(stream_text(c) for c in code_cells(notebook) if "mean clearance" in stream_text(c))
    shape = re.search(r"checkpoint costs: \((\d+), (\d+), (\d+), (\d+)\)", text)
    # cases, radii, runs and checkpoints of the smoke-test budgets
    assert shape and tuple(map(int, shape.groups())) == (2, 2, 2, 3)
    table = text.split("mean clearance", 1)[1]
    rows = [line.split() for line in table.splitlines() if line.strip()]
    assert [(case, float(radius)) for case, radius, *_ in rows] == [
        ("base", 50.0),
        ("base", 100.0),
        ("safer", 50.0),
        ("safer", 100.0),
    ]


def test_committed_notebook_has_no_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(notebook)
    for cell in code_cells(notebook):
        assert cell.outputs == [] and cell.execution_count is None, cell.source


def test_notebook_and_py_twin_have_the_same_cells():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    twin = jupytext.read(TWIN)
    cells = [(cell.cell_type, cell.source) for cell in notebook.cells]
    assert cells == [(cell.cell_type, cell.source) for cell in twin.cells]
