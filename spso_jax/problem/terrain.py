"""Terrain: ground-height grids from GeoTIFF files, a synthetic map, and the paper's packaged map.

One module: every way a height grid is made (file, array, synthetic, packaged) and the one lookup
of a height share the Terrain type and its checks.
"""

from __future__ import annotations

import hashlib
import importlib.resources
import logging
import lzma
import math
import os
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

GDAL_NODATA_TAG = 42113  # ASCII tag holding the raster's nodata value
# The paper's map inside the package: the reference program's ChrismasTerrain.tif heights, encoded
# by encode_heights (licence beside it in spso_jax/data/).
CHRISTMAS_DATA = "ChrismasTerrain.heights.xz"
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
            f"{name} must be a 2-D (H, W) grid of at least 2 x 2 cells, "
            f"got {array.ndim}-D shape {array.shape}"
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
                f"terrain {path} has {int(missing.sum())} nodata cells (GDAL nodata {nodata:g}), "
                f"first at row {rows[0] + 1}, column {cols[0] + 1} (1-based); "
                "fill them before planning"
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
        surface += rng.uniform(0.3, 1.0) * np.exp(
            -0.5 * (((rows - cy) / sy) ** 2 + ((cols - cx) / sx) ** 2)
        )
    # gentle ridges so that the map is not a set of isolated bumps
    surface += 0.15 * np.sin(cols / width * 5.0 + rng.uniform(0, 6.3)) * np.cos(rows / height * 4.0)
    low, high = CHRISTMAS_HEIGHT_RANGE
    surface = (surface - surface.min()) / (surface.max() - surface.min())
    return Terrain(heights=jnp.asarray((low + (high - low) * surface).astype(np.float32)))


def default_cache_dir() -> Path:
    """The user's cache folder of spso_jax (JAX's compilation cache goes under it).

    ``$SPSO_JAX_CACHE`` when set, else ``$XDG_CACHE_HOME/spso_jax``, else ``~/.cache/spso_jax``;
    always absolute: JAX's compile options hold the compilation cache's folder as spelled, so a
    relative spelling of the same folder would key every program anew.
    """
    if os.environ.get("SPSO_JAX_CACHE"):
        return Path(os.environ["SPSO_JAX_CACHE"]).expanduser().absolute()
    return (
        (Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "spso_jax")
        .expanduser()
        .absolute()
    )


_HEIGHTS_MAGIC = (
    b"SPSOHGT1"  # format tag of encode_heights, followed by H and W as little-endian uint32
)


def encode_heights(heights) -> bytes:
    """Losslessly compresses a float32 height grid (the format of the packaged map).

    The float32 bit patterns, read as little-endian uint32, are differenced down the columns
    (row r minus row r - 1, modulo 2**32; row 0 kept), their bytes split into four planes (byte
    0 of every cell, then byte 1, ...), and the tag, H, W and the planes compressed with xz.
    :func:`decode_heights` restores the same bits.

    Args:
      heights: (H, W) float32 array-like.

    Returns:
      The encoded bytes.
    """
    array = np.asarray(heights)
    if array.ndim != 2 or array.dtype != np.float32:
        raise ValueError(f"heights must be a 2-D float32 grid, got {array.ndim}-D {array.dtype}")
    bits = np.ascontiguousarray(array, dtype="<f4").view("<u4")
    delta = bits.copy()
    delta[1:] -= bits[:-1]
    planes = delta.view(np.uint8).reshape(-1, 4).T.tobytes()
    header = _HEIGHTS_MAGIC + np.asarray(array.shape, "<u4").tobytes()
    return lzma.compress(header + planes, preset=9 | lzma.PRESET_EXTREME)


def decode_heights(data: bytes) -> np.ndarray:
    """The (H, W) float32 height grid of :func:`encode_heights`'s bytes, bit for bit.

    Raises:
      ValueError: the bytes are not in that format, or truncated.
    """
    try:
        raw = lzma.decompress(data)
    except lzma.LZMAError as error:
        raise ValueError(f"height data is not xz-compressed: {error}") from None
    tag = len(_HEIGHTS_MAGIC)
    if raw[:tag] != _HEIGHTS_MAGIC or len(raw) < tag + 8:
        raise ValueError("height data lacks the spso_jax heights tag")
    height, width = (int(n) for n in np.frombuffer(raw, "<u4", count=2, offset=tag))
    planes = np.frombuffer(raw, np.uint8, offset=tag + 8)
    if planes.size != 4 * height * width:
        raise ValueError(
            f"height data holds {planes.size} bytes, "
            f"expected {4 * height * width} for {height} x {width}"
        )
    delta = np.ascontiguousarray(planes.reshape(4, -1).T).view("<u4").reshape(height, width)
    bits = np.cumsum(delta, axis=0, dtype=np.uint32)  # wraps modulo 2**32, undoing the differences
    return bits.astype("<u4", copy=False).view("<f4").astype(np.float32, copy=False)


def christmas_path() -> Path:
    """Path of the packaged Christmas map's data file (inside the installed package)."""
    return Path(str(importlib.resources.files("spso_jax") / "data" / CHRISTMAS_DATA))


def christmas_terrain() -> Terrain:
    """The paper's Christmas map, read from the package: no network, no file of your own.

    The heights are bit for bit those the reference program reads from its ChrismasTerrain.tif
    (what ``load_geotiff`` returns for that file; checked against
    :data:`CHRISTMAS_HEIGHTS_SHA256` on every load).

    Returns:
      The 879 x 1045 :class:`Terrain`, float32 metres from about 48.9 to 296.0; x and y are
      1-based column and row numbers (5 m cells in the original, grid units here as there).

    Raises:
      OSError: the packaged file is missing or damaged (reinstall the package).
    """
    path = christmas_path()
    try:
        heights = decode_heights(path.read_bytes())
    except (OSError, ValueError) as error:
        raise OSError(
            f"the packaged Christmas map {path} is unreadable ({error}); reinstall spso_jax"
        ) from None
    digest = hashlib.sha256(heights.tobytes()).hexdigest()
    if heights.shape != CHRISTMAS_SHAPE or digest != CHRISTMAS_HEIGHTS_SHA256:
        raise OSError(
            f"the packaged Christmas map {path} does not match its checksum; reinstall spso_jax"
        )
    return Terrain(heights=jnp.asarray(heights))


def open_terrain(source: str | os.PathLike) -> Terrain:
    """A map by name: ``"christmas"`` (the packaged paper map), ``"synthetic"`` or a GeoTIFF path.

    Returns:
      The :class:`Terrain` (float32 metres; see :func:`christmas_terrain`,
      :func:`synthetic_terrain` with seed 0, :func:`load_geotiff`).

    Raises:
      FileNotFoundError: no such file (the message names the two packaged maps as well).
      ValueError: as :func:`load_geotiff` for a file that is not a usable GeoTIFF.
    """
    if str(source) == "christmas":
        return christmas_terrain()
    if str(source) == "synthetic":
        return synthetic_terrain()
    if not Path(source).exists():
        raise FileNotFoundError(
            f"terrain file not found: {source} (the packaged maps are christmas and synthetic)"
        )
    return load_geotiff(source)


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
    """sha256 (hex) of the terrain's heights array bytes, C order; identifies a result's map."""
    return hashlib.sha256(np.ascontiguousarray(np.asarray(terrain.heights)).tobytes()).hexdigest()
