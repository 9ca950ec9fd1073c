"""The package's shape: few top-level modules, layers importing only downwards, the public names."""

import ast
import importlib.util
from pathlib import Path

import spso_jax

PACKAGE = Path(spso_jax.__file__).resolve().parent
# Lower layers never import upper ones; the top-level utilities import no subpackage.
LAYERS = ("problem", "optimizers", "flight", "batching", "suite", "app")
UTILITIES = ("_xla", "validation", "files")
FACADE = ("__init__", "__main__")  # spso_jax itself re-exports every layer
# spso_jax.configs, the Hydra configs' package (configs/ in a checkout), registers the app's schema
APP_PACKAGES = ("configs",)
PUBLIC = (
    "spso pso ga get_optimizer OPTIMIZERS paper_scenario christmas_terrain path_cost cost_terms "
    "decode_spherical plan_dynamic run_flights run_plans make_scenario Scenario load_geotiff "
    "synthetic_terrain swarm_init swarm_step"
).split()


def _module_name(path: Path) -> str:
    """``spso_jax.problem.cost`` of spso_jax/problem/cost.py (a package's name for its __init__)."""
    parts = ("spso_jax", *path.relative_to(PACKAGE).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}
MODULES.update(
    {
        f"spso_jax.{name}": Path(importlib.util.find_spec(f"spso_jax.{name}").origin)
        for name in APP_PACKAGES
    }
)


def _layer(module: str) -> int | None:
    """The layer of a module of the package: 0 for the top-level utilities, 1 + the index in
    LAYERS for a subpackage's; None for the package itself (the facade) and other packages."""
    parts = module.split(".")
    if parts[0] != "spso_jax" or len(parts) == 1:
        return None
    if parts[1] in LAYERS:
        return 1 + LAYERS.index(parts[1])
    if parts[1] in APP_PACKAGES:
        return len(LAYERS)
    return 0 if parts[1] in UTILITIES else None


def _imported(module: str, path: Path) -> set[str]:
    """Every module ``module`` imports, relative or absolute, at its top or inside functions.

    ``from X import name`` counts ``X.name`` where that is a module of the package, ``X`` otherwise.
    """
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module
            for alias in node.names:
                name = f"{source}.{alias.name}"
                found.add(name if name in MODULES else source)
    return found


def test_the_package_folder_holds_few_modules():
    top = sorted(path.name for path in PACKAGE.glob("*.py") if path.stem not in FACADE)
    assert len(top) <= 8, f"{len(top)} modules directly in spso_jax/: {top}"


def _upward(module: str, path: Path) -> list[str]:
    """``module -> imported`` for each import of ``path`` from a higher layer than ``module``'s."""
    layer = _layer(module)
    pairs = []
    for imported in sorted(_imported(module, path)):
        if imported == "spso_jax" or imported.startswith("spso_jax."):
            target = _layer(imported)
            # the facade re-exports every layer: importing it is importing the top one
            if target is None or target > layer:
                pairs.append(f"{module} -> {imported}")
    return pairs


def test_the_import_check_finds_upward_imports_wherever_they_are(tmp_path):
    # a check that finds nothing must be able to find something: relative and absolute imports,
    # at the top and inside a function, of a module placed in problem/
    source = tmp_path / "cost.py"
    source.write_text(
        "from ..files import write_atomic\n"
        "from . import geometry\n"
        "from .paths import decode_spherical\n"
        "def f():\n"
        "    from ..flight import dynamic\n"
        "    import spso_jax.app.cli\n"
        "    from .. import plan_dynamic\n"
    )
    module = "spso_jax.problem.cost"
    assert _imported(module, source) == {
        "spso_jax",
        "spso_jax.files",
        "spso_jax.problem.geometry",
        "spso_jax.problem.paths",
        "spso_jax.flight.dynamic",
        "spso_jax.app.cli",
    }
    assert _upward(module, source) == [
        f"{module} -> spso_jax",
        f"{module} -> spso_jax.app.cli",
        f"{module} -> spso_jax.flight.dynamic",
    ]


def test_layers_import_only_downwards():
    upward = [
        pair
        for module, path in MODULES.items()
        if _layer(module) is not None  # not the facade, spso_jax/__init__.py and __main__.py
        for pair in _upward(module, path)
    ]
    assert upward == [], "imports from a higher layer:\n" + "\n".join(upward)


def test_top_level_utilities_import_no_subpackage():
    imports = {
        module: sorted(
            imported
            for imported in _imported(module, MODULES[module])
            if imported == "spso_jax" or imported.startswith("spso_jax.")
        )
        for module in (f"spso_jax.{name}" for name in UTILITIES)
    }
    offending = {
        module: [name for name in names if _layer(name) != 0] for module, names in imports.items()
    }
    assert all(names == [] for names in offending.values()), offending


def test_every_layer_and_utility_is_present():
    # the layer map above names folders and modules that exist: a renamed one fails here
    for name in LAYERS:
        assert (PACKAGE / name / "__init__.py").is_file(), name
    for name in UTILITIES:
        assert (PACKAGE / f"{name}.py").is_file(), name


def test_public_names_are_importable_from_the_package():
    missing = [name for name in PUBLIC if getattr(spso_jax, name, None) is None]
    assert missing == [], f"not importable from spso_jax: {missing}"
    namespace = {}
    exec(f"from spso_jax import {', '.join(PUBLIC)}", namespace)  # the import statement itself
    assert all(namespace[name] is getattr(spso_jax, name) for name in PUBLIC)
