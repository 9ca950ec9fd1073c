"""Batches of independent runs over local devices: padding, sharding and one program per device."""

from __future__ import annotations

import os
from collections.abc import Callable

import jax
import jax.numpy as jnp


def usable_cores() -> int:
    """The CPU cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _mesh():
    devices = jax.local_devices()
    return jax.make_mesh(
        (len(devices),), ("batch",), axis_types=(jax.sharding.AxisType.Auto,), devices=devices
    )


def spread_over_devices(batch):
    """Shards a batch of independent runs over all local devices (a 1-D mesh), padding it evenly.

    The batch is padded with copies of its first member up to a multiple of the device count;
    :func:`drop_padding` removes it from the results. With one device nothing moves.

    Args:
      batch: a pytree of arrays with a leading (F,) batch axis.

    Returns:
      ``(sharded, F)``: the padded, sharded batch and the number of real members.
    """
    count = len(jax.tree_util.tree_leaves(batch)[0])
    devices = len(jax.local_devices())
    if devices == 1:
        return batch, count
    padding = (-count) % devices
    padded = jax.tree_util.tree_map(
        lambda leaf: (
            jnp.concatenate([leaf, jnp.repeat(leaf[:1], padding, axis=0)]) if padding else leaf
        ),
        batch,
    )
    sharding = jax.sharding.NamedSharding(_mesh(), jax.sharding.PartitionSpec("batch"))
    return jax.device_put(padded, sharding), count


def replicated(tree):
    """``tree`` copied onto every local device (for the arguments shared by a sharded batch)."""
    if len(jax.local_devices()) == 1:
        return tree
    return jax.device_put(tree, jax.sharding.NamedSharding(_mesh(), jax.sharding.PartitionSpec()))


def drop_padding(result, count: int):
    """The first ``count`` members of a batched result (drops the padding)."""
    if len(jax.tree_util.tree_leaves(result)[0]) == count:
        return result
    return jax.tree_util.tree_map(lambda leaf: leaf[:count], result)


def per_device(batched: Callable, batch_arguments: int) -> Callable:
    """``batched`` run by every device on its own shard of the batch, with no communication.

    ``batched`` takes ``batch_arguments`` arrays with a leading batch axis, then replicated ones.
    The runs are independent, and ``jax.shard_map`` says so: each device vmaps its own shard,
    whatever the optimiser's sorts and gathers, rather than leaving the batch to the automatic
    partitioner (``benchmarks/bench_sharding.py`` times the two). With one device nothing changes.
    """
    if len(jax.local_devices()) == 1:
        return batched
    batch, whole = jax.sharding.PartitionSpec("batch"), jax.sharding.PartitionSpec()

    def sharded(*arguments):
        specs = (batch,) * batch_arguments + (whole,) * (len(arguments) - batch_arguments)
        # no collectives inside, so no need to track which values vary across devices
        return jax.shard_map(
            batched, mesh=_mesh(), in_specs=specs, out_specs=batch, check_vma=False
        )(*arguments)

    return sharded
