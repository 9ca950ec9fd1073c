"""The sdist and the wheel built from it carry the paper's map and its licence."""

import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAP_FILES = {
    "spso_jax/data/ChrismasTerrain.heights.xz",
    "spso_jax/data/ChrismasTerrain.LICENSE.txt",
}


def _build(kind, source, out):
    """Builds a ``kind`` ("sdist" or "wheel") of the project in ``source`` into ``out``.

    Returns:
      The path of the built archive.
    """
    script = f"from setuptools import build_meta; print(build_meta.build_{kind}({str(out)!r}))"
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=source, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return out / done.stdout.strip().splitlines()[-1]


@pytest.mark.slow
def test_sdist_and_wheel_carry_the_map_and_its_licence(tmp_path):
    sdist = _build("sdist", ROOT, tmp_path)
    with tarfile.open(sdist) as archive:
        top = archive.getnames()[0].split("/")[0]
        names = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
        assert MAP_FILES <= names, sorted(names)
        archive.extractall(tmp_path / "unpacked", filter="data")
    wheel = _build("wheel", tmp_path / "unpacked" / top, tmp_path)
    with zipfile.ZipFile(wheel) as archive:
        assert MAP_FILES <= set(archive.namelist()), archive.namelist()
        packaged = archive.read("spso_jax/data/ChrismasTerrain.heights.xz")
    assert packaged == (ROOT / "spso_jax/data/ChrismasTerrain.heights.xz").read_bytes()
