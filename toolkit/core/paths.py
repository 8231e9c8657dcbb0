"""Path confinement: a path that comes from data may not leave its root.

The one mechanism, for reading and for writing:

* Reading: annotation files carry paths (LabelMe's ``imagePath``, COCO's ``file_name``, VOC
  split-file stems, the files a reader finds by listing a folder). A hostile or careless
  file could point at ``../../etc/passwd``, or a symbolic link inside the dataset at a file
  outside it; every file a reader opens goes through `resolve_data_path` (or `data_file`),
  which refuses what escapes the dataset root unless the user allowed it
  (``--allow-outside-root``).
* Writing: output names are made from sample stems; `check_name` makes sure a stem is one
  plain file-name component (no separator, no ``..``, valid UTF-8, short enough for the
  longest suffix a writer adds), so ``DEST / f"{stem}.jpg"`` cannot leave ``DEST``.
"""

from __future__ import annotations

import functools
import os
import re
from pathlib import Path, PurePosixPath

from semgrasp.core.errors import DataError, printable

_WINDOWS_DRIVE = re.compile(r"^[A-Za-z]:[\\/]")
# 255 bytes is the file-name limit of every common file system; writers append at most
# ``_perfect_depth.tiff`` (19 bytes) to a stem.
MAX_NAME_BYTES = 255 - len("_perfect_depth.tiff")
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def normalise_separators(reference: str) -> str:
    """Turn Windows separators into ``/`` (annotation tools on Windows write ``a\\b.jpg``)."""
    return reference.replace("\\", "/")


def resolve_data_path(
    reference: str,
    *,
    base: str | os.PathLike[str],
    root: str | os.PathLike[str] | None = None,
    allow_escape: bool = False,
    file: str | os.PathLike[str] | None = None,
    field: str | None = None,
) -> Path:
    """Resolve `reference` (relative to `base`) and check that it stays under `root`.

    `root` defaults to `base`. Symbolic links are resolved before the check, so a link that
    points outside the root is refused too. Absolute paths and Windows drive paths are
    refused unless `allow_escape`. `file` and `field` name the origin in the error.
    """
    if not reference or not reference.strip():
        raise DataError(file, field, "empty path")
    if "\x00" in reference:
        raise DataError(file, field, f"path {printable(reference)!r} holds a NUL character")
    if printable(reference) != reference:
        raise DataError(file, field, f"path {printable(reference)!r} is not valid Unicode")
    text = normalise_separators(reference)
    if any(len(part.encode("utf-8")) > 255 for part in text.split("/")):
        raise DataError(file, field, "a file name in the path is over 255 bytes long")
    is_absolute = PurePosixPath(text).is_absolute() or bool(_WINDOWS_DRIVE.match(reference))
    if is_absolute and not allow_escape:
        raise DataError(file, field, f"absolute path {reference!r} is not allowed in a data file")
    candidate = Path(text) if is_absolute else Path(base) / text
    confine = root if root is not None else base
    return _confine(candidate, confine, allow_escape, file, field, shown=reference)


@functools.lru_cache(maxsize=4096)
def _real_folder(folder: str) -> str:
    return os.path.realpath(folder)


def _realpath(path: Path) -> Path:
    """`os.path.realpath`, with the folders' real paths cached: a dataset's folders do not
    move during a run, and resolving every component of every file is a system call each."""
    folder, name = os.path.split(os.path.abspath(path))
    joined = os.path.join(_real_folder(folder), name)
    return Path(os.path.realpath(joined) if os.path.islink(joined) else joined)


def _confine(
    candidate: Path,
    root: str | os.PathLike[str],
    allow_escape: bool,
    file: str | os.PathLike[str] | None,
    field: str | None,
    *,
    shown: str,
) -> Path:
    resolved = _realpath(candidate)
    if allow_escape:
        return resolved
    confine = Path(_real_folder(os.path.abspath(root)))
    if resolved != confine and confine not in resolved.parents:
        raise DataError(
            file,
            field,
            f"path {shown!r} escapes the dataset root {str(confine)!r} "
            "(pass --allow-outside-root to permit it)",
        )
    return resolved


def data_file(
    path: str | os.PathLike[str],
    *,
    root: str | os.PathLike[str],
    allow_escape: bool = False,
    field: str | None = None,
) -> Path:
    """`path` (a file a reader is about to open, built from the dataset root and names found
    in it) resolved, refused when it, or a symbolic link on its way, leaves `root`."""
    return _confine(Path(path), root, allow_escape, path, field, shown=os.fspath(path))


def check_name(
    name: str, *, file: str | os.PathLike[str] | None = None, field: str | None = None
) -> str:
    """Return `name` when it is safe as one output file-name component, else `DataError`.

    Refused: empty names, ``.`` and ``..``, path separators (``/`` and ``\\``), control
    characters (NUL, newline), text that is not valid UTF-8 (file names read from a disk in
    another encoding arrive as surrogate escapes) and names over `MAX_NAME_BYTES` bytes.
    """
    if not name or name in (".", ".."):
        raise DataError(file, field, f"{name!r} cannot be a file name")
    if "/" in name or "\\" in name:
        raise DataError(file, field, f"{name!r} holds a path separator; a stem is one file name")
    if _CONTROL.search(name):
        raise DataError(file, field, f"{name!r} holds a control character")
    try:
        size = len(name.encode("utf-8"))
    except UnicodeEncodeError:
        raise DataError(
            file, field, f"the file name {printable(name)!r} is not valid UTF-8; rename it"
        ) from None
    if size > MAX_NAME_BYTES:
        raise DataError(
            file, field, f"the name is {size} bytes long; at most {MAX_NAME_BYTES} are supported"
        )
    return name
