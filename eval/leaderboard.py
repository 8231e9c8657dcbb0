"""Leaderboard tables: views of the records' result frame, beside the seed papers' numbers.

`build_leaderboard(records)` turns the records (`semgrasp.eval.record_frame.collect_records`)
into the result frame (`semgrasp.eval.record_frame.records_frame`: one row per measured
result) and shows each table as a view of it:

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
The grasp view puts a model's image-wise and object-wise records side by side. Rows keep
fractions as the records do; the writers show percentages. Reference rows come from
``reference_results.yaml`` (packaged beside this module) and stay in their own list, marked
with the paper, table, hardware and data. A record of another kind, a shard whose merged
record is read too, and a file under a folder that `semgrasp.core.records.read_record` refuses,
are listed as skipped with the reason; a record of a known kind that lacks a field, or holds
a value of the wrong type there, is a `DataError` naming the file and the field.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from semgrasp.eval.record_frame import records_frame
from semgrasp.eval.result_rows import LoadedRecord, distinct_names, result_rows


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


@dataclass
class Leaderboard:
    tables: list[Table]
    used: list[LoadedRecord]
    skipped: list[tuple[str, str]]  # (label, reason)
    frame: Any = None  # the result frame (pandas.DataFrame) the tables are views of


REFERENCE_COLUMNS = [
    Column("source", "Reported by"),
    Column("hardware", "Hardware"),
    Column("note", "Note"),
]


def load_references() -> dict[str, Any]:
    """The seed papers' published numbers (``reference_results.yaml``)."""
    import yaml

    text = (resources.files("semgrasp.eval") / "reference_results.yaml").read_text("utf-8")
    return yaml.safe_load(text)


def is_missing(value: Any) -> bool:
    """None, NaN, or an empty string: a cell with nothing to show."""
    return value is None or value == "" or (isinstance(value, float) and math.isnan(value))


# -- tables -----------------------------------------------------------------------------------

TABLES: dict[str, tuple[str, str, list[Column]]] = {
    "segmentation": (
        "Semantic segmentation",
        "layout of the main paper's Table I",
        [
            Column("method", "Model"),
            Column("data_split", "Data / split"),
            Column("images", "Images", "int"),
            Column("miou", "MIoU %", "pct"),
            Column("mpa", "MPA %", "pct"),
            Column("aacc", "aAcc %", "pct"),
            Column("fps", "FPS (network)", "num1"),
            Column("params_m", "Params (M)", "num2"),
            Column("gflops", "GFLOPs", "num2"),
            Column("speed", "Speed measured on (input, record)"),
            Column("record", "Record"),
        ],
    ),
    "speed": (
        "Model speed",
        "end to end = uint8 image → label map; network = the model stage of the same calls "
        "(prepared tensor → logits), so end to end is never the faster",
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
            Column("device", "Device"),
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
            Column("device", "Device"),
            Column("record", "Record"),
        ],
    ),
    "detection": (
        "Object detection",
        "layout of YOLO–GG's Tables 1 and 3 (COCO mAP, misdetections, omissions)",
        [
            Column("method", "Method"),
            Column("data_split", "Data / split"),
            Column("map", "mAP@[.5:.95] %", "pct"),
            Column("map50", "mAP@.5 %", "pct"),
            Column("precision", "Precision %", "pct"),
            Column("recall", "Recall %", "pct"),
            Column("misdetections", "Misdetections", "int"),
            Column("omissions", "Omissions", "int"),
            Column("objects", "Objects", "int"),
            Column("detection_ms", "Detection time (ms)", "num1"),
            Column("device", "Device"),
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
            Column("device", "Device"),
            Column("record", "Record"),
        ],
    ),
}


def _reference_rows(references: dict[str, Any], key: str) -> list[dict[str, Any]]:
    papers = references.get("papers", {})
    rows = []
    for entry in references.get(key) or []:
        row = dict(entry)
        paper, _, where = str(row.get("source", "")).partition(",")
        row["source"] = f"{papers.get(paper.strip(), paper.strip())},{where}" if where else paper
        if "data" in row:  # the tables whose column shows data and split together
            row.setdefault("data_split", row["data"])
        rows.append(row)
    return rows


# -- views ------------------------------------------------------------------------------------


def _view(frame: Any, table: str) -> list[dict[str, Any]]:
    """The frame's rows of `table` as dicts, NaN as None."""
    rows = frame[frame["table"] == table].to_dict("records")
    return [{k: None if is_missing(v) else v for k, v in row.items()} for row in rows]


