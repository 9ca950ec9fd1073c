# The embedded procedural map (879 x 1045 cells): runs offline.
source: synthetic
seed: 0
path: null
