"""Finished chunks of a study kept in its run directory, so that a stopped study can resume."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np

from ..files import write_atomic

FOLDER = "chunks"
MANIFEST = "manifest.json"


class ChunkStore:
    """The finished chunks of one study in ``directory/chunks``: one file a chunk, each written
    atomically (a kill loses at most the chunk in flight), and the settings they were made with.

    A new store refuses a directory that already holds chunks unless it is resuming, and a
    resuming one refuses chunks made with other settings, naming them.

    Args:
      directory: the run directory.
      fingerprint: JSON-ready settings that decide the outcomes (the resolved config without
        the settings of output and progress, and the library's version).
      resume: go on with the chunks already in ``directory``.

    Raises:
      ValueError: chunks are there and ``resume`` is false, or they were made otherwise.
    """

    def __init__(self, directory: str | Path, fingerprint: dict, *, resume: bool):
        self.folder = Path(directory) / FOLDER
        manifest = self.folder / MANIFEST
        fingerprint = json.loads(json.dumps(fingerprint))  # as it reads back from the file
        self.resumed = manifest.exists()  # an earlier run's chunks (refused unless resuming)
        if self.resumed:
            if not resume:
                raise ValueError(
                    f"resume: {self.folder} holds the finished chunks of a stopped study; "
                    "add resume=true to go on with them, or run in another directory"
                )
            made = json.loads(manifest.read_text(encoding="utf-8"))
            differ = _differences(made, fingerprint)
            if differ:
                raise ValueError(
                    f"resume: the chunks in {self.folder} were made with other settings: "
                    + "; ".join(differ[:4])
                )
        else:
            write_atomic(manifest, json.dumps(fingerprint, indent=1, sort_keys=True) + "\n")

    def _path(self, phase: int, chunk: int) -> Path:
        return self.folder / f"phase{phase:02d}-chunk{chunk:06d}.npz"

    def has(self, phase: int, chunk: int) -> bool:
        """Whether the chunk is finished."""
        return self._path(phase, chunk).exists()

    def load(self, phase: int, chunk: int, bounds: tuple[int, int]):
        """The chunk's saved ``(records, examples)``, or None if it is not finished.

        Raises:
          ValueError: the saved chunk holds other members (another ``chunk_size``).
        """
        path = self._path(phase, chunk)
        if not path.exists():
            return None
        with np.load(path) as saved:
            made = tuple(int(v) for v in saved["bounds"])
            if made != tuple(bounds):
                raise ValueError(
                    f"chunk_size: the finished chunks in {self.folder} hold runs {made[0]} to "
                    f"{made[1] - 1} in chunk {chunk}, this run's {bounds[0]} to {bounds[1] - 1}; "
                    f"resume with chunk_size={made[1] - made[0]}"
                )
            records = json.loads(str(saved["records"]))
            examples = {}
            for name in saved.files:
                if name.startswith("example."):
                    _, job, field = name.split(".", 2)
                    examples.setdefault(int(job), {})[field] = saved[name]
        return records, examples

    def save(self, phase: int, chunk: int, bounds, records: list[dict], examples: dict) -> None:
        """Writes a finished chunk: its job records and the full outcomes ``examples`` (job ->
        field -> array) that the figures draw."""
        arrays = dict(
            bounds=np.asarray(bounds, np.int64),
            records=np.asarray(json.dumps(records, allow_nan=True)),
        )
        for job, fields in examples.items():
            for field, value in fields.items():
                arrays[f"example.{job}.{field}"] = np.asarray(value)
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        write_atomic(self._path(phase, chunk), buffer.getvalue())

    def remove(self) -> None:
        """Deletes the chunks (once the study's results are written)."""
        shutil.rmtree(self.folder, ignore_errors=True)


def _differences(made: dict, now: dict, prefix: str = "") -> list[str]:
    """``"name: A there, B here"`` for every setting that differs (nested keys dotted)."""
    lines = []
    for name in sorted(set(made) | set(now)):
        there, here = made.get(name), now.get(name)
        if isinstance(there, dict) and isinstance(here, dict):
            lines += _differences(there, here, f"{prefix}{name}.")
        elif there != here:
            lines.append(f"{prefix}{name}: {json.dumps(there)} there, {json.dumps(here)} here")
    return lines
