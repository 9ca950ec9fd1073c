"""Studies in chunks: fixed-size slices of a batch run one after another through one program.

A chunk's members are independent runs, so a run's outcome is the same bitwise whatever the
chunk it falls in (``tests/test_chunks.py``). Peak memory is set by the chunk, not by the study,
and each chunk is small enough to stay in a CPU's caches or large enough to fill a GPU.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..validation import check_int
from .sharding import spread_over_devices

# Flights a CPU device runs at once by default: 4 to 64 a device were measured against each
# other (docs/performance.md, "Studies of any size"); more leave the caches and wait on the
# chunk's slowest fallback search.
CPU_MEMBERS_PER_DEVICE = 8
# At most this many members an accelerator by default, so that progress lines and resumable
# chunks still come every few seconds; memory usually allows fewer.
MAX_MEMBERS_PER_ACCELERATOR = 8192
# A chunk may take this share of the memory the device has free.
MEMORY_SHARE = 0.5
# Bytes a member holds while it runs: per particle and free node of its plans, and per iteration
# of each plan (its best costs are kept). XLA's memory analysis of the compiled flights, 500 and
# 100 particles, 8 and 18 nodes, 20 and 200 iterations, gave SPSO 77-93, the GA 134-136 and
# evosax's CMA-ES 151-159 bytes per particle and node, and 10-12 per plan and iteration; the
# estimate takes the largest, so that a chunk it allows fits whatever the optimiser.
BYTES_PER_NODE = 160
BYTES_PER_ITERATION = 12


class Chunk(NamedTuple):
    """One chunk: members ``start`` to ``stop`` of the batch (``stop - start`` real members)."""

    index: int
    start: int
    stop: int


def chunk_bounds(count: int, chunk_size: int) -> list[Chunk]:
    """The chunks of a batch of ``count`` members, each of at most ``chunk_size``."""
    return [
        Chunk(index, start, min(start + chunk_size, count))
        for index, start in enumerate(range(0, count, chunk_size))
    ]


def host_members(members):
    """``members`` with every leaf on the host as NumPy, PRNG keys as ``(key data, impl)``, so
    that slicing and padding chunks compiles nothing (:func:`chunk_members`)."""

    def to_host(leaf):
        if jax.dtypes.issubdtype(leaf.dtype, jax.dtypes.prng_key):
            return _Keys(np.asarray(jax.random.key_data(leaf)), jax.random.key_impl(leaf))
        return np.asarray(leaf)

    return tuple(to_host(leaf) for leaf in members)


class _Keys(NamedTuple):
    data: np.ndarray
    impl: object


def chunk_members(members, chunk: Chunk, chunk_size: int) -> tuple:
    """The chunk's slice of ``members`` (arrays leading with the batch axis, or
    :func:`host_members`), padded to ``chunk_size`` with copies of its first member, so that
    every chunk has one shape."""
    padding = chunk_size - (chunk.stop - chunk.start)

    def piece(leaf):
        part = np.asarray(leaf[chunk.start : chunk.stop])
        return np.concatenate([part, np.repeat(part[:1], padding, axis=0)]) if padding else part

    return tuple(
        jax.random.wrap_key_data(piece(leaf.data), impl=leaf.impl)
        if isinstance(leaf, _Keys)
        else piece(leaf)
        for leaf in (host_members(members) if not _on_host(members) else members)
    )


def _on_host(members) -> bool:
    return all(isinstance(leaf, (np.ndarray, _Keys)) for leaf in members)


def member_bytes(*, population: int, nodes: int, iterations: int, plans: int = 1) -> int:
    """Estimated bytes one member (a flight or a static plan) holds while it runs.

    Args:
      population: particles (individuals) of each plan.
      nodes: free nodes of each plan (a flight: W - 2).
      iterations: iterations of each plan (their best costs are kept).
      plans: plans the member makes (a flight: W - 2 checkpoints).
    """
    working = BYTES_PER_NODE * population * max(nodes, 1)
    return working + BYTES_PER_ITERATION * iterations * plans


def free_memory(device=None) -> int:
    """Bytes the device can still give a program: a GPU's free memory, or the host's available
    memory for a CPU device (``/proc/meminfo``'s MemAvailable where there is one)."""
    device = device or jax.local_devices()[0]
    stats = device.memory_stats() if device.platform != "cpu" else None
    if stats and "bytes_limit" in stats:
        return int(stats["bytes_limit"] - stats.get("bytes_in_use", 0))
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")


def resolve_chunk_size(chunk_size: int | None, count: int, per_member: int) -> int:
    """The members of a chunk: ``chunk_size``, or the default for this machine when None.

    The default is :data:`CPU_MEMBERS_PER_DEVICE` a device on CPUs; on accelerators as many as
    :data:`MEMORY_SHARE` of the free memory holds, at most
    :data:`MAX_MEMBERS_PER_ACCELERATOR` a device; never more than ``count``. A chunk that
    cannot fit in the free memory is refused before anything is compiled.

    Args:
      chunk_size: None, or the members of a chunk, >= 1.
      count: the batch's members, >= 1.
      per_member: bytes one member holds (:func:`member_bytes`).

    Raises:
      ValueError: naming ``chunk_size`` (or the sizes, when a single member cannot fit).
    """
    devices = jax.local_devices()
    on_cpu = devices[0].platform == "cpu"
    # CPU devices share the host's memory; accelerators have their own
    budget = int(MEMORY_SHARE * free_memory(devices[0])) * (1 if on_cpu else len(devices))
    fits = budget // max(per_member, 1)
    if fits < 1:
        raise ValueError(
            f"population, n_nodes, iterations: one run needs about {_gib(per_member)}, more than "
            f"the {_gib(budget)} this machine can give a chunk"
        )
    if chunk_size is None:
        per_device = CPU_MEMBERS_PER_DEVICE if on_cpu else MAX_MEMBERS_PER_ACCELERATOR
        return max(1, min(per_device * len(devices), count, fits))
    chunk_size = check_int("chunk_size", chunk_size, 1)
    if chunk_size * per_member > budget:
        raise ValueError(
            f"chunk_size must be at most {fits} here: a chunk of {chunk_size} needs about "
            f"{_gib(chunk_size * per_member)}, more than the {_gib(budget)} free for it"
        )
    return min(chunk_size, count)


def _gib(size: float) -> str:
    return f"{size / 2**30:.2f} GiB" if size >= 2**27 else f"{size / 2**20:.0f} MiB"


def run_chunks(
    compiled, shared: tuple, members, chunk_size: int, chunks=None, stop=None, spread=True
) -> Iterator:
    """Runs ``chunks`` (default: all) of ``members`` through ``compiled``, one after another.

    The next chunk is dispatched before the current one's result is handed over, so that the
    host's work on a result overlaps the next chunk's run. Once ``stop()`` is true no chunk is
    dispatched, and the one already running is still handed over.

    Args:
      compiled: the program of one chunk: ``compiled(*chunk_arguments, *shared)``.
      shared: its replicated arguments (scenario, coefficients).
      members: the per-member arguments, each leading with the batch axis.
      chunk_size: members of every chunk (the last is padded).
      chunks: the :class:`Chunk` list to run; default every chunk of the batch.
      stop: None, or a callable asked before each dispatch.
      spread: split each chunk across the local devices (False: the program runs on one).

    Yields:
      ``(chunk, result)``: the result of the chunk's real members, NumPy leaves.
    """
    members = host_members(members)
    count = len(members[0].data if isinstance(members[0], _Keys) else members[0])
    chunks = chunk_bounds(count, chunk_size) if chunks is None else list(chunks)

    def dispatch(chunk):
        arguments = chunk_members(members, chunk, chunk_size)
        if spread:
            arguments, _ = spread_over_devices(arguments)
        return chunk, compiled(*arguments, *shared)

    def handed_over(chunk, result):
        real = chunk.stop - chunk.start
        return chunk, jax.tree.map(lambda leaf: leaf[:real], jax.device_get(result))

    pending = None
    for chunk in chunks:
        if stop is not None and stop():
            break
        started = dispatch(chunk)
        if pending is not None:
            yield handed_over(*pending)
        pending = started
    if pending is not None:
        yield handed_over(*pending)


def concatenated(results: list):
    """Chunk results (NumPy leaves) joined along the batch axis, as JAX arrays."""
    return jax.tree.map(lambda *leaves: jnp.asarray(np.concatenate(leaves)), *results)
