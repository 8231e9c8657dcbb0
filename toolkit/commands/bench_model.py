"""semgrasp bench model: FPS, parameters and FLOPs of a registered model (JSON record)."""

from __future__ import annotations

import argparse
from typing import Any


def add_common(parser: argparse.ArgumentParser) -> None:
    """The options `bench model` and `bench compare` share."""
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument("--size", default="512", help="input size: N or WxH pixels (default 512)")
    parser.add_argument("--batch", type=int, default=1)
    add_device_argument(parser)
    parser.add_argument("--threads", type=int, help="CPU threads (torch and onnxruntime)")
    parser.add_argument("--dtype", default="float32", choices=["float32", "float16", "bfloat16"])
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--iterations", type=int, default=30)
    parser.add_argument(
        "--amp",
        choices=["bf16", "fp16"],
        help="autocast the eager models to bfloat16 or float16 (mixed precision; for GPUs)",
    )
    parser.add_argument(
        "--channels-last", action="store_true", help="channels-last memory format (for GPUs)"
    )
    parser.add_argument(
        "--compile",
        action="store_true",
        help="torch.compile the eager models (compiled during the warm-up; needs a C++ "
        "compiler on the CPU)",
    )
    parser.add_argument("--num-classes", type=int, default=21)
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="builder option for every model, e.g. output_stride=8 (repeatable)",
    )
    parser.add_argument("--out", help="JSON record path (default: runs/bench/<kind>-<time>.json)")


def configure(parser: argparse.ArgumentParser) -> None:

    parser.add_argument("model", help="registered model name")
    parser.add_argument(
        "--runtime",
        default="eager",
        choices=["eager", "onnx", "both"],
        help="PyTorch eager, ONNX Runtime, or both alternated (ratio = ONNX / eager)",
    )
    add_common(parser)


def parse_options(texts: list[str]) -> dict[str, Any]:
    from semgrasp.core.config import parse_override

    options: dict[str, Any] = {}
    for text in texts:
        keys, value = parse_override(text)
        options[".".join(keys)] = value
    return options


def execute(kind: str, specs: list, args: argparse.Namespace) -> dict[str, Any]:
    """Run the benchmark, write the record, print a summary; returns the record."""
    import datetime as dt
    from pathlib import Path

    from semgrasp.commands.arguments import parse_size
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import make_record, write_record
    from semgrasp.eval.speed import Speedups, benchmark, fps_target
    from semgrasp.models.registry import list_models
    from semgrasp.training.distributed import pick_device

    args.device = str(pick_device(args.device))  # auto: a GPU when there is one
    unknown = [spec.name for spec in specs if spec.name not in list_models()]
    if unknown:
        raise SemgraspError(
            f"unknown model {unknown[0]!r} (registered: {', '.join(list_models())})"
        )
    if args.device != "cpu" and any(spec.runtime == "onnx" for spec in specs):
        raise SemgraspError("the ONNX runtime path runs on the CPU; use --device cpu")
    fields = benchmark(
        specs,
        num_classes=args.num_classes,
        size=parse_size(args.size),
        batch=args.batch,
        device=args.device,
        threads=args.threads,
        warmup=args.warmup,
        iterations=args.iterations,
        dtype=args.dtype,
        speedups=Speedups(
            amp={"bf16": "bfloat16", "fp16": "float16"}.get(args.amp or ""),
            channels_last=args.channels_last,
            compile=args.compile,
        ),
    )
    fields["target"] = fps_target(fields, args.device)
    record = make_record(kind, **fields)
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%d-%H%M%S")
    out = Path(args.out or f"runs/bench/{kind.replace('.', '-')}-{stamp}.json")
    write_record(out, record)
    for fact in fields["models"]:
        net, e2e = fact["timing"]["network"], fact["timing"]["end_to_end"]
        print(
            f"{fact['label']}: {fact['params'] / 1e6:.2f} M params, "
            f"{fact['flops'] / 1e9:.1f} GFLOPs; "
            f"network {net['fps']:.2f} FPS (median {net['median_s'] * 1e3:.1f} ms, "
            f"p90 {net['p90_s'] * 1e3:.1f} ms); end to end {e2e['fps']:.2f} FPS"
        )
    if "ratio" in fields:
        ratio = fields["ratio"]
        print(
            f"ratio ({fields['ratio_of']}): network {ratio['network']:.2f}×, "
            f"end to end {ratio['end_to_end']:.2f}×"
        )
    env = fields["environment"]
    print(
        f"device {env['device']} ({env['device_name']}), {env['threads']} threads, {env['dtype']}"
    )
    print(f"record: {out}")
    return record


def run(args: argparse.Namespace) -> int:
    from semgrasp.eval.speed import ModelSpec

    options = parse_options(args.option)
    runtimes = ["onnx", "eager"] if args.runtime == "both" else [args.runtime]
    execute("bench.model", [ModelSpec(args.model, options, r) for r in runtimes], args)
    return 0
