"""`semgrasp zoo rescore`: score zoo models on regenerated benchmark data and compare with the
records in their manifest (exit 1 on a difference); ``--write`` records the numbers instead."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data",
        required=True,
        help="a benchmark folder (semgrasp synth --benchmark NAME OUT [--splits S --limit N])",
    )
    parser.add_argument("--split", default="test", help="the split to score (default test)")
    parser.add_argument("--models", default=None, metavar="A,B", help="only these zoo models")
    parser.add_argument("--zoo", default=None, metavar="DIR", help="another zoo folder")
    parser.add_argument(
        "--write",
        action="store_true",
        help="store the measured numbers as the models' records (for the zoo's maintainers)",
    )


def record_key(data, split: str) -> str:
    """``<benchmark>/<split>`` or ``<benchmark>/<split>[:N]`` for a folder made with --limit N."""
    import json
    from pathlib import Path

    from semgrasp.core.errors import DataError

    path = Path(data) / "synth.json"
    try:
        synth = json.loads(path.read_text(encoding="utf-8"))
        name = synth["benchmark"]["name"]
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise DataError(path, "benchmark", "not a benchmark folder (synth --benchmark)") from error
    limit = synth.get("limit")
    return f"{name}/{split}" + ("" if limit is None else f"[:{limit}]")


def run(args: argparse.Namespace) -> int:
    from semgrasp.core.errors import SemgraspError
    from semgrasp.models.pretrained import set_records, zoo_entries, zoo_entry
    from semgrasp.pipelines.zoo_scoring import differences, jsonable, score_model

    key = record_key(args.data, args.split)
    names = None if args.models is None else [n for n in args.models.split(",") if n]
    entries = zoo_entries(args.zoo) if names is None else [zoo_entry(n, args.zoo) for n in names]
    if not entries:
        raise SemgraspError("no zoo models to score (semgrasp zoo list)")
    failed = 0
    for entry in entries:
        measured = jsonable(score_model(f"zoo:{entry.name}", args.data, args.split))
        shown = ", ".join(f"{k} {v}" for k, v in measured.items())
        if args.write:
            set_records(entry.name, {**entry.records, key: measured}, args.zoo)
            print(f"recorded {entry.name} [{key}]: {shown}")
            continue
        if key not in entry.records:
            failed += 1
            print(
                f"FAILED  {entry.name}: no record for {key} (records: "
                f"{', '.join(entry.records)}); measured: {shown}"
            )
            continue
        problems = differences(measured, entry.records[key])
        failed += bool(problems)
        status = "ok    " if not problems else "FAILED"
        print(f"{status}  {entry.name} [{key}]: {shown}" + "".join(f"\n  {p}" for p in problems))
    if not args.write:
        print(f"{len(entries) - failed} of {len(entries)} models match their records")
    return 1 if failed else 0
