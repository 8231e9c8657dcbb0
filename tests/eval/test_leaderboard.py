"""Leaderboard tables from records: golden Markdown / CSV, HTML structure, errors, references.

The records under tests/data/records are real ones (from `semgrasp eval seg | eval grasp |
eval grasp-files | eval task-grasp | eval det | bench model | sim grasp | sim viewpoint |
check`), trimmed of their per-image lists. To regenerate the goldens after a deliberate change:
``semgrasp report tests/data/records --out tests/data/report --no-plots`` (then review the diff).
"""

from __future__ import annotations

import contextlib
import copy
import csv
import functools
import io
import json
import operator
import re
import shutil
from collections.abc import Iterator
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

from semgrasp.core.errors import DataError
from semgrasp.eval.leaderboard import build_leaderboard, load_references
from semgrasp.eval.record_frame import collect_records
from semgrasp.eval.record_metrics import METRICS, metric_value
from semgrasp.eval.report_writer import (
    render_html,
    render_markdown,
    report_json,
    table_csv,
    write_report,
)
from semgrasp.eval.result_rows import LoadedRecord

DATA = Path(__file__).resolve().parents[1] / "data"
RECORDS = DATA / "records"
GOLDEN = DATA / "report"
SEEDS = Path(__file__).resolve().parents[2].parent / "shared" / "seeds"


def _board(paths=(RECORDS,)):
    records, skipped = collect_records(list(paths))
    return build_leaderboard(records, skipped)


def test_markdown_and_csv_match_the_goldens(tmp_path):
    written = write_report(_board(), tmp_path, plots=False)
    golden = sorted(p.name for p in GOLDEN.iterdir() if p.suffix in (".md", ".csv"))
    # results.csv holds each record's path on this machine: tests/eval/test_record_frame.py
    assert golden == sorted(
        n for n in written if n.endswith((".md", ".csv")) and n != "results.csv"
    )
    for name in golden:
        assert (tmp_path / name).read_text() == (GOLDEN / name).read_text(), name


def test_rows_hold_the_records_numbers():
    tables = {t.key: t for t in _board().tables}
    seg = tables["segmentation"].rows[0]
    record = json.loads((RECORDS / "seg" / "eval-seg-val.json").read_text())
    bench = json.loads((RECORDS / "seg" / "bench-improved_deeplabv3plus.json").read_text())
    assert seg["miou"] == record["miou"] and seg["mpa"] == record["mpa"]
    # speed joined from the bench record of the same builder
    assert seg["fps"] == bench["models"][0]["timing"]["network"]["fps"]
    assert seg["params_m"] == pytest.approx(bench["models"][0]["params"] / 1e6)
    grasp = [r for r in tables["grasp"].rows if r.get("iw") is not None]
    assert len(grasp) == 1 and grasp[0].get("ow") is not None  # IW and OW side by side
    image = json.loads((RECORDS / "grasp" / "eval-grasp-image.json").read_text())
    assert grasp[0]["iw"] == image["accuracy_mean"] and grasp[0]["iw_folds"] == 2
    assert "[one checkpoint on every fold]" in grasp[0]["method"]
    oracle = next(r for r in tables["task_grasp"].rows if r["method"] == "oracle")
    assert oracle["success_rate"] == 0.87 and oracle["trials"] == 100
    detection = tables["detection"].rows[0]
    assert detection["precision"] is None  # NaN in the record (nothing detected) → no value
    assert detection["omissions"] == 100


def test_unknown_kinds_and_other_json_are_skipped_not_errors():
    skipped = dict(_board().skipped)
    assert "no leaderboard table" in skipped["check.json"]
    assert "not a semgrasp record" in skipped["notes.json"]


def test_a_record_missing_a_field_names_file_and_field(tmp_path):
    record = json.loads((RECORDS / "seg" / "eval-seg-val.json").read_text())
    del record["miou"]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(record))
    with pytest.raises(DataError) as error:
        _board([tmp_path])
    assert error.value.file == str(path) and error.value.field == "miou"


def test_bad_files_are_errors(tmp_path):
    broken = tmp_path / "broken.json"
    broken.write_text("{ not json")
    with pytest.raises(DataError, match="not a readable JSON record"):
        collect_records([broken])
    named = tmp_path / "named.json"
    named.write_text("[1]")
    with pytest.raises(DataError, match="not a semgrasp record"):
        collect_records([named])  # a file named directly must be a record
    with pytest.raises(DataError, match="no such file"):
        collect_records([tmp_path / "absent"])


