"""The planning problem: terrain, scenario, its checks, geometry, path encodings, cost kernels."""
