"""semgrasp eval seg: score a segmentation checkpoint on a VOC split (MIoU, MPA, aAcc)."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument("--checkpoint", required=True, help="a checkpoint written by train seg")
    parser.add_argument("--data", required=True, help="VOC segmentation folder")
    parser.add_argument("--split", default="val", help="ImageSets/Segmentation/<split>.txt")
    parser.add_argument(
        "--size", help="inference size: N or NxN pixels (default: the training size)"
    )
    add_device_argument(parser)
    parser.add_argument("--out", help="JSON record (default: <run>/eval-<split>.json)")
    parser.add_argument("--plot", help="confusion-matrix PNG (default: beside the record)")
    parser.add_argument(
        "--save-predictions",
        metavar="DIR",
        help="also write every prediction of the split here: <stem>.png (VOC palette) and "
        "<stem>_overlay.png (like mmsegmentation's --show-dir)",
    )
    parser.add_argument("--max-pixels", type=int, help="refuse images larger than this")


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.arguments import parse_size
    from semgrasp.core.errors import DataError
    from semgrasp.core.image_io import write_image
    from semgrasp.core.records import device_facts, make_record, write_record
    from semgrasp.datasets.segmentation_dataset import VOCSource
    from semgrasp.datasets.voc import overlay, write_palette_png
    from semgrasp.eval.segmentation_plot import plot_confusion
    from semgrasp.models.checkpoint import model_from_checkpoint, record_dir
    from semgrasp.models.segmenter import Segmenter
    from semgrasp.training.distributed import pick_device
    from semgrasp.training.segmentation_task import score_segmenter

    checkpoint_path = Path(args.checkpoint)
    chosen = parse_size(args.size, square=True)[0] if args.size is not None else None
    model, checkpoint = model_from_checkpoint(checkpoint_path)
    if checkpoint.get("task") != "segmentation":
        raise DataError(
            checkpoint_path,
            "task",
            f"a {checkpoint.get('task') or 'non-segmentation'} checkpoint, not a segmentation "
            "one (semgrasp train seg)",
        )
    classes = list(checkpoint["classes"])
    source = VOCSource(args.data, args.split, max_pixels=args.max_pixels)
    size = int(chosen or checkpoint.get("input_size") or 512)
    device = pick_device(args.device)
    segmenter = Segmenter.from_model(model, size, device)
    saver = None
    if args.save_predictions:
        folder = Path(args.save_predictions)

        def saver(index: int, image, predicted) -> None:
            stem = source.items[index]
            write_palette_png(folder / f"{stem}.png", predicted)
            write_image(folder / f"{stem}_overlay.png", overlay(image, predicted))

    metric = score_segmenter(
        segmenter,
        source,
        classes,
        max_pixels=args.max_pixels,
        on_prediction=saver,
        model_from=f"the checkpoint {checkpoint_path}",
        data_from=f"the data {args.data}",
    )
    summary = metric.summary()
    out = Path(args.out) if args.out else record_dir(checkpoint_path) / f"eval-{args.split}.json"
    plot = Path(args.plot) if args.plot else out.with_suffix(".png")
    plot_confusion(metric.compute()["confusion"], classes, plot)
    record = make_record(
        "eval.seg",
        device=device_facts(device),
        checkpoint=str(checkpoint_path),
        model=checkpoint["builder"],
        model_options=checkpoint.get("model_options", {}),
        data=str(args.data),
        split=args.split,
        images=len(source),
        size=size,
        protocol="longer side scaled to size, padded; logits resized back; scored at label size",
        plot=str(plot),
        **summary,
    )
    write_record(out, record)
    _print_classes(summary["per_class"])
    print(
        f"{args.split}: {len(source)} images  MIoU {summary['miou']:.4f}  "
        f"MPA {summary['mpa']:.4f}  aAcc {summary['aacc']:.4f}"
    )
    if summary["excluded_names"]:
        print(
            f"excluded (absent from truth and prediction): {', '.join(summary['excluded_names'])}"
        )
    print(f"record: {out}\nplot: {plot}")
    return 0


def _print_classes(per_class: list[dict]) -> None:
    """The per-class IoU and accuracy (%), as mmsegmentation prints them; ``-`` for a class
    absent from both truth and prediction (excluded, not 0)."""
    from rich.table import Table

    from semgrasp.commands.console import SafeConsole

    table = Table("class", "IoU %", "Acc %")
    for row in per_class:
        cells = ["-" if row[key] is None else f"{100 * row[key]:.2f}" for key in ("iou", "acc")]
        table.add_row(str(row["name"]), *cells)
    SafeConsole(soft_wrap=True).print(table)
