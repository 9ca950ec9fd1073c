"""The spso-jax application: Hydra config, command line, experiment runner, results, figures.

The library (``spso_jax``) never imports this package; this package imports the library.
"""
