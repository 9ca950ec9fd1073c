"""The planning problem: terrain, scenario and its checks, geometry, path encodings, cost kernels."""
