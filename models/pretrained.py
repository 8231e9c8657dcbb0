"""The model zoo: trained weights shipped inside the project, and `zoo:NAME` checkpoint paths.

A zoo is a folder with ``manifest.json`` and one checkpoint file per model. The shipped zoo is
``models/weights/`` (``SEMGRASP_ZOO`` or ``--zoo DIR`` names another). Each manifest entry:

    name      the model's zoo name (``zoo:NAME`` loads it)
    task      segmentation | grasp | detection
    builder   the registered model builder the checkpoint names
    file      the checkpoint's file name inside the zoo folder
    sha256    of that file (checked before every load), bytes: its size
    dtype     how the floating-point weights are stored (float16: loaded into float32 models)
    command   the exact `semgrasp` command that trained it, config: the run's resolved config
    data      the data version it was trained on (e.g. ``{"benchmark": "clutter-v1", ...}``)
    records   metric records measured with the shipped file (what `zoo rescore` and the
              re-scoring test compare against)
    notes     what a reader should know that the fields do not say (e.g. a run stopped early)

Files are slim checkpoints (`pack_checkpoint`): the model, its classes, view and config; no
optimizer state; a checksum of their content (the shipped files predate it and have none: the
manifest's sha256 covers them). They load through `semgrasp.models.checkpoint.load_checkpoint`.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semgrasp.core.errors import DataError, SemgraspError

ZOO_PREFIX = "zoo:"
DEFAULT_ZOO = Path(__file__).with_name("weights")
MANIFEST = "manifest.json"
MANIFEST_FORMAT = "semgrasp.zoo"
_VERIFIED: dict[tuple[str, int, int], str] = {}  # (path, size, mtime_ns) → sha256 seen


@dataclass(frozen=True)
class ZooEntry:
    """One model of a zoo (the module docstring's fields); `path` is the file on disk."""

    name: str
    task: str
    builder: str
    file: str
    sha256: str
    bytes: int
    path: Path
    dtype: str = "float32"
    command: str = ""
    config: dict[str, Any] = field(default_factory=dict)
    data: dict[str, Any] = field(default_factory=dict)
    records: dict[str, Any] = field(default_factory=dict)
    notes: str = ""

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "task": self.task,
            "builder": self.builder,
            "file": self.file,
            "sha256": self.sha256,
            "bytes": self.bytes,
            "dtype": self.dtype,
            "command": self.command,
            "config": self.config,
            "data": self.data,
            "records": self.records,
            "notes": self.notes,
        }


def zoo_dir(zoo: str | os.PathLike[str] | None = None) -> Path:
    """The zoo folder: `zoo`, else ``$SEMGRASP_ZOO``, else the shipped one."""
    if zoo is not None:
        return Path(zoo)
    return Path(os.environ.get("SEMGRASP_ZOO") or DEFAULT_ZOO)


def zoo_entries(zoo: str | os.PathLike[str] | None = None) -> list[ZooEntry]:
    """Every model of the zoo's manifest, in its order (an absent manifest: none)."""
    folder = zoo_dir(zoo)
    path = folder / MANIFEST
    if not path.is_file():
        return []
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise DataError(path, None, f"not a readable zoo manifest ({error})") from error
    if not isinstance(raw, dict) or raw.get("format") != MANIFEST_FORMAT:
        raise DataError(path, "format", f"not a zoo manifest (expected {MANIFEST_FORMAT!r})")
    entries = []
    for index, item in enumerate(raw.get("models", [])):
        try:
            file = str(item["file"])
            if Path(file).name != file or file in ("", ".", ".."):
                raise ValueError(f"file {file!r} must be a plain name inside the zoo folder")
            entries.append(
                ZooEntry(
                    name=str(item["name"]),
                    task=str(item["task"]),
                    builder=str(item["builder"]),
                    file=file,
                    sha256=str(item["sha256"]),
                    bytes=int(item["bytes"]),
                    path=folder / file,
                    dtype=str(item.get("dtype", "float32")),
                    command=str(item.get("command", "")),
                    config=dict(item.get("config") or {}),
                    data=dict(item.get("data") or {}),
                    records=dict(item.get("records") or {}),
                    notes=str(item.get("notes", "")),
                )
            )
        except (KeyError, TypeError, ValueError) as error:
            raise DataError(path, f"models[{index}]", str(error)) from error
    return entries


def zoo_entry(name: str, zoo: str | os.PathLike[str] | None = None) -> ZooEntry:
    """The entry called `name`; a clear error listing the zoo's models otherwise."""
    entries = zoo_entries(zoo)
    for entry in entries:
        if entry.name == name:
            return entry
    known = ", ".join(e.name for e in entries) or "none"
    raise SemgraspError(
        f"zoo:{name}: no such model in {zoo_dir(zoo)} (models: {known}; `semgrasp zoo list`)"
    )


def has_model(name: str, zoo: str | os.PathLike[str] | None = None) -> bool:
    return any(entry.name == name for entry in zoo_entries(zoo))


def file_sha256(path: str | os.PathLike[str]) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def checked_file(entry: ZooEntry) -> Path:
    """`entry`'s file after checking it exists, has its size and its sha256 (once per
    process for an unchanged file)."""
    path = entry.path
    if not path.is_file():
        raise DataError(path, None, f"zoo model {entry.name!r}: file missing")
    stat = path.stat()
    if stat.st_size != entry.bytes:
        raise DataError(
            path, "bytes", f"zoo model {entry.name!r}: {stat.st_size} bytes, manifest {entry.bytes}"
        )
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns)
    if _VERIFIED.get(key) != entry.sha256:
        actual = file_sha256(path)
        if actual != entry.sha256:
            raise DataError(
                path,
                "sha256",
                f"zoo model {entry.name!r}: sha256 {actual[:12]}… differs from the manifest's "
                f"{entry.sha256[:12]}… (a damaged or replaced file)",
            )
        _VERIFIED[key] = actual
    return path


