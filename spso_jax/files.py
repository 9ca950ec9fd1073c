"""Atomic file output: a reader sees the old file or the complete new one, never a partial one."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def write_atomic_with(path: str | os.PathLike, write: Callable[[str], None]) -> Path:
    """Calls ``write(temporary)`` on a file beside ``path``, then renames it onto ``path``.

    The temporary file keeps ``path``'s suffix (writers that pick a format from it work) and gets
    an ordinary file's permissions; it is removed if ``write`` fails, leaving any old file intact.

    Returns:
      The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(
        prefix=f".{path.stem}-", suffix=path.suffix, dir=path.parent
    )
    os.close(handle)
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp makes the file private
        write(temporary)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


def write_atomic(path: str | os.PathLike, data: str | bytes) -> Path:
    """Writes text (UTF-8) or bytes to ``path`` atomically, flushed to disk before the rename."""

    def write(temporary: str) -> None:
        with open(temporary, "wb") as stream:
            stream.write(data.encode("utf-8") if isinstance(data, str) else data)
            stream.flush()
            os.fsync(stream.fileno())

    return write_atomic_with(path, write)
