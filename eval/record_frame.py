"""Any set of JSON records as one tidy `pandas.DataFrame`: one row per measured result.

    from semgrasp.eval import load_records
    df = load_records("runs/")                      # folders are walked for *.json
    df[df.table == "segmentation"][["method", "data", "miou", "fps"]]
    df.attrs["skipped"]                             # [(record, reason), …]

Columns: the identity columns (`semgrasp.eval.result_rows.IDENTITY`: table, kind, method,
model, run, data, split, device), then every metric any row has (NaN where a row has none;
rates as fractions, times with their unit in the name: ``detection_s``, ``network_ms``),
then record, record_path, created. The leaderboard's tables are views of this frame
(`semgrasp.eval.leaderboard`) and ``semgrasp report --csv`` writes it whole.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from semgrasp.core.errors import DataError, printable
from semgrasp.core.records import read_record
from semgrasp.eval.result_rows import IDENTITY, PROVENANCE, LoadedRecord, result_rows


def collect_records(
    paths: Sequence[str | Path] | str | Path,
) -> tuple[list[LoadedRecord], list[tuple[str, str]]]:
    """Records under `paths` (folders walked for ``*.json``, sorted) and, with the reason, the
    JSON files found there that `read_record` refuses. A file named directly must be a
    record: its refusal is the error. Labels are `printable` (a file name that is not UTF-8
    shows U+FFFD)."""
    if isinstance(paths, (str, Path)):
        paths = [paths]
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


def records_frame(rows: Iterable[dict[str, Any]]):  # -> pandas.DataFrame
    """`rows` (`semgrasp.eval.result_rows`) as a DataFrame in the module docstring's column
    order; missing values are NaN."""
    import pandas as pd

    rows = list(rows)
    metrics: dict[str, None] = {}
    for row in rows:
        metrics.update((key, None) for key in row if key not in IDENTITY + PROVENANCE)
    frame = pd.DataFrame(rows, columns=IDENTITY + list(metrics) + PROVENANCE)
    return frame


def load_records(paths: Sequence[str | Path] | str | Path):  # -> pandas.DataFrame
    """Every result of the records under `paths` as one DataFrame (module docstring); the
    files skipped, with the reason, are in ``frame.attrs["skipped"]``."""
    records, skipped = collect_records(paths)
    rows, _, not_shown = result_rows(records)
    frame = records_frame(rows)
    frame.attrs["skipped"] = skipped + not_shown
    return frame


def csv_value(value: Any) -> Any:
    """A value as a CSV cell of the reports: missing (None, NaN) empty, a float to 6
    significant digits, builder options and other containers as JSON text."""
    import json
    import math

    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True, ensure_ascii=False)
    return value


def frame_csv(frame: Any) -> str:
    """CSV text of a result frame: one line per row, every column; an interval ``ci`` as
    ``ci_low`` / ``ci_high``, builder options as JSON, missing values empty, floats to 6
    significant digits, text a spreadsheet would run as a formula quoted
    (`semgrasp.core.csv_safe`)."""
    from semgrasp.core.csv_safe import csv_text

    header: list[str] = []
    for column in frame.columns:
        header += ["ci_low", "ci_high"] if column == "ci" else [column]
    lines = []
    for row in frame.to_dict("records"):
        line = {}
        for column, value in row.items():
            if column == "ci":
                pair = value if isinstance(value, (list, tuple)) else (None, None)
                line.update(ci_low=csv_value(pair[0]), ci_high=csv_value(pair[1]))
            else:
                line[column] = csv_value(value)
        lines.append(line)
    return csv_text(header, lines)
