"""`semgrasp convert`: read a dataset in one format and write it in another."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from semgrasp.commands.arguments import add_backend_arguments, backend_of, seed_value, worker_count
from semgrasp.core.errors import SemgraspError

# Dedicated flags → (side, option name): passed to the reader ("read") or writer ("write")
# when that class declares the option; a flag the chosen formats do not take is an error.
FLAG_OPTIONS: dict[str, tuple[str, str]] = {
    "grasp_label": ("read", "grasp_labels"),
    "negative_grasp_label": ("read", "negative_grasp_labels"),
    "val_fraction": ("write", "val_fraction"),
    "seed": ("write", "seed"),
    "viz": ("write", "viz"),
    "segmentation": ("write", "segmentation"),
}


def add_dataset_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags every command that reads a dataset takes."""
    parser.add_argument(
        "--labels", metavar="FILE", help="labels file (__ignore__, _background_, classes)"
    )
    parser.add_argument(
        "--max-pixels",
        type=int,
        metavar="N",
        help="refuse images with more pixels than this (default 100 million)",
    )
    parser.add_argument(
        "--allow-outside-root",
        action="store_true",
        help="let paths in data files point outside the dataset folder",
    )
    parser.add_argument(
        "--read-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a format-specific reader option (repeatable)",
    )
    parser.add_argument(
        "--workers",
        type=worker_count,
        default="auto",
        metavar="N",
        help="worker processes, or auto (default: the usable cores, one per 8 items and per "
        "768 MiB of free memory at most)",
    )


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.datasets.formats import readable_formats, writable_formats

    parser.add_argument("--from", dest="from_format", required=True, choices=readable_formats())
    parser.add_argument("--to", dest="to_format", required=True, choices=writable_formats())
    parser.add_argument("source", metavar="SRC", help="the dataset to read")
    parser.add_argument("dest", metavar="DST", help="the output folder (empty or new)")
    add_dataset_arguments(parser)
    add_backend_arguments(parser)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--overwrite", action="store_true", help="replace DST's contents")
    mode.add_argument(
        "--resume", action="store_true", help="continue an interrupted conversion into DST"
    )
    parser.add_argument(
        "--strict",
        action="store_true",
        help="stop at the first bad item (exit 1) instead of skipping it",
    )
    parser.add_argument(
        "--grasp-label",
        action="append",
        metavar="LABEL",
        help="LabelMe: 4-point polygons with this label are grasps (repeatable)",
    )
    parser.add_argument(
        "--negative-grasp-label",
        action="append",
        metavar="LABEL",
        help="LabelMe: shapes with this label are negative grasps (repeatable)",
    )
    parser.add_argument("--val-fraction", type=float, help="VOC: share of images in val.txt")
    parser.add_argument("--seed", type=seed_value, help="VOC: seed of the train/val split")
    parser.add_argument(
        "--viz", action="store_true", default=None, help="VOC: also write overlay images"
    )
    parser.add_argument("--segmentation", choices=("rle", "polygon"), help="COCO: mask encoding")
    parser.add_argument(
        "--write-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a format-specific writer option (repeatable)",
    )
    parser.add_argument("--summary", metavar="PATH", help="also write the summary as a JSON record")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def parse_key_values(pairs: list[str], flag: str) -> dict[str, str]:
    options = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise SemgraspError(f"{flag} {pair!r}: expected KEY=VALUE")
        options[key.strip()] = value
    return options


def collect_options(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, Any]]:
    """Reader and writer options from the dedicated flags and --read/--write-option."""
    from semgrasp.datasets.formats import reader_class, writer_class

    read = parse_key_values(args.read_option, "--read-option")
    write = parse_key_values(args.write_option, "--write-option")
    declared = {
        "read": {o.name for o in reader_class(args.from_format).OPTIONS},
        "write": {o.name for o in writer_class(args.to_format).OPTIONS},
    }
    for flag, (side, name) in FLAG_OPTIONS.items():
        value = getattr(args, flag)
        if value is None:
            continue
        if name not in declared[side]:
            fmt = args.from_format if side == "read" else args.to_format
            raise SemgraspError(
                f"--{flag.replace('_', '-')} does not apply to "
                f"--{'from' if side == 'read' else 'to'} {fmt}"
            )
        (read if side == "read" else write)[name] = value
    return read, write


