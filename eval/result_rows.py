"""Measured results of JSON records as rows: one row per result, the same identity columns
for every kind, then the kind's own numbers.

=================  =================================  ==========================================
table              records (kind)                     one row per
=================  =================================  ==========================================
segmentation       ``eval.seg``                       record (+ speed of a ``bench.model``)
speed              ``bench.model``, ``bench.compare``  timed model of the record
grasp              ``eval.grasp``, ``eval.rectangle``  record (image-wise, object-wise, other)
task_grasp         ``eval.task_grasp``, ``sim.grasp``  method of the record / record
detection          ``eval.det``                       record
objects            ``eval.task_grasp`` ``by_objects``  object count of the record
viewpoint          ``sim.viewpoint``                  record
=================  =================================  ==========================================

Identity columns (`IDENTITY`): ``table``, ``kind``, ``method`` (the name shown; distinct
within its table, see `distinct_names`), ``model`` (builder or method), ``run`` (the
training run of the checkpoint — ``runs/<run>/checkpoints/x.pt`` or ``zoo:<name>`` — else
the record's folder or file stem), ``data`` (the dataset folder's name), ``split``,
``device`` (where the numbers were measured: the record's ``device`` facts, else its host),
``record`` (the path shown: relative to the folder it was found in) and ``record_path``.
Rates are fractions as the records hold them; times carry their unit in the column name.

A ``sim.grasp`` / ``sim.viewpoint`` shard whose merged record (``sim merge``) is among the
records is left out: the merge holds its trials. A field a row needs that is missing or of
the wrong type is a `DataError` naming the file and the field.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from semgrasp.core.errors import DataError, printable
from semgrasp.eval.intervals import wilson_interval
from semgrasp.eval.record_metrics import checked, count, grasp_split_kind, metric_value, number
from semgrasp.eval.record_metrics import field as record_field

IDENTITY = ["table", "kind", "method", "model", "run", "data", "split", "device"]
PROVENANCE = ["record", "record_path", "created"]

KIND_TABLE = {
    "eval.seg": "segmentation",
    "bench.model": "speed",
    "bench.compare": "speed",
    "eval.grasp": "grasp",
    "eval.rectangle": "grasp",
    "eval.task_grasp": "task_grasp",
    "sim.grasp": "task_grasp",
    "eval.det": "detection",
    "sim.viewpoint": "viewpoint",
}


@dataclass(frozen=True)
class LoadedRecord:
    path: Path
    label: str  # the path shown in tables: relative to the folder it was found in
    record: dict[str, Any]


# -- fields -----------------------------------------------------------------------------------


def _get(item: LoadedRecord, path: str, shape: type | None = None) -> Any:
    return record_field(item.record, path, str(item.path), shape)


def _optional(item: LoadedRecord, path: str, shape: type) -> Any:
    """The `shape` (Mapping or list) at `path`; None where the record lacks it or has null."""
    return record_field(item.record, path, str(item.path), shape, default=None)


def _num(item: LoadedRecord, path: str) -> float | None:
    return number(_get(item, path), str(item.path), path)


def _count(item: LoadedRecord, path: str) -> int | None:
    return count(_get(item, path), str(item.path), path)


def _options(item: LoadedRecord) -> dict[str, Any]:
    """The builder options the record's model was made with (``model_options``)."""
    return dict(_optional(item, "model_options", Mapping) or {})


def _success_interval(item: LoadedRecord, trials: int) -> list[float] | None:
    """``success_rate_ci95`` as [low, high] fractions; None without trials or a bound."""
    if not trials:
        return None
    if len(_get(item, "success_rate_ci95", list)) != 2:
        raise DataError(item.path, "success_rate_ci95", "expected [low, high]")
    bounds = [_num(item, f"success_rate_ci95.{k}") for k in (0, 1)]
    return None if None in bounds else bounds


# -- identity ---------------------------------------------------------------------------------


