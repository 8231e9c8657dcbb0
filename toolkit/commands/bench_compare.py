"""semgrasp bench compare: time two models alternately in one run; report the FPS ratio A / B."""

from __future__ import annotations

import argparse

from semgrasp.commands.bench_model import add_common


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model_a", metavar="A", help="registered model name (numerator)")
    parser.add_argument("model_b", metavar="B", help="registered model name (denominator)")
    parser.add_argument("--runtime", default="eager", choices=["eager", "onnx"])
    add_common(parser)
    parser.add_argument(
        "--option-a", action="append", default=[], metavar="KEY=VALUE", help="options for A only"
    )
    parser.add_argument(
        "--option-b", action="append", default=[], metavar="KEY=VALUE", help="options for B only"
    )


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.bench_model import execute, parse_options
    from semgrasp.eval.speed import ModelSpec

    shared = parse_options(args.option)
    specs = [
        ModelSpec(args.model_a, {**shared, **parse_options(args.option_a)}, args.runtime),
        ModelSpec(args.model_b, {**shared, **parse_options(args.option_b)}, args.runtime),
    ]
    execute("bench.compare", specs, args)
    return 0
