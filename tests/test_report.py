"""spso-jax-report over multiruns: every job of a sweep accounted for, killed and cluster too."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from spso_jax.app.report import main as report_main
from spso_jax.app.report import sweep_jobs, unfinished_jobs
from spso_jax.app.results_file import read_results

OFFLINE = {"HTTPS_PROXY": "http://127.0.0.1:9", "HTTP_PROXY": "http://127.0.0.1:9", "NO_PROXY": ""}
TINY_PLAN = (
    "experiment=plan",
    "population=6",
    "iterations=1",
    "n_nodes=3",
    "plots=false",
    "progress=false",
)


def _fake_sweep(directory: Path, task: list[str], params=None) -> Path:
    """A sweep folder as Hydra leaves it: multirun.yaml, then job folders that know their number."""
    directory.mkdir(parents=True, exist_ok=True)
    OmegaConf.save(
        OmegaConf.create({"hydra": {"overrides": {"task": task}, "sweeper": {"params": params}}}),
        directory / "multirun.yaml",
    )
    return directory


def _fake_job(sweep: Path, folder: str, number: int) -> Path:
    """A job folder whose .hydra/hydra.yaml gives its number; returns its results.json path."""
    (sweep / folder / ".hydra").mkdir(parents=True)
    OmegaConf.save(
        OmegaConf.create({"hydra": {"job": {"num": number}}}),
        sweep / folder / ".hydra" / "hydra.yaml",
    )
    return sweep / folder / "results.json"


@pytest.mark.parametrize(
    "task, params",
    [
        (["experiment=plan", "seed=0,1,2", "population=6"], None),
        (["algorithm=spso,ga", "+extra=range(3)", "runs=2"], None),
        (["iterations=1"], {"seed": "4,5"}),
        (["experiment=plan"], None),
    ],
)
def test_sweep_jobs_are_hydras_jobs_in_hydras_order(tmp_path, task, params):
    sweep = _fake_sweep(tmp_path, task, params)
    jobs = sweep_jobs(sweep)
    overrides = task + [f"{key}={value}" for key, value in (params or {}).items()]
    (expected,) = BasicSweeper.split_arguments(
        OverridesParser.create().parse_overrides(overrides), None
    )
    assert [list(job.overrides) for job in jobs] == expected
    assert [job.number for job in jobs] == list(range(len(expected)))


def test_unfinished_jobs_are_those_without_complete_results_wherever_their_folders_are(tmp_path):
    first = _fake_sweep(tmp_path / "16-00", ["seed=0,1,2"])
    second = _fake_sweep(tmp_path / "17-00", ["seed=7,8"])
    # job 1 of the first sweep died after starting; job 2 never started; folder names need not be
    # numbers
    finished = [
        _fake_job(first, "0", 0),
        _fake_job(first, "seed_2", 2),
        _fake_job(second, "a", 0),
        _fake_job(second, "b", 1),
    ]
    _fake_job(first, "1", 1)
    unfinished = unfinished_jobs(tmp_path, finished)
    assert [(job.sweep, job.number, job.overrides) for job in unfinished] == [
        (first, 1, ("seed=1",))
    ]
    assert unfinished_jobs(tmp_path, finished[:1]) == [*sweep_jobs(first)[1:], *sweep_jobs(second)]
    assert unfinished_jobs(tmp_path / "17-00", finished) == []
    assert str(unfinished[0]) == f"job 1 of {first} (seed=1)"


def _environment(tmp_path) -> dict:
    return {
        **os.environ,
        **OFFLINE,
        "JAX_PLATFORMS": "cpu",
        "SPSO_JAX_CACHE": str(tmp_path / "cache"),
    }


@pytest.mark.slow
def test_report_names_the_job_a_killed_multirun_did_not_finish(tmp_path):
    sweep = tmp_path / "sweep"
    command = [
        sys.executable,
        "-m",
        "spso_jax",
        "-m",
        *TINY_PLAN,
        "seed=0,1,2",
        f"hydra.sweep.dir={sweep}",
    ]
    multirun = subprocess.Popen(
        command,
        env=_environment(tmp_path),
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 600
        while not (sweep / "1" / ".hydra" / "hydra.yaml").exists():  # job 1 has started
            assert multirun.poll() is None and time.monotonic() < deadline, "job 1 never started"
            time.sleep(0.02)
        os.killpg(multirun.pid, signal.SIGKILL)
    finally:
        multirun.wait(timeout=60)
    assert (sweep / "0" / "results.json").exists() and not (sweep / "1" / "results.json").exists()

    report = subprocess.run(
        [sys.executable, "-m", "spso_jax.app.report", str(sweep), "--no-plots"],
        capture_output=True,
        text=True,
        env=_environment(tmp_path),
        timeout=300,
    )
    assert report.returncode == 1, report.stderr
    assert f"job 1 of {sweep} ({' '.join(TINY_PLAN)} seed=1) did not finish" in report.stderr
    assert f"job 2 of {sweep} ({' '.join(TINY_PLAN)} seed=2) did not finish" in report.stderr
    assert "merged 1 results" in report.stdout
    tables = (
        sweep / "tables.md"
    ).read_text()  # what finished is still merged, and the header says what did not
    assert "Not finished, so not in these tables: job 1 of" in tables and "seed=2)." in tables
    assert report_main([str(sweep), "--no-plots", "--partial"]) == 0


@pytest.mark.slow
def test_the_slurm_launchers_settings_run_a_multirun_on_submitits_local_executor(tmp_path):
    """The cluster route up to the scheduler: the SLURM config's resources, submitit's local run."""
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        slurm = compose(
            config_name="config", overrides=["hydra/launcher=slurm"], return_hydra_config=True
        )
        local = compose(
            config_name="config",
            overrides=["hydra/launcher=submitit_local"],
            return_hydra_config=True,
        )
    assert slurm.hydra.launcher._target_.endswith("SlurmLauncher")
    shared = sorted(
        set(slurm.hydra.launcher)
        & set(local.hydra.launcher) - {"_target_", "submitit_folder", "name"}
    )
    assert {
        "timeout_min",
        "cpus_per_task",
        "gpus_per_node",
        "mem_gb",
        "nodes",
        "tasks_per_node",
    } <= set(shared)
    resources = [f"hydra.launcher.{key}={slurm.hydra.launcher[key]}" for key in shared]
    sweep = tmp_path / "sweep"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "spso_jax",
            "-m",
            *TINY_PLAN,
            "seed=0,1",
            "hydra/launcher=submitit_local",
            *resources,
            f"hydra.sweep.dir={sweep}",
        ],
        capture_output=True,
        text=True,
        env=_environment(tmp_path),
        cwd=tmp_path,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr
    assert sorted(
        read_results(sweep / job / "results.json")["runs"][0]["seed"] for job in ("0", "1")
    ) == [0, 1]
    logs = list((sweep / ".submitit").rglob("*_log.out"))
    assert len(logs) == 2 and all(
        "results.json" in log.read_text() for log in logs
    )  # each job ran by submitit
    assert report_main([str(sweep), "--no-plots"]) == 0
