"""CI scoring: run or read the evaluations a suite names and check their thresholds.

A suite is a YAML file::

    name: my-suite
    evaluations:                     # run in order
      - name: data                   # a step without checks: it passes when it exits 0
        run: [synth, "{work}/data", --preset, demo, --scenes, "4", --quiet]
      - name: seg
        run: [eval, seg, --checkpoint, ckpt.pt, --data, "{work}/data", --out, "{out}"]
        baseline: baselines/seg.json # a record file, or the name of an earlier evaluation
        checks:
          - miou >= 0.85
          - miou >= baseline - 0.01  # no worse than the baseline by more than one point
          - fps[improved_deeplabv3plus] >= 20
      - name: published
        record: runs/old/eval-val.json   # read a record instead of running anything
        checks: [mpa > 0.9]

``run`` is a ``semgrasp`` argument list, run in this process; ``{work}`` is the work folder,
``{out}`` this evaluation's record (``{work}/<name>.json``), ``{suite}`` the suite's folder.
The record read is ``record`` if given (placeholders allowed), else ``{out}``. Relative paths
in ``record`` and ``baseline`` are relative to the suite's folder. A check is
``METRIC OP VALUE`` with OP one of ``>= > <= < ==`` and VALUE a number, ``baseline`` or
``baseline ± NUMBER``; metric names are those of `semgrasp.eval.record_metrics` (fractions for
rates, so one point is 0.01).
"""

from __future__ import annotations

import operator
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.core.records import read_record
from semgrasp.eval.record_metrics import metric_value, parse_metric

OPERATORS: dict[str, Callable[[float, float], bool]] = {
    ">=": operator.ge,
    ">": operator.gt,
    "<=": operator.le,
    "<": operator.lt,
    "==": operator.eq,
}
_CHECK = re.compile(
    r"^\s*(?P<metric>[a-z][a-z0-9_]*(?:\[[^\]]+\])?)\s*(?P<op>>=|<=|==|>|<)\s*"
    r"(?:(?P<baseline>baseline)\s*(?:(?P<sign>[+-])\s*(?P<offset>[0-9.eE+-]+))?|"
    r"(?P<value>[+-]?[0-9.eE+-]+))\s*$"
)


@dataclass(frozen=True)
class Check:
    """``metric op value`` or ``metric op baseline ± offset``."""

    text: str
    metric: str
    op: str
    value: float | None  # None: relative to the baseline
    offset: float = 0.0


@dataclass
class Evaluation:
    name: str
    run: list[str] | None
    record: str | None
    baseline: str | None
    checks: list[Check]


@dataclass
class Suite:
    name: str
    path: Path
    evaluations: list[Evaluation]


@dataclass
class CheckResult:
    evaluation: str
    check: str
    passed: bool
    value: float | None = None
    threshold: float | None = None
    message: str = ""
    error: bool = False  # the check could not be made (run failed, record or metric missing)
    seconds: float = 0.0


@dataclass
class SuiteResult:
    suite: str
    results: list[CheckResult] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)


def parse_check(text: str, file: str | Path | None = None, where: str | None = None) -> Check:
    match = _CHECK.match(str(text))
    if not match:
        raise DataError(
            file,
            where,
            f"{text!r} is not a check: 'METRIC OP NUMBER' or 'METRIC OP baseline [± NUMBER]' "
            f"with OP one of {' '.join(OPERATORS)}",
        )
    try:
        parse_metric(match["metric"])
        if match["baseline"]:
            offset = float(match["offset"]) if match["offset"] else 0.0
            offset = -offset if match["sign"] == "-" else offset
            return Check(str(text).strip(), match["metric"], match["op"], None, offset)
        return Check(str(text).strip(), match["metric"], match["op"], float(match["value"]))
    except ValueError as error:
        raise DataError(file, where, f"{text!r}: {error}") from None


