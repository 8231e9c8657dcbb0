"""`semgrasp bench convert`: conversion throughput with 1 and 2 workers against the baseline."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--fixtures",
        default=str(Path(__file__).resolve().parents[2].parent / "shared" / "fixtures"),
        help="the shared fixtures folder holding labelme/ (default: ../shared/fixtures)",
    )
    parser.add_argument("--images", type=int, default=240, help="dataset size (default 240)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each (median counts)")
    parser.add_argument(
        "--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)"
    )
    labelme = parser.add_mutually_exclusive_group()
    labelme.add_argument(
        "--labelme-converter",
        metavar="CMD",
        help="run labelme's own converter in the same alternation, as CMD SRC DST --labels FILE "
        '--noobject --noviz (e.g. "python labelme/examples/semantic_segmentation/'
        "labelme2voc.py\" from labelme's sources; an outside process, never imported): the "
        "record gets the ratio",
    )
    labelme.add_argument(
        "--labelme-seconds",
        type=float,
        metavar="S",
        help="or the seconds labelme's labelme2voc.py (--noobject --noviz) took on the same "
        "dataset, measured elsewhere (make it with --images N)",
    )
    parser.add_argument(
        "--out",
        default="runs/bench/convert.json",
        metavar="PATH",
        help="the JSON record (default runs/bench/convert.json)",
    )


def run(args: argparse.Namespace) -> int:
    import shlex

    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import make_record, write_record
    from semgrasp.datasets.convert_benchmark import run_benchmark

    fixtures = Path(args.fixtures)
    if not (fixtures / "labelme").is_dir():
        raise SemgraspError(f"{fixtures} holds no labelme/ examples; pass --fixtures")
    command = shlex.split(args.labelme_converter) if args.labelme_converter else None
    if args.labelme_converter is not None and not command:
        raise SemgraspError("--labelme-converter is empty; give the command that runs it")
    console = SafeConsole(soft_wrap=True)
    with console.status(f"converting {args.images} images {args.repeats} times…"):
        results = run_benchmark(
            fixtures,
            images=args.images,
            repeats=args.repeats,
            workers=tuple(args.workers),
            labelme_s=args.labelme_seconds,
            labelme_command=command,
        )
    for key, rate in results["images_per_second"].items():
        console.print(
            f"{key:>10}: {rate:7.1f} images/s (best {results['best_seconds'][key]:.2f} s, "
            f"median {results['median_seconds'][key]:.2f} s)"
        )
    console.print(
        f"conversion / baseline = {results['cost_vs_baseline']:.2f} "
        f"(median {results['cost_vs_baseline_median']:.2f}; target ≤ "
        f"{results['target_cost_vs_baseline']})"
    )
    for key, value in results.get("speedup", {}).items():
        console.print(
            f"speed-up {key} = {value:.2f}× (median {results['speedup_median'][key]:.2f}×; "
            f"target ≥ {results['target_speedup']})"
        )
    default = results["best_seconds"]["default_process"]
    line = f"default options, whole process: {default:.2f} s"
    if results["vs_labelme"] is not None:
        line += (
            f"; labelme {results['labelme_s']:.2f} s = {results['vs_labelme']:.2f}× "
            f"(target ≥ {results['target_vs_labelme']:g})"
        )
    console.print(line)
    load = results["load_average_before"]
    if load and load[0] > 0.5:
        console.print(
            f"[yellow]note[/]: load average {load[0]:.2f} before the run; other processes "
            "were competing for the CPUs"
        )
    path = write_record(args.out, make_record("bench.convert", **results))
    console.print(f"record written to {path}")
    return 0
