"""Terrain loading, the synthetic default, the cached download and the ground lookup."""

import shutil

import jax.numpy as jnp
import numpy as np
import pytest
import tifffile

from spso_jax import Terrain, fetch_christmas, load_geotiff, synthetic_terrain, terrain_from_array
from spso_jax.terrain import CHRISTMAS_SHAPE, ground_height
from conftest import CHRISTMAS_PATH


def test_christmas_file_loads_as_the_reference_reads_it(christmas):
    heights = np.asarray(christmas.heights)
    assert heights.shape == CHRISTMAS_SHAPE and heights.dtype == np.float32
    np.testing.assert_allclose([heights.min(), heights.max()], [48.924694, 296.0362], rtol=1e-6)


def test_negative_heights_are_set_to_zero(tmp_path):
    grid = np.arange(20, dtype=np.float32).reshape(4, 5) - 5
    path = tmp_path / "dem.tif"
    tifffile.imwrite(path, grid)
    heights = np.asarray(load_geotiff(path).heights)
    np.testing.assert_array_equal(heights, np.maximum(grid, 0))


@pytest.mark.parametrize(
    "grid, message",
    [
        (np.zeros((3, 4, 5), np.float32), "must be a 2-D"),
        (np.zeros(7, np.float32), "must be a 2-D"),
        (np.array([[1.0, np.nan], [2.0, 3.0]], np.float32), "1 non-finite .* row 1, column 2"),
    ],
)
def test_bad_rasters_are_rejected(tmp_path, grid, message):
    path = tmp_path / "bad.tif"
    tifffile.imwrite(path, grid, photometric="minisblack" if grid.ndim == 3 else None)
    with pytest.raises(ValueError, match=message):
        load_geotiff(path)
    with pytest.raises(ValueError, match=message):
        terrain_from_array(grid)


def test_missing_and_foreign_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="terrain file not found"):
        load_geotiff(tmp_path / "absent.tif")
    text = tmp_path / "notes.tif"
    text.write_text("not a tiff")
    with pytest.raises(ValueError, match="not a readable TIFF"):
        load_geotiff(text)


def test_synthetic_terrain_is_deterministic_with_the_paper_range():
    first, second = synthetic_terrain(), synthetic_terrain()
    heights = np.asarray(first.heights)
    assert heights.shape == CHRISTMAS_SHAPE
    np.testing.assert_array_equal(heights, np.asarray(second.heights))
    np.testing.assert_allclose([heights.min(), heights.max()], [48.924694, 296.0362], rtol=1e-5)
    assert not np.array_equal(heights, np.asarray(synthetic_terrain(seed=1).heights))
    assert synthetic_terrain(shape=(30, 40)).heights.shape == (30, 40)


def test_ground_lookup_uses_matlab_rounding_on_the_one_based_grid():
    heights = jnp.asarray(np.arange(12, dtype=np.float32).reshape(3, 4))
    terrain = Terrain(heights)
    # x = 1.5 rounds up to column 2 (jnp.round would give 2 -> column 2 as well, 2.5 differs)
    x = jnp.array([1.0, 1.5, 2.5, 4.0, 1.49])
    y = jnp.array([1.0, 1.0, 2.5, 3.0, 1.5])
    expected = [heights[0, 0], heights[0, 1], heights[2, 2], heights[2, 3], heights[1, 0]]
    np.testing.assert_array_equal(ground_height(terrain, x, y), np.asarray(expected))


def _copy_from_shared(url, output_file, pooch):
    shutil.copyfile(CHRISTMAS_PATH, output_file)


def test_fetch_christmas_caches_and_checks_the_hash(tmp_path):
    if not CHRISTMAS_PATH.is_file():
        pytest.skip("the shared Christmas map is absent")
    terrain = fetch_christmas(tmp_path, downloader=_copy_from_shared)
    assert terrain.heights.shape == CHRISTMAS_SHAPE

    def offline(url, output_file, pooch):
        raise ConnectionError("no network")

    # cached with the right hash: no download is attempted
    assert fetch_christmas(tmp_path, downloader=offline).heights.shape == CHRISTMAS_SHAPE
    # a corrupted cache is not used: it is fetched again, and offline that fails clearly
    (tmp_path / "ChrismasTerrain.tif").write_bytes(b"corrupt")
    with pytest.raises(OSError, match="terrain=file terrain.path=PATH"):
        fetch_christmas(tmp_path, downloader=offline)
    assert fetch_christmas(tmp_path, downloader=_copy_from_shared).heights.shape == CHRISTMAS_SHAPE
