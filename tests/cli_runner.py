"""Runs the spso-jax command line for the tests: in a fresh interpreter, or in this process.

Both return a :class:`subprocess.CompletedProcess` (exit code, stdout, stderr), so one test can
check either. In this process, an exception that escapes the command line is printed as the
interpreter would print it (a traceback, exit code 1); the environment, the arguments and the
working directory are restored afterwards, Hydra leaves the logging alone (its logging set-up
would close the handlers of the test session), and JAX's persistent compilation cache stays off
(turned on, it would stay on for the rest of the session, in the user's cache folder).
"""

import contextlib
import io
import os
import subprocess
import sys
import traceback


def _arguments(overrides, cwd, multirun):
    where = f"hydra.sweep.dir={cwd}" if multirun else f"hydra.run.dir={cwd}"
    return [*(["-m"] if multirun else []), *overrides, where]


def in_subprocess(*overrides, cwd, env=None, multirun=False, timeout=900):
    """``python -m spso_jax OVERRIDES`` in ``cwd`` on the CPU, ``env`` added to its environment."""
    environment = {**os.environ, "JAX_PLATFORMS": "cpu", **(env or {})}
    command = [sys.executable, "-m", "spso_jax", *_arguments(overrides, cwd, multirun)]
    return subprocess.run(
        command, capture_output=True, text=True, env=environment, cwd=cwd, timeout=timeout
    )


def in_process(monkeypatch, *overrides, cwd, env=None, multirun=False):
    """``spso_jax.app.cli.main()`` with the same arguments, in this process (no new interpreter)."""
    from spso_jax.app import cli

    quiet = ("hydra/job_logging=none", "hydra/hydra_logging=none", "compilation_cache=false")
    argv = ["spso-jax", *_arguments((*overrides, *quiet), cwd, multirun)]
    out, err = io.StringIO(), io.StringIO()
    with monkeypatch.context() as patch:
        patch.setattr(sys, "argv", argv)
        patch.chdir(cwd)
        for name, value in {"HYDRA_FULL_ERROR": "1", **(env or {})}.items():
            patch.setenv(name, value)
        flags = os.environ.get("XLA_FLAGS", "")
        if "xla_force_host_platform_device_count" not in flags:  # main() would add it for good
            patch.setenv("XLA_FLAGS", f"{flags} --xla_force_host_platform_device_count=1".strip())
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                cli.main()
                code = 0
            except SystemExit as stop:
                code = stop.code if isinstance(stop.code, int) else 1
            except Exception:  # noqa: BLE001  (what the interpreter would show)
                traceback.print_exc()
                code = 1
    return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())
