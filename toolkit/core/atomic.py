"""Atomic file writes: write to a temporary file beside the target, then rename.

A reader never sees a half-written file: either the old content (or no file) or the new one.
An exception or a signal handled by Python (Ctrl-C, SIGTERM turned into SystemExit) removes the
temporary file. A process killed outright (SIGKILL, power loss) can leave a temporary file
named ``.<name>.tmp-*``; `remove_stale_temporaries` deletes those before a run resumes.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from semgrasp.core.ownership import note_written

TEMP_MARKER = ".tmp-"


def _temporary_name(path: Path) -> Path:
    # Same folder (rename stays on one file system) and same suffix (writers that pick the
    # format from the extension, such as Pillow and OpenCV, still work).
    # The stem is shortened where needed so that a name near the 255-byte limit still has a
    # temporary name that fits.
    tail = f"{TEMP_MARKER}{os.getpid()}-{secrets.token_hex(4)}{path.suffix}"
    stem = path.stem
    room = 255 - 1 - len(tail.encode("utf-8", "surrogateescape"))
    while len(stem.encode("utf-8", "surrogateescape")) > room:
        stem = stem[:-1]
    return path.with_name(f".{stem}{tail}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, fsync: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write to; on success it is renamed onto `path`.

    The parent folder is created when missing. With `fsync`, the file's data is flushed to
    disk before the rename (for checkpoints that must survive a power loss).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = _temporary_name(target)
    try:
        yield temporary
        if not temporary.exists():
            raise FileNotFoundError(f"{target}: nothing was written to the temporary file")
        if fsync:
            fd = os.open(temporary, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        # A new file goes into the ledger before the rename, so a kill between the two leaves a
        # listed file that does not exist (harmless), never a file the ledger does not list
        # (which --overwrite would then refuse as someone else's).
        existed = target.exists()
        if not existed:
            note_written(target)
        os.replace(temporary, target)
        if existed:
            note_written(target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()
        raise


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str],
    mode: str = "w",
    *,
    encoding: str | None = "utf-8",
    fsync: bool = False,
) -> Iterator[IO[Any]]:
    """Open `path` for writing through a temporary file (`mode` "w" or "wb")."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes only ('w' or 'wb'), not {mode!r}")
    with atomic_path(path, fsync=fsync) as temporary:
        kwargs = {"encoding": encoding} if mode == "w" else {}
        with open(temporary, mode, **kwargs) as handle:
            yield handle


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, *, fsync: bool = False) -> None:
    with atomic_open(path, "wb", fsync=fsync) as handle:
        handle.write(data)


def atomic_write_text(path: str | os.PathLike[str], text: str, *, fsync: bool = False) -> None:
    with atomic_open(path, "w", fsync=fsync) as handle:
        handle.write(text)


def atomic_write_json(path: str | os.PathLike[str], obj: Any, *, indent: int | None = 2) -> None:
    """Write `obj` as UTF-8 JSON (non-ASCII kept as is) atomically."""
    atomic_write_text(path, json.dumps(obj, indent=indent, ensure_ascii=False) + "\n")


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Delete temporary files left under `folder` by killed writers; returns what was removed."""
    removed = []
    for candidate in Path(folder).rglob(f".*{TEMP_MARKER}*"):
        if candidate.is_file():
            candidate.unlink()
            removed.append(candidate)
    return removed
