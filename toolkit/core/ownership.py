"""Output folders semgrasp owns: ``--overwrite`` deletes only what semgrasp wrote there.

A command that writes a folder (``convert``, ``augment``, ``synth``, ``demo``) claims it with
`output_folder`:

* it takes the folder's exclusive lock (`semgrasp.core.locks`): a second writer is refused;
* an empty or new folder is used as it is; a non-empty one is refused unless ``--resume``
  (kept) or ``--overwrite``: then every file in it must be one semgrasp wrote, or nothing is
  deleted and the error lists what is in the way;
* while the command runs, every file it writes through `semgrasp.core.atomic` (in this process or
  a worker) is appended to the folder's ledger, ``.semgrasp-owned`` (one relative path a
  line), so even a run killed half-way leaves a record of its files;
* when the command succeeds, the ledger is rewritten as the list of every file the folder
  holds but those that were there, not semgrasp's, when it began (a resumed run keeps a file
  of yours, and it stays yours); when it fails in a folder it created and wrote nothing to,
  the folder is removed.

A folder inside a claimed folder that holds a ledger of its own (a conversion the demo ran)
is judged by its own ledger. Symbolic links are never followed when deleting.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from semgrasp.core.errors import SemgraspError

LEDGER = ".semgrasp-owned"
_HEADER = "# files semgrasp wrote in this folder; --overwrite deletes only these\n"
# The real paths of the folders being written now, for `note_written` (in the environment so
# that worker processes, forked or spawned, see them too).
_ACTIVE = "SEMGRASP_OUTPUT_FOLDERS"
_SHOWN = 8


def _active() -> list[str]:
    text = os.environ.get(_ACTIVE, "")
    return [root for root in text.split(os.pathsep) if root]


def note_written(path: str | os.PathLike[str]) -> None:
    """Record `path` (just written) in the ledger of the innermost folder being written that
    holds it; nothing when no such folder is active."""
    roots = _active()
    if not roots:
        return
    real = os.path.abspath(path)  # no system calls; the real path only where links intervene
    inside = [root for root in roots if real.startswith(root + os.sep)]
    if not inside:
        real = os.path.realpath(path)
        inside = [root for root in roots if real.startswith(root + os.sep)]
    if not inside:
        return
    root = max(inside, key=len)
    line = os.fsencode(real[len(root) + 1 :].replace(os.sep, "/")) + b"\n"
    os.write(_ledger_fd(root), line)  # one append: lines of several processes never interleave


# root → (process id, inode, descriptor) of its open ledger: one open per process and ledger,
# reopened when the ledger was replaced (sealed, cleared) or in a forked child.
_OPEN: dict[str, tuple[int, int, int]] = {}


def _ledger_fd(root: str) -> int:
    path = os.path.join(root, LEDGER)
    known = _OPEN.get(root)
    if known is not None and known[0] == os.getpid():
        try:
            if os.stat(path).st_ino == known[1]:
                return known[2]
        except FileNotFoundError:
            pass
        os.close(known[2])
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_CLOEXEC, 0o644)
    _OPEN[root] = (os.getpid(), os.fstat(fd).st_ino, fd)
    return fd


def _ledger(folder: Path) -> set[str] | None:
    """The relative paths the folder's ledger lists, or None when it has no ledger."""
    try:
        data = (folder / LEDGER).read_bytes()
    except (FileNotFoundError, NotADirectoryError):
        return None
    lines = (os.fsdecode(line) for line in data.splitlines())
    return {line for line in lines if line and not line.startswith("#")}


def owned_files(folder: str | os.PathLike[str]) -> set[str]:
    """The relative paths (``/``-separated) the ledger of `folder` lists; empty without one."""
    return _ledger(Path(folder)) or set()


def _is_temporary(name: str) -> bool:
    from semgrasp.core.atomic import TEMP_MARKER

    return name.startswith(".") and TEMP_MARKER in name


def survey(folder: str | os.PathLike[str]) -> tuple[list[Path], list[Path]]:
    """``(files semgrasp wrote, everything else)`` under `folder`; the second list holds
    every entry of a folder without a ledger. Temporary files of killed writes count as
    semgrasp's; links count as entries, never followed."""
    root = Path(folder)
    owned = _ledger(root)
    ours: list[Path] = []
    foreign: list[Path] = []
    for directory, folders, files in os.walk(root):
        here = Path(directory)
        for name in list(folders):
            sub = here / name
            if sub.is_symlink():
                files.append(name)
                folders.remove(name)
            elif (sub / LEDGER).is_file():
                folders.remove(name)
                inner_ours, inner_foreign = survey(sub)
                ours += [*inner_ours, sub / LEDGER]
                foreign += inner_foreign
        for name in files:
            path = here / name
            if here == root and name == LEDGER:
                continue
            relative = path.relative_to(root).as_posix()
            mine = owned is not None and (relative in owned or _is_temporary(name))
            (ours if mine else foreign).append(path)
    return ours, foreign


