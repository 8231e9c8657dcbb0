"""`semgrasp augment`: the originals and K augmented copies of every sample of a dataset."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands import convert
    from semgrasp.datasets.augment import RECIPES

    convert.configure(parser)
    parser.add_argument(
        "--copies", type=int, required=True, metavar="K", help="augmented copies per sample"
    )
    parser.add_argument(
        "--recipe",
        action="append",
        choices=sorted(RECIPES),
        default=None,
        help="augmentation recipe, repeatable, applied in order "
        "(default: paper); see docs/augmentation.md",
    )
    parser.add_argument(
        "--augment-seed",
        type=int,
        default=0,
        help="seed of the augmentation (--seed is the VOC split's)",
    )
    parser.add_argument(
        "--no-original",
        action="store_true",
        help="write only the augmented copies, not the originals",
    )


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.convert import run_conversion
    from semgrasp.datasets.augment import AugmentedReader, get_recipes

    names = args.recipe or ["paper"]
    recipes = get_recipes(names)

    def wrap(reader):
        return AugmentedReader(
            reader,
            recipes,
            copies=args.copies,
            seed=args.augment_seed,
            keep_original=not args.no_original,
        )

    return run_conversion(
        args,
        wrap_reader=wrap,
        job_extra={
            "augment": {
                "recipes": names,
                "copies": args.copies,
                "seed": args.augment_seed,
                "keep_original": not args.no_original,
            }
        },
    )
