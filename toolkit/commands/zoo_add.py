"""`semgrasp zoo add`: pack a training checkpoint into a zoo (how the shipped zoo is made)."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", metavar="CHECKPOINT", help="a training checkpoint (.pt)")
    parser.add_argument("--name", required=True, help="the zoo name (zoo:NAME)")
    parser.add_argument("--zoo", default=None, metavar="DIR", help="another zoo folder")
    parser.add_argument(
        "--command", default="", dest="train_command", help="the command that trained it"
    )
    parser.add_argument(
        "--data", default=None, help="the data it was trained on: a benchmark folder"
    )
    parser.add_argument(
        "--float32", action="store_true", help="keep float32 weights (default: float16)"
    )
    parser.add_argument("--notes", default="", help="a note for readers of the manifest")


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from semgrasp.models.pretrained import add_to_zoo

    data = {}
    if args.data:
        definition = Path(args.data) / "benchmark.json"
        if definition.is_file():
            bench = json.loads(definition.read_text(encoding="utf-8"))
            data = {"benchmark": bench["name"], "version": bench["version"]}
        else:
            data = {"folder": str(args.data)}
    entry = add_to_zoo(
        args.checkpoint,
        args.name,
        zoo=args.zoo,
        command=args.train_command,
        data=data,
        half=not args.float32,
        notes=args.notes,
    )
    print(f"zoo:{entry.name} ← {args.checkpoint}: {entry.bytes} bytes, sha256 {entry.sha256}")
    return 0