def load_suite(path: str | Path) -> Suite:
    """Read and validate a suite file (module docstring)."""
    from semgrasp.core.config import read_yaml

    path = Path(path)
    data = read_yaml(path)
    entries = data.get("evaluations")
    if not isinstance(entries, list) or not entries:
        raise DataError(path, "evaluations", "a non-empty list is required")
    evaluations: list[Evaluation] = []
    names: set[str] = set()
    for k, entry in enumerate(entries):
        where = f"evaluations[{k}]"
        if not isinstance(entry, dict):
            raise DataError(path, where, "each evaluation is a mapping")
        unknown = set(entry) - {"name", "run", "record", "baseline", "checks"}
        if unknown:
            raise DataError(path, f"{where}.{sorted(unknown)[0]}", "unknown key")
        name = entry.get("name")
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise DataError(path, f"{where}.name", "required: letters, digits, _ . -")
        if name in names:
            raise DataError(path, f"{where}.name", f"{name!r} is used twice")
        names.add(name)
        run = entry.get("run")
        if run is not None and (
            not isinstance(run, list)
            or not run
            or not all(isinstance(a, (str, int, float)) for a in run)
        ):
            raise DataError(path, f"{where}.run", "a list of semgrasp arguments")
        record = entry.get("record")
        if run is None and record is None:
            raise DataError(path, where, "needs 'run' (a command) or 'record' (a file)")
        baseline = entry.get("baseline")
        if baseline is not None and not isinstance(baseline, str):
            raise DataError(path, f"{where}.baseline", "a record path or an evaluation name")
        texts = entry.get("checks") or []
        if not isinstance(texts, list):
            raise DataError(path, f"{where}.checks", "a list of checks")
        checks = [parse_check(t, path, f"{where}.checks[{j}]") for j, t in enumerate(texts)]
        if any(c.value is None for c in checks) and baseline is None:
            raise DataError(path, f"{where}.baseline", "required by a check against 'baseline'")
        evaluations.append(
            Evaluation(name, [str(a) for a in run] if run else None, record, baseline, checks)
        )
    return Suite(str(data.get("name") or path.stem), path, evaluations)


def _judge(
    check: Check, record: dict[str, Any], source: Path, baseline: tuple[dict, Path] | None
) -> CheckResult:
    value = metric_value(record, check.metric, str(source))
    if check.value is None:
        assert baseline is not None  # load_suite requires it
        reference = metric_value(baseline[0], check.metric, str(baseline[1]))
        if reference is None:
            return CheckResult("", check.text, False, value, None, "no baseline value", True)
        threshold = reference + check.offset
    else:
        threshold = check.value
    if value is None:
        return CheckResult("", check.text, False, None, threshold, "no value in the record", True)
    passed = OPERATORS[check.op](value, threshold)
    return CheckResult("", check.text, passed, value, threshold, "" if passed else "threshold")


def run_suite(
    suite: Suite,
    work: Path,
    run_command: Callable[[list[str]], int],
    announce: Callable[[str], None] = print,
) -> SuiteResult:
    """Run / read every evaluation in order and judge its checks; never raises for a failed
    evaluation (its checks fail as errors), only for a malformed suite."""
    started = time.perf_counter()
    result = SuiteResult(suite.name)
    folder = suite.path.parent.resolve()
    records: dict[str, tuple[dict[str, Any], Path]] = {}

    def substitute(text: str, name: str) -> str:
        places = {"{work}": work, "{out}": work / f"{name}.json", "{suite}": folder}
        for place, value in places.items():
            text = text.replace(place, str(value))
        return text

    def located(text: str, name: str) -> Path:
        path = Path(substitute(text, name))
        return path if path.is_absolute() else folder / path

    for evaluation in suite.evaluations:
        begin = time.perf_counter()
        problem = ""
        if evaluation.run:
            argv = [substitute(a, evaluation.name) for a in evaluation.run]
            announce(f"[{evaluation.name}] semgrasp {' '.join(argv)}")
            try:
                code = run_command(argv)
            except SystemExit as error:  # argparse errors
                code = error.code if isinstance(error.code, int) else 2
            except Exception as error:  # a crash fails this evaluation, not the suite run
                code, problem = 1, f"crashed: {type(error).__name__}: {error}"
            if code != 0:
                problem = problem or f"'semgrasp {' '.join(argv)}' exited {code}"
        record_path = (
            located(evaluation.record, evaluation.name)
            if evaluation.record
            else work / f"{evaluation.name}.json"
        )
        loaded: dict[str, Any] | None = None
        writes_record = any("{out}" in a for a in evaluation.run or [])
        if not problem and (evaluation.checks or evaluation.record or writes_record):
            try:
                loaded = read_record(record_path)
                records[evaluation.name] = (loaded, record_path)
            except SemgraspError as error:
                problem = str(error)
        baseline = None
        if not problem and evaluation.baseline:
            if evaluation.baseline in records:
                baseline = records[evaluation.baseline]
            else:
                path = located(evaluation.baseline, evaluation.name)
                try:
                    baseline = (read_record(path), path)
                except SemgraspError as error:
                    problem = f"baseline: {error}"
        if problem or not evaluation.checks:
            outcome = [
                CheckResult(evaluation.name, c.text, False, message=problem, error=True)
                for c in evaluation.checks
            ] or [
                CheckResult(
                    evaluation.name, "runs", not problem, message=problem, error=bool(problem)
                )
            ]
        else:
            outcome = []
            for check in evaluation.checks:
                try:
                    judged = _judge(check, loaded, record_path, baseline)
                except SemgraspError as error:
                    judged = CheckResult("", check.text, False, message=str(error), error=True)
                judged.evaluation = evaluation.name
                outcome.append(judged)
        seconds = time.perf_counter() - begin
        for item in outcome:
            item.seconds = seconds / len(outcome)
        result.results += outcome
    result.seconds = time.perf_counter() - started
    return result


