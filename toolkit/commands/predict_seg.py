"""semgrasp predict seg: label maps (palette PNG) and overlays for images, from a checkpoint."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument(
        "images", nargs="+", metavar="IMAGE", help="image files, or folders of .jpg / .png images"
    )
    parser.add_argument("--checkpoint", required=True, help="a checkpoint written by train seg")
    parser.add_argument(
        "--onnx", help="run this exported model with onnxruntime (classes from --checkpoint)"
    )
    parser.add_argument("--out", default="predictions", help="output folder")
    parser.add_argument(
        "--size", help="inference size: N or NxN pixels (default: the training size)"
    )
    add_device_argument(parser)
    parser.add_argument("--max-pixels", type=int, help="refuse images larger than this")


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.arguments import parse_size
    from semgrasp.core.errors import DataError
    from semgrasp.core.image_io import read_image, write_image
    from semgrasp.datasets.voc import overlay, write_palette_png
    from semgrasp.models.checkpoint import load_checkpoint, model_from_checkpoint
    from semgrasp.models.segmenter import Segmenter
    from semgrasp.training.distributed import pick_device

    chosen = parse_size(args.size, square=True)[0] if args.size is not None else None
    if args.onnx:
        from semgrasp.models.export import OnnxModel

        checkpoint = load_checkpoint(args.checkpoint)
        size = int(chosen or checkpoint.get("input_size") or 512)
        exported = OnnxModel(args.onnx)
        outputs = exported.output_channels
        if outputs is not None and outputs != len(checkpoint.get("classes") or []):
            raise DataError(
                args.onnx,
                None,
                f"predicts {outputs} classes, but --checkpoint {args.checkpoint} (whose class "
                f"names label them) lists {len(checkpoint.get('classes') or [])}: export the "
                "ONNX file from that checkpoint",
            )
        segmenter = Segmenter(exported, size)
    else:
        model, checkpoint = model_from_checkpoint(
            args.checkpoint, task="segmentation", option="--checkpoint"
        )
        size = int(chosen or checkpoint.get("input_size") or 512)
        segmenter = Segmenter.from_model(model, size, pick_device(args.device))
    out = Path(args.out)
    failed = 0
    paths = _image_paths(args.images)
    for path in paths:
        try:
            image = read_image(path, max_pixels=args.max_pixels)
        except DataError as error:
            print(f"skipped: {error}", file=sys.stderr)
            failed += 1
            continue
        label = segmenter(image)
        write_palette_png(out / f"{path.stem}.png", label)
        write_image(out / f"{path.stem}_overlay.png", overlay(image, label))
        present = [checkpoint["classes"][i] for i in sorted(set(label.flatten().tolist()))]
        print(f"{path}: {', '.join(present)} → {out / (path.stem + '.png')}")
    print(f"{len(paths) - failed} predicted, {failed} skipped; classes: {checkpoint['classes']}")
    return 1 if failed else 0


def _image_paths(names: list[str]) -> list[Path]:
    """The images named, a folder standing for its .jpg / .png files (sorted)."""
    from semgrasp.commands.arguments import folder_images

    paths: list[Path] = []
    for name in names:
        path = Path(name)
        paths += folder_images(path) if path.is_dir() else [path]
    return paths
