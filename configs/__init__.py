"""Hydra configuration files of the spso-jax command line (installed as spso_jax.configs)."""
