"""Terrain: ground-height grids from GeoTIFF files, a synthetic default, and the paper's map."""

from __future__ import annotations

import hashlib
import logging
import math
import os
from pathlib import Path
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

CHRISTMAS_URL = "https://raw.githubusercontent.com/duongpm/SPSO/main/ChrismasTerrain.tif"
GDAL_NODATA_TAG = 42113  # ASCII tag holding the raster's nodata value
CHRISTMAS_FILE = "ChrismasTerrain.tif"
CHRISTMAS_SHA256 = "481f16efbea8270a6d609ad5dc147063e8acbd88482ea0bc36d99b1e99bda197"
CHRISTMAS_SHAPE = (879, 1045)
# sha256 of the Christmas map's float32 heights array (C order), whatever file it was read from.
CHRISTMAS_HEIGHTS_SHA256 = "355009b36b4d86aa91b07d8daff54d822e7e4e4c1bdc88aeed8e1a9699092936"
# Height range of the Christmas map, metres; the synthetic default spans the same range.
CHRISTMAS_HEIGHT_RANGE = (48.924694, 296.0362)


class Terrain(NamedTuple):
    """A ground-height grid (a pytree with one leaf).

    Grid coordinates are 1-based as in the reference: x runs over columns 1..W and y over rows
    1..H; the ground under (x, y) is ``heights[round(y) - 1, round(x) - 1]`` (see
    :func:`ground_height`).

    Attributes:
      heights: (H, W) ground heights, metres.
    """

    heights: jax.Array


def terrain_from_array(heights, *, name: str = "heights") -> Terrain:
    """Checks a height grid and wraps it as a :class:`Terrain`.

    Negative heights are set to 0, as the reference does.

    Args:
      heights: (H, W) array-like of ground heights in metres, finite, H and W >= 2.
      name: what to call the data in error messages.

    Raises:
      ValueError: the array is not 2-D, too small, or holds NaN or infinite values.
    """
    array = np.asarray(heights)
    if array.ndim != 2 or min(array.shape) < 2:
        raise ValueError(
            f"{name} must be a 2-D (H, W) grid of at least 2 x 2 cells, got {array.ndim}-D shape {array.shape}"
        )
    if not np.issubdtype(array.dtype, np.number) or np.iscomplexobj(array):
        raise ValueError(f"{name} must hold real numbers, got dtype {array.dtype}")
    array = array.astype(np.float32)
    bad = ~np.isfinite(array)
    if bad.any():
        rows, cols = np.nonzero(bad)
        raise ValueError(
            f"{name} has {int(bad.sum())} non-finite (NaN, inf or nodata) cells, first at "
            f"row {rows[0] + 1}, column {cols[0] + 1} (1-based); fill them before planning"
        )
    return Terrain(heights=jnp.asarray(np.maximum(array, 0.0)))


def load_geotiff(path: str | os.PathLike) -> Terrain:
    """Reads a single-band DEM from a GeoTIFF file with tifffile.

    Args:
      path: file path. Cells are taken as grid units (the reference's convention: the Christmas
        map has 5 m cells but x and y are column and row numbers).

    Returns:
      A :class:`Terrain` whose heights are float32 metres, negatives set to 0.

    Raises:
      FileNotFoundError: no file at ``path``.
      ValueError: not a TIFF, not a 2-D raster, nodata cells (the GDAL nodata tag) or non-finite
        cells, with their count and the first one's row and column.
    """
    import tifffile

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"terrain file not found: {path}")
    logger = logging.getLogger("tifffile")
    level = logger.level
    logger.setLevel(logging.ERROR)  # GDAL nodata tags of float32 maps log a harmless warning
    try:
        with tifffile.TiffFile(path) as tif:
            array = tif.asarray()
            nodata_tag = tif.pages[0].tags.get(GDAL_NODATA_TAG)
            nodata = _parse_nodata(nodata_tag.value if nodata_tag is not None else None)
    except Exception as error:  # tifffile raises several types for foreign files
        raise ValueError(f"terrain file {path} is not a readable TIFF: {error}") from None
    finally:
        logger.setLevel(level)
    array = np.squeeze(array) if array.ndim > 2 else array
    if nodata is not None and array.ndim == 2 and np.issubdtype(array.dtype, np.number):
        missing = np.isclose(array.astype(np.float64), nodata, rtol=1e-6, atol=0.0)
        if missing.any():
            rows, cols = np.nonzero(missing)
            raise ValueError(
                f"terrain {path} has {int(missing.sum())} nodata cells (GDAL nodata {nodata:g}), first at row "
                f"{rows[0] + 1}, column {cols[0] + 1} (1-based); fill them before planning"
            )
    return terrain_from_array(array, name=f"terrain {path}")


