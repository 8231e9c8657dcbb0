"""`semgrasp report` and `semgrasp score`: files written, exit codes, the shipped suite."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import pytest

from semgrasp.cli import main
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
