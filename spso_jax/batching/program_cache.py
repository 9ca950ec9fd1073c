"""Traced programs kept on disk as serialized ``jax.export`` modules: a later run skips tracing."""

from __future__ import annotations

import functools
import hashlib
import logging
from collections.abc import Callable
from pathlib import Path

import jax
import numpy as np

from ..files import write_atomic

_LOG = logging.getLogger(__name__)
_PLAIN = (str, int, float, bool, type(None))
# JAX's settings that change what a traced program computes
_TRACING_FLAGS = (
    "jax_enable_x64",
    "jax_default_prng_impl",
    "jax_threefry_partitionable",
    "jax_default_matmul_precision",
)


@functools.cache
def _serializable(pytrees: tuple[type, ...]) -> bool:
    """Registers ``pytrees`` (NamedTuple types) with ``jax.export`` once; False where serialization
    is unavailable."""
    try:
        import flatbuffers  # noqa: F401  (jax.export's serialization needs it)

        for pytree in pytrees:
            jax.export.register_namedtuple_serialization(
                pytree, serialized_name=f"spso_jax.{pytree.__name__}"
            )
    except (ImportError, AttributeError) as missing:
        _LOG.info("traced programs are not cached: %s", missing)
        return False
    return True


LIBRARY = Path(__file__).resolve().parents[1]


@functools.cache
def library_digest(root: Path = LIBRARY) -> str:
    """sha256 of the library's Python sources under ``root`` (the application, ``app/``, left out):
    any change to them is a new program."""
    digest = hashlib.sha256()
    for source in sorted(root.rglob("*.py")):
        relative = source.relative_to(root)
        if relative.parts[0] == "app":
            continue
        digest.update(relative.as_posix().encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()


def _plain(value) -> bool:
    """Whether ``value`` is made of strings, numbers, booleans and None only.

    Such a value's repr is its identity, so it can go into a cache key.
    """
    if isinstance(value, (tuple, list)):
        return all(_plain(item) for item in value)
    return isinstance(value, _PLAIN)


def program_key(name: str, static: dict, arguments: tuple) -> str | None:
    """The cache key of ``name`` traced with ``static`` settings on ``arguments``.

    The key holds the library's sources (not ``app/``), JAX's version and configuration, the
    devices, the static settings, and each argument's tree structure, shape, dtype and sharding
    (not its values: a traced program does not depend on them). A static setting that is not
    plain data (a callable, an array) makes the program uncacheable: the key is then None.
    """
    if not _plain(tuple(static.values())):
        return None
    structure, leaves = argument_signature(arguments)
    parts = [
        name,
        library_digest(),
        jax.__version__,
        np.__version__,
        repr(sorted(static.items())),
        str(structure),
        repr([getattr(jax.config, flag, None) for flag in _TRACING_FLAGS]),
        repr([(device.platform, device.id) for device in jax.devices()]),
    ]
    parts += [f"{kind} {sharding}" for kind, sharding in leaves]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def argument_signature(arguments: tuple) -> tuple:
    """What a traced program depends on in its arguments (hashable): their tree structure, and
    each leaf's type (shape and dtype) and sharding, not its values."""
    leaves, structure = jax.tree_util.tree_flatten(arguments)
    return structure, tuple((jax.typeof(leaf), getattr(leaf, "sharding", None)) for leaf in leaves)


def lower_cached(
    function: Callable,
    static: dict,
    arguments: tuple,
    directory: Path | None,
    pytrees: tuple[type, ...] = (),
):
    """``function.lower(*arguments, **static)``, through a traced program kept in ``directory``.

    The first call traces ``function`` with ``jax.export``, writes the serialized program to
    ``directory / NAME-KEY.jaxexport`` (NAME the function's; atomically) and lowers it; a later
    call with the same key reads it back and lowers it without tracing. Either way the same
    module is lowered, so that JAX's persistent compilation cache holds it for the next run.
    Without a directory, for an uncacheable key, or where the program cannot be exported or
    read, ``function`` is lowered as usual: the cache never stops a run.

    Args:
      function: a ``jax.jit`` function taking ``*arguments`` and ``**static``; its name names
        the file and the compiled module (``jit_NAME``, as when it is lowered directly).
      static: its static keyword arguments.
      arguments: its array arguments (pytrees of the package's types).
      directory: the cache folder, or None.
      pytrees: the NamedTuple types in the arguments and results, registered for serialization
        under ``spso_jax.NAME``.

    Returns:
      A ``jax.stages.Lowered``.
    """
    name = function.__name__
    key = (
        program_key(name, static, arguments)
        if directory is not None and _serializable(tuple(pytrees))
        else None
    )
    if key is None:
        return function.lower(*arguments, **static)
    path = Path(directory) / f"{name}-{key[:32]}.jaxexport"
    exported = None
    if path.exists():
        try:
            exported = jax.export.deserialize(bytearray(path.read_bytes()))
        except Exception as error:  # noqa: BLE001  (a truncated or foreign file: trace again)
            _LOG.warning("traced program %s unreadable (%s): tracing again", path, error)
    if exported is None:
        try:
            exported = jax.export.export(jax.jit(functools.partial(function, **static)))(*arguments)
            blob = exported.serialize()
        except Exception as error:  # noqa: BLE001  (host callbacks, for example, cannot be exported)
            _LOG.info("program %s not cached: %s", name, error)
            return function.lower(*arguments, **static)
        write_atomic(path, bytes(blob))

    def program(*batch):
        return exported.call(*batch)

    program.__name__ = program.__qualname__ = name
    return jax.jit(program).lower(*arguments)
