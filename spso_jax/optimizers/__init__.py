"""The optimisers: registry, the swarm (SPSO, PSO), the GA, the evosax adapter, polish, initial populations."""