def _number(value: float | None) -> str:
    return "—" if value is None else f"{value:.6g}"


def result_table(result: SuiteResult) -> list[tuple[str, str, str, str, str]]:
    """(evaluation, check, value, threshold, PASS / FAIL / ERROR + reason) rows."""
    rows = []
    for r in result.results:
        status = "PASS" if r.passed else "ERROR" if r.error else "FAIL"
        rows.append(
            (
                r.evaluation,
                r.check,
                _number(r.value),
                _number(r.threshold),
                f"{status}{': ' + r.message if r.message and not r.passed else ''}",
            )
        )
    return rows


def format_table(result: SuiteResult) -> str:
    """The pass / fail table as plain text (readable in CI logs of any width)."""
    header = ("evaluation", "check", "value", "threshold", "result")
    rows = [header, *result_table(result)]
    widths = [max(len(row[k]) for row in rows) for k in range(4)]
    lines = []
    for row in rows:
        cells = [row[k].ljust(widths[k]) if k < 2 else row[k].rjust(widths[k]) for k in range(4)]
        lines.append("  ".join([*cells, row[4]]).rstrip())
    lines.insert(1, "  ".join("-" * w for w in [*widths, len(header[4])]))
    return "\n".join(lines)


def junit_xml(result: SuiteResult) -> str:
    """JUnit XML: one testsuite, one testcase per check (``classname`` = the evaluation)."""
    import xml.etree.ElementTree as ET

    failures = sum(not r.passed and not r.error for r in result.results)
    errors = sum(r.error for r in result.results)
    suites = ET.Element("testsuites")
    suite = ET.SubElement(
        suites,
        "testsuite",
        name=result.suite,
        tests=str(len(result.results)),
        failures=str(failures),
        errors=str(errors),
        time=f"{result.seconds:.3f}",
    )
    for r in result.results:
        case = ET.SubElement(
            suite,
            "testcase",
            classname=f"semgrasp.score.{result.suite}.{r.evaluation}",
            name=r.check,
            time=f"{r.seconds:.3f}",
        )
        if not r.passed:
            tag = "error" if r.error else "failure"
            text = (
                r.message
                if r.error
                else f"value {_number(r.value)} does not satisfy {r.check} "
                f"(threshold {_number(r.threshold)})"
            )
            ET.SubElement(case, tag, message=text).text = text
    ET.indent(suites)
    return (
        '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suites, encoding="unicode") + "\n"
    )


def result_fields(result: SuiteResult) -> dict[str, Any]:
    """The JSON record's own fields (``semgrasp.core.records.make_record("score", **fields)``)."""
    return {
        "suite": result.suite,
        "passed": result.passed,
        "checks": len(result.results),
        "failed": sum(not r.passed for r in result.results),
        "seconds": result.seconds,
        "results": [
            {
                "evaluation": r.evaluation,
                "check": r.check,
                "passed": r.passed,
                "error": r.error,
                "value": r.value,
                "threshold": r.threshold,
                "message": r.message,
            }
            for r in result.results
        ],
    }
