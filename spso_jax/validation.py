"""Eager checks of optimiser settings, run in plain Python before any tracing."""

from __future__ import annotations


def check_int(name: str, value, minimum: int) -> int:
    """Returns ``value`` as an int, or raises ``ValueError`` naming the setting and its range."""
    if isinstance(value, bool) or not isinstance(value, int) and not (hasattr(value, "__index__")):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    value = int(value)
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


def check_level(name: str, value) -> int | None:
    """Returns ``value``, None or an XLA backend optimisation level (0 to 3), or raises
    ``ValueError`` naming the setting and its range."""
    if value is None:
        return None
    if isinstance(value, bool) or not hasattr(value, "__index__") or not 0 <= int(value) <= 3:
        raise ValueError(f"{name} must be null or an integer from 0 to 3, got {value!r}")
    return int(value)


def check_choice(name: str, value, choices) -> None:
    """Raises ``ValueError`` naming the setting and its choices unless ``value`` is one of them."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")


def check_range(name: str, value, low: float, high: float, *, low_open: bool = False) -> None:
    """Raises ``ValueError`` unless ``low <= value <= high`` (``low < value`` when open).

    Traced values are not checked (they have no value yet).
    """
    import jax

    if isinstance(value, jax.core.Tracer):
        return
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    inside = (low < number if low_open else low <= number) and number <= high
    if not inside:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be in {bracket}{low:g}, {high:g}], got {number:g}")


def check_plan_sizes(n_nodes, population, iterations, max_init_draws) -> None:
    """The shape settings every optimiser shares: N >= 1, P >= 2, T >= 1, initial draws >= 1."""
    check_int("n_nodes", n_nodes, 1)
    check_int("population", population, 2)
    check_int("iterations", iterations, 1)
    check_int("max_init_draws", max_init_draws, 1)
