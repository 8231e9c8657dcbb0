"""Metric names → fields of JSON records: the one table `semgrasp score` and the report read.

A metric is named by ``NAME`` or ``NAME[SELECTOR]``. The selector picks one entry where a
record holds several: a method of ``eval.task_grasp`` or ``bench.pipeline``, a model label of
``bench.model`` / ``bench.compare``, a class name for ``class_iou``. Without a selector a
record with exactly one entry uses it; with several it is an error that lists them.

Values are the record's own units: rates and accuracies are fractions in [0, 1] (so "one
point" is 0.01), times are in the unit the name ends with (``_ms``, ``_s``). A value the
record leaves null (nothing scored, NaN) reads as None. `METRICS` is printed by
``semgrasp score --metrics`` and documented in docs/report.md.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from semgrasp.core.errors import DataError

Record = Mapping[str, Any]


_REQUIRED: Any = object()
_SHAPES = {Mapping: "an object", list: "a list"}
MAX_COUNT = 2**53  # a count above this is no count a record of this toolkit holds


def _describe(value: Any) -> str:
    """A JSON value as an error message shows it: a container by its type, a long text cut."""
    for shape, name in _SHAPES.items():
        if isinstance(value, shape):
            return name
    text = repr(value)
    return text if len(text) <= 40 else text[:39] + "…"


def checked(value: Any, shape: type, source: str | None, path: str) -> Any:
    """`value` when it is a `shape` (Mapping or list); DataError(source, path) otherwise."""
    if not isinstance(value, shape):
        raise DataError(source, path, f"expected {_SHAPES[shape]}, got {_describe(value)}")
    return value


def field(
    record: Record,
    path: str,
    source: str | None = None,
    shape: type | None = None,
    default: Any = _REQUIRED,
) -> Any:
    """``record["a"]["b"]`` for ``path="a.b"`` (digits index lists), `checked` against
    `shape` when given. A missing key is DataError(source, path) — or `default`, when one is
    given, as is a null."""
    value: Any = record
    walked = []
    for key in path.split("."):
        walked.append(key)
        if isinstance(value, list) and key.isdigit() and int(key) < len(value):
            value = value[int(key)]
        elif isinstance(value, Mapping) and key in value:
            value = value[key]
        elif default is not _REQUIRED:
            return default
        else:
            kind = record.get("kind") if isinstance(record, Mapping) else None
            raise DataError(
                source, ".".join(walked), f"missing from this {kind} record" if kind else "missing"
            )
    if value is None and default is not _REQUIRED:
        return default
    return value if shape is None else checked(value, shape, source, path)


def number(value: Any, source: str | None, path: str) -> float | None:
    """A JSON number as float; None for null / NaN; DataError for anything else."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DataError(source, path, f"expected a number, got {_describe(value)}")
    return None if math.isnan(value) else float(value)


def count(value: Any, source: str | None, path: str) -> int | None:
    """A JSON whole number from 0 to `MAX_COUNT` as int; None for null / NaN; DataError for
    anything else."""
    read = number(value, source, path)
    if read is None:
        return None
    if not (0 <= read <= MAX_COUNT and read.is_integer()):
        raise DataError(
            source, path, f"expected a count (a whole number ≥ 0), got {_describe(value)}"
        )
    return int(read)


def pick(entries: Mapping[str, Any], selector: str | None, what: str, source: str | None) -> Any:
    """The entry named `selector`, or the only entry when `selector` is None."""
    names = list(entries)
    if selector is None:
        if len(names) == 1:
            return entries[names[0]]
        raise DataError(source, what, f"{len(names)} entries: name one with [..] of {names}")
    if selector not in entries:
        raise DataError(source, f"{what}[{selector}]", f"not in the record; it has {names}")
    return entries[selector]


def grasp_split_kind(record: Record) -> str | None:
    """``"image"`` / ``"object"`` for image- / object-wise folds of an ``eval.grasp`` record,
    None for another split (an ImageSets list, a split file)."""
    split = record.get("split")
    if not isinstance(split, Mapping):
        return None
    if split.get("split") in ("image", "object"):
        return str(split["split"])
    return None


def _models(record: Record, source: str | None) -> dict[str, Any]:
    models = field(record, "models", source, list)
    if not models:
        raise DataError(source, "models", "expected a non-empty list")
    entries = (field(record, f"models.{k}", source, Mapping) for k in range(len(models)))
    return {str(m.get("label", k)): m for k, m in enumerate(entries)}


def _model(record: Record, selector: str | None, source: str | None) -> Mapping[str, Any]:
    return pick(_models(record, source), selector, "models", source)


