"""`semgrasp stats`: per-class counts and image sizes as a table, a CSV and a bar chart."""

from __future__ import annotations

import argparse
from pathlib import Path

from semgrasp.commands.convert import add_dataset_arguments, parse_key_values


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.datasets.formats import readable_formats

    parser.add_argument("dataset", metavar="DATASET", help="a dataset folder (or COCO JSON)")
    parser.add_argument(
        "--format", choices=readable_formats(), help="the dataset's format (default: guessed)"
    )
    add_dataset_arguments(parser)
    parser.add_argument(
        "--out",
        metavar="DIR",
        help="also write stats.csv and stats.png into this folder",
    )
    parser.add_argument("--json", metavar="PATH", help="also write the numbers as a JSON record")


def run(args: argparse.Namespace) -> int:
    from rich.table import Table

    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.records import make_record, write_record
    from semgrasp.datasets.stats import dataset_stats, write_bar_chart, write_csv

    console = SafeConsole(soft_wrap=True)
    with console.status("counting…"):
        stats = dataset_stats(
            args.dataset,
            format_name=args.format,
            labels=args.labels,
            max_pixels=args.max_pixels,
            allow_outside_root=args.allow_outside_root,
            read_options=parse_key_values(args.read_option, "--read-option"),
            workers=args.workers,
        )
    table = Table(title=f"{stats.dataset} ({stats.format}): {stats.images} images")
    for column in ("id", "class", "images", "instances", "grasps", "pixels", "share"):
        table.add_column(column, justify="left" if column == "class" else "right")
    for row in stats.rows():
        table.add_row(
            str(row["class_id"]),
            row["class"],
            str(row["images"]),
            str(row["instances"]),
            str(row["grasps"]),
            f"{row['pixels']:,}",
            f"{100 * row['pixel_share']:.2f} %",
        )
    console.print(table)
    sizes = ", ".join(f"{w}x{h}: {n}" for (h, w), n in sorted(stats.image_sizes.items()))
    console.print(f"image sizes (WxH: images): {sizes or 'none'}")
    console.print(
        f"grasps of no instance: {stats.image_grasps}; negative grasps: {stats.negative_grasps}"
    )
    if stats.unreadable:
        console.print(f"[red]{len(stats.unreadable)} unreadable item(s)[/] (run semgrasp check)")
    if args.out:
        out = Path(args.out)
        csv_path = write_csv(stats, out / "stats.csv")
        png_path = write_bar_chart(stats, out / "stats.png")
        console.print(f"wrote {csv_path} and {png_path}", highlight=False)
    if args.json:
        write_record(args.json, make_record("stats", **stats.to_json()))
    return 0