def _refuse_foreign(folder: Path, foreign: list[Path]) -> None:
    shown = ", ".join(str(path.relative_to(folder)) for path in foreign[:_SHOWN])
    more = f" and {len(foreign) - _SHOWN} more" if len(foreign) > _SHOWN else ""
    if _ledger(folder) is None:
        reason = "was not written by semgrasp (it has no .semgrasp-owned ledger)"
    else:
        reason = f"holds {len(foreign)} file(s) semgrasp did not write"
    raise SemgraspError(
        f"--overwrite: {folder} {reason}; nothing was deleted. In the way: {shown}{more}. "
        "Move them away or choose another folder"
    )


def clear_owned(folder: str | os.PathLike[str]) -> int:
    """Delete what semgrasp wrote in `folder` (and the folders that held only that); refuse,
    deleting nothing, when anything else is there. Returns the number of files deleted."""
    root = Path(folder)
    ours, foreign = survey(root)
    if foreign:
        _refuse_foreign(root, foreign)
    parents = set()
    for path in ours:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
        parents.update(p for p in path.parents if p != root and root in p.parents)
    for directory in sorted(parents, key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):  # not empty: it holds something else
            directory.rmdir()
    with contextlib.suppress(FileNotFoundError):
        (root / LEDGER).unlink()
    return len(ours)


def occupied(folder: Path) -> bool:
    """Whether `folder` holds anything besides its ledger."""
    return folder.is_dir() and any(entry.name != LEDGER for entry in os.scandir(folder))


def _seal(folder: Path, theirs: frozenset[Path] = frozenset()) -> None:
    """Rewrite the ledger as every file the folder holds now (nested ledgers aside), but
    `theirs`: files that were there, not semgrasp's, when the command began (a resumed run
    keeps them, and they stay the user's)."""
    from semgrasp.core.atomic import atomic_write_bytes

    ours, foreign = survey(folder)
    nested = {path.parent for path in ours if path.name == LEDGER}
    files = [
        path
        for path in ours + [path for path in foreign if path not in theirs]
        if not any(n == path.parent or n in path.parents for n in nested)
    ]
    listed = sorted(os.fsencode(p.relative_to(folder).as_posix()) for p in files)
    listed += sorted(os.fsencode(n.relative_to(folder).as_posix()) + b"/" for n in nested)
    atomic_write_bytes(folder / LEDGER, _HEADER.encode() + b"".join(f + b"\n" for f in listed))


@contextlib.contextmanager
def output_folder(
    folder: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    resume: bool = False,
    resumable: bool = False,
    among_others: bool = False,
    what: str = "the output folder",
) -> Iterator[Path]:
    """Claim `folder` for writing for the duration of the block (module docstring).

    `resume` keeps what the folder holds (the command continues an interrupted run);
    `overwrite` first deletes what semgrasp wrote there (`clear_owned`); `resumable` says
    whether the refusal of a non-empty folder should mention ``--resume``. With
    `among_others` (a report written into a folder of the user's) nothing is refused or
    deleted and the ledger lists only the files written, never what was there before. Raises
    `SemgraspError` for a file in the way, a non-empty folder without either, or a folder
    another process is writing.
    """
    from semgrasp.core.locks import folder_lock

    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise SemgraspError(f"{what} {path} is a file, not a folder")
    if overwrite and resume:
        raise SemgraspError("--overwrite and --resume exclude each other")
    with folder_lock(path):
        created = not path.exists()
        if occupied(path) and not (resume or among_others):
            if not overwrite:
                raise SemgraspError(
                    f"{what} {path} is not empty; pass --overwrite to replace what semgrasp "
                    "wrote there"
                    + (" or --resume to continue an interrupted run" if resumable else "")
                )
            clear_owned(path)
        path.mkdir(parents=True, exist_ok=True)
        ledger = path / LEDGER
        new_ledger = not ledger.exists()
        if new_ledger:
            ledger.write_text(_HEADER, encoding="utf-8")
        theirs = frozenset(survey(path)[1]) if resume else frozenset()
        real = os.path.realpath(path)
        previous = os.environ.get(_ACTIVE)
        os.environ[_ACTIVE] = os.pathsep.join([*_active(), real])
        try:
            yield path
        except BaseException:
            _restore(previous, real)
            # A failed command leaves nothing behind where it wrote nothing.
            if new_ledger and _ledger(path) == set():
                with contextlib.suppress(OSError):
                    ledger.unlink()
                    if created:
                        path.rmdir()
            raise
        _restore(previous, real)
        if not among_others:
            _seal(path, theirs)


def _restore(previous: str | None, root: str) -> None:
    """End `root`'s claim: the active folders as they were before it, its ledger closed."""
    known = _OPEN.pop(root, None)
    if known is not None and known[0] == os.getpid():
        os.close(known[2])
    if previous is None:
        os.environ.pop(_ACTIVE, None)
    else:
        os.environ[_ACTIVE] = previous
