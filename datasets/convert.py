"""The conversion engine: any registered reader piped into any registered writer.

Format-agnostic: it knows only the `Reader` / `Writer` contract of `semgrasp.datasets.formats`.

* Parallel: ``workers`` processes (of this machine, or Ray actors with ``backend``) each read
  one item, write its files and then its *part* (what the aggregate files need) into the
  journal; at the end the main process lets the writer write its aggregate files from all
  parts.
* Atomic: every file is written through `semgrasp.core.atomic`; a sample counts as converted only
  once its part is in the journal (``DEST/.semgrasp-convert/parts/``), which happens after all
  its files are in place.
* Resumable: after a kill, ``resume=True`` removes stale temporary files, keeps the samples
  the journal lists and converts the rest; the result equals an uninterrupted run (writers
  are deterministic, aggregate files are written once from all parts in item order). The
  journal is deleted when the conversion finishes.
* Safe: the destination is claimed with `semgrasp.core.ownership.output_folder` (one writer at a
  time; a non-empty destination is refused unless ``resume``, or ``overwrite``, which deletes
  only what semgrasp wrote there); a destination that is, holds or lies inside the source is
  refused; item names that are not one plain, UTF-8 file name are skipped with the reason.
* Watchful: a worker process that dies stops the run at once (`WorkerDied`, naming the
  unfinished items); ``resume`` finishes them.
* Honest: a bad item is skipped with its reason (or, with ``strict``, stops the run before the
  aggregate files are written; fix it and resume); warnings and the contents the target format
  cannot hold are reported in the `ConvertSummary`.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from semgrasp.core.atomic import atomic_write_json
from semgrasp.core.errors import DataError, SemgraspError, printable
from semgrasp.core.ownership import output_folder
from semgrasp.core.parallel import (
    LOCAL,
    Backend,
    WorkerDied,
    parallel_map,
    resolve_workers,
    worker_state,
)
from semgrasp.datasets.formats import (
    CONTENTS,
    Reader,
    Writer,
    get_format,
    lost_information,
    output_stem,
    reader_class,
    writer_class,
)

JOURNAL = ".semgrasp-convert"
Progress = Callable[[int, int], None]


@dataclass
class Skipped:
    """An item that was not converted, and why."""

    item: str
    reason: str


@dataclass
class ConvertSummary:
    """What a conversion did. `converted` counts samples done in this run, `resumed` those
    an earlier, interrupted run had done; `files` are the writer's aggregate files; `lost`
    the contents the target format cannot hold that some sample had; `warnings` every
    warning's text and `warning_counts` their number per `DataWarning` code."""

    source: str
    dest: str
    from_format: str
    to_format: str
    total: int = 0
    converted: int = 0
    resumed: int = 0
    skipped: list[Skipped] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    lost: list[str] = field(default_factory=list)
    warning_counts: dict[str, int] = field(default_factory=dict)
    class_names: list[str] = field(default_factory=list)
    labels_file: str | None = None
    files: list[str] = field(default_factory=list)
    workers: int = 1
    stopped: bool = False
    seconds: float = 0.0

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _describe(error: BaseException) -> str:
    if isinstance(error, DataError):
        return str(error)
    return f"{type(error).__name__}: {error}"


def contents_of(sample: Any) -> list[str]:
    """The `CONTENTS` a sample actually holds (in that order)."""
    held = {
        "image": any(x is not None for x in (sample.image, sample.image_file, sample.image_data)),
        "depth": sample.depth is not None,
        "semantic": sample.semantic is not None and bool(sample.semantic.any()),
        "instances": bool(sample.instances),
        "grasps": bool(sample.all_grasps().size),
        "negative_grasps": bool(sample.negative_grasps.size),
    }
    return [name for name in CONTENTS if held[name]]


Converted = tuple[str, dict[str, Any] | None, str | None, list[tuple[str, str]], list[str]]


