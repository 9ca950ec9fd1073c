"""Two evosax 0.3 strategies whose steps run here without their large intermediates: same updates.

evosax's xNES forms the (P, D, D) outer products of its samples to weight them by fitness, and
its DifferentialEvolution draws each member's three partners with ``jax.random.choice`` over a
P-vector of probabilities, P x P draws a generation. On the leaderboard's 500 x 200 plans these
took 4 to 7 times the other strategies' time (docs/suite.md). The classes below change only that:

- :class:`XNES`: the fitness-weighted sum of ``z z^T`` as one (D, P) x (P, D) product, the same
  sum in another order (equal within float rounding);
- :class:`DifferentialEvolution`: each partner drawn uniformly from the members it may be, by one
  integer draw shifted past the excluded members (:func:`index_excluding`): the distribution of
  evosax's ``choice`` with zero weights on them, at O(1) a partner.

Everything else (parameters, state, fitness shaping, the other steps) is evosax's own.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax
from evosax.algorithms import DifferentialEvolution as _EvosaxDifferentialEvolution
from evosax.algorithms import xNES as _EvosaxXNES


def index_excluding(key: jax.Array, excluded: jax.Array, size: int) -> jax.Array:
    """An index drawn uniformly from ``[0, size)`` without the ``excluded`` ones.

    Args:
      key: PRNG key.
      excluded: (k,) int, distinct indices to leave out; an entry >= ``size`` leaves out nothing.
      size: the number of indices, static; more than the excluded ones in range.

    Returns:
      () int32: a uniform draw among the ``size - k'`` indices left (k' the excluded in range).
    """
    excluded = jnp.sort(excluded)
    index = jax.random.randint(key, (), 0, size - jnp.sum(excluded < size))
    for k in range(excluded.shape[0]):  # shift past each excluded index at or below it, in order
        index = index + (index >= excluded[k])
    return index


class XNES(_EvosaxXNES):
    """evosax's xNES with its gradient of the shape matrix as one matrix product."""

    def _tell(self, key, population, fitness, state, params):
        """evosax's xNES update, with ``sum_i f_i (z_i z_i^T - I)`` as ``(f z)^T z - sum(f) I``."""
        grad_mean = -state.std * state.B @ jnp.dot(fitness, state.z)
        updates, opt_state = self.optimizer.update(grad_mean, state.opt_state, state.mean)
        mean = optax.apply_updates(state.mean, updates)
        eye = jnp.eye(self.num_dims)
        grad_m = (state.z * fitness[:, None]).T @ state.z - jnp.sum(fitness) * eye
        grad_std = jnp.trace(grad_m) / self.num_dims
        std = state.std * jnp.exp(0.5 * state.lr_std * grad_std)
        shape = state.B * jnp.exp(0.5 * params.lr_B * (grad_m - grad_std * eye))
        return state.replace(mean=mean, std=std, opt_state=opt_state, B=shape)


class DifferentialEvolution(_EvosaxDifferentialEvolution):
    """evosax's DE/rand/1/bin (DE/best/1/bin with elitism), partners drawn at O(1) each."""

    def _ask(self, key, state, params):
        """evosax's DE trial vectors: base ``a`` (the best with elitism, else another member),
        difference partners ``b != c`` among the members other than the target and ``a``, and
        binomial crossover with one dimension forced."""
        size = self.population_size
        member_keys = jax.random.split(key, size)
        dither_key = jax.random.fold_in(key, size)
        best_index = jnp.argmin(state.fitness)

        def dithered(key):
            return jax.random.uniform(
                jax.random.fold_in(key, state.generation_counter),
                (),
                minval=params.differential_weight_min,
                maxval=params.differential_weight_max,
            )

        weight = jax.lax.cond(
            params.differential_weight_min < params.differential_weight_max,
            dithered,
            lambda _: params.differential_weight,
            dither_key,
        )

        def trial(key, member):
            key_a, key_forced, key_mask, key_partners = jax.random.split(key, 4)
            base_index = index_excluding(key_a, member[None], size)
            base_index = jnp.where(params.elitism, best_index, base_index)
            forced = jax.nn.one_hot(jax.random.choice(key_forced, self.num_dims), self.num_dims)
            uniform = jax.random.uniform(key_mask, (self.num_dims,))
            mask = jnp.logical_or(uniform < params.crossover_rate, forced)
            # the base is left out once: with elitism it may be the target itself
            other_base = jnp.where(base_index == member, size, base_index)
            vector = state.population[base_index]
            for _ in range(self.num_diff):
                key_partners, key_b, key_c = jax.random.split(key_partners, 3)
                b = index_excluding(key_b, jnp.stack([member, other_base]), size)
                c = index_excluding(key_c, jnp.stack([member, other_base, b]), size)
                difference = state.population[b] - state.population[c]
                vector = jnp.where(mask, vector + weight * difference, state.population[member])
            return vector

        return jax.vmap(trial)(member_keys, jnp.arange(size)), state


# The strategies of evosax.algorithms that run with the steps above, by their evosax names.
STEPS = {"xNES": XNES, "DifferentialEvolution": DifferentialEvolution}
