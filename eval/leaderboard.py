"""Leaderboard tables from JSON result records, beside the seed papers' published numbers.

`collect_records(paths)` walks run folders and record files; `build_leaderboard(records)`
turns every record of a known kind into rows of one table per benchmark:

=================  ========================================  ===============================
table              records                                   layout
=================  ========================================  ===============================
segmentation       ``eval.seg`` (+ ``bench.model`` speed)     main paper's Table I
speed              ``bench.model``, ``bench.compare``         params, FLOPs, FPS per model
grasp              ``eval.grasp``, ``eval.rectangle``         main paper's Table II (IW, OW)
task_grasp         ``eval.task_grasp``, ``sim.grasp``         main paper's Table III
detection          ``eval.det``                               YOLO–GG's Tables 1 and 3
objects            ``eval.task_grasp`` with ``by_objects``    YOLO–GG's Table 4
viewpoint          ``sim.viewpoint``                          success, moves, time
=================  ========================================  ===============================

A segmentation row takes FPS, params and FLOPs from the newest ``bench.model`` record of the
same builder and the same builder options as the checkpoint's (none: the cells stay empty).
Rows keep fractions as the records do; the writers show percentages. Reference rows come from
``reference_results.yaml`` (packaged beside this module) and stay in their own list, marked
with the paper, table, hardware and data. A record of another kind, and a file under a folder
that `semgrasp.records.read_record` refuses, is listed as skipped with the reason; a record of
a known kind that lacks a field, or holds a value of the wrong type there, is a `DataError`
naming the file and the field.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from semgrasp.errors import DataError, printable
from semgrasp.eval.intervals import wilson_interval
from semgrasp.eval.record_metrics import checked, count, grasp_split_kind, metric_value, number
from semgrasp.eval.record_metrics import field as record_field
from semgrasp.records import read_record


@dataclass(frozen=True)
class Column:
    """A table column: `kind` says how a value is shown — ``text``, ``int``, ``pct``
    (fraction shown ×100), ``pct_pm`` (``key``, ``key_std``, ``key_folds``: mean ± std over
    folds), ``ci`` (``key`` = [low, high] fractions), ``num1`` / ``num2`` / ``num3``
    (decimals)."""

    key: str
    header: str
    kind: str = "text"


@dataclass
class Table:
    key: str
    title: str
    basis: str
    columns: list[Column]
    rows: list[dict[str, Any]] = field(default_factory=list)
    references: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class LoadedRecord:
    path: Path
    label: str  # the path shown in tables: relative to the folder it was found in
    record: dict[str, Any]


@dataclass
class Leaderboard:
    tables: list[Table]
    used: list[LoadedRecord]
    skipped: list[tuple[str, str]]  # (label, reason)


REFERENCE_COLUMNS = [
    Column("source", "Reported by"),
    Column("hardware", "Hardware"),
    Column("note", "Note"),
]


def collect_records(
    paths: Sequence[str | Path],
) -> tuple[list[LoadedRecord], list[tuple[str, str]]]:
    """Records under `paths` (folders walked for ``*.json``, sorted) and, with the reason, the
    JSON files found there that `read_record` refuses. A file named directly must be a
    record: its refusal is the error. Labels are `printable` (a file name that is not UTF-8
    shows U+FFFD)."""
    records: list[LoadedRecord] = []
    skipped: list[tuple[str, str]] = []
    for given in paths:
        root = Path(given)
        if root.is_dir():
            files = [
                (p, printable(p.relative_to(root).as_posix()), False)
                for p in sorted(root.rglob("*.json"))
                if not p.is_dir()
            ]
        elif root.is_file():
            files = [(root, printable(root.name), True)]
        else:
            raise DataError(root, None, "no such file or folder")
        for path, label, named in files:
            try:
                records.append(LoadedRecord(path, label, read_record(path)))
            except DataError as error:
                if named:
                    raise
                skipped.append(
                    (label, f"{error.field}: {error.reason}" if error.field else error.reason)
                )
    return records, skipped


def load_references() -> dict[str, Any]:
    """The seed papers' published numbers (``reference_results.yaml``)."""
    import yaml

    text = (resources.files("semgrasp.eval") / "reference_results.yaml").read_text("utf-8")
    return yaml.safe_load(text)


# -- labels -----------------------------------------------------------------------------------


def _run_name(checkpoint: Any) -> str | None:
    """``runs/<name>/checkpoints/last.pt`` → ``<name>``."""
    if not isinstance(checkpoint, str):
        return None
    path = Path(checkpoint)
    return path.parent.parent.name if path.parent.name == "checkpoints" else path.stem