class _Tables(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tables: list[list[str]] = []  # header cells of each table
        self.sections: list[str] = []
        self.images: list[str] = []
        self.links: list[str] = []
        self._in_th = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table":
            self.tables.append([])
        elif tag == "th":
            self._in_th = True
        elif tag == "section":
            self.sections.append(attrs.get("id", ""))
        elif tag == "img":
            self.images.append(attrs.get("src", ""))
        elif tag in ("link", "script", "a"):
            self.links.append(attrs.get("href") or attrs.get("src") or "")

    def handle_endtag(self, tag):
        if tag == "th":
            self._in_th = False

    def handle_data(self, data):
        if self._in_th:
            self.tables[-1].append(data)


def test_html_is_self_contained_and_holds_every_table(tmp_path):
    board = _board()
    write_report(board, tmp_path)
    parser = _Tables()
    parser.feed((tmp_path / "report.html").read_text())
    shown = [t for t in board.tables if t.rows or t.references]
    expected = sum(bool(t.rows) + bool(t.references) for t in shown)
    assert len(parser.tables) == expected
    assert [s for s in parser.sections if s not in ("figures", "skipped")] == [t.key for t in shown]
    headers = [h for table in parser.tables for h in table]
    assert "MIoU %" in headers and "IW %" in headers and "Misdetections" in headers
    assert parser.images and all(s.startswith("data:image/png;base64,") for s in parser.images)
    assert not parser.links  # no external assets
    pngs = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert any("class_iou" in n for n in pngs) and any("confusion" in n for n in pngs)
    assert any("accuracy_vs_latency" in n for n in pngs) and any("success" in n for n in pngs)
    assert len(parser.images) == len(pngs)
    write_report(_board([RECORDS / "sim"]), tmp_path)  # a second report into the same folder
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "01_accuracy_vs_latency.png",
        "02_success_task_grasp.png",
        "03_success_viewpoint.png",
    ]


def test_reference_rows_stay_apart_and_name_their_source():
    board = _board()
    for table in board.tables:
        for row in table.references:
            assert row.get("source") and row.get("hardware"), row
        assert not any("source" in row for row in table.rows)
    markdown = (GOLDEN / "report.md").read_text()
    assert markdown.count("Reported by the papers (not measured here)") == sum(
        bool(t.references) for t in board.tables
    )


_PAPERS = {"main": "000_", "yolo_gg": "001_", "rem": "002_"}


def test_reference_numbers_are_the_papers_own():
    if not SEEDS.is_dir():
        pytest.skip(f"{SEEDS} not present")
    texts = {key: next(SEEDS.glob(f"{prefix}*.txt")).read_text() for key, prefix in _PAPERS.items()}
    references = load_references()
    count = 0
    for key, rows in references.items():
        if key == "papers":
            continue
        for row in rows:
            text = texts[row["source"].split(",")[0]]
            for name, value in row.items():
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    continue
                if name == "trials":
                    assert "100" in text
                    continue
                percent = name in ("miou", "mpa", "iw", "ow", "success_rate", "map50")
                written = f"{round(value * 100 if percent else value, 2):g}"
                zeros = "0*" if "." in written else r"(?:\.0+)?"
                token = rf"(?<![\d.]){re.escape(written)}{zeros}(?!\d|\.\d)"
                if name in ("misdetections", "omissions", "detection_ms"):
                    # YOLO–GG's Table 1 cells run together in the text ("2428 ms")
                    cells = f"{row['misdetections']}{row['omissions']}{row['detection_ms']} ms"
                    assert cells in text, (row, name)
                elif key == "objects":  # Table 4's cells run together too: "2962494"
                    cells = "{objects}{a:g}{recognition_ms}{g:g}".format(
                        a=100 * row["recognition_accuracy"], g=100 * row["grasp_accuracy"], **row
                    )
                    assert cells in text, (row, name)
                elif key == "detection":  # Table 3 too: "YOLOv374.50"
                    assert f"{row['method']}{100 * value:.2f}" in text, (row, name)
                else:
                    assert re.search(token, text), (row, name, written)
                count += 1
    assert count > 40


def test_report_of_a_copy_without_references(tmp_path):
    shutil.copytree(RECORDS / "sim", tmp_path / "sim")
    records, skipped = collect_records([tmp_path])
    board = build_leaderboard(records, skipped, references={})
    write_report(board, tmp_path / "out", plots=False)
    text = (tmp_path / "out" / "report.md").read_text()
    assert "Reported by the papers" not in text and "oracle" in text


