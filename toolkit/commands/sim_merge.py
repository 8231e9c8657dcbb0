"""`semgrasp sim merge`: one record from the records of a trial run's shards."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "records", nargs="+", help="the shards' JSON records (sim grasp or viewpoint)"
    )
    parser.add_argument("--out", required=True, metavar="PATH", help="the merged record")


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.errors import DataError, SemgraspError
    from semgrasp.core.records import make_record, read_record, write_record
    from semgrasp.sim import grasp_trials, viewpoint_trials
    from semgrasp.sim.trial_runner import merge_records

    records = []
    for path in args.records:
        record = read_record(path)
        if "trials" not in record:
            raise DataError(path, "trials", "missing: not a sim trial record")
        _check_shard(path, record)
        records.append(record)
    kinds = {"sim.grasp": grasp_trials.summarise, "sim.viewpoint": viewpoint_trials.summarise}
    kind = records[0].get("kind")
    if kind not in kinds:
        raise SemgraspError(f"{args.records[0]}: kind {kind!r} is not a sim trial record")
    merged = merge_records(records, kinds[kind])
    merged.pop("kind", None)
    write_record(args.out, make_record(kind, **merged))
    SafeConsole().print(
        f"merged {len(records)} records: {merged['successes']}/{merged['trials_scored']} "
        f"successes; wrote {args.out}",
        highlight=False,
    )
    return 0


def _check_shard(path: str, record: dict) -> None:
    """A shard's record holds trials of its shard only: a list of trials with whole-number
    indices k ≡ i (mod n), below the run's trial count. DataError naming the field."""
    from semgrasp.core.errors import DataError, SemgraspError
    from semgrasp.sim.trial_runner import parse_shard

    try:
        index, count = parse_shard(str(record.get("shard") or "0/1"))
    except SemgraspError:
        shard = record.get("shard")
        raise DataError(path, "shard", f"{shard!r} is not i/n with 0 <= i < n") from None
    trials, requested = record["trials"], record.get("trials_requested")
    if not isinstance(trials, list):
        raise DataError(path, "trials", "not a list of trials")
    for position, trial in enumerate(trials):
        number = trial.get("index") if isinstance(trial, dict) else None
        if not isinstance(number, int) or isinstance(number, bool) or number < 0:
            raise DataError(path, f"trials[{position}].index", "missing or not a whole number")
        if number % count != index or (isinstance(requested, int) and number >= requested):
            raise DataError(
                path,
                f"trials[{position}].index",
                f"trial {number} is not one of shard {index}/{count} of {requested} trials",
            )
