"""An exclusive lock per output folder: one writer at a time.

The lock is a small file beside the folder (``.<name>.semgrasp-lock`` in its parent, so it
exists before the folder does and never shows among the outputs), locked with ``flock``.
The kernel drops the lock when its holder dies, however it dies, so a killed run never
leaves a folder locked; the file itself is removed on release. A second writer is refused at
once, with the holder's process id.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from semgrasp.core.errors import SemgraspError

SUFFIX = ".semgrasp-lock"


def lock_path(folder: str | os.PathLike[str]) -> Path:
    """Where the lock of `folder` lives (beside its real path, links resolved)."""
    real = Path(os.path.realpath(folder))
    return real.parent / f".{real.name}{SUFFIX}"


class FolderBusy(SemgraspError):
    """Another process holds the folder's lock."""


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the exclusive lock of `folder` for the duration of the block.

    Raises `FolderBusy` when another process holds it. The lock covers the folder's real
    path, so two spellings of one folder (a symbolic link, ``a/../a``) share a lock.
    """
    path = lock_path(folder)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise SemgraspError(f"cannot lock {folder}: {error.strerror or error}") from None
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as error:
            raise SemgraspError(
                f"cannot lock {folder} ({path}: {error.strerror or error})"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
            os.close(fd)
            if error.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise FolderBusy(
                    f"{folder} is being written by another semgrasp process (pid {holder}); "
                    "wait for it to finish, or choose another folder"
                ) from None
            raise SemgraspError(f"cannot lock {folder}: {error.strerror or error}") from None
        # The file may have been removed by its previous holder between our open and flock:
        # then we hold a lock on a file nobody else can find; take the one at the path.
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
        os.close(fd)
