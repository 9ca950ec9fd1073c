"""spso_jax._xla's XLA:CPU workarounds: the same values; carries batched like their references."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax._xla import batched_like, kept_apart, stored, unfoldable_one


def test_values_are_unchanged_and_follow_the_references_batching():
    carry = (jnp.arange(3.0), jnp.int32(-1), jnp.array([jnp.inf, jnp.nan]))
    references = (jnp.array([0.0, jnp.nan]), jnp.zeros((0, 2)))  # NaN and an empty leaf are fine
    same = batched_like(carry, references)
    for a, b in zip(same, carry, strict=True):
        np.testing.assert_array_equal(a, b)
        assert a.dtype == b.dtype
    # under vmap over the references the carry comes out batched: out_axes=None refuses it
    batched = jax.vmap(lambda r: batched_like(carry, (r, references[1])))(jnp.ones((4, 2)))
    for a, b in zip(batched, carry, strict=True):
        np.testing.assert_array_equal(a, np.broadcast_to(b, (4,) + b.shape))
    with pytest.raises(ValueError, match="out_axes"):
        jax.vmap(lambda r: batched_like(carry, r), out_axes=None)(jnp.ones((4, 2)))
    # ... and stays unbatched when no reference is batched
    plain = jax.vmap(lambda r: batched_like(carry, references), out_axes=None)(jnp.ones((4, 2)))
    np.testing.assert_array_equal(plain[0], carry[0])


def test_keys_pass_through_and_key_references_count():
    keys = jax.random.split(jax.random.key(0), 3)
    (key,) = batched_like((jax.random.key(1),), keys[0])
    assert jax.random.key_data(key).tolist() == jax.random.key_data(jax.random.key(1)).tolist()
    counts = jax.vmap(lambda k: batched_like(jnp.float32(2.0), k))(keys)
    np.testing.assert_array_equal(counts, [2.0, 2.0, 2.0])


def _loop(one_outside: bool):
    """A loop whose body reads ``stored(x)`` twice: ``one`` made outside the loop or inside it."""

    def run(x, count):
        outer = unfoldable_one(count, x.dtype)

        def body(_, x):
            one = outer if one_outside else unfoldable_one(count, x.dtype)
            moved = stored(jnp.sin(x) * 0.5 + 0.25, one)
            return moved * moved[::-1] + moved

        return jax.lax.fori_loop(0, 3, body, x)

    return run


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float16])
def test_stored_is_x_bit_for_bit(dtype):
    x = jnp.array([0.0, -0.0, 1.5, -3.25e-4, jnp.inf, -jnp.inf, jnp.nan, 6.0e4], dtype)
    bits = np.dtype(f"uint{8 * np.dtype(dtype).itemsize}")
    for count in (jnp.int32(0), jnp.int32(7)):
        one = unfoldable_one(count, dtype)
        assert one.dtype == dtype and one.shape == ()
        same = jax.jit(stored)(x, one)
        assert same.dtype == dtype
        np.testing.assert_array_equal(np.asarray(same).view(bits), np.asarray(x).view(bits))


def test_the_division_survives_xla_with_the_one_made_outside_the_loop():
    # the workaround holds while XLA keeps the division; with the 1 made inside the loop, XLA
    # multiplies by a hoisted reciprocal instead, the cheap operation it copies into each reader
    x, count = jnp.linspace(-1.0, 1.0, 64, dtype=jnp.float32), jnp.int32(4)
    runs = {outside: jax.jit(_loop(outside)) for outside in (True, False)}
    programs = {outside: run.lower(x, count).compile().as_text() for outside, run in runs.items()}
    assert "f32[64]{0} divide(" in programs[True]
    assert "f32[64]{0} divide(" not in programs[False]
    np.testing.assert_array_equal(runs[True](x, count), runs[False](x, count))


def test_kept_apart_is_f_in_a_conditional_and_follows_a_batched_count():
    def f(x):
        return {"costs": jnp.sum(x[0] * x[1], axis=0), "count": jnp.int32(3)}

    x = (jnp.arange(6.0).reshape(2, 3), jnp.linspace(-1.0, 2.0, 6).reshape(2, 3))
    expected = f(x)
    for count in (jnp.int32(0), jnp.int32(5)):
        apart = jax.jit(kept_apart, static_argnums=0)(f, x, count)
        jax.tree.map(np.testing.assert_array_equal, apart, expected)
    program = jax.jit(lambda x, c: kept_apart(f, x, c)).lower(x, jnp.int32(0)).compile()
    assert "conditional(" in program.as_text()  # XLA could not decide the test
    # a batched count turns the conditional into a select: still f(x), member by member
    counts = jnp.arange(4, dtype=jnp.int32)
    batched = jax.vmap(lambda c: kept_apart(f, x, c))(counts)
    jax.tree.map(
        lambda a, b: np.testing.assert_array_equal(a, np.broadcast_to(b, (4,) + b.shape)),
        batched,
        expected,
    )
