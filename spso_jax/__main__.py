"""``python -m spso_jax``: the spso-jax command line."""

from .app.cli import main

if __name__ == "__main__":  # a spawned figure worker imports this module too
    main()
