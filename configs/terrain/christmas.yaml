# The paper's Christmas map, downloaded once and cached (sha256 checked).
source: christmas
seed: null
path: null
