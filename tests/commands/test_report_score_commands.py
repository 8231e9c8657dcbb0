"""`semgrasp report` and `semgrasp score`: files written, exit codes, the shipped suite."""

from __future__ import annotations

import json
import os
import shutil
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import pytest

from semgrasp.cli import main
from semgrasp.core import records
from semgrasp.eval.scoring import load_suite

RECORDS = Path(__file__).resolve().parents[1] / "data" / "records"


def test_report_writes_every_output(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", str(RECORDS), "--out", str(out), "--no-plots"]) == 0
    for name in ("report.md", "report.html", "report.json", "segmentation.csv", "grasp.csv"):
        assert (out / name).is_file(), name
    printed = capsys.readouterr().out
    assert str(out / "report.html") in printed and "skipped check.json" in printed
    summary = json.loads((out / "report.json").read_text())
    assert {t["key"] for t in summary["tables"]} >= {"segmentation", "grasp", "task_grasp"}


def test_report_of_a_malformed_record_exits_1_naming_it(tmp_path, capsys):
    bad = tmp_path / "eval.json"
    bad.write_text(json.dumps({"kind": "sim.grasp", "schema": 1}))
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "r")]) == 1
    assert f"{bad}: trials_scored: missing" in capsys.readouterr().err


DEEP = "[" * 100_000 + "]" * 100_000
HOSTILE = {
    "deep.json": DEEP.encode(),
    "deep-object.json": ('{"kind": "x", "a": ' + '{"a": ' * 100_000 + "}" * 100_001).encode(),
    "inf.json": b'{"kind": "sim.grasp", "success_rate": 1e999}',
    "latin1.json": b'{"kind": "sim.grasp", "method": "caf\xe9"}',
    "surrogate.json": b'{"kind": "sim.grasp", "method": "\\ud800"}',
    "big.json": b'{"kind": "sim.grasp", "pad": "' + b"x" * 2**21 + b'"}',
}


