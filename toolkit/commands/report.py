"""semgrasp report: leaderboard tables (Markdown, HTML, CSV, JSON) from JSON result records."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Read the JSON records under run folders (or record files) and write a leaderboard: "
        "report.md, a self-contained report.html, one CSV per table and report.json, with the "
        "seed papers' published numbers as separate reference rows."
    )
    parser.add_argument("runs", nargs="+", metavar="RUN", help="run folders or record files")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--title", default="semgrasp leaderboard", help="report title")
    parser.add_argument("--no-plots", action="store_true", help="tables only (faster)")


def run(args: argparse.Namespace) -> int:
    from semgrasp.errors import SemgraspError
    from semgrasp.eval.leaderboard import build_leaderboard, collect_records
    from semgrasp.eval.report_writer import write_report

    records, skipped = collect_records(args.runs)
    board = build_leaderboard(records, skipped)
    if not board.used:
        reasons = "".join(f"\n  skipped {label}: {reason}" for label, reason in board.skipped)
        raise SemgraspError(
            f"no result records under {' '.join(args.runs)}: nothing to report (records are "
            f"the JSON files eval, bench and sim commands write){reasons}"
        )
    written = write_report(board, args.out, title=args.title, plots=not args.no_plots)
    for table in board.tables:
        if table.rows:
            print(f"{table.title}: {len(table.rows)} row(s)")
    for label, reason in board.skipped:
        print(f"skipped {label}: {reason}")
    print(f"{len(board.used)} records → {written['report.md']}\nreport: {written['report.html']}")
    return 0
