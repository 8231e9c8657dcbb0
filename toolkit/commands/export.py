"""semgrasp export: write a model as ONNX (from a checkpoint, or a registered model's builder)."""

from __future__ import annotations

import argparse
from pathlib import Path

TOLERANCE = 1e-4


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--format", default="onnx", choices=["onnx"], help="export format")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--checkpoint", help="a checkpoint written by train seg")
    source.add_argument("--model", help="a registered model name (random weights)")
    parser.add_argument("--num-classes", type=int, default=21, help="with --model")
    parser.add_argument("--out", required=True, help="output .onnx file")
    parser.add_argument(
        "--size", default=None, help="traced input size WxH or one number (default: training size)"
    )
    parser.add_argument("--opset", type=int, default=18)
    parser.add_argument(
        "--no-check",
        action="store_true",
        help=f"skip running onnxruntime against PyTorch (max |difference| ≤ {TOLERANCE})",
    )


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import torch

    from semgrasp.commands.arguments import parse_size
    from semgrasp.core.errors import SemgraspError
    from semgrasp.models import build_model
    from semgrasp.models.checkpoint import model_from_checkpoint
    from semgrasp.models.export import OnnxModel, export_onnx

    if args.checkpoint:
        model, checkpoint = model_from_checkpoint(
            args.checkpoint, task="segmentation", option="--checkpoint"
        )
        default = checkpoint.get("input_size") or 512
    else:
        model = build_model(args.model, num_classes=args.num_classes).eval()
        default = 512
    size = parse_size(args.size or str(default))
    out = export_onnx(model, Path(args.out), size=size, opset=args.opset)
    print(f"wrote {out} (input 'image' N×3×H×W, output 'logits'; traced at {size[1]}x{size[0]})")
    if args.no_check:
        return 0
    example = torch.randn(1, 3, *size, generator=torch.Generator().manual_seed(0))
    with torch.inference_mode():
        expected = model(example).numpy()
    difference = float(np.abs(OnnxModel(out)(example.numpy()) - expected).max())
    print(f"onnxruntime vs PyTorch: max |difference| {difference:.2e} (tolerance {TOLERANCE})")
    if difference > TOLERANCE:
        raise SemgraspError(f"{out}: ONNX output differs from PyTorch by {difference:.2e}")
    return 0
