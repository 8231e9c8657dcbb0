"""Property-based fuzzing of the JSON record reader and what reads records after it.

Real records (tests/data/records) are broken by the harness of tests/helpers/fuzzing.py: values of
the wrong type, special numbers (NaN, ±inf, 1e300, 10**400), missing keys, duplicated list
entries, deep nesting, lone surrogates, bad encodings. `read_record` must give a record as
its docstring promises or a `DataError`; `metric_value`, `collect_records`,
`build_leaderboard` and the Markdown report must give a value or a `DataError`.
Budget: ``--fuzz-examples N`` (docs/development.md, Fuzzing).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
from hypothesis import strategies as st

from semgrasp.core.errors import DataError
from semgrasp.core.records import MAX_RECORD_DEPTH, read_record
from semgrasp.eval.leaderboard import build_leaderboard
from semgrasp.eval.record_frame import collect_records
from semgrasp.eval.record_metrics import METRICS, metric_value
from semgrasp.eval.report_writer import render_markdown
from tests.helpers.fuzzing import ROOT, Case, Json, fuzz, insane, mutated_case

pytestmark = pytest.mark.fuzz

RECORDS = sorted((Path(__file__).parents[1] / "data" / "records").rglob("*.json"))
KINDS = sorted({metric.kind for metric in METRICS} | {"doctor", "bench.convert", ""})


def nested(depth: int) -> Any:
    """``[[[...]]]`` `depth` levels deep."""
    value: Any = []
    for _ in range(depth - 1):
        value = [value]
    return value


HINTS = (
    (("kind",), st.sampled_from(KINDS)),
    (
        ("*",),
        st.sampled_from(
            tuple(nested(n) for n in (MAX_RECORD_DEPTH - 1, MAX_RECORD_DEPTH, 65, 500))
        ),
    ),
)


@st.composite
def record_cases(draw: st.DrawFn) -> Case:
    """One or two real records in the root, broken."""
    chosen = draw(st.lists(st.sampled_from(RECORDS), min_size=1, max_size=2, unique=True))
    specs = {
        f"{ROOT}/{index}-{path.name}": Json(json.loads(path.read_text(encoding="utf-8")), HINTS)
        for index, path in enumerate(chosen)
    }
    return draw(mutated_case(specs))


def check_values(value: Any, depth: int = 1) -> None:
    """What `read_record` promises of every value: finite or NaN numbers, valid Unicode,
    at most `MAX_RECORD_DEPTH` levels."""
    insane(depth <= MAX_RECORD_DEPTH, "record nested too deeply")
    children = value.items() if isinstance(value, dict) else enumerate(value)
    for key, child in children:
        for scalar in (key, child):
            if isinstance(scalar, str):
                try:
                    scalar.encode("utf-8")
                except UnicodeEncodeError:
                    insane(False, "record string is not valid Unicode", repr(scalar))
            elif isinstance(scalar, (int, float)):
                insane(not math.isinf(float(scalar)), "record number not finite", scalar)
        if isinstance(child, (dict, list)):
            check_values(child, depth + 1)


def selectors(record: Mapping[str, Any]) -> list[str | None]:
    """None and the entry names a metric selector may pick in `record`."""
    names: list[Any] = []
    for key in ("methods", "stages"):
        if isinstance(record.get(key), Mapping):
            names += list(record[key])[:2]
    for key, name in (("models", "label"), ("per_class", "name")):
        if isinstance(record.get(key), list):
            names += [e.get(name) for e in record[key][:2] if isinstance(e, Mapping)]
    return [None, *(str(n) for n in names if n is not None)]


def check_records(case: Case, folder: Path) -> None:
    """`read_record` per file, every metric of its kind, then the leaderboard and report."""
    root = folder / ROOT
    for name in case.files:
        path = folder / name
        try:
            record = read_record(path)
        except DataError:
            continue
        insane(isinstance(record, dict) and isinstance(record.get("kind"), str), "no kind")
        check_values(record)
        for metric in (m for m in METRICS if m.kind == record["kind"]):
            for selector in selectors(record):
                text = metric.name if selector is None else f"{metric.name}[{selector}]"
                try:
                    value = metric_value(record, text, str(path))
                except DataError:
                    continue
                insane(
                    value is None or isinstance(value, float) and not math.isnan(value),
                    "metric value not a number or None",
                    f"{text} = {value!r}",
                )
    try:
        records, skipped = collect_records([root])
        board = build_leaderboard(records, skipped, references={})
        render_markdown(board, [], "fuzz")
    except DataError:
        return


def test_records_give_a_value_or_a_data_error(fuzz_settings, tmp_path):
    fuzz(record_cases(), check_records, settings=fuzz_settings, workdir=tmp_path)
