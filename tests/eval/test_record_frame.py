"""Records as one result frame: rows, names, deduplication; the report rendered from it."""

from __future__ import annotations

import base64
import copy
import csv
import io
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from semgrasp.cli import main
from semgrasp.eval import load_records
from semgrasp.eval.leaderboard import build_leaderboard
from semgrasp.eval.record_frame import collect_records, frame_csv
from semgrasp.eval.report_writer import write_report
from semgrasp.eval.result_rows import IDENTITY

RECORDS = Path(__file__).resolve().parents[1] / "data" / "records"
SIM = json.loads((RECORDS / "sim" / "sim-grasp-oracle.json").read_text())


def _write(folder: Path, name: str, record: dict) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record))
    return path


def _shards(folder: Path) -> None:
    """sim-grasp-oracle as two shards and their merge (the fields `sim merge` reads)."""
    for k in (0, 1):
        shard = copy.deepcopy(SIM)
        shard.update(shard=f"{k}/2", trials_scored=50, successes=43 + k, success_rate=0.86 + k / 50)
        _write(folder, f"shards/oracle-{k}.json", shard)
    merged = copy.deepcopy(SIM)
    merged.update(shard="merged", shards=["0/2", "1/2"], created="2026-12-14T00:00:00+00:00")
    _write(folder, "oracle-merged.json", merged)


def test_the_frame_holds_one_row_per_result_identity_first():
    frame = load_records(RECORDS)
    assert list(frame.columns[: len(IDENTITY)]) == IDENTITY
    assert list(frame.columns[-3:]) == ["record", "record_path", "created"]
    counts = frame["table"].value_counts().to_dict()
    # 15 task-grasp rows: 1 sim trial record + 6 + 8 methods of the two eval.task_grasp records
    assert counts == {
        "task_grasp": 15,
        "objects": 6,
        "grasp": 4,
        "segmentation": 1,
        "speed": 1,
        "detection": 1,
        "viewpoint": 1,
    }
    seg = frame[frame.table == "segmentation"].iloc[0]
    record = json.loads((RECORDS / "seg" / "eval-seg-val.json").read_text())
    assert seg["miou"] == record["miou"] and seg["run"] == "seg" and seg["data"] == "d150"
    grasp = frame[(frame.table == "grasp") & (frame.split == "object-wise")].iloc[0]
    assert grasp["folds"] == 2 and grasp["model"] == "grconvnet"
    assert dict(frame.attrs["skipped"]) == {
        "notes.json": "not a semgrasp record (no 'kind')",
        "check.json": "kind 'check': no leaderboard table",
    }


def test_a_merged_record_replaces_its_shards(tmp_path):
    _shards(tmp_path)
    frame = load_records(tmp_path)
    assert len(frame) == 1 and frame.iloc[0]["split"] == "merged shards"
    skipped = dict(frame.attrs["skipped"])
    assert skipped == {
        "shards/oracle-0.json": "a shard of a merged record that is read too",
        "shards/oracle-1.json": "a shard of a merged record that is read too",
    }
    # without their merge, shards are rows of their own, named by their shard
    frame = load_records(tmp_path / "shards")
    assert sorted(frame["method"]) == ["oracle (shard 0/2)", "oracle (shard 1/2)"]


def test_the_same_record_twice_is_one_row(tmp_path):
    path = _write(tmp_path, "a/sim.json", SIM)
    _write(tmp_path, "b/copy.json", SIM)
    records, _ = collect_records([tmp_path, path])
    board = build_leaderboard(records)
    assert len(board.frame) == 1
    assert dict(board.skipped) == {
        "b/copy.json": "a copy of a record read before (same result, time)",
        "sim.json": "the same file as a record read before",
    }


def test_rows_sharing_a_method_get_distinct_names(tmp_path):
    for k, (preset, objects) in enumerate(
        [("dense", 10), ("stacked", 10), ("dense", 5), ("dense", 10), ("dense", 10)]
    ):
        record = copy.deepcopy(SIM)
        record["settings"].update(preset=preset, objects=objects)
        record["created"] = f"2026-12-14T00:00:0{k}+00:00"
        _write(tmp_path, f"run{k}/sim-grasp.json", record)
    names = list(load_records(tmp_path)["method"])
    assert len(set(names)) == 5
    assert names[1] == "oracle (stacked, 10 objects)" and names[2] == "oracle (dense, 5 objects)"
    assert names[0] == "oracle (dense, 10 objects) (run0/sim-grasp.json)"