def _timing(part: str, key: str) -> Callable[..., float | None]:
    def read(record: Record, selector: str | None, source: str | None) -> float | None:
        timing = field(_model(record, selector, source), f"timing.{part}", source, Mapping)
        value = number(timing.get(key), source, f"models.timing.{part}.{key}")
        return None if value is None else (value * 1000.0 if key == "median_s" else value)

    return read


def _model_count(key: str, scale: float) -> Callable[..., float | None]:
    def read(record: Record, selector: str | None, source: str | None) -> float | None:
        value = number(field(_model(record, selector, source), key, source), source, key)
        return None if value is None else value / scale

    return read


def _plain(path: str, scale: float = 1.0) -> Callable[..., float | None]:
    def read(record: Record, selector: str | None, source: str | None) -> float | None:
        value = number(field(record, path, source), source, path)
        return None if value is None else value * scale

    return read


def _entry(container: str, path: str) -> Callable[..., float | None]:
    def read(record: Record, selector: str | None, source: str | None) -> float | None:
        entries = field(record, container, source, Mapping)
        entry = checked(pick(entries, selector, container, source), Mapping, source, container)
        return number(field(entry, path, source), source, f"{container}.{path}")

    return read


def _grasp_split(kind: str) -> Callable[..., float | None]:
    def read(record: Record, selector: str | None, source: str | None) -> float | None:
        if grasp_split_kind(record) != kind:
            raise DataError(source, "split", f"not {kind}-wise folds: {record.get('split')}")
        return number(field(record, "accuracy_mean", source), source, "accuracy_mean")

    return read


def _fold_latency(part: str) -> Callable[..., float | None]:
    def read(record: Record, selector: str | None, source: str | None) -> float | None:
        paths = (
            f"folds.{k}.latency.{part}.median_ms"
            for k in range(len(field(record, "folds", source, list)))
        )
        values = [number(field(record, path, source), source, path) for path in paths]
        values = [v for v in values if v is not None]
        return sum(values) / len(values) if values else None

    return read


def per_class(record: Record, source: str | None) -> list[Mapping[str, Any]]:
    """The ``per_class`` entries of an ``eval.seg`` record, each an object."""
    classes = field(record, "per_class", source, list)
    return [field(record, f"per_class.{k}", source, Mapping) for k in range(len(classes))]


def _class_iou(record: Record, selector: str | None, source: str | None) -> float | None:
    classes = {str(c.get("name")): c for c in per_class(record, source)}
    return number(pick(classes, selector, "per_class", source).get("iou"), source, "iou")


@dataclass(frozen=True)
class Metric:
    """One metric name for one record kind: where it is read from and in which unit."""

    name: str
    kind: str
    source: str
    unit: str
    read: Callable[[Record, str | None, str | None], float | None]


_SIM = ("sim.grasp", "sim.viewpoint")