def _model_label(model: str, checkpoint: Any) -> str:
    run = _run_name(checkpoint)
    return model if not run or run == model else f"{model} ({run})"


def _data_label(data: Any, split: Any = None) -> str:
    name = Path(str(data)).name if data else "—"
    return f"{name} / {split}" if split else name


def _get(record: LoadedRecord, path: str, shape: type | None = None) -> Any:
    return record_field(record.record, path, str(record.path), shape)


def _optional(record: LoadedRecord, path: str, shape: type) -> Any:
    """The `shape` (Mapping or list) at `path`; None where the record lacks it or has null."""
    return record_field(record.record, path, str(record.path), shape, default=None)


def _num(record: LoadedRecord, path: str) -> float | None:
    return number(_get(record, path), str(record.path), path)


def _count(record: LoadedRecord, path: str) -> int | None:
    return count(_get(record, path), str(record.path), path)


def _options(record: LoadedRecord) -> dict[str, Any]:
    """The builder options the record's model was made with (``model_options``)."""
    return dict(_optional(record, "model_options", Mapping) or {})


def _success_interval(record: LoadedRecord, trials: int) -> list[float] | None:
    """``success_rate_ci95`` as [low, high] fractions; None without trials or a bound."""
    if not trials:
        return None
    if len(_get(record, "success_rate_ci95", list)) != 2:
        raise DataError(record.path, "success_rate_ci95", "expected [low, high]")
    bounds = [_num(record, f"success_rate_ci95.{k}") for k in (0, 1)]
    return None if None in bounds else bounds


def _interval(successes: int, trials: int) -> list[float] | None:
    return list(wilson_interval(successes, trials)) if trials else None


# -- rows per kind ----------------------------------------------------------------------------


def _segmentation_row(item: LoadedRecord) -> dict[str, Any]:
    model = str(_get(item, "model"))
    label = _model_label(model, item.record.get("checkpoint"))
    options = _options(item)
    if options:  # as `bench model` labels them: name[key=value,…]
        extra = ",".join(f"{k}={v}" for k, v in sorted(options.items()))
        label = label.replace(model, f"{model}[{extra}]", 1)
    return {
        "method": label,
        "data": _data_label(_get(item, "data"), item.record.get("split")),
        "images": _count(item, "images"),
        "miou": _num(item, "miou"),
        "mpa": _num(item, "mpa"),
        "aacc": _num(item, "aacc"),
        "record": item.label,
    }


def _speed_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    env = _get(item, "environment", Mapping)
    protocol = _get(item, "protocol", Mapping)
    size = _optional(item, "protocol.size", list) or []

    def scaled(path: str, scale: float) -> float | None:
        value = _num(item, path)
        return None if value is None else value / scale

    rows = []
    for k in range(len(_get(item, "models", list))):
        model = _get(item, f"models.{k}", Mapping)
        rows.append(
            {
                "method": str(_get(item, f"models.{k}.label")),
                "model": str(model.get("model")),
                "options": dict(_optional(item, f"models.{k}.options", Mapping) or {}),
                "runtime": str(model.get("runtime", "eager")),
                "input": "×".join(str(s) for s in size) + f", batch {protocol.get('batch', 1)}",
                "params_m": scaled(f"models.{k}.params", 1e6),
                "gflops": scaled(f"models.{k}.flops", 1e9),
                "fps": _num(item, f"models.{k}.timing.network.fps"),
                "fps_end_to_end": _num(item, f"models.{k}.timing.end_to_end.fps"),
                "device": f"{env.get('device')} ({env.get('device_name')}), "
                f"{env.get('threads')} threads, {env.get('dtype')}",
                "created": str(item.record.get("created", "")),
                "record": item.label,
            }
        )
    return rows


def _split_label(split: Any) -> str:
    if isinstance(split, dict):
        if "split_list" in split:
            return f"list {split['split_list']}"
        if "split_file" in split:
            return f"file {Path(str(split['split_file'])).name}"
    return "other"