def test_frame_csv_holds_every_result(tmp_path):
    frame = load_records(RECORDS)
    rows = list(csv.DictReader(io.StringIO(frame_csv(frame))))
    assert len(rows) == len(frame)
    oracle = next(r for r in rows if r["method"] == "oracle")
    assert float(oracle["success_rate"]) == 0.87
    assert float(oracle["ci_low"]) < 0.87 < float(oracle["ci_high"])
    assert main(["report", str(RECORDS), "--csv", str(tmp_path / "all.csv")]) == 0
    assert (tmp_path / "all.csv").read_text() == frame_csv(frame)
    assert not (tmp_path / "report.md").exists()


def test_report_needs_an_output(capsys):
    assert main(["report", str(RECORDS)]) == 1
    assert "give --out DIR" in capsys.readouterr().err


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.images: list[dict[str, str]] = []
        self.cells: list[str] = []
        self._in_cell = False

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs))
        self._in_cell = tag == "td"

    def handle_data(self, data):
        if self._in_cell:
            self.cells.append(data)

    def handle_endtag(self, tag):
        self._in_cell = False


@pytest.mark.slow
def test_the_html_report_names_rows_once_and_embeds_every_figure(tmp_path):
    records = tmp_path / "records"
    for name in ("seg/eval-seg-val.json", "seg/bench-improved_deeplabv3plus.json"):
        _write(records, name, json.loads((RECORDS / name).read_text()))
    _write(
        records,
        "grasp/eval-grasp-image.json",
        json.loads((RECORDS / "grasp/eval-grasp-image.json").read_text()),
    )
    _shards(records)
    stacked = copy.deepcopy(SIM)
    stacked["settings"]["preset"] = "stacked"
    _write(records, "oracle-stacked.json", stacked)
    written = write_report(build_leaderboard(*collect_records([records])), tmp_path / "out")
    page = _Page()
    page.feed(written["report.html"].read_text())
    cells = page.cells
    # names: the model and its run, never the record's file name in the name column
    assert "improved_deeplabv3plus (seg)" in cells
    assert "oracle (dense, 10 objects)" in cells and "oracle (stacked, 10 objects)" in cells
    # deduplication: the merged trials are one row, the shards none
    assert not any("shards/" in c for c in cells)
    assert sum(c.startswith("oracle (") for c in cells) == 2
    # every figure is embedded, a PNG, with its title as alt text
    markdown = written["report.md"].read_text()
    linked = re.findall(r"!\[([^\]]*)\]\((plots/[^)]+\.png)\)", markdown)
    assert linked and len(page.images) == len(linked)
    for image, (title, path) in zip(page.images, linked, strict=True):
        data = base64.b64decode(image["src"].removeprefix("data:image/png;base64,"))
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data == (tmp_path / "out" / path).read_bytes()
        assert image["alt"] == title.replace("\\", "")
    assert "per-class IoU: improved_deeplabv3plus (seg)" in markdown
    # notes show code as code, not as literal backticks
    html = written["report.html"].read_text()
    assert "`" not in re.sub(r"<img[^>]*>", "", html)


@pytest.mark.slow
def test_every_report_figure_reads(tmp_path):
    """No label overprints another, none is cut, none covers a plot; percentages from 0 to
    100; every point of a scatter named once in its panel's legend."""
    from semgrasp.eval.report_plots import report_figures
    from tests.helpers.figure_checks import assert_readable

    board = build_leaderboard(*collect_records([RECORDS]))
    figures = report_figures(board)
    assert [name.split("_")[0] for name, *_ in figures] == [
        "class",
        "confusion",
        "miou",
        "accuracy",
        "success",
        "success",
    ]
    for name, _, draw in figures:
        figure = draw()
        assert_readable(figure, texts_in_panels=name.startswith(("class_iou", "confusion")))
        for axes in figure.axes:
            if axes.get_label() == "<colorbar>":
                assert axes.get_ylabel(), f"{name}: a colour bar without a label"
                continue
            assert axes.get_title(), f"{name}: a panel without a title"
            legend = axes.get_legend()
            if legend is not None:  # the scatter panels
                labels = [t.get_text() for t in legend.get_texts()]
                assert len(labels) == len(set(labels)) == len(axes.collections)
                low, high = axes.get_ylim()
                assert low <= 0 and 100 <= high < 110 and axes.get_xlim()[0] <= 0
        figure.clf()


def test_the_report_draws_one_figure_at_a_time(monkeypatch):
    """However many records, only the figure being saved is open (each is closed before the
    next is drawn): memory does not grow with the records."""
    import matplotlib.pyplot as plt

    from semgrasp.eval import report_plots

    board = build_leaderboard(*collect_records([RECORDS]))
    plt.close("all")
    open_counts = []
    png = report_plots._png

    def counting(figure):
        open_counts.append(len(plt.get_fignums()))
        return png(figure)

    monkeypatch.setattr(report_plots, "_png", counting)
    plots = report_plots.report_plots(board)
    assert len(plots) == 6 and max(open_counts) == 1 and plt.get_fignums() == []