def _data_split(row: dict[str, Any]) -> str:
    name = row.get("data") or "—"
    return f"{name} / {row['split']}" if row.get("split") else name


def _segmentation_view(rows: list[dict[str, Any]], speed: list[dict[str, Any]]) -> None:
    for row in rows:
        row["data_split"] = _data_split(row)
        matches = [
            s
            for s in speed
            if s["model"] == row["model"]
            and s["runtime"] == "eager"
            and (s.get("options") or {}) == (row.get("options") or {})
        ]
        if matches:
            best = max(matches, key=lambda s: str(s.get("created") or ""))
            row.update(
                fps=best["fps"],
                params_m=best["params_m"],
                gflops=best["gflops"],
                speed=f"{best['device']}; {best['input']} ({best['record']})",
            )


def _grasp_view(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (method, data): its image-wise and object-wise records side by side; a
    second record of the same split, and a record of another split, get rows of their own."""
    out: dict[tuple[str, ...], dict[str, Any]] = {}
    for row in rows:
        kind = row["split_kind"]
        prefix = {"image": "iw", "object": "ow"}.get(kind, "other")
        key: tuple[str, ...] = (row["method"], str(row.get("data")))
        if prefix == "other" or prefix in out.get(key, {}):
            key = (*key, row["record"])
        merged = out.setdefault(
            key,
            {
                "method": row["method"],
                # a predictions record names its subset; eval grasp records their split kind
                "data": _data_split(row) if row["kind"] == "eval.rectangle" else row["data"] or "—",
                "device": row.get("device"),
                "_latency": {"network_ms": [], "end_to_end_ms": []},
                "_records": [],
            },
        )
        merged[prefix] = row["accuracy"]
        merged[f"{prefix}_std"] = row.get("accuracy_std")
        merged[f"{prefix}_folds"] = row.get("folds")
        if prefix == "other":
            merged["other_split"] = row.get("split_label")
        for name, values in merged["_latency"].items():
            if row.get(name) is not None:
                values.append(row[name])
        merged["_records"].append(row["record"])
    for merged in out.values():
        for name, values in merged.pop("_latency").items():
            merged[name] = sum(values) / len(values) if values else None
        merged["record"] = ", ".join(merged.pop("_records"))
    rows = list(out.values())
    distinct_names(rows)  # one model on two datasets: two rows, each named by its data
    return rows


def _notes(table: Table) -> None:
    key = table.key
    if key == "segmentation" and any(r.get("fps") is None for r in table.rows):
        table.notes.append(
            "FPS, params and FLOPs come from a `semgrasp bench model` record of the same "
            "model and options; empty where none was given."
        )
    if key == "speed" and any(
        not r.get("same_calls")
        and None not in (r.get("fps"), r.get("fps_end_to_end"))
        and r["fps_end_to_end"] > r["fps"]
        for r in table.rows
    ):
        table.notes.append(
            "Some records time the network and the end-to-end path in separate passes "
            "(written before both were timed in the same calls), so machine load differed "
            "between them and end to end shows faster; time the model again with "
            "`semgrasp bench model`."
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


def build_leaderboard(
    records: Iterable[LoadedRecord],
    skipped: Sequence[tuple[str, str]] = (),
    references: dict[str, Any] | None = None,
) -> Leaderboard:
    """Tables of every known record (module docstring), reference rows beside them."""
    references = load_references() if references is None else references
    rows, used, not_shown = result_rows(records)
    frame = records_frame(rows)
    speed = _view(frame, "speed")
    segmentation = _view(frame, "segmentation")
    _segmentation_view(segmentation, speed)
    views = {
        "segmentation": segmentation,
        "speed": speed,
        "grasp": _grasp_view(_view(frame, "grasp")),
        "task_grasp": _view(frame, "task_grasp"),
        "detection": [{**r, "data_split": _data_split(r)} for r in _view(frame, "detection")],
        "objects": _view(frame, "objects"),
        "viewpoint": _view(frame, "viewpoint"),
    }
    tables = []
    for key, (title, basis, columns) in TABLES.items():
        table = Table(key, title, basis, columns, views[key], _reference_rows(references, key))
        _notes(table)
        tables.append(table)
    return Leaderboard(tables, used, list(skipped) + not_shown, frame)
