"""Path confinement: a path read from a data file may not leave its dataset root.

Annotation files carry paths (LabelMe's ``imagePath``, COCO's ``file_name``). A hostile or
careless file could point at ``../../etc/passwd``; every such path goes through
`resolve_data_path`, which refuses what escapes the root unless the user allowed it.
"""

from __future__ import annotations

import os
import re
from pathlib import Path, PurePosixPath

from semgrasp.errors import DataError

_WINDOWS_DRIVE = re.compile(r"^[A-Za-z]:[\\/]")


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
    text = normalise_separators(reference)
    is_absolute = PurePosixPath(text).is_absolute() or bool(_WINDOWS_DRIVE.match(reference))
    if is_absolute and not allow_escape:
        raise DataError(file, field, f"absolute path {reference!r} is not allowed in a data file")
    candidate = Path(text) if is_absolute else Path(base) / text
    resolved = Path(os.path.realpath(candidate))
    if allow_escape:
        return resolved
    confine = Path(os.path.realpath(root if root is not None else base))
    if resolved != confine and confine not in resolved.parents:
        raise DataError(
            file,
            field,
            f"path {reference!r} escapes the dataset root {str(confine)!r} "
            "(pass --allow-outside-root to permit it)",
        )
    return resolved