def test_speed_joins_only_the_same_builder_options(tmp_path):
    seg = json.loads((RECORDS / "seg" / "eval-seg-val.json").read_text())
    seg.update(model="deeplabv3plus", model_options={"backbone": "mobilenet_v2"})
    (tmp_path / "eval.json").write_text(json.dumps(seg))
    bench = json.loads((RECORDS / "seg" / "bench-improved_deeplabv3plus.json").read_text())
    for name, options, params in (
        ("xception", {}, 54_711_461),
        ("mobile", seg["model_options"], 5_000_000),
    ):
        copy = json.loads(json.dumps(bench))
        copy["models"][0].update(model="deeplabv3plus", label=name, options=options, params=params)
        (tmp_path / f"bench-{name}.json").write_text(json.dumps(copy))
    (row,) = {t.key: t for t in _board([tmp_path]).tables}["segmentation"].rows
    assert row["params_m"] == 5.0 and "bench-mobile.json" in row["speed"]


def _record_with(tmp_path: Path, source: str, name: str = "bad.json", **fields) -> Path:
    record = json.loads((RECORDS / source).read_text())
    record.update(fields)
    path = tmp_path / name
    path.write_text(json.dumps(record))
    return path


def test_a_folder_lists_what_read_record_refuses_and_reports_the_rest(tmp_path):
    shutil.copytree(RECORDS / "sim", tmp_path / "sim")
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (tmp_path / "inf.json").write_text('{"kind": "sim.grasp", "success_rate": 1e999}')
    (tmp_path / "latin1.json").write_bytes(b'{"kind": "x\xff"}')
    records, skipped = collect_records([tmp_path])
    assert sorted(r.label for r in records) == [
        "sim/sim-grasp-oracle.json",
        "sim/sim-viewpoint.json",
    ]
    reasons = dict(skipped)
    assert "nested too deeply" in reasons["deep.json"]
    assert reasons["inf.json"].startswith("success_rate: a number beyond the float range")
    assert "not UTF-8 text" in reasons["latin1.json"]
    with pytest.raises(DataError, match="nested too deeply"):
        collect_records([tmp_path / "deep.json"])  # named directly: it must be a record


@pytest.mark.parametrize(
    ("source", "fields", "field", "reason"),
    [
        ("seg/eval-seg-val.json", {"miou": "high"}, "miou", "expected a number, got 'high'"),
        ("seg/eval-seg-val.json", {"images": 2.5}, "images", "expected a count"),
        ("seg/eval-seg-val.json", {"model_options": ["a"]}, "model_options", "expected an object"),
        ("seg/bench-improved_deeplabv3plus.json", {"protocol": []}, "protocol", "an object"),
        ("seg/bench-improved_deeplabv3plus.json", {"models": {"a": 1}}, "models", "a list"),
        ("seg/bench-improved_deeplabv3plus.json", {"models": ["m"]}, "models.0", "an object"),
        ("grasp/eval-grasp-image.json", {"folds": 3}, "folds", "expected a list, got 3"),
        ("grasp/eval-grasp-image.json", {"checkpoints": {"a": 1}}, "checkpoints", "a list"),
        ("grasp/eval-grasp-image.json", {"view": "x" * 100}, "view", "got 'xxxxxxxxx"),
        ("sim/sim-grasp-oracle.json", {"trials_scored": 1e300}, "trials_scored", "a count"),
        ("sim/sim-grasp-oracle.json", {"success_rate_ci95": 0.5}, "success_rate_ci95", "list"),
        ("sim/sim-grasp-oracle.json", {"success_rate_ci95": [0.5]}, "success_rate_ci95", "[low"),
        ("sim/sim-viewpoint.json", {"final_phases": [1]}, "final_phases", "an object"),
        ("task/eval-task-grasp.json", {"methods": {"a": 1}}, "methods[a]", "an object, got 1"),
        (
            "task/eval-task-grasp.json",
            {"methods": {"a": {"correct": 5, "n": 3, "median_ms": 1, "accuracy": 1}}},
            "methods[a].correct",
            "5 correct of 3 queries",
        ),
        ("task/eval-task-grasp-by-objects.json", {"by_objects": {}}, "by_objects", "a list"),
        ("det/eval-det-val.json", {"metrics": []}, "metrics.map", "missing"),
    ],
)
def test_a_field_of_the_wrong_type_names_file_and_field(tmp_path, source, fields, field, reason):
    path = _record_with(tmp_path, source, **fields)
    with pytest.raises(DataError) as error:
        _board([tmp_path])
    assert (error.value.file, error.value.field) == (str(path), field)
    assert reason in error.value.reason and len(error.value.reason) < 120