def _convert_one(item: str) -> Converted:
    """(item, part or None, skip reason or None, warnings as (code, text), the contents the
    sample held) for one item."""
    state = worker_state()
    reader: Reader = state["reader"]
    writer: Writer = state["writer"]
    sample = None
    try:
        sample = reader.read(item)
        sample.validate()
        contents = contents_of(sample)
        part = writer.write(sample)
        record = {"item": item, "part": part, "contents": contents}
        atomic_write_json(state["journal"] / f"{reader.stem(item)}.json", record, indent=None)
    except Exception as error:  # one bad item must not stop the others
        warnings = [(w.code, str(w)) for w in sample.warnings] if sample is not None else []
        return item, None, _describe(error), warnings, []
    return item, part, None, [(w.code, str(w)) for w in sample.warnings], contents


# -- the destination and its journal ----------------------------------------------------


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _check_overlap(source: Path, dest: Path) -> None:
    src, dst = source.resolve(), dest.resolve()
    if _inside(src, dst):
        raise SemgraspError(f"the destination {dest} is or contains the source {source}")
    if src.is_dir() and _inside(dst, src):
        raise SemgraspError(
            f"the destination {dest} lies inside the source {source}; its outputs would be "
            "read as input: choose a folder outside it"
        )


def _job(
    source: Path,
    from_format: str,
    to_format: str,
    labels: Path | None,
    read_options: dict[str, Any],
    write_options: dict[str, Any],
    class_names: list[str],
    items: list[str],
) -> dict[str, Any]:
    return json.loads(
        json.dumps(
            {
                "from": from_format,
                "to": to_format,
                "source": str(source.resolve()),
                "labels": None if labels is None else str(Path(labels).resolve()),
                "read_options": read_options,
                "write_options": write_options,
                "class_names": class_names,
                "items": items,
            },
            default=str,
        )
    )


def _prepare_dest(dest: Path, job: dict[str, Any], *, resume: bool, held: set[str]) -> dict:
    """Start the journal of `dest` or, with `resume`, read it (`semgrasp.core.journal`);
    returns the parts already done ({stem: (item, part)}) and adds the contents their samples
    held to `held`."""
    from semgrasp.core.journal import open_journal

    done: dict[str, tuple[str, dict[str, Any]]] = {}
    records = open_journal(dest, JOURNAL, job, resume=resume, what="conversion", command="convert")
    for stem, record in records.items():
        try:
            done[stem] = (record["item"], record["part"])
            held.update(record.get("contents", CONTENTS))
        except (KeyError, TypeError):
            (dest / JOURNAL / "parts" / f"{stem}.json").unlink()  # that sample is converted again
    return done


