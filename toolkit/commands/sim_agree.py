"""`semgrasp sim agree`: how many trials two records of the same trials end alike."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("first", help="a sim grasp or sim viewpoint record")
    parser.add_argument("second", help="a record of the same trials (method, seed), run elsewhere")
    parser.add_argument(
        "--min-share",
        type=float,
        default=None,
        metavar="S",
        help="exit 1 when fewer than this share of the trials agree (e.g. 0.98)",
    )
    parser.add_argument("--out", default=None, metavar="PATH", help="a JSON record of the result")


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.errors import DataError, SemgraspError
    from semgrasp.core.records import make_record, read_record, write_record
    from semgrasp.sim.trial_runner import outcome_agreement

    if args.min_share is not None and not 0 <= args.min_share <= 1:
        raise SemgraspError("--min-share: a share, from 0 to 1")
    records = []
    for path in (args.first, args.second):
        record = read_record(path)
        if "trials" not in record:
            raise DataError(path, "trials", "missing: not a sim trial record")
        records.append(record)
    result = outcome_agreement(*records)
    lines = [
        f"{result['agree']} of {result['trials']} trials end alike ({100 * result['share']:.1f} %)"
    ]
    lines += [f"  trial {i}: {a} / {b}" for i, a, b in result["differ"]]
    SafeConsole().print("\n".join(lines), highlight=False)
    if args.out:
        write_record(
            args.out,
            make_record("sim.agreement", records=[args.first, args.second], **result),
        )
    return 0 if args.min_share is None or result["share"] >= args.min_share else 1