def run_name(checkpoint: Any) -> str | None:
    """``runs/<name>/checkpoints/last.pt`` → ``<name>``; ``zoo:<name>`` stays; another file →
    its stem."""
    if not isinstance(checkpoint, str) or not checkpoint:
        return None
    if checkpoint.startswith("zoo:"):
        return checkpoint
    path = Path(checkpoint)
    return path.parent.parent.name if path.parent.name == "checkpoints" else path.stem


def _record_run(item: LoadedRecord) -> str:
    """A record without a checkpoint: its folder under the walked root, else its stem."""
    parts = Path(item.label).parts
    return parts[-2] if len(parts) > 1 else Path(item.label).stem


def _model_label(model: str, run: str | None) -> str:
    return model if not run or run == model else f"{model} ({run})"


def _data_name(data: Any) -> str | None:
    return Path(str(data)).name if data else None


def _data_label(data: Any, split: Any = None) -> str:
    name = _data_name(data) or "—"
    return f"{name} / {split}" if split else name


def device_text(facts: Any) -> str | None:
    """``cpu (x86_64), 2 threads, float32`` from a record's device / environment facts."""
    if not isinstance(facts, Mapping) or not facts.get("device"):
        return None
    text = str(facts["device"])
    if facts.get("device_name"):
        text += f" ({facts['device_name']})"
    threads = facts.get("threads")
    if threads:
        text += f", {threads} thread{'' if threads == 1 else 's'}"
    if facts.get("dtype"):
        text += f", {facts['dtype']}"
    return text


def _device(item: LoadedRecord) -> str | None:
    """Where the record's numbers were measured: its ``device`` facts, else its host."""
    text = device_text(item.record.get("device"))
    if text:
        return text
    host = item.record.get("host")
    if isinstance(host, Mapping) and host.get("machine"):
        cores = host.get("cpu_count")
        return f"host {host['machine']}" + (f", {cores} CPUs" if cores else "")
    return None


def _row(item: LoadedRecord, **values: Any) -> dict[str, Any]:
    """A row: the identity columns (`IDENTITY`), `values`, then provenance."""
    row: dict[str, Any] = {
        "table": KIND_TABLE[item.record["kind"]],
        "kind": item.record["kind"],
        "method": None,
        "model": None,
        "run": None,
        "data": None,
        "split": None,
        "device": _device(item),
    }
    row.update(values)
    row.update(
        record=item.label, record_path=printable(str(item.path)), created=item.record.get("created")
    )
    return row


# -- rows per kind ----------------------------------------------------------------------------


def _segmentation_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    model = str(_get(item, "model"))
    options = _options(item)
    name = model
    if options:  # as `bench model` labels them: name[key=value,…]
        name += "[" + ",".join(f"{k}={v}" for k, v in sorted(options.items())) + "]"
    run = run_name(item.record.get("checkpoint"))
    return [
        _row(
            item,
            method=_model_label(name, run),
            model=model,
            options=options,
            run=run or _record_run(item),
            data=_data_name(_get(item, "data")),
            split=item.record.get("split"),
            images=_count(item, "images"),
            miou=_num(item, "miou"),
            mpa=_num(item, "mpa"),
            aacc=_num(item, "aacc"),
        )
    ]


def _speed_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    protocol = _get(item, "protocol", Mapping)
    size = _optional(item, "protocol.size", list) or []
    timed = protocol.get("timed") if isinstance(protocol.get("timed"), Mapping) else {}

    def scaled(path: str, scale: float) -> float | None:
        value = _num(item, path)
        return None if value is None else value / scale

    rows = []
    for k in range(len(_get(item, "models", list))):
        model = _get(item, f"models.{k}", Mapping)
        rows.append(
            _row(
                item,
                method=str(_get(item, f"models.{k}.label")),
                model=str(model.get("model")),
                options=dict(_optional(item, f"models.{k}.options", Mapping) or {}),
                run=_record_run(item),
                device=device_text(item.record.get("environment")) or _device(item),
                runtime=str(model.get("runtime", "eager")),
                input="×".join(str(s) for s in size) + f", batch {protocol.get('batch', 1)}",
                params_m=scaled(f"models.{k}.params", 1e6),
                gflops=scaled(f"models.{k}.flops", 1e9),
                fps=_num(item, f"models.{k}.timing.network.fps"),
                fps_end_to_end=_num(item, f"models.{k}.timing.end_to_end.fps"),
                same_calls=bool(timed.get("same_calls")),
            )
        )
    return rows


