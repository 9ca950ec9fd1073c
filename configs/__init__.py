"""spso-jax's Hydra configs; importing the package registers their typed schema.

The schema is the dataclasses of spso_jax.app.config.
"""

from spso_jax.app.config import register

register()
