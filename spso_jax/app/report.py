"""spso-jax-report DIR: merges the results.json files under DIR (a multirun) into DIR/tables.md and figures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .files import write_atomic
from .results_file import read_results
from .tables import render_tables


def merge(directory: str | Path) -> tuple[str, list[dict], list[Path], list[tuple[Path, str]]]:
    """Reads every ``results.json`` under ``directory`` and renders their runs as one table set.

    Returns:
      ``(markdown, records, merged, skipped)``: the tables, the merged run records, the files
      merged and the (file, reason) of incomplete files left out.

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
        raise ValueError(f"the results under {directory} come from {len(terrains)} different terrains")
    records = [record for document in documents for record in document["runs"]]
    jobs = ", ".join(
        f"`{path.parent.relative_to(directory)}` ({document['experiment']}, "
        f"{'/'.join(sorted({r['algorithm'] for r in document['runs']}))}, "
        f"{document['config']['population']} x {document['config']['iterations']})"
        for path, document in zip(merged, documents)
    )
    terrain = documents[0]["terrain"]
    header = f"Merged from {len(documents)} jobs on the {terrain['source']} terrain {tuple(terrain['shape'])}: {jobs}."
    return render_tables(records, terrain_sha256=terrains.pop(), header=header), records, merged, skipped


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``spso-jax-report``; returns the exit code (2 for bad input)."""
    parser = argparse.ArgumentParser(prog="spso-jax-report", description=__doc__.split(": ", 1)[1])
    parser.add_argument("directory", help="a multirun (or run) directory holding results.json files")
    parser.add_argument("--no-plots", action="store_true", help="write tables.md only")
    arguments = parser.parse_args(argv)
    try:
        markdown, records, merged, skipped = merge(arguments.directory)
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
