# A GeoTIFF DEM of your own: terrain=file terrain.path=PATH
source: file
seed: null
path: ???