def _split_label(split: Any) -> str:
    if isinstance(split, Mapping):
        if "split_list" in split:
            return f"list {split['split_list']}"
        if "split_file" in split:
            return f"file {Path(str(split['split_file'])).name}"
    return "other"


def _grasp_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    if item.record["kind"] == "eval.rectangle":
        name = Path(str(_get(item, "predictions"))).name
        return [
            _row(
                item,
                method=f"predictions {name}",
                model="predictions",
                run=name,
                data=_data_name(_get(item, "dataset")),
                split=item.record.get("subset"),
                split_kind="other",
                split_label=f"{_get(item, 'n')} images",
                accuracy=_num(item, "accuracy"),
                accuracy_std=None,
                folds=None,
            )
        ]
    view = _optional(item, "view", Mapping) or {}
    checkpoints = _get(item, "checkpoints", list)
    model = str(_get(item, "model"))
    run = run_name(checkpoints[0] if checkpoints else None)
    label = _model_label(model, run)
    if view.get("mask_mode") not in (None, "none"):
        label += f", mask {view['mask_mode']}"
    if item.record.get("same_checkpoint_all_folds"):
        label += " [one checkpoint on every fold]"
    if item.record.get("legacy_gt_crop"):
        label += " [LEGACY crops on the labels]"
    kind = grasp_split_kind(item.record) or "other"
    folds = len(_get(item, "folds", list))
    latency = {
        name: metric_value(item.record, metric, str(item.path))
        for metric, name in (
            ("grasp_network_ms", "network_ms"),
            ("grasp_latency_ms", "end_to_end_ms"),
        )
    }
    return [
        _row(
            item,
            method=label,
            model=model,
            run=run or _record_run(item),
            data=_data_name(_get(item, "data")),
            split={"image": "image-wise", "object": "object-wise"}.get(
                kind, _split_label(item.record.get("split"))
            ),
            split_kind=kind,
            split_label=None if kind != "other" else _split_label(item.record.get("split")),
            accuracy=_num(item, "accuracy_mean"),
            accuracy_std=_num(item, "accuracy_std"),
            folds=folds,
            **latency,
        )
    ]


def _failures(counts: Any) -> str:
    if not isinstance(counts, Mapping):
        return ""
    return ", ".join(f"{k} {v}" for k, v in counts.items() if v) or "none"


def _shard(item: LoadedRecord) -> str | None:
    """``shard i/n`` of a trial record run in shards, ``merged`` for a merge, else None."""
    shard = item.record.get("shard")
    if shard == "merged":
        return "merged shards"
    return f"shard {shard}" if isinstance(shard, str) and shard != "0/1" else None


def _sim_grasp_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    settings = _optional(item, "settings", Mapping) or {}
    trials = _count(item, "trials_scored") or 0
    method = str(_get(item, "method"))
    return [
        _row(
            item,
            method=method,
            model=method,
            run=_record_run(item),
            split=_shard(item),
            variant=f"{settings.get('preset', '?')}, {settings.get('objects', '?')} objects",
            protocol=f"SAPIEN trials, {settings.get('preset', '?')} "
            f"({settings.get('objects', '?')} objects)",
            success_rate=_num(item, "success_rate"),
            ci=_success_interval(item, trials),
            trials=trials,
            detection_s=_num(item, "detection_s.mean"),
            failures=_failures(item.record.get("failures")),
        )
    ]