@pytest.mark.parametrize(
    ("fields", "field"),
    [
        ({"per_class": [1]}, "per_class.0"),
        ({"per_class": [{"name": "a", "iou": "x"}]}, "per_class.0.iou"),
        ({"confusion": [[1, 2], [3]]}, "confusion"),
        ({"confusion": [[1]]}, "confusion"),  # one row, fifteen classes
        ({"confusion": [["a"] * 15] * 15}, "confusion.0.0"),
    ],
)
def test_a_broken_figure_field_names_file_and_field(tmp_path, fields, field):
    from semgrasp.eval.report_plots import report_plots

    path = _record_with(tmp_path, "seg/eval-seg-val.json", **fields)
    with pytest.raises(DataError) as error:
        report_plots(_board([tmp_path]))
    assert (error.value.file, error.value.field) == (str(path), field)


_HOSTILE = ("=x", ["a"], {"a": 1}, -1, 1e300, 10**300, None, True, [[1, 2], [3]])


def _paths(value: Any, prefix: tuple = ()) -> Iterator[tuple]:
    yield prefix
    if isinstance(value, (dict, list)):
        children = value.items() if isinstance(value, dict) else enumerate(value[:2])
        for key, child in children:
            yield from _paths(child, (*prefix, key))


def _report_texts(item: LoadedRecord) -> None:
    """Everything `semgrasp report --no-plots` makes of one record."""
    board = build_leaderboard([item], (), {})
    render_markdown(board, [], "t")
    render_html(board, [], "t")
    for table in board.tables:
        table_csv(table.columns, table.rows)
    json.dumps(report_json(board, []))


def test_any_field_of_a_record_broken_gives_a_report_or_a_data_error():
    """Every field of every test record (two entries of a list), set to each hostile value
    or deleted: the tables, Markdown, HTML, CSV, JSON and every metric of `semgrasp score`
    come out or raise a DataError — no other exception. (Figures: the tests above.)"""
    for file in sorted(RECORDS.rglob("*.json")):
        base = json.loads(file.read_text())
        if not isinstance(base, dict) or base["kind"] == "check":
            continue
        metrics = {m.name for m in METRICS if m.kind == base["kind"]}
        for path in list(_paths(base))[1:]:
            if path == ("kind",):
                continue
            for value in (*_HOSTILE, "delete"):
                record = copy.deepcopy(base)
                parent = functools.reduce(operator.getitem, path[:-1], record)
                if value == "delete":
                    del parent[path[-1]]
                else:
                    parent[path[-1]] = value
                with contextlib.suppress(DataError):
                    _report_texts(LoadedRecord(file, file.name, record))
                for metric in metrics:
                    with contextlib.suppress(DataError):
                        metric_value(record, metric, str(file))


def _unescaped_pipes(line: str) -> int:
    pipes, escaped = 0, False
    for char in line:
        pipes += char == "|" and not escaped
        escaped = char == "\\" and not escaped
    return pipes


def test_markdown_shows_hostile_names_as_text(tmp_path):
    run = "<img src=x onerror=alert(1)>|x\\|y\nz ![t](t.png)"  # a folder name: no /
    _record_with(
        tmp_path,
        "seg/eval-seg-val.json",
        name="<b onclick=x>r.json",
        model="<script>alert(1)</script>",
        checkpoint=f"runs/{run}/checkpoints/last.pt",
    )
    (tmp_path / "[x](javascript:alert(1)).json").write_text("{}")
    markdown = render_markdown(_board([tmp_path]), [], "<i>title</i> & co")
    assert markdown.startswith("# &lt;i&gt;title&lt;/i&gt; &amp; co\n")
    for live in ("<script", "<img", "<b ", "![t](", "[x](", "\nz"):
        assert live not in markdown, live
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in markdown
    assert "&lt;img src=x onerror=alert(1)&gt;\\|x\\\\\\|y z !\\[t\\](t.png)" in markdown
    assert "\\[x\\](javascript:alert(1)).json: not a semgrasp record" in markdown
    section = markdown.split("## Semantic segmentation")[1].split("\n\n")[2].splitlines()
    assert len({_unescaped_pipes(line) for line in section}) == 1  # every row: 13 cells


def test_csv_quotes_text_that_would_run_as_a_formula(tmp_path):
    _record_with(
        tmp_path,
        "seg/eval-seg-val.json",
        name="-2+3+cmd.json",
        model='=HYPERLINK("http://t.example")',
        data="/d/\tx",
        miou=-0.25,
        checkpoint=None,
    )
    write_report(_board([tmp_path]), tmp_path / "out", plots=False)
    text = (tmp_path / "out" / "segmentation.csv").read_text()
    (row,) = csv.DictReader(io.StringIO(text))
    assert row["method"] == '\'=HYPERLINK("http://t.example")'
    assert row["data_split"] == "'\tx / val" and row["record"] == "'-2+3+cmd.json"
    assert row["miou"] == "-0.25" and row["images"] == "60"  # numbers as they are
