"""The optimisers: registry, swarm (SPSO, PSO), GA, evosax adapter, polish, initial populations."""
