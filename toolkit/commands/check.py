"""`semgrasp check`: report what is wrong with a dataset (exit 1 when it finds errors)."""

from __future__ import annotations

import argparse

from semgrasp.commands.convert import add_dataset_arguments, parse_key_values


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.datasets.formats import readable_formats

    parser.add_argument("dataset", metavar="DATASET", help="a dataset folder (or COCO JSON)")
    parser.add_argument(
        "--format", choices=readable_formats(), help="the dataset's format (default: guessed)"
    )
    add_dataset_arguments(parser)
    parser.add_argument("--json", metavar="PATH", help="also write the report as a JSON record")
    parser.add_argument("--limit", type=int, default=50, help="findings shown (default 50)")
    parser.add_argument(
        "--strict", action="store_true", help="count warnings (clipped points…) as errors"
    )


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.records import make_record, write_record
    from semgrasp.datasets.check import check_dataset

    console = SafeConsole(soft_wrap=True)
    with console.status("checking…"):
        report = check_dataset(
            args.dataset,
            format_name=args.format,
            labels=args.labels,
            max_pixels=args.max_pixels,
            allow_outside_root=args.allow_outside_root,
            read_options=parse_key_values(args.read_option, "--read-option"),
            workers=args.workers,
            strict=args.strict,
        )
    for finding in report.findings[: args.limit]:
        colour = "red" if finding.level == "error" else "yellow"
        console.print(f"[{colour}]{finding.level}[/] \\[{finding.code}]", end=" ")
        console.print(str(finding).split(": ", 1)[1], markup=False, highlight=False)
    if len(report.findings) > args.limit:
        console.print(f"… and {len(report.findings) - args.limit} more (see --json)")
    console.print(
        f"{report.dataset} ({report.format}): {report.items} item(s), "
        f"{len(report.errors)} error(s), {len(report.warnings)} warning(s)"
    )
    if args.json:
        write_record(args.json, make_record("check", **report.to_json()))
    if not report.items:
        console.print(
            f"[red]error[/] {report.dataset}: no {report.format} items found — nothing was "
            "checked (is it the dataset's root folder, and the right --format?)"
        )
        return 1
    return 1 if report.errors else 0
