"""`semgrasp bench rectangle-metric`: exact shapely IoU vs a rasterising IoU, and the metric."""

from __future__ import annotations

import argparse

from semgrasp.commands.arguments import seed_value


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--images", type=int, default=10_000, help="synthetic images (10000)")
    parser.add_argument("--predictions", type=int, default=5, help="predictions per image (5)")
    parser.add_argument("--ground-truths", type=int, default=8, help="ground truths per image (8)")
    parser.add_argument(
        "--raster-images",
        type=int,
        default=100,
        help="images timed with the (slow) rasterising IoU (100)",
    )
    parser.add_argument("--repeats", type=int, default=3, help="timed runs; the median is kept")
    parser.add_argument("--seed", type=seed_value, default=0)
    parser.add_argument(
        "--out",
        default="runs/bench/rectangle-metric.json",
        metavar="PATH",
        help="JSON record to write (default runs/bench/rectangle-metric.json)",
    )


def run(args: argparse.Namespace) -> int:
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import make_record, write_record
    from semgrasp.eval.rectangle_bench import run_benchmark

    if min(args.images, args.predictions, args.ground_truths, args.raster_images) < 1:
        raise SemgraspError("--images, --predictions, --ground-truths, --raster-images must be ≥ 1")
    fields = run_benchmark(
        images=args.images,
        raster_images=args.raster_images,
        n_pred=args.predictions,
        n_gt=args.ground_truths,
        seed=args.seed,
        repeats=max(args.repeats, 1),
    )
    path = write_record(args.out, make_record("bench.rectangle_metric", **fields))
    exact, raster = fields["exact_iou"], fields["raster_iou"]
    batched = fields["exact_iou_batched"]
    print(f"exact IoU       {exact['pairs_per_s']:12,.0f} pairs/s (one N x M matrix per image)")
    print(f"exact, batched  {batched['pairs_per_s']:12,.0f} pairs/s (all images in one call)")
    print(f"rasterising IoU {raster['pairs_per_s']:12,.0f} pairs/s")
    print(
        f"speed-up        {fields['speedup_per_pair']:12,.1f}x per pair "
        f"({fields['speedup_per_pair_batched']:,.1f}x batched)"
    )
    print(f"whole metric    {fields['metric']['images_per_s']:12,.0f} images/s")
    print(f"analytic cases  max |error| {fields['analytic']['max_abs_error']:.2e}")
    print(f"record: {path}")
    return 0
