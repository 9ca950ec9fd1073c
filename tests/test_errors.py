"""Bad input through the real command line: exit code 2, a short message naming what is wrong.

Each check runs the command line twice: in this process (the fast tier) and as ``python -m
spso_jax`` in a fresh interpreter (the slow tier, ``-m slow``).
"""

import functools
import os
import signal
import subprocess
import sys
import time

import cli_runner
import numpy as np
import pytest
import tifffile

from spso_jax.app.results_file import read_results


@pytest.fixture(params=["in_process", pytest.param("subprocess", marks=pytest.mark.slow)])
def command_line(request, monkeypatch):
    """The command line: ``command_line(*overrides, cwd=..., env=None)`` -> CompletedProcess."""
    if request.param == "subprocess":
        return functools.partial(cli_runner.in_subprocess, timeout=300)
    return functools.partial(cli_runner.in_process, monkeypatch)


def _expect_error(done, *fragments):
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) <= 8, (
        done.stderr
    )
    assert any(line.startswith("spso-jax: error: ") for line in done.stderr.splitlines()), (
        done.stderr
    )
    for fragment in fragments:
        assert fragment in done.stderr, done.stderr
    assert "wrote" not in done.stdout


SETTINGS = [
    (("population=1",), ("population must be >= 2, got 1",)),
    (("iterations=0",), ("iterations must be >= 1, got 0",)),
    (("runs=0",), ("runs must be >= 1, got 0",)),
    (("n_waypoints=2",), ("n_waypoints must be >= 3, got 2",)),
    (("motion_radius=[50,-5]",), ("motion_radius must be in [0, inf], got -5",)),
    (("case.weights=[1,5,-10,1]",), ("case.weights must be 4 finite values >= 0",)),
    (("scenario.start=[0,100,150]",), ("start x must be in [1, 1045], got 0",)),
    (("scenario.goal=[800,900,150]",), ("goal y must be in [1, 879], got 900",)),
    (
        ("scenario.threats=[[200,100,150,30]]",),
        ("start (200, 100) lies inside threat 1's collision zone",),
    ),
    (("scenario.threats=[[500,500,150,0]]",), ("threat 1 radius R must be > 0, got 0",)),
    (("population=many",), ("population=many", "could not be converted to Integer")),
    (("colour=red",), ("Could not override 'colour'", "Key 'colour' not in 'Config'")),
    (("algorithm=sgd",), ("Could not find 'algorithm/sgd'", "spso")),
    (("experiment=test4",), ("Could not find 'experiment/test4'", "radius_sweep")),
    (("algorithm.settings.inertia=-1",), ("inertia must be in [0, inf], got -1",)),
    (
        ("+algorithm.settings.speed=3",),
        ("algorithm.settings.speed is not a setting of spso", "inertia"),
    ),
    (
        ("+nosuchkey=1",),
        ("unknown setting nosuchkey",),
    ),  # `+` adds a key Hydra does not know: refused
    (
        ("+experiment.tests.averaged.radius=5",),
        ("unknown setting experiment.tests.averaged.radius",),
    ),
    (
        ("experiment.tests.averaged.cases=[bold]",),
        ("experiment.tests.averaged.cases must be one of base",),
    ),
    (
        ("motion_model=zigzag",),
        ("motion_model must be one of random_walk, drifting, got 'zigzag'",),
    ),
    (("terrain=file",), ("terrain.path must name a GeoTIFF file",)),
    (("chunk_size=0",), ("chunk_size must be >= 1, got 0",)),
    (("chunk_size=1000000000",), ("chunk_size must be at most", "more than the")),
    (("population=100000000",), ("population, n_nodes, iterations: one run needs about",)),
]


@pytest.mark.parametrize("overrides, fragments", SETTINGS, ids=[" ".join(o) for o, _ in SETTINGS])
def test_bad_settings_stop_before_any_work(tmp_path, command_line, overrides, fragments):
    done = command_line(
        "iterations=1", "population=4", "runs=1", "plots=false", *overrides, cwd=tmp_path
    )
    _expect_error(done, *fragments)
    assert not (tmp_path / "results.json").exists()


def _write_tiff(path, array, **options):
    tifffile.imwrite(path, array, **options)
    return path


def _dem_cases(folder):
    hills = np.full((879, 1045), 120.0, np.float32)
    with_nan = hills.copy()
    with_nan[10, 20] = with_nan[30, 40] = np.nan
    with_nodata = hills.copy()
    with_nodata[5:7, 8] = -9999.0
    (folder / "notes.tif").write_text("elevation, roughly\n")
    return [
        (folder / "missing.tif", ("terrain file not found",)),
        (folder / "notes.tif", ("is not a readable TIFF",)),
        (
            _write_tiff(folder / "rgb.tif", np.zeros((879, 1045, 3), np.uint8)),
            ("must be a 2-D (H, W) grid", "3-D"),
        ),
        (
            _write_tiff(folder / "line.tif", np.zeros((1, 1045), np.float32)),
            ("must be a 2-D (H, W) grid of at least 2 x 2 cells", "shape (1, 1045)"),
        ),
        (_write_tiff(folder / "nan.tif", with_nan), ("2 non-finite", "row 11, column 21")),
        (
            _write_tiff(
                folder / "nodata.tif", with_nodata, extratags=[(42113, "s", 0, "-9999", True)]
            ),
            ("2 nodata cells (GDAL nodata -9999)", "row 6, column 9"),
        ),
        (_write_tiff(folder / "small.tif", hills[:300, :400]), ("x must be in [1, 400], got 800",)),
    ]


def test_bad_terrain_files(tmp_path, command_line):
    for path, fragments in _dem_cases(tmp_path):
        done = command_line(
            "terrain=file",
            f"terrain.path={path}",
            "experiment=plan",
            "iterations=1",
            "population=4",
            "plots=false",
            cwd=tmp_path,
        )
        _expect_error(done, *fragments)


def test_debug_switch_shows_the_traceback(tmp_path, command_line):
    done = command_line("population=1", "plots=false", cwd=tmp_path, env={"SPSO_JAX_DEBUG": "1"})
    assert (
        done.returncode != 0
        and "Traceback" in done.stderr
        and "population must be >= 2" in done.stderr
    )


@pytest.mark.slow
def test_interrupted_multirun_keeps_finished_jobs(tmp_path):
    environment = {**os.environ, "JAX_PLATFORMS": "cpu"}
    command = [
        sys.executable,
        "-m",
        "spso_jax",
        "-m",
        "experiment=plan",
        "seed=0,1,2,3,4,5",
        "population=6",
        "iterations=1",
        "n_nodes=3",
        "plots=false",
        f"hydra.sweep.dir={tmp_path}",
    ]
    process = subprocess.Popen(
        command,
        env=environment,
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 240
        while len(list(tmp_path.glob("*/results.json"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(process.pid, signal.SIGKILL)  # part-way, possibly in the middle of a write
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    finished = sorted(tmp_path.glob("*/results.json"))
    assert 2 <= len(finished) < 6, "the sweep should have been stopped part-way"
    for path in finished:
        document = read_results(path)  # complete and valid, never a partial file
        assert len(document["runs"]) == 1
        assert not list(path.parent.glob(".results*"))  # no temporary file left behind