def _task_grasp_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    rows = []
    source = str(item.path)
    checkpoints = item.record.get("checkpoints")
    grasp = checkpoints.get("grasp") if isinstance(checkpoints, Mapping) else None
    data, split = _data_name(_get(item, "data")), item.record.get("split")
    for name, method in _get(item, "methods", Mapping).items():
        where = f"methods[{name}]"
        checked(method, Mapping, source, where)
        for key in ("correct", "n", "median_ms", "accuracy"):
            if key not in method:
                raise DataError(
                    source, f"{where}.{key}", "missing from this eval.task_grasp record"
                )
        correct, queries = (count(method[k], source, f"{where}.{k}") or 0 for k in ("correct", "n"))
        if correct > queries:
            raise DataError(source, f"{where}.correct", f"{correct} correct of {queries} queries")
        median_ms, accuracy = (
            number(method[k], source, f"{where}.{k}") for k in ("median_ms", "accuracy")
        )
        rows.append(
            _row(
                item,
                method=name,
                model=name,
                run=run_name(grasp) or _record_run(item),
                data=data,
                split=split,
                protocol=f"image queries, rectangle metric ({_data_label(data, split)})",
                success_rate=accuracy,
                ci=list(wilson_interval(correct, queries)) if queries else None,
                trials=queries,
                detection_s=None if median_ms is None else median_ms / 1000.0,
                failures=f"no grasp {method.get('no_grasp', 0)}",
            )
        )
    return rows


def _objects_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    """YOLO–GG's Table 4 rows of an ``eval task-grasp --by-objects`` record (none without)."""
    groups = _optional(item, "by_objects", list) or []
    keys = ("objects", "images", "recognition_accuracy", "misdetections", "omissions")
    keys += ("recognition_ms", "grasp_accuracy", "grasp_queries")
    counts = {"objects", "images", "misdetections", "omissions", "grasp_queries"}
    checkpoints = item.record.get("checkpoints")
    detector = checkpoints.get("det") if isinstance(checkpoints, Mapping) else None
    rows = []
    for k in range(len(groups)):
        values = {
            key: (_count if key in counts else _num)(item, f"by_objects.{k}.{key}") for key in keys
        }
        row = _row(
            item,
            method=f"YOLO–GG, {values['objects']} objects",
            model="yolo-gg",
            run=run_name(detector) or _record_run(item),
            data=_data_name(item.record.get("data")),
            split=item.record.get("split"),
            **values,
        )
        row["table"] = "objects"
        rows.append(row)
    return rows


def _detection_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    run = run_name(item.record.get("checkpoint"))
    timing = _optional(item, "detection_time", Mapping) or {}
    return [
        _row(
            item,
            method=_model_label("detector", run),
            model="detector",
            run=run or _record_run(item),
            data=_data_name(_get(item, "data")),
            split=item.record.get("split"),
            device=device_text(item.record.get("device")) or device_text(timing) or _device(item),
            **{k: _num(item, f"metrics.{k}") for k in ("map", "map50", "precision", "recall")},
            **{k: _count(item, f"metrics.{k}") for k in ("misdetections", "omissions", "objects")},
            detection_ms=_num(item, "detection_time.median_ms"),
        )
    ]


def _viewpoint_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    segmenter = item.record.get("segmenter")
    trials = _count(item, "trials_scored") or 0
    phases = _optional(item, "final_phases", Mapping) or {}
    run = run_name(segmenter)
    return [
        _row(
            item,
            method="ground-truth segmentation" if not segmenter else _model_label("segmenter", run),
            model=str(item.record.get("method") or "viewpoint"),
            run=run or _record_run(item),
            split=_shard(item),
            success_rate=_num(item, "success_rate"),
            ci=_success_interval(item, trials),
            trials=trials,
            steps=_num(item, "steps.mean"),
            path_m=_num(item, "path_m.mean"),
            trial_s=_num(item, "trial_s.mean"),
            final_phases=", ".join(f"{k} {v}" for k, v in phases.items()),
        )
    ]