def _parse_nodata(value) -> float | None:
    """The GDAL nodata value of a TIFF tag (an ASCII number), or None when absent or unreadable."""
    try:
        number = float(str(value).strip().strip("\x00"))
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def synthetic_terrain(seed: int = 0, shape: tuple[int, int] = CHRISTMAS_SHAPE) -> Terrain:
    """A deterministic procedural DEM: smooth hills in the Christmas map's height range.

    The same ``seed`` and ``shape`` give the same heights on every machine (NumPy's PCG64).

    Args:
      seed: seed of the hill layout.
      shape: (H, W) grid size in cells; the default is the Christmas map's 879 x 1045.

    Returns:
      A :class:`Terrain` with float32 heights spanning about 48.9 to 296.0 metres.
    """
    height, width = (int(s) for s in shape)
    if height < 2 or width < 2:
        raise ValueError(f"shape must be at least (2, 2), got {shape}")
    rng = np.random.default_rng(seed)
    rows = np.arange(height, dtype=np.float64)[:, None]
    cols = np.arange(width, dtype=np.float64)[None, :]
    scale = np.hypot(height, width)
    surface = np.zeros((height, width))
    for _ in range(24):
        cy, cx = rng.uniform(0, height), rng.uniform(0, width)
        sy, sx = rng.uniform(0.03, 0.12, size=2) * scale
        surface += rng.uniform(0.3, 1.0) * np.exp(-0.5 * (((rows - cy) / sy) ** 2 + ((cols - cx) / sx) ** 2))
    # gentle ridges so that the map is not a set of isolated bumps
    surface += 0.15 * np.sin(cols / width * 5.0 + rng.uniform(0, 6.3)) * np.cos(rows / height * 4.0)
    low, high = CHRISTMAS_HEIGHT_RANGE
    surface = (surface - surface.min()) / (surface.max() - surface.min())
    return Terrain(heights=jnp.asarray((low + (high - low) * surface).astype(np.float32)))


def default_cache_dir() -> Path:
    """Folder for downloaded maps: ``$SPSO_JAX_CACHE`` or the user's cache folder."""
    import pooch

    return Path(os.environ.get("SPSO_JAX_CACHE") or pooch.os_cache("spso_jax"))


def fetch_christmas(
    cache_dir: str | os.PathLike | None = None, *, downloader: Callable | None = None
) -> Terrain:
    """Downloads the paper's Christmas map once, caches it and checks its sha256.

    A cached file whose checksum does not match is downloaded again (pooch), never used.

    Args:
      cache_dir: cache folder; default :func:`default_cache_dir`.
      downloader: a pooch downloader ``(url, output_file, pooch) -> None``; default HTTP.

    Returns:
      The 879 x 1045 :class:`Terrain`.

    Raises:
      OSError: the map could not be downloaded (offline); the message says how to pass a local
        copy instead.
    """
    import pooch

    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    try:
        path = pooch.retrieve(
            CHRISTMAS_URL,
            known_hash=f"sha256:{CHRISTMAS_SHA256}",
            fname=CHRISTMAS_FILE,
            path=folder,
            downloader=downloader,
            progressbar=False,
        )
    except Exception as error:
        raise OSError(
            f"could not download the Christmas map from {CHRISTMAS_URL} ({type(error).__name__}: "
            f"{error}). Offline? Pass a local copy instead: load_geotiff(PATH), or on the command "
            f"line terrain=file terrain.path=PATH"
        ) from None
    return load_geotiff(path)


def matlab_round(values: jax.Array) -> jax.Array:
    """MATLAB's ``round`` for non-negative values: halves go up (``jnp.round`` goes to even)."""
    return jnp.floor(values + 0.5)


def ground_height(terrain: Terrain, x: jax.Array, y: jax.Array) -> jax.Array:
    """Ground height under grid points, as the reference looks it up.

    Args:
      terrain: the map.
      x, y: arrays of the same shape, 1-based grid coordinates (columns, rows). Points off the map
        take the nearest edge cell.

    Returns:
      Heights in metres, shape of ``x``, dtype of the heights grid.
    """
    rows = matlab_round(y).astype(jnp.int32) - 1
    cols = matlab_round(x).astype(jnp.int32) - 1
    height, width = terrain.heights.shape
    flat = terrain.heights.reshape(-1)
    index = jnp.clip(rows, 0, height - 1) * width + jnp.clip(cols, 0, width - 1)
    return jnp.take(flat, index, mode="clip")


def heights_sha256(terrain: Terrain) -> str:
    """sha256 (hex) of the terrain's heights array bytes, C order: identifies the map of a result."""
    return hashlib.sha256(np.ascontiguousarray(np.asarray(terrain.heights)).tobytes()).hexdigest()