def print_summary(console: Any, summary: Any, *, examples: int = 3) -> None:
    """The end-of-run summary: converted, skipped with reasons, warnings counted by kind with
    the first `examples` of each (every one is in ``--summary``), what was written."""
    done = summary.converted + summary.resumed
    resumed = f" ({summary.resumed} from the interrupted run)" if summary.resumed else ""
    console.print(
        f"converted {done} of {summary.total} item(s){resumed} into {summary.dest} "
        f"in {summary.seconds:.1f} s with {summary.workers} worker(s)"
    )
    if summary.lost:
        console.print(
            f"[yellow]--to {summary.to_format} cannot hold[/]: {', '.join(summary.lost)} "
            "(the source has them; they were dropped)"
        )
    if summary.skipped:
        console.print(f"[red]skipped {len(summary.skipped)}[/]:")
        for skipped in summary.skipped:
            console.print(f"  {skipped.reason}", markup=False, highlight=False)
    if summary.warnings:
        kinds = ", ".join(f"{n} {code}" for code, n in sorted(summary.warning_counts.items()))
        console.print(f"[yellow]{len(summary.warnings)} warning(s)[/] ({kinds}):")
        shown = _first_of_each_kind(summary.warnings, examples)
        for warning in shown:
            console.print(f"  {warning}", markup=False, highlight=False)
        if len(summary.warnings) > len(shown):
            more = len(summary.warnings) - len(shown)
            console.print(f"  … and {more} more like them (--summary FILE lists every one)")
    if summary.stopped:
        console.print(
            "[red]stopped (--strict)[/]: fix the item above and rerun with --resume; the "
            "aggregate files were not written"
        )
    for path in summary.files:
        console.print(f"wrote {path}", highlight=False)


def _first_of_each_kind(warnings: list[str], count: int) -> list[str]:
    """The first `count` warnings of each reason (the text after the file and field)."""
    seen: dict[str, int] = {}
    shown = []
    for warning in warnings:
        reason = warning.rsplit(": ", 1)[-1]
        kind = "".join("#" if c.isdigit() else c for c in reason)  # "3 point(s)" ~ "5 point(s)"
        seen[kind] = seen.get(kind, 0) + 1
        if seen[kind] <= count:
            shown.append(warning)
    return shown


def _class_id_notice(console: Any, args: argparse.Namespace, summary: Any) -> None:
    """LabelMe has no class ids: they come from ``--labels``, else the folder's labels.txt,
    else the labels found, sorted."""
    if args.from_format != "labelme" or args.labels or args.to_format not in ("voc", "coco"):
        return
    if summary.labels_file:
        console.print(f"classes: {summary.labels_file} (the folder's labels file)", highlight=False)
        return
    names = ", ".join(f"{i} {name}" for i, name in enumerate(summary.class_names[1:], 1))
    console.print(
        f"[yellow]note[/]: no --labels file and no labels.txt in the folder, so class ids "
        f"follow the labels in alphabetical order ({names or 'none found'}); pass --labels "
        "FILE (__ignore__, _background_, then one class a line) to fix the ids, as labelme's "
        "own converter requires",
        highlight=False,
    )


def run(args: argparse.Namespace) -> int:
    return run_conversion(args)


def run_conversion(args: argparse.Namespace, **engine_options: Any) -> int:
    """Run the conversion the parsed `args` describe; `engine_options` go to `convert()`
    (``semgrasp augment`` passes its reader wrapper this way)."""
    from semgrasp.commands.arguments import progress_bar
    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.records import make_record, write_record
    from semgrasp.datasets.convert import convert

    read_options, write_options = collect_options(args)
    with progress_bar(f"{args.from_format} → {args.to_format}", quiet=args.quiet) as progress:
        summary = convert(
            Path(args.source),
            Path(args.dest),
            from_format=args.from_format,
            to_format=args.to_format,
            labels=args.labels,
            workers=args.workers,
            backend=backend_of(args),
            strict=args.strict,
            overwrite=args.overwrite,
            resume=args.resume,
            read_options=read_options,
            write_options=write_options,
            max_pixels=args.max_pixels,
            allow_outside_root=args.allow_outside_root,
            progress=progress,
            **engine_options,
        )
    console = SafeConsole(soft_wrap=True)
    print_summary(console, summary)
    _class_id_notice(console, args, summary)
    if args.summary:
        write_record(args.summary, make_record("convert", **summary.to_json()))
    nothing = summary.total > 0 and summary.converted + summary.resumed == 0
    return 1 if (summary.skipped and (args.strict or nothing)) else 0