def resolve_checkpoint(path: str | os.PathLike[str]) -> Path:
    """A checkpoint path, with ``zoo:NAME`` resolved to the zoo's checked file."""
    text = os.fspath(path)
    if text.startswith(ZOO_PREFIX):
        return checked_file(zoo_entry(text[len(ZOO_PREFIX) :]))
    return Path(text)


def load_model(name: str, map_location: Any = "cpu"):
    """Zoo model `name` built, its weights loaded (float32, eval mode): ``(model, checkpoint)``.
    For a whole pipeline use ``GraspNet.from_checkpoint("zoo:NAME")``, ``load_segmenter(…)``
    or ``Detector.from_checkpoint(…)``, which take ``zoo:NAME`` like a path."""
    from semgrasp.models.checkpoint import model_from_checkpoint

    return model_from_checkpoint(f"{ZOO_PREFIX}{name}", map_location)


def pack_checkpoint(checkpoint: Mapping[str, Any], *, half: bool = True) -> dict[str, Any]:
    """A slim copy of a training checkpoint for shipping: the fields a model needs to load
    and describe itself, floating-point weights as float16 when `half`, and its checksum."""
    import torch

    from semgrasp.models.checkpoint import content_checksum

    keep = ("format", "version", "task", "builder", "model_options", "classes", "config")
    keep += ("metrics", "epoch", "step", "input_size", "grasp_view")
    slim = {key: checkpoint[key] for key in keep if key in checkpoint}
    state = {}
    for key, value in checkpoint["state_dict"].items():
        floating = torch.is_tensor(value) and value.is_floating_point()
        state[key] = value.to(torch.float16) if half and floating else value
    slim["state_dict"] = state
    slim["storage_dtype"] = "float16" if half else "float32"
    slim["checksum"] = content_checksum(slim)
    return slim


def write_manifest(entries: list[ZooEntry], zoo: str | os.PathLike[str] | None = None) -> Path:
    from semgrasp.core.atomic import atomic_write_json

    path = zoo_dir(zoo) / MANIFEST
    atomic_write_json(
        path,
        {"format": MANIFEST_FORMAT, "version": 1, "models": [e.to_json() for e in entries]},
    )
    return path


def add_to_zoo(
    checkpoint_path: str | os.PathLike[str],
    name: str,
    *,
    zoo: str | os.PathLike[str] | None = None,
    command: str = "",
    data: Mapping[str, Any] | None = None,
    records: Mapping[str, Any] | None = None,
    half: bool = True,
    notes: str = "",
) -> ZooEntry:
    """Pack a training checkpoint into the zoo as `name` (replacing an entry of that name)
    and record it in the manifest; returns the new entry."""
    import torch

    from semgrasp.core.atomic import atomic_path
    from semgrasp.models.checkpoint import load_checkpoint

    if not name or any(c in name for c in "/\\:") or name.startswith("."):
        raise SemgraspError(f"zoo name {name!r}: letters, digits, - and _ only")
    checkpoint = load_checkpoint(checkpoint_path)
    folder = zoo_dir(zoo)
    folder.mkdir(parents=True, exist_ok=True)
    file = f"{name}.pt"
    buffer = io.BytesIO()  # not the temporary file: its random name would go into the archive
    torch.save(pack_checkpoint(checkpoint, half=half), buffer)
    with atomic_path(folder / file, fsync=True) as temporary:
        Path(temporary).write_bytes(buffer.getvalue())
    path = folder / file
    entry = ZooEntry(
        name=name,
        task=str(checkpoint.get("task", "")),
        builder=str(checkpoint["builder"]),
        file=file,
        sha256=file_sha256(path),
        bytes=path.stat().st_size,
        path=path,
        dtype="float16" if half else "float32",
        command=command,
        config=dict(checkpoint.get("config") or {}),
        data=dict(data or {}),
        records=dict(records or {}),
        notes=notes,
    )
    entries = zoo_entries(zoo)
    names = [e.name for e in entries]
    if name in names:  # a new version keeps its place in the list
        entries[names.index(name)] = entry
    else:
        entries.append(entry)
    write_manifest(entries, zoo)
    return entry


def set_records(
    name: str, records: Mapping[str, Any], zoo: str | os.PathLike[str] | None = None
) -> ZooEntry:
    """Replace the metric records of zoo model `name` (measured with its shipped file)."""
    from dataclasses import replace

    entries = zoo_entries(zoo)
    updated = None
    for index, entry in enumerate(entries):
        if entry.name == name:
            updated = entries[index] = replace(entry, records=dict(records))
    if updated is None:
        zoo_entry(name, zoo)  # raises the listing error
    write_manifest(entries, zoo)
    return updated


def verify_zoo(zoo: str | os.PathLike[str] | None = None) -> list[tuple[ZooEntry, str | None]]:
    """Each entry with None when its file matches its sha256 and size and the model it names
    builds and takes its weights, else the reason it does not."""
    from semgrasp.models.checkpoint import model_from_checkpoint

    results = []
    for entry in zoo_entries(zoo):
        try:
            checked_file(entry)
            _, checkpoint = model_from_checkpoint(entry.path)
            if checkpoint["builder"] != entry.builder:
                raise DataError(entry.path, "builder", f"is {checkpoint['builder']!r}")
            results.append((entry, None))
        except (SemgraspError, DataError, OSError) as error:
            results.append((entry, str(error)))
    return results
