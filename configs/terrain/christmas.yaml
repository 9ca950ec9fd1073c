# The paper's Christmas map (879 x 1045), packaged with spso_jax: the main job's default, no network.
source: christmas
seed: null
path: null