def test_report_lists_hostile_files_as_skipped_and_reports_the_rest(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(records, "MAX_RECORD_BYTES", 2**21)  # 2 MiB here: big.json is over
    runs, out = tmp_path / "runs", tmp_path / "report"
    shutil.copytree(RECORDS / "sim", runs / "sim")
    for name, data in HOSTILE.items():
        (runs / name).write_bytes(data)
    assert main(["report", str(runs), "--out", str(out), "--no-plots"]) == 0
    printed = capsys.readouterr()
    assert printed.err == ""
    for line in (
        "skipped deep.json: nested too deeply",
        "skipped deep-object.json: nested too deeply",
        "skipped inf.json: success_rate: a number beyond the float range",
        "skipped latin1.json: not UTF-8 text (byte 0xe9 at offset 36)",
        "skipped surrogate.json: method: a string with a lone surrogate",
        "skipped big.json: larger than 2 MiB, the limit for a record",
    ):
        assert line in printed.out, line
    assert "2 records" in printed.out and (out / "task_grasp.csv").is_file()
    assert "- deep.json: nested too deeply" in (out / "report.md").read_text()


def test_report_of_files_named_in_bytes_that_are_not_utf8(tmp_path, capsys):
    runs, out = tmp_path / "runs", tmp_path / "report"
    runs.mkdir()
    (runs / os.fsdecode(b"ok\xfe.json")).write_bytes(
        (RECORDS / "sim" / "sim-viewpoint.json").read_bytes()
    )
    (runs / os.fsdecode(b"\xff.json")).write_text("[1]")
    assert main(["report", str(runs), "--out", str(out), "--no-plots"]) == 0
    assert "skipped \ufffd.json: not a semgrasp record" in capsys.readouterr().out
    assert "| ok\ufffd.json |" in (out / "report.md").read_text()


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("deep.json", "nested too deeply"),
        ("inf.json", "success_rate: a number beyond the float range"),
        ("latin1.json", "not UTF-8 text (byte 0xe9 at offset 36)"),
    ],
)
def test_a_hostile_file_named_directly_exits_1_naming_it(tmp_path, capsys, name, reason):
    bad = tmp_path / name
    bad.write_bytes(HOSTILE[name])
    good = RECORDS / "sim" / "sim-grasp-oracle.json"
    assert main(["report", str(good), str(bad), "--out", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"semgrasp report: error: {bad}: {reason}") and err.count("\n") == 1


def test_report_of_a_field_of_the_wrong_type_exits_1_naming_it(tmp_path, capsys):
    record = json.loads((RECORDS / "sim" / "sim-grasp-oracle.json").read_text())
    record["success_rate_ci95"] = "=x"
    bad = tmp_path / "eval.json"
    bad.write_text(json.dumps(record))
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert err == f"semgrasp report: error: {bad}: success_rate_ci95: expected a list, got '=x'\n"


def test_score_of_a_hostile_record_is_an_error_not_a_crash(tmp_path, capsys):
    (tmp_path / "deep.json").write_text(DEEP)
    suite = tmp_path / "suite.yaml"
    suite.write_text("evaluations:\n  - {name: d, record: deep.json, checks: ['miou >= 0']}\n")
    assert main(["score", "--suite", str(suite)]) == 1
    printed = capsys.readouterr()
    assert "ERROR" in printed.out and "deep.json: nested too deeply" in printed.out
    assert printed.err == ""


def _suite(tmp_path: Path, threshold: float) -> Path:
    suite = tmp_path / f"suite-{threshold}.yaml"
    record = RECORDS / "sim" / "sim-grasp-oracle.json"
    suite.write_text(
        "evaluations:\n"
        f"  - {{name: sim, record: {record}, checks: ['success_rate >= {threshold}']}}\n"
    )
    return suite


@pytest.mark.parametrize(("threshold", "code"), [(0.85, 0), (0.9, 1)])
def test_score_exit_code_junit_and_record(tmp_path, capsys, threshold, code):
    junit, out = tmp_path / "junit.xml", tmp_path / "score.json"
    argv = ["score", "--suite", str(_suite(tmp_path, threshold))]
    assert main([*argv, "--junit", str(junit), "--out", str(out)]) == code
    printed = capsys.readouterr().out
    assert ("PASS" if code == 0 else "FAIL") in printed
    failures = ET.parse(junit).getroot().find("testsuite").get("failures")
    assert failures == str(code)
    record = json.loads(out.read_text())
    assert record["kind"] == "score" and record["passed"] is (code == 0)
    assert record["results"][0]["value"] == 0.87


def test_score_of_a_bad_suite_is_an_error(tmp_path, capsys):
    suite = tmp_path / "s.yaml"
    suite.write_text("evaluations: []\n")
    assert main(["score", "--suite", str(suite)]) == 1
    assert "evaluations: a non-empty list is required" in capsys.readouterr().err


def test_score_lists_its_metric_names(capsys):
    assert main(["score", "--metrics"]) == 0
    printed = capsys.readouterr().out
    assert "miou" in printed and "grasp_iw" in printed and "success_rate" in printed


def test_the_sample_suite_ships_and_is_valid():
    path = Path(str(resources.files("semgrasp") / "suites" / "sample.yaml"))
    suite = load_suite(path)
    assert suite.name == "sample"
    assert any(c.value is None for e in suite.evaluations for c in e.checks)  # a relative one


@pytest.mark.slow
@pytest.mark.sim
def test_the_sample_suite_passes_on_data_it_makes(tmp_path):
    junit = tmp_path / "sample.xml"
    argv = ["score", "--suite", "sample", "--work", str(tmp_path / "work")]
    assert main([*argv, "--junit", str(junit)]) == 0
    testsuite = ET.parse(junit).getroot().find("testsuite")
    assert testsuite.get("failures") == "0" and testsuite.get("errors") == "0"
    assert int(testsuite.get("tests")) >= 10


def test_report_replaces_its_own_figures_and_no_file_of_yours(tmp_path, capsys):
    out = tmp_path / "report"
    (out / "plots").mkdir(parents=True)
    mine = out / "plots" / "09_my_figure.png"
    mine.write_bytes(b"mine")
    assert main(["report", str(RECORDS), "--out", str(out)]) == 0
    assert (out / "plots" / "06_success_viewpoint.png").is_file()
    assert main(["report", str(RECORDS / "sim"), "--out", str(out)]) == 0  # 3 figures
    capsys.readouterr()
    figures = sorted(p.name for p in (out / "plots").iterdir())
    assert figures == [
        "01_accuracy_vs_latency.png",
        "02_success_task_grasp.png",
        "03_success_viewpoint.png",
        "09_my_figure.png",  # a file of yours: never deleted
    ]


def test_report_refuses_to_replace_a_report_of_yours_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.md").write_text("my own notes")
    assert main(["report", str(RECORDS), "--out", str(out)]) == 1
    error = capsys.readouterr().err
    assert "would replace report.md" in error and "nothing was written" in error
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]
    assert (out / "report.md").read_text() == "my own notes"
