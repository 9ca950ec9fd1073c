"""``python -m spso_jax``: the spso-jax command line."""

from .cli import main

main()
