"""semgrasp report: leaderboard tables (Markdown, HTML, CSV, JSON) from JSON result records."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Read the JSON records under run folders (or record files) and write a leaderboard: "
        "report.md, a self-contained report.html, one CSV per table, results.csv (every "
        "result, one per line) and report.json, with the seed papers' published numbers as "
        "separate reference rows. With --csv only, write just the results table."
    )
    parser.add_argument("runs", nargs="+", metavar="RUN", help="run folders or record files")
    parser.add_argument("--out", metavar="DIR", help="output folder of the report")
    parser.add_argument(
        "--csv",
        metavar="FILE",
        help="also (or, without --out, only) write every result as one CSV table: the frame "
        "semgrasp.eval.load_records returns",
    )
    parser.add_argument("--title", default="semgrasp leaderboard", help="report title")
    parser.add_argument("--no-plots", action="store_true", help="tables only (faster)")


def run(args: argparse.Namespace) -> int:
    from semgrasp.core.errors import SemgraspError
    from semgrasp.eval.leaderboard import build_leaderboard
    from semgrasp.eval.record_frame import collect_records
    from semgrasp.eval.report_writer import write_report

    if not args.out and not args.csv:
        raise SemgraspError(
            "give --out DIR (the report) or --csv FILE (the results table), or both"
        )
    records, skipped = collect_records(args.runs)
    board = build_leaderboard(records, skipped)
    if not board.used:
        reasons = "".join(f"\n  skipped {label}: {reason}" for label, reason in board.skipped)
        raise SemgraspError(
            f"no result records under {' '.join(args.runs)}: nothing to report (records are "
            f"the JSON files eval, bench and sim commands write){reasons}"
        )
    written = {}
    if args.out:
        written = write_report(board, args.out, title=args.title, plots=not args.no_plots)
    if args.csv:
        from semgrasp.core.atomic import atomic_write_text
        from semgrasp.eval.record_frame import frame_csv

        atomic_write_text(args.csv, frame_csv(board.frame))
    for table in board.tables:
        if table.rows:
            print(f"{table.title}: {len(table.rows)} row(s)")
    for label, reason in board.skipped:
        print(f"skipped {label}: {reason}")
    if written:
        print(f"{len(board.used)} records → {written['report.md']}")
        print(f"report: {written['report.html']}")
    if args.csv:
        print(f"{len(board.frame)} results → {args.csv}")
    return 0
