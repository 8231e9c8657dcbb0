"""Suites, thresholds (absolute and relative to a baseline), JUnit XML."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from semgrasp.core.errors import DataError
from semgrasp.eval.record_metrics import metric_value
from semgrasp.eval.scoring import junit_xml, load_suite, parse_check, result_fields, run_suite

RECORDS = Path(__file__).resolve().parents[1] / "data" / "records"
SEG = RECORDS / "seg" / "eval-seg-val.json"


def _seg(tmp_path: Path, name: str, **values) -> Path:
    record = json.loads(SEG.read_text())
    record.update(values)
    path = tmp_path / name
    path.write_text(json.dumps(record))
    return path


def _suite(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "suite.yaml"
    path.write_text(text)
    return path


def _never_run(argv):
    raise AssertionError(f"nothing should run: {argv}")


def test_parse_check_forms():
    check = parse_check("miou >= 0.85")
    assert (check.metric, check.op, check.value) == ("miou", ">=", 0.85)
    relative = parse_check("miou >= baseline - 0.01")
    assert relative.value is None and relative.offset == pytest.approx(-0.01)
    assert parse_check("fps>baseline+2").offset == 2.0
    named = parse_check("task_accuracy[GR-ConvNet alone] < 1")
    assert named.metric == "task_accuracy[GR-ConvNet alone]"
    for bad in ("miou", "miou => 1", "miou >= x", "MIoU >= 1", "miou >= baseline * 2"):
        with pytest.raises(DataError):
            parse_check(bad)


def test_thresholds_pass_and_fail_as_written(tmp_path):
    _seg(tmp_path, "seg.json", miou=0.30)
    suite = _suite(
        tmp_path,
        """
name: t
evaluations:
  - name: seg
    record: seg.json
    checks: ["miou >= 0.30", "miou > 0.30", "miou <= 0.2999", "miou < 0.31", "miou == 0.3"]
""",
    )
    result = run_suite(load_suite(suite), tmp_path, _never_run)
    assert [r.passed for r in result.results] == [True, False, False, True, True]
    assert not result.passed
    assert not any(r.error for r in result.results)


def test_relative_thresholds_against_a_baseline_record_and_an_evaluation(tmp_path):
    _seg(tmp_path, "baseline.json", miou=0.30)
    _seg(tmp_path, "close.json", miou=0.2950)  # 0.5 points worse
    _seg(tmp_path, "far.json", miou=0.2850)  # 1.5 points worse
    suite = _suite(
        tmp_path,
        """
evaluations:
  - {name: close, record: close.json, baseline: baseline.json, checks: ["miou >= baseline - 0.01"]}
  - {name: far, record: far.json, baseline: baseline.json, checks: ["miou >= baseline - 0.01"]}
  - name: by_name
    record: far.json
    baseline: close
    checks: ["miou < baseline", "mpa == baseline"]
""",
    )
    result = run_suite(load_suite(suite), tmp_path, _never_run)
    assert [(r.evaluation, r.passed) for r in result.results] == [
        ("close", True),
        ("far", False),
        ("by_name", True),
        ("by_name", True),
    ]
    assert result.results[1].threshold == pytest.approx(0.29)
    assert result.results[1].value == pytest.approx(0.285)


def test_runs_and_their_failures(tmp_path):
    _seg(tmp_path, "seg.json")
    calls = []

    def run_command(argv):
        calls.append(argv)
        if argv[0] == "fails":
            return 1
        if argv[0] == "crashes":
            raise RuntimeError("boom")
        Path(argv[1]).write_text(SEG.read_text())
        return 0

    suite = _suite(
        tmp_path,
        """
evaluations:
  - {name: good, run: [write, "{out}"], checks: ["miou > 0.2"]}
  - {name: bad, run: [fails, "{work}/x"]}
  - {name: crash, run: [crashes], checks: ["miou > 0"]}
  - {name: metric, record: "{work}/good.json", checks: ["fps > 1", "class_iou[nope] > 0"]}
  - {name: here, record: "{suite}/seg.json", checks: ["class_iou[_background_] > 0.5"]}
