"""``python -m spso_jax``: the spso-jax command line."""

from .app.cli import main

main()