ROWS: dict[str, Callable[[LoadedRecord], list[dict[str, Any]]]] = {
    "eval.seg": _segmentation_rows,
    "bench.model": _speed_rows,
    "bench.compare": _speed_rows,
    "eval.grasp": _grasp_rows,
    "eval.rectangle": _grasp_rows,
    "eval.task_grasp": lambda item: _task_grasp_rows(item) + _objects_rows(item),
    "sim.grasp": _sim_grasp_rows,
    "eval.det": _detection_rows,
    "sim.viewpoint": _viewpoint_rows,
}


# -- the set of records -----------------------------------------------------------------------

_MERGE_KEYS = ("kind", "method", "seed", "trials_requested", "settings")


def merged_shards(records: Iterable[LoadedRecord]) -> set[int]:
    """`id`s of the shard records whose merged record (``sim merge``: ``shard: "merged"``) is
    among `records`: the same kind, method, seed, trials and settings, and its shard listed in
    the merge's ``shards``."""
    records = list(records)
    merges = [r for r in records if r.record.get("shard") == "merged"]
    covered = set()
    for item in records:
        shard = item.record.get("shard")
        if not isinstance(shard, str) or shard == "merged":
            continue
        for merge in merges:
            listed = merge.record.get("shards")
            same = all(merge.record.get(k) == item.record.get(k) for k in _MERGE_KEYS)
            if same and isinstance(listed, list) and shard in listed:
                covered.add(id(item))
    return covered


def _same_result(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return all(a.get(k) == b.get(k) for k in ("table", "kind", "method", "data", "split")) and (
        a.get("created") == b.get("created")
    )


def distinct_names(rows: list[dict[str, Any]]) -> None:
    """Make ``method`` distinct within each table, in place: rows sharing a name get, in this
    order, the first of data, variant (a trial preset), split, run, record whose values tell
    them apart (as ``name (value)``); the record always does. A grasp model's image-wise and
    object-wise records keep one name (the table shows them side by side)."""
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for row in rows:
        key = (row.get("table"), row.get("split_kind"), str(row["method"]))
        groups.setdefault(key, []).append(row)
    for (*_, name), group in groups.items():
        if len(group) < 2:
            continue
        for key in ("data", "variant", "split", "run", "record"):
            values = [str(row.get(key) or "—") for row in group]
            if len(set(values)) > 1:
                for row, value in zip(group, values, strict=True):
                    row["method"] = f"{name} ({value})"
                break
    seen: dict[tuple[Any, ...], int] = {}
    for row in rows:
        key = (row.get("table"), row.get("split_kind"), row["method"])
        seen[key] = seen.get(key, 0) + 1
    for row in rows:  # two values equal within a group: the record settles it
        if seen[(row.get("table"), row.get("split_kind"), row["method"])] > 1:
            row["method"] = f"{row['method']} ({row['record']})"


def result_rows(
    records: Iterable[LoadedRecord],
) -> tuple[list[dict[str, Any]], list[LoadedRecord], list[tuple[str, str]]]:
    """(rows, records used, (label, reason) of records skipped) for `records`: rows as the
    module docstring says; a record of a kind no table shows, a shard its merged record
    replaces, and the same file read twice are skipped with the reason."""
    records = list(records)
    covered = merged_shards(records)
    rows: list[dict[str, Any]] = []
    used: list[LoadedRecord] = []
    skipped: list[tuple[str, str]] = []
    seen_paths: set[Path] = set()
    for item in records:
        builder = ROWS.get(item.record["kind"])
        if builder is None:
            skipped.append((item.label, f"kind {item.record['kind']!r}: no leaderboard table"))
            continue
        real = item.path.resolve()
        if real in seen_paths:
            skipped.append((item.label, "the same file as a record read before"))
            continue
        seen_paths.add(real)
        if id(item) in covered:
            skipped.append((item.label, "a shard of a merged record that is read too"))
            continue
        built = builder(item)
        if built and any(_same_result(row, old) for row in built for old in rows):
            skipped.append((item.label, "a copy of a record read before (same result, time)"))
            continue
        rows += built
        used.append(item)
    distinct_names(rows)
    return rows, used, skipped