""",
    )
    result = run_suite(load_suite(suite), tmp_path, run_command)
    assert calls[0] == ["write", str(tmp_path / "good.json")]
    assert calls[1] == ["fails", f"{tmp_path}/x"]
    outcome = {(r.evaluation, r.check): r for r in result.results}
    assert outcome[("good", "miou > 0.2")].passed
    assert outcome[("bad", "runs")].error and "exited 1" in outcome[("bad", "runs")].message
    assert "RuntimeError: boom" in outcome[("crash", "miou > 0")].message
    assert "not defined for eval.seg" in outcome[("metric", "fps > 1")].message
    assert "not in the record" in outcome[("metric", "class_iou[nope] > 0")].message
    assert outcome[("here", "class_iou[_background_] > 0.5")].passed


def test_junit_xml_parses_and_counts(tmp_path):
    _seg(tmp_path, "seg.json", miou=0.5)
    suite = _suite(
        tmp_path,
        """
name: ci
evaluations:
  - {name: seg, record: seg.json, checks: ["miou >= 0.4", "miou >= 0.6"]}
  - {name: gone, record: absent.json, checks: ["miou >= 0"]}
""",
    )
    result = run_suite(load_suite(suite), tmp_path, _never_run)
    root = ET.fromstring(junit_xml(result))
    (testsuite,) = root.findall("testsuite")
    assert testsuite.get("name") == "ci"
    assert (testsuite.get("tests"), testsuite.get("failures"), testsuite.get("errors")) == (
        "3",
        "1",
        "1",
    )
    cases = testsuite.findall("testcase")
    assert [c.get("name") for c in cases] == ["miou >= 0.4", "miou >= 0.6", "miou >= 0"]
    assert cases[0].find("failure") is None
    assert "threshold 0.6" in cases[1].find("failure").get("message")
    assert "record not found" in cases[2].find("error").get("message")
    fields = result_fields(result)
    assert fields["passed"] is False and fields["failed"] == 2
    json.dumps(fields, allow_nan=False)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("name: x\n", "evaluations"),
        ("evaluations: [{name: a}]\n", "evaluations[0]"),
        ("evaluations: [{name: a, record: r.json, oops: 1}]\n", "evaluations[0].oops"),
        (
            "evaluations: [{name: a, record: r.json, checks: ['miou >= baseline']}]\n",
            "evaluations[0].baseline",
        ),
        ("evaluations: [{name: a, record: r}, {name: a, record: r}]\n", "evaluations[1].name"),
        (
            "evaluations: [{name: a, record: r, checks: ['miou >> 1']}]\n",
            "evaluations[0].checks[0]",
        ),
    ],
)
def test_malformed_suites_name_the_field(tmp_path, text, field):
    with pytest.raises(DataError) as error:
        load_suite(_suite(tmp_path, text))
    assert error.value.field == field


def test_metric_names_read_the_record_fields():
    task = json.loads((RECORDS / "task" / "eval-task-grasp.json").read_text())
    assert metric_value(task, "task_accuracy[GR-ConvNet alone]") == 0.1875
    with pytest.raises(DataError, match="name one with"):
        metric_value(task, "task_accuracy")
    image = json.loads((RECORDS / "grasp" / "eval-grasp-image.json").read_text())
    assert metric_value(image, "grasp_iw") == image["accuracy_mean"]
    with pytest.raises(DataError, match="not object-wise"):
        metric_value(image, "grasp_ow")
    sim = json.loads((RECORDS / "sim" / "sim-grasp-oracle.json").read_text())
    assert metric_value(sim, "success_ci_low") == sim["success_rate_ci95"][0]
    det = json.loads((RECORDS / "det" / "eval-det-val.json").read_text())
    assert metric_value(det, "precision") is None  # NaN: nothing detected
