"""spso-jax's Hydra configs; importing the package registers their typed schema (spso_jax.config)."""

from spso_jax.config import register

register()