def _grasp_rows(items: list[LoadedRecord]) -> list[dict[str, Any]]:
    """One row per (model, run, view, data): its image-wise and object-wise folds side by
    side; a record of another split is a row of its own."""
    rows: dict[tuple[str, ...], dict[str, Any]] = {}
    for item in items:
        if item.record["kind"] == "eval.rectangle":
            label = f"predictions {Path(str(_get(item, 'predictions'))).name}"
            rows[("rect", item.label)] = {
                "method": label,
                "data": _data_label(_get(item, "dataset"), item.record.get("subset")),
                "other": _num(item, "accuracy"),
                "other_split": f"{_get(item, 'n')} images",
                "records": [item.label],
            }
            continue
        view = _optional(item, "view", Mapping) or {}
        checkpoints = _get(item, "checkpoints", list)
        label = _model_label(str(_get(item, "model")), checkpoints[0] if checkpoints else None)
        if view.get("mask_mode") not in (None, "none"):
            label += f", mask {view['mask_mode']}"
        if item.record.get("same_checkpoint_all_folds"):
            label += " [one checkpoint on every fold]"
        if item.record.get("legacy_gt_crop"):
            label += " [LEGACY crops on the labels]"
        split = grasp_split_kind(item.record)
        prefix = {"image": "iw", "object": "ow"}.get(split or "", "other")
        key = (label, _data_label(_get(item, "data")), "folds" if split else item.label)
        if prefix in rows.get(key, {}):  # a second image- (object-) wise record: its own row
            key = (*key, item.label)
        row = rows.setdefault(
            key,
            {"method": label, "data": _data_label(_get(item, "data")), "records": []},
        )
        folds = len(_get(item, "folds", list))
        row[prefix] = _num(item, "accuracy_mean")
        row[f"{prefix}_std"] = _num(item, "accuracy_std")
        row[f"{prefix}_folds"] = folds
        if prefix == "other":
            row["other_split"] = _split_label(item.record.get("split"))
        for metric, name in (
            ("grasp_network_ms", "network_ms"),
            ("grasp_latency_ms", "end_to_end_ms"),
        ):
            value = metric_value(item.record, metric, str(item.path))
            if value is not None:
                row.setdefault(f"_{name}", []).append(value)
        row["records"].append(item.label)
    out = []
    for row in rows.values():
        for name in ("network_ms", "end_to_end_ms"):
            values = row.pop(f"_{name}", [])
            row[name] = sum(values) / len(values) if values else None
        row["record"] = ", ".join(row.pop("records"))
        out.append(row)
    return out


def _failures(counts: Any) -> str:
    if not isinstance(counts, dict):
        return ""
    return ", ".join(f"{k} {v}" for k, v in counts.items() if v) or "none"


def _task_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    if item.record["kind"] == "sim.grasp":
        settings = _optional(item, "settings", Mapping) or {}
        trials = _count(item, "trials_scored") or 0
        return [
            {
                "method": str(_get(item, "method")),
                "protocol": f"SAPIEN trials, {settings.get('preset', '?')} "
                f"({settings.get('objects', '?')} objects)",
                "success_rate": _num(item, "success_rate"),
                "ci": _success_interval(item, trials),
                "trials": trials,
                "detection_s": _num(item, "detection_s.mean"),
                "failures": _failures(item.record.get("failures")),
                "record": item.label,
            }
        ]
    rows = []
    data = _data_label(_get(item, "data"), item.record.get("split"))
    source = str(item.path)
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
            {
                "method": name,
                "protocol": f"image queries, rectangle metric ({data})",
                "success_rate": accuracy,
                "ci": _interval(correct, queries),
                "trials": queries,
                "detection_s": None if median_ms is None else median_ms / 1000.0,
                "failures": f"no grasp {method.get('no_grasp', 0)}",
                "record": item.label,
            }
        )
    return rows


def _detection_row(item: LoadedRecord) -> dict[str, Any]:
    return {
        "method": _model_label("detector", item.record.get("checkpoint")),
        "data": _data_label(_get(item, "data"), item.record.get("split")),
        **{key: _num(item, f"metrics.{key}") for key in ("map", "map50", "precision", "recall")},
        **{
            key: _count(item, f"metrics.{key}") for key in ("misdetections", "omissions", "objects")
        },
        "detection_ms": _num(item, "detection_time.median_ms"),
        "record": item.label,
    }


def _objects_rows(item: LoadedRecord) -> list[dict[str, Any]]:
    """YOLO–GG's Table 4 rows of an ``eval task-grasp --by-objects`` record (none without)."""
    groups = _optional(item, "by_objects", list) or []
    keys = ("objects", "images", "recognition_accuracy", "misdetections", "omissions")
    keys += ("recognition_ms", "grasp_accuracy", "grasp_queries")
    counts = {"objects", "images", "misdetections", "omissions", "grasp_queries"}
    return [
        {
            **{
                key: (_count if key in counts else _num)(item, f"by_objects.{k}.{key}")
                for key in keys
            },
            "record": item.label,
        }
        for k in range(len(groups))
    ]


