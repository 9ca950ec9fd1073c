"""Batching: studies over seeds, cases and radii, sharding, the traced-program cache."""
