"""spso-jax-report DIR: merges a multirun's results.json files into DIR/tables.md and figures."""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path
from typing import NamedTuple

from ..files import write_atomic
from .results_file import read_results
from .tables import render_tables


class SweepJob(NamedTuple):
    """One job of a Hydra multirun: its sweep's folder, its number and the overrides making it."""

    sweep: Path
    number: int
    overrides: tuple[str, ...]

    def __str__(self) -> str:
        return f"job {self.number} of {self.sweep} ({' '.join(self.overrides)})"


def sweep_jobs(sweep: Path) -> list[SweepJob]:
    """Every job of the multirun whose folder ``sweep`` holds ``multirun.yaml``.

    The jobs are the sweep overrides' cartesian product in Hydra's basic sweeper's order, numbered
    from 0 as Hydra numbers them (``hydra.job.num``).
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    hydra = OmegaConf.load(sweep / "multirun.yaml").hydra
    task = list(hydra.overrides.task)
    task += [f"{key}={value}" for key, value in (hydra.sweeper.get("params") or {}).items()]
    choices = []
    for override in OverridesParser.create().parse_overrides(task):
        if override.is_sweep_override():
            key = override.get_key_element()
            choices.append([f"{key}={value}" for value in override.sweep_string_iterator()])
        else:
            choices.append([override.input_line])
    return [
        SweepJob(sweep, number, tuple(job))
        for number, job in enumerate(itertools.product(*choices))
    ]


def _job_number(folder: Path) -> int | None:
    """``hydra.job.num`` of the job that ran in ``folder``, from its ``.hydra/hydra.yaml``."""
    path = folder / ".hydra" / "hydra.yaml"
    if not path.is_file():
        return None
    from omegaconf import OmegaConf

    number = OmegaConf.select(OmegaConf.load(path), "hydra.job.num")
    return None if number is None else int(number)


def unfinished_jobs(directory: Path, finished: list[Path]) -> list[SweepJob]:
    """The jobs of the multiruns under ``directory`` that wrote no complete ``results.json``.

    Args:
      directory: a sweep's folder (it holds ``multirun.yaml``) or a folder above several.
      finished: the complete ``results.json`` files found under it.
    """
    unfinished = []
    for sweep in sorted(path.parent for path in Path(directory).rglob("multirun.yaml")):
        done = {_job_number(path.parent) for path in finished if sweep in path.parents}
        unfinished += [job for job in sweep_jobs(sweep) if job.number not in done]
    return unfinished


class Merged(NamedTuple):
    """What :func:`merge` returns.

    Attributes:
      markdown: the tables.
      records: the merged run records.
      merged: the ``results.json`` files merged.
      skipped: (file, reason) of the incomplete files left out.
      unfinished: the multirun's jobs with no complete ``results.json`` (named in the tables'
        header).
    """

    markdown: str
    records: list[dict]
    merged: list[Path]
    skipped: list[tuple[Path, str]]
    unfinished: list[SweepJob]


def merge(directory: str | Path) -> Merged:
    """Reads every ``results.json`` under ``directory`` and renders their runs as one table set.

    Raises:
      FileNotFoundError: ``directory`` does not exist.
      ValueError: no complete results under it, or results from different terrains.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"no such directory: {directory}")
    documents, merged, skipped = [], [], []
    for path in sorted(directory.rglob("results.json")):
        try:
            documents.append(read_results(path))
            merged.append(path)
        except (ValueError, OSError) as error:
            skipped.append((path, str(error)))
    if not documents:
        raise ValueError(f"no complete results.json under {directory}")
    terrains = {document["terrain"]["sha256"] for document in documents}
    if len(terrains) > 1:
        raise ValueError(
            f"the results under {directory} come from {len(terrains)} different terrains"
        )
    records = [record for document in documents for record in document["runs"]]
    jobs = ", ".join(
        f"`{path.parent.relative_to(directory)}` ({document['experiment']}, "
        f"{'/'.join(sorted({r['algorithm'] for r in document['runs']}))}, "
        f"{document['config']['population']} x {document['config']['iterations']})"
        for path, document in zip(merged, documents, strict=True)
    )
    terrain = documents[0]["terrain"]
    header = (
        f"Merged from {len(documents)} jobs on the {terrain['source']} terrain "
        f"{tuple(terrain['shape'])}: {jobs}."
    )
    unfinished = unfinished_jobs(directory, merged)
    if unfinished:
        header += " Not finished, so not in these tables: " + "; ".join(map(str, unfinished)) + "."
    return Merged(
        render_tables(records, terrain_sha256=terrains.pop(), header=header),
        records,
        merged,
        skipped,
        unfinished,
    )


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``spso-jax-report``; returns the exit code (2 for bad input)."""
    parser = argparse.ArgumentParser(prog="spso-jax-report", description=__doc__.split(": ", 1)[1])
    parser.add_argument(
        "directory", help="a multirun (or run) directory holding results.json files"
    )
    parser.add_argument("--no-plots", action="store_true", help="write tables.md only")
    parser.add_argument(
        "--partial",
        action="store_true",
        help="exit 0 even when some jobs of the multirun did not finish",
    )
    arguments = parser.parse_args(argv)
    if _leaderboards(Path(arguments.directory)):
        return _merge_leaderboards(Path(arguments.directory), not arguments.no_plots)
    try:
        markdown, records, merged, skipped, unfinished = merge(arguments.directory)
    except (FileNotFoundError, ValueError) as error:
        print(f"spso-jax-report: {error}", file=sys.stderr)
        return 2
    for path, reason in skipped:
        print(f"skipped incomplete {path}: {reason}", file=sys.stderr)
    written = [write_atomic(Path(arguments.directory) / "tables.md", markdown)]
    if not arguments.no_plots:
        from .figures import mean_cost_figures

        written += mean_cost_figures(records, Path(arguments.directory))
    print(f"merged {len(merged)} results into " + ", ".join(str(path) for path in written))
    for job in unfinished:
        print(f"spso-jax-report: {job} did not finish", file=sys.stderr)
    if unfinished and not arguments.partial:
        print(
            f"spso-jax-report: {len(unfinished)} of the multirun's jobs did not finish; "
            "their results are missing from the tables (--partial accepts that)",
            file=sys.stderr,
        )
        return 1
    return 0


def _leaderboards(directory: Path) -> list[Path]:
    from .leaderboard_command import is_leaderboard

    if not directory.is_dir():
        return []
    merged = directory / "results.json"  # a merge's own output is not a job
    found = sorted(directory.rglob("results.json"))
    return [path for path in found if path != merged and is_leaderboard(path)]


def _merge_leaderboards(directory: Path, plots: bool) -> int:
    """The leaderboard jobs under ``directory`` as one results.json, leaderboard.md and figures."""
    from .leaderboard_command import merge_leaderboards, write_outputs

    paths = _leaderboards(directory)
    try:
        document, arrays = merge_leaderboards(paths)
    except ValueError as error:
        print(f"spso-jax-report: {error}", file=sys.stderr)
        return 2
    written = [write_atomic(directory / "results.json", json.dumps(document, indent=1) + "\n")]
    written += write_outputs(document, directory, arrays, plots)
    print(f"merged {len(paths)} leaderboards into " + ", ".join(str(path) for path in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