def convert(
    source: str | os.PathLike[str],
    dest: str | os.PathLike[str],
    *,
    from_format: str,
    to_format: str,
    labels: str | os.PathLike[str] | None = None,
    workers: int | str = 1,
    backend: Backend = LOCAL,
    strict: bool = False,
    overwrite: bool = False,
    resume: bool = False,
    read_options: dict[str, Any] | None = None,
    write_options: dict[str, Any] | None = None,
    max_pixels: int | None = None,
    allow_outside_root: bool = False,
    progress: Progress | None = None,
    wrap_reader: Callable[[Reader], Reader] | None = None,
    job_extra: dict[str, Any] | None = None,
) -> ConvertSummary:
    """Convert the dataset at `source` (format `from_format`) into `dest` (`to_format`).

    Options are those of the reader and writer classes (``OPTIONS``); see the module
    docstring for the guarantees. `wrap_reader` replaces the reader by one built on it (the
    augmentation reader of `semgrasp augment`); `job_extra` describes that wrapping, so that
    ``--resume`` refuses a run made with other settings. Raises `SemgraspError` for unusable
    arguments; bad items are skipped (listed in the summary) unless `strict`.
    """
    if overwrite and resume:
        raise SemgraspError("--overwrite and --resume exclude each other")
    started = time.perf_counter()
    source, dest = Path(source), Path(dest)
    for name in (from_format, to_format):
        get_format(name)  # an unknown name fails here, listing the known ones
    if not source.exists():
        raise SemgraspError(f"the source {source} does not exist")
    _check_overlap(source, dest)
    read_options, write_options = dict(read_options or {}), dict(write_options or {})
    reader = reader_class(from_format)(
        source,
        labels=labels,
        max_pixels=max_pixels,
        allow_outside_root=allow_outside_root,
        **read_options,
    )
    if wrap_reader is not None:
        reader = wrap_reader(reader)
    items = reader.items()
    class_names = reader.class_names()
    writer = writer_class(to_format)(dest, class_names, max_pixels=max_pixels, **write_options)
    summary = ConvertSummary(
        str(source),
        str(dest),
        from_format,
        to_format,
        total=len(items),
        lost=lost_information(from_format, to_format),
        class_names=list(class_names),
        labels_file=None if getattr(reader, "labels", None) is None else str(reader.labels),
    )
    stem_of: dict[str, str] = {}  # the items that will be converted, and their stems
    first_item: dict[str, str] = {}
    for item in items:
        try:
            stem = output_stem(reader, item)
        except DataError as error:
            summary.skipped.append(Skipped(printable(item), f"{error}; not converted"))
            continue
        if stem in first_item:
            summary.skipped.append(
                Skipped(item, f"duplicate stem {stem!r} (also {first_item[stem]}); not converted")
            )
            continue
        first_item[stem] = item
        stem_of[item] = stem
    job = _job(
        source,
        from_format,
        to_format,
        labels,
        read_options,
        write_options,
        class_names,
        list(stem_of),
    )
    if job_extra:
        job["extra"] = json.loads(json.dumps(job_extra, default=str))
    with output_folder(
        dest, overwrite=overwrite, resume=resume, resumable=True, what="the destination"
    ):
        held: set[str] = set()
        done = _prepare_dest(dest, job, resume=resume, held=held)
        writer.prepare()
        journal = dest / JOURNAL / "parts"
        todo: list[str] = []
        for item, stem in stem_of.items():
            if stem in done and done[stem][0] == item:
                summary.resumed += 1
            else:
                todo.append(item)
        state = {"reader": reader, "writer": writer, "journal": journal}
        summary.workers = resolve_workers(workers, len(todo), backend=backend)
        results = parallel_map(
            _convert_one, todo, workers=summary.workers, state=state, backend=backend
        )
        finished: set[str] = set()
        try:
            if progress:
                progress(summary.resumed, len(stem_of))
            for item, part, reason, warnings, contents in _finishing(results, todo, finished):
                finished.add(item)
                held.update(contents)
                for code, text in warnings:
                    summary.warnings.append(text)
                    summary.warning_counts[code] = summary.warning_counts.get(code, 0) + 1
                if reason is not None:
                    summary.skipped.append(Skipped(item, reason))
                    if strict:
                        summary.stopped = True
                        break
                else:
                    done[stem_of[item]] = (item, part)
                    summary.converted += 1
                if progress:
                    progress(summary.resumed + summary.converted, len(stem_of))
        finally:
            results.close()
        if not summary.stopped:
            parts = [(stem_of[i], done[stem_of[i]][1]) for i in items if stem_of.get(i) in done]
            summary.files = [str(path) for path in writer.finish(parts)]
            shutil.rmtree(dest / JOURNAL, ignore_errors=True)
    # what the target cannot hold and some sample of the source had
    summary.lost = [name for name in summary.lost if name in held]
    summary.seconds = time.perf_counter() - started
    return summary


def _finishing(results: Iterable[Any], todo: list[str], finished: set[str]) -> Iterator[Any]:
    """`results`, with a dead worker reported as the items still unfinished."""
    try:
        yield from results
    except WorkerDied as error:
        unfinished = [item for item in todo if item not in finished]
        shown = ", ".join(printable(item) for item in unfinished[:5])
        more = " …" if len(unfinished) > 5 else ""
        raise WorkerDied(
            f"{error}; {len(unfinished)} item(s) unfinished ({shown}{more}); what is done is "
            "kept: rerun with --resume to finish"
        ) from None


def iter_samples(
    reader: Reader, function: Callable[[Any], Any], items: Iterable[str], *, workers: int = 1
) -> Iterator[Any]:
    """Run `function(item)` (which reads `reader_state()`) over `items` in order, in
    `workers` processes: the shared engine of ``check`` and ``stats``."""
    return parallel_map(function, list(items), workers=workers, state={"reader": reader})


def reader_state() -> Reader:
    """The reader inside a function run by `iter_samples`."""
    return worker_state()["reader"]