def _viewpoint_row(item: LoadedRecord) -> dict[str, Any]:
    segmenter = item.record.get("segmenter")
    trials = _count(item, "trials_scored") or 0
    phases = _optional(item, "final_phases", Mapping) or {}
    return {
        "method": "ground-truth segmentation"
        if not segmenter
        else _model_label("segmenter", segmenter),
        "success_rate": _num(item, "success_rate"),
        "ci": _success_interval(item, trials),
        "trials": trials,
        "steps": _num(item, "steps.mean"),
        "path_m": _num(item, "path_m.mean"),
        "trial_s": _num(item, "trial_s.mean"),
        "final_phases": ", ".join(f"{k} {v}" for k, v in phases.items()),
        "record": item.label,
    }


# -- tables -----------------------------------------------------------------------------------

TABLES: dict[str, tuple[str, str, list[Column]]] = {
    "segmentation": (
        "Semantic segmentation",
        "layout of the main paper's Table I",
        [
            Column("method", "Model"),
            Column("data", "Data / split"),
            Column("images", "Images", "int"),
            Column("miou", "MIoU %", "pct"),
            Column("mpa", "MPA %", "pct"),
            Column("aacc", "aAcc %", "pct"),
            Column("fps", "FPS", "num1"),
            Column("params_m", "Params (M)", "num2"),
            Column("gflops", "GFLOPs", "num2"),
            Column("device", "Device"),
            Column("speed_input", "Speed input"),
            Column("record", "Record"),
        ],
    ),
    "speed": (
        "Model speed",
        "network = prepared tensor → logits; end to end = uint8 image → label map",
        [
            Column("method", "Model"),
            Column("runtime", "Runtime"),
            Column("input", "Input"),
            Column("params_m", "Params (M)", "num2"),
            Column("gflops", "GFLOPs", "num2"),
            Column("fps", "FPS (network)", "num1"),
            Column("fps_end_to_end", "FPS (end to end)", "num1"),
            Column("device", "Device"),
            Column("record", "Record"),
        ],
    ),
    "grasp": (
        "Grasp detection (rectangle metric)",
        "layout of the main paper's Table II: accuracy mean ± std over folds (folds)",
        [
            Column("method", "Method"),
            Column("data", "Data"),
            Column("iw", "IW %", "pct_pm"),
            Column("ow", "OW %", "pct_pm"),
            Column("other", "Other split %", "pct_pm"),
            Column("other_split", "Other split"),
            Column("network_ms", "Network ms", "num1"),
            Column("end_to_end_ms", "End-to-end ms", "num1"),
            Column("record", "Record"),
        ],
    ),
    "task_grasp": (
        "Task-oriented grasping and simulated grasp trials",
        "layout of the main paper's Table III: success rate with its 95 % Wilson interval",
        [
            Column("method", "Method"),
            Column("protocol", "Protocol"),
            Column("success_rate", "Success %", "pct"),
            Column("ci", "95 % interval %", "ci"),
            Column("trials", "Trials", "int"),
            Column("detection_s", "Detection time (s)", "num3"),
            Column("failures", "Failures"),
            Column("record", "Record"),
        ],
    ),
    "detection": (
        "Object detection",
        "layout of YOLO–GG's Tables 1 and 3 (COCO mAP, misdetections, omissions)",
        [
            Column("method", "Method"),
            Column("data", "Data / split"),
            Column("map", "mAP@[.5:.95] %", "pct"),
            Column("map50", "mAP@.5 %", "pct"),
            Column("precision", "Precision %", "pct"),
            Column("recall", "Recall %", "pct"),
            Column("misdetections", "Misdetections", "int"),
            Column("omissions", "Omissions", "int"),
            Column("objects", "Objects", "int"),
            Column("detection_ms", "Detection time (ms)", "num1"),
            Column("record", "Record"),
        ],
    ),
    "objects": (
        "Recognition and grasping by number of objects",
        "layout of YOLO–GG's Table 4 (eval task-grasp --by-objects: the YOLO–GG row)",
        [
            Column("objects", "Objects", "int"),
            Column("images", "Images", "int"),
            Column("recognition_accuracy", "Recognition accuracy %", "pct"),
            Column("misdetections", "Misdetections", "int"),
            Column("omissions", "Omissions", "int"),
            Column("recognition_ms", "Recognition time (ms)", "num1"),
            Column("grasp_accuracy", "Grasp accuracy %", "pct"),
            Column("grasp_queries", "Grasp queries", "int"),
            Column("record", "Record"),
        ],
    ),
    "viewpoint": (
        "Viewpoint adjustment",
        "semantic-guided viewpoint adjustment trials (the main paper's strategy, its Fig. 8)",
        [
            Column("method", "Semantic images"),
            Column("success_rate", "Success %", "pct"),
            Column("ci", "95 % interval %", "ci"),
            Column("trials", "Trials", "int"),
            Column("steps", "Moves (mean, successful)", "num1"),
            Column("path_m", "Path m (mean)", "num3"),
            Column("trial_s", "Time per trial (s)", "num2"),
            Column("final_phases", "Final phases"),
            Column("record", "Record"),
        ],
    ),
}