METRICS: tuple[Metric, ...] = (
    Metric("miou", "eval.seg", "miou", "fraction", _plain("miou")),
    Metric("mpa", "eval.seg", "mpa", "fraction", _plain("mpa")),
    Metric("aacc", "eval.seg", "aacc", "fraction", _plain("aacc")),
    Metric("class_iou", "eval.seg", "per_class[name].iou", "fraction", _class_iou),
    *(
        metric
        for kind in ("bench.model", "bench.compare")
        for metric in (
            Metric(
                "fps", kind, "models[label].timing.network.fps", "1/s", _timing("network", "fps")
            ),
            Metric(
                "fps_end_to_end",
                kind,
                "models[label].timing.end_to_end.fps",
                "1/s",
                _timing("end_to_end", "fps"),
            ),
            Metric(
                "latency_ms",
                kind,
                "models[label].timing.network.median_s × 1000",
                "ms",
                _timing("network", "median_s"),
            ),
            Metric("params", kind, "models[label].params", "count", _model_count("params", 1.0)),
            Metric(
                "params_m",
                kind,
                "models[label].params / 1e6",
                "million",
                _model_count("params", 1e6),
            ),
            Metric(
                "gflops", kind, "models[label].flops / 1e9", "GFLOP", _model_count("flops", 1e9)
            ),
        )
    ),
    Metric("grasp_accuracy", "eval.grasp", "accuracy_mean", "fraction", _plain("accuracy_mean")),
    Metric("grasp_accuracy_std", "eval.grasp", "accuracy_std", "fraction", _plain("accuracy_std")),
    Metric(
        "grasp_iw",
        "eval.grasp",
        "accuracy_mean (image-wise folds)",
        "fraction",
        _grasp_split("image"),
    ),
    Metric(
        "grasp_ow",
        "eval.grasp",
        "accuracy_mean (object-wise folds)",
        "fraction",
        _grasp_split("object"),
    ),
    Metric(
        "grasp_latency_ms",
        "eval.grasp",
        "mean over folds of folds[].latency.end_to_end.median_ms",
        "ms",
        _fold_latency("end_to_end"),
    ),
    Metric(
        "grasp_network_ms",
        "eval.grasp",
        "mean over folds of folds[].latency.network.median_ms",
        "ms",
        _fold_latency("network"),
    ),
    Metric("grasp_accuracy", "eval.rectangle", "accuracy", "fraction", _plain("accuracy")),
    Metric(
        "task_accuracy",
        "eval.task_grasp",
        "methods[method].accuracy",
        "fraction",
        _entry("methods", "accuracy"),
    ),
    Metric(
        "task_no_grasp",
        "eval.task_grasp",
        "methods[method].no_grasp",
        "count",
        _entry("methods", "no_grasp"),
    ),
    Metric(
        "task_ms",
        "eval.task_grasp",
        "methods[method].median_ms",
        "ms",
        _entry("methods", "median_ms"),
    ),
    *(
        metric
        for kind in _SIM
        for metric in (
            Metric("success_rate", kind, "success_rate", "fraction", _plain("success_rate")),
            Metric(
                "success_ci_low",
                kind,
                "success_rate_ci95[0]",
                "fraction",
                _plain("success_rate_ci95.0"),
            ),
            Metric(
                "success_ci_high",
                kind,
                "success_rate_ci95[1]",
                "fraction",
                _plain("success_rate_ci95.1"),
            ),
            Metric("trials", kind, "trials_scored", "count", _plain("trials_scored")),
            Metric("trial_s", kind, "trial_s.mean", "s", _plain("trial_s.mean")),
        )
    ),
    Metric("detection_s", "sim.grasp", "detection_s.mean", "s", _plain("detection_s.mean")),
    Metric(
        "viewpoint_steps",
        "sim.viewpoint",
        "steps.mean (successful trials)",
        "moves",
        _plain("steps.mean"),
    ),
    Metric("map", "eval.det", "metrics.map (COCO mAP@[.5:.95])", "fraction", _plain("metrics.map")),
    Metric("map50", "eval.det", "metrics.map50", "fraction", _plain("metrics.map50")),
    Metric("precision", "eval.det", "metrics.precision", "fraction", _plain("metrics.precision")),
    Metric("recall", "eval.det", "metrics.recall", "fraction", _plain("metrics.recall")),
    Metric(
        "misdetections",
        "eval.det",
        "metrics.misdetections",
        "count",
        _plain("metrics.misdetections"),
    ),
    Metric("omissions", "eval.det", "metrics.omissions", "count", _plain("metrics.omissions")),
    Metric(
        "detection_ms",
        "eval.det",
        "detection_time.median_ms",
        "ms",
        _plain("detection_time.median_ms"),
    ),
    Metric(
        "pipeline_ms",
        "bench.pipeline",
        "stages[method].total.median_ms",
        "ms",
        _entry("stages", "total.median_ms"),
    ),
    Metric("errors", "check", "errors", "count", _plain("errors")),
    Metric("warnings", "check", "warnings", "count", _plain("warnings")),
)

_BY_NAME = {(m.name, m.kind): m for m in METRICS}
_NAME = re.compile(r"^([a-z][a-z0-9_]*)(?:\[([^\]]+)\])?$")


def parse_metric(text: str) -> tuple[str, str | None]:
    """``"task_accuracy[GR-ConvNet alone]"`` → ("task_accuracy", "GR-ConvNet alone")."""
    match = _NAME.match(text.strip())
    if not match:
        raise ValueError(f"{text!r} is not a metric name (NAME or NAME[SELECTOR])")
    return match[1], match[2]


def metric_value(record: Record, text: str, source: str | None = None) -> float | None:
    """The value of metric `text` (``NAME`` or ``NAME[SELECTOR]``) in `record`."""
    try:
        name, selector = parse_metric(text)
    except ValueError as error:
        raise DataError(source, None, str(error)) from None
    kind = str(record.get("kind"))
    metric = _BY_NAME.get((name, kind))
    if metric is None:
        known = sorted(m.name for m in METRICS if m.kind == kind)
        raise DataError(
            source,
            "kind",
            f"metric {name!r} is not defined for {kind} records"
            + (f" (they have {', '.join(known)})" if known else " (no metric reads this kind)"),
        )
    return metric.read(record, selector, source)
