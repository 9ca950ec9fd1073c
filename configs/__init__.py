"""spso-jax's Hydra configs; importing the package registers their typed schema (spso_jax.app.config)."""

from spso_jax.app.config import register

register()