_KIND_TABLE = {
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


def _attach_speed(segmentation: list[tuple[LoadedRecord, dict]], speed: list[dict]) -> None:
    for item, row in segmentation:
        model = str(item.record.get("model"))
        options = _options(item)
        matches = [
            s
            for s in speed
            if s["model"] == model and s["runtime"] == "eager" and s["options"] == options
        ]
        if matches:
            best = max(matches, key=lambda s: s["created"])
            row.update(
                fps=best["fps"],
                params_m=best["params_m"],
                gflops=best["gflops"],
                device=best["device"],
                speed_input=f"{best['input']} ({best['record']})",
            )


def _reference_rows(references: dict[str, Any], key: str) -> list[dict[str, Any]]:
    papers = references.get("papers", {})
    rows = []
    for entry in references.get(key) or []:
        row = dict(entry)
        paper, _, where = str(row.get("source", "")).partition(",")
        row["source"] = f"{papers.get(paper.strip(), paper.strip())},{where}" if where else paper
        rows.append(row)
    return rows


def build_leaderboard(
    records: Iterable[LoadedRecord],
    skipped: Sequence[tuple[str, str]] = (),
    references: dict[str, Any] | None = None,
) -> Leaderboard:
    """Tables of every known record (module docstring), reference rows beside them."""
    references = load_references() if references is None else references
    by_table: dict[str, list[LoadedRecord]] = {key: [] for key in TABLES}
    skipped_out = list(skipped)
    used = []
    for item in records:
        table = _KIND_TABLE.get(item.record["kind"])
        if table is None:
            skipped_out.append((item.label, f"kind {item.record['kind']!r}: no leaderboard table"))
            continue
        by_table[table].append(item)
        used.append(item)
    speed = [row for item in by_table["speed"] for row in _speed_rows(item)]
    segmentation = [(item, _segmentation_row(item)) for item in by_table["segmentation"]]
    _attach_speed(segmentation, speed)
    rows = {
        "segmentation": [row for _, row in segmentation],
        "speed": speed,
        "grasp": _grasp_rows(by_table["grasp"]),
        "task_grasp": [row for item in by_table["task_grasp"] for row in _task_rows(item)],
        "detection": [_detection_row(item) for item in by_table["detection"]],
        "objects": [
            row
            for item in by_table["task_grasp"]
            if item.record["kind"] == "eval.task_grasp"
            for row in _objects_rows(item)
        ],
        "viewpoint": [_viewpoint_row(item) for item in by_table["viewpoint"]],
    }
    tables = []
    for key, (title, basis, columns) in TABLES.items():
        table = Table(key, title, basis, columns, rows[key], _reference_rows(references, key))
        if key == "segmentation" and any(r.get("fps") is None for r in table.rows):
            table.notes.append(
                "FPS, params and FLOPs come from a `semgrasp bench model` record of the same "
                "model and options; empty where none was given."
            )
        if key == "task_grasp":
            table.notes.append(
                "Image queries score one grasp per (image, target class) with the rectangle "
                "metric; simulated trials execute it in SAPIEN. The paper's rows are 100 grasps "
                "of a real robot: a different protocol, shown for scale."
            )
        if key == "objects":
            table.notes.append(
                "Recognition accuracy is TP / (TP + misdetections + omissions) at the "
                "detector's score threshold; grasp accuracy is the rectangle metric on the "
                "images' queries. The paper's rows are 100 real-robot trials per object count."
            )
        if key == "viewpoint" and not table.references:
            table.notes.append(
                "The main paper shows the viewpoint adjustment in figures only (Fig. 8 and 9): "
                "no published numbers to compare with."
            )
        tables.append(table)
    return Leaderboard(tables, used, skipped_out)


def is_missing(value: Any) -> bool:
    """None, NaN, or an empty string: a cell with nothing to show."""
    return value is None or value == "" or (isinstance(value, float) and math.isnan(value))
