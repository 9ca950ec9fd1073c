# A procedural map of the paper map's size (879 x 1045 cells) and height range: tests, quick runs.
source: synthetic
seed: 0
path: null
