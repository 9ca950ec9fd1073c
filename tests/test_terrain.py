"""Terrain loading, the synthetic map, the packaged paper map and the ground lookup."""

import hashlib
import lzma
import re
import socket

import jax.numpy as jnp
import numpy as np
import pytest
import tifffile

import spso_jax.problem.terrain
from spso_jax import (
    Terrain,
    christmas_terrain,
    load_geotiff,
    open_terrain,
    synthetic_terrain,
    terrain_from_array,
)
from spso_jax.problem.terrain import (
    CHRISTMAS_HEIGHTS_SHA256,
    CHRISTMAS_SHAPE,
    christmas_path,
    decode_heights,
    default_cache_dir,
    encode_heights,
    ground_height,
    heights_sha256,
)


def test_packaged_christmas_heights_are_the_reference_map_bit_for_bit(christmas):
    heights = np.asarray(christmas.heights)
    assert heights.shape == CHRISTMAS_SHAPE and heights.dtype == np.float32
    # sha256 of the float32 heights load_geotiff reads from the reference's ChrismasTerrain.tif
    assert (
        hashlib.sha256(np.ascontiguousarray(heights).tobytes()).hexdigest()
        == CHRISTMAS_HEIGHTS_SHA256
    )
    assert heights_sha256(christmas) == CHRISTMAS_HEIGHTS_SHA256
    np.testing.assert_allclose([heights.min(), heights.max()], [48.924694, 296.0362], rtol=1e-6)


def test_packaged_map_is_small_licensed_and_read_without_network(monkeypatch):
    path = christmas_path()
    assert path.is_file() and path.stat().st_size < 6_000_000
    licence = (path.parent / "ChrismasTerrain.LICENSE.txt").read_text()
    assert (
        "Manh Duong Phung" in licence
        and "Redistribution and use in source and binary forms" in licence
    )

    def no_network(*args, **kwargs):
        raise OSError("network access attempted")

    monkeypatch.setattr(socket, "socket", no_network)
    monkeypatch.setattr(socket, "create_connection", no_network)
    assert christmas_terrain().heights.shape == CHRISTMAS_SHAPE


def test_damaged_packaged_map_says_to_reinstall(tmp_path, monkeypatch):
    damaged = tmp_path / "map.xz"
    monkeypatch.setattr(spso_jax.problem.terrain, "christmas_path", lambda: damaged)
    for content in (b"", b"not xz", encode_heights(np.zeros(CHRISTMAS_SHAPE, np.float32))):
        damaged.write_bytes(content)
        with pytest.raises(OSError, match="reinstall spso_jax"):
            christmas_terrain()
    damaged.unlink()
    with pytest.raises(OSError, match="reinstall spso_jax"):
        christmas_terrain()


def test_height_encoding_round_trips_every_bit_pattern():
    rng = np.random.default_rng(0)
    # arbitrary bit patterns (NaNs, infinities, subnormals, negative zero) must come back unchanged
    bits = rng.integers(0, 2**32, size=(7, 5), dtype=np.uint64).astype(np.uint32)
    bits[0, :3] = [0x80000000, 0x7F800001, 0x00000001]
    grid = bits.view(np.float32)
    back = decode_heights(encode_heights(grid))
    assert back.dtype == np.float32 and back.shape == (7, 5)
    np.testing.assert_array_equal(back.view(np.uint32), bits)
    with pytest.raises(ValueError, match="2-D float32"):
        encode_heights(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="heights tag"):
        decode_heights(lzma.compress(b"something else"))
    raw = lzma.decompress(encode_heights(grid[:3]))
    with pytest.raises(ValueError, match="holds 59 bytes, expected 60 for 3 x 5"):
        decode_heights(lzma.compress(raw[:-1]))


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


def test_open_terrain_reads_the_named_maps(christmas_heights):
    np.testing.assert_array_equal(open_terrain("christmas").heights, christmas_heights)
    np.testing.assert_array_equal(
        open_terrain("synthetic").heights, synthetic_terrain(seed=0).heights
    )


def test_open_terrain_reads_a_geotiff_path_as_text_or_path(tmp_path):
    grid = np.arange(12, dtype=np.float32).reshape(3, 4) - 2
    path = tmp_path / "christmas"  # a path that ends in a map's name is still a path
    tifffile.imwrite(path, grid)
    for source in (path, str(path)):
        terrain = open_terrain(source)
        assert isinstance(terrain, Terrain) and terrain.heights.dtype == jnp.float32
        np.testing.assert_array_equal(terrain.heights, np.maximum(grid, 0))  # load_geotiff's


def test_open_terrain_refuses_an_unknown_name_or_a_foreign_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # not a name it knows (names are exact) and no such file: the error names what was asked for
    for source in ("Christmas", "mountains", tmp_path / "absent.tif"):
        with pytest.raises(FileNotFoundError, match=re.escape(f"terrain file not found: {source}")):
            open_terrain(source)
    with pytest.raises(FileNotFoundError, match="the packaged maps are christmas and synthetic"):
        open_terrain("mountains")
    (tmp_path / "notes.tif").write_text("not a tiff")
    with pytest.raises(ValueError, match="notes.tif is not a readable TIFF"):
        open_terrain("notes.tif")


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


def test_cache_folder_is_absolute_however_it_is_spelled(tmp_path, monkeypatch):
    # JAX keys compiled programs by the compilation cache's folder as spelled: one folder, one
    # spelling
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SPSO_JAX_CACHE", "cache")
    relative = default_cache_dir()
    monkeypatch.setenv("SPSO_JAX_CACHE", str(tmp_path / "cache"))
    assert relative.is_absolute() and relative == default_cache_dir()
    monkeypatch.delenv("SPSO_JAX_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", "xdg")
    assert default_cache_dir() == tmp_path / "xdg" / "spso_jax"
