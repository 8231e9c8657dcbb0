"""semgrasp score: run a suite's evaluations, check thresholds, write JUnit XML and JSON."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Run or read the evaluations a suite YAML names, check their thresholds "
        "('miou >= 0.85', 'grasp_accuracy >= baseline - 0.01'), print a pass / fail table, "
        "write JUnit XML and a JSON record; exit 1 when any check fails."
    )
    parser.add_argument(
        "--suite", metavar="SUITE", help="a suite YAML, or the name of a shipped one (sample)"
    )
    parser.add_argument("--junit", metavar="PATH", help="JUnit XML report")
    parser.add_argument("--out", metavar="PATH", help="JSON record of the results")
    parser.add_argument(
        "--work", metavar="DIR", help="folder for the runs' outputs (default: a temporary one)"
    )
    parser.add_argument(
        "--metrics", action="store_true", help="list the metric names and their record fields"
    )


def _suite_path(text: str):
    from importlib import resources
    from pathlib import Path

    from semgrasp.core.errors import SemgraspError

    path = Path(text)
    if path.suffix or path.exists():
        return path
    folder = resources.files("semgrasp") / "suites"
    shipped = folder / f"{text}.yaml"
    if shipped.is_file():
        return Path(str(shipped))
    names = sorted(
        p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml")
    )
    raise SemgraspError(
        f"--suite {text!r}: no such file and no shipped suite of that name "
        f"(shipped: {', '.join(names)})"
    )


def run(args: argparse.Namespace) -> int:
    import tempfile
    from pathlib import Path

    from semgrasp.core.atomic import atomic_write_text
    from semgrasp.core.errors import SemgraspError

    if args.metrics:
        from semgrasp.eval.record_metrics import METRICS

        width = max(len(m.name) for m in METRICS)
        kinds = max(len(m.kind) for m in METRICS)
        for metric in METRICS:
            print(
                f"{metric.name:<{width}}  {metric.kind:<{kinds}}  {metric.source} [{metric.unit}]"
            )
        return 0
    if not args.suite:
        raise SemgraspError("--suite: required (a suite YAML, or 'sample')")
    from semgrasp.cli import main
    from semgrasp.core.records import make_record, write_record
    from semgrasp.eval.scoring import (
        format_table,
        junit_xml,
        load_suite,
        result_fields,
        run_suite,
    )

    suite_file = _suite_path(args.suite)
    suite = load_suite(suite_file)
    with tempfile.TemporaryDirectory(prefix="semgrasp-score-") as scratch:
        work = Path(args.work) if args.work else Path(scratch)
        work.mkdir(parents=True, exist_ok=True)
        result = run_suite(suite, work.resolve(), main)
    print(format_table(result))
    if args.junit:
        atomic_write_text(args.junit, junit_xml(result))
    if args.out:
        fields = result_fields(result)
        record = make_record("score", suite_file=str(suite_file), work=args.work, **fields)
        write_record(args.out, record)
    failed = sum(not r.passed for r in result.results)
    print(
        f"{suite.name}: {len(result.results) - failed}/{len(result.results)} checks passed "
        f"in {result.seconds:.1f} s" + (f"; JUnit {args.junit}" if args.junit else "")
    )
    return 0 if result.passed else 1
