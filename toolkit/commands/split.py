"""`semgrasp split`: write image-wise, object-wise or k-fold split files."""

from __future__ import annotations

import argparse

from semgrasp.commands.arguments import seed_value


def configure(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Split a dataset into train / validation sets and write the split as a JSON file "
        "(and optionally train.txt / val.txt lists). Deterministic for a given seed."
    )
    parser.add_argument("dataset", nargs="?", help="dataset folder (with --format)")
    parser.add_argument("--format", dest="source_format", metavar="FORMAT", help="dataset format")
    parser.add_argument("--stems", metavar="FILE", help="split these stems (one a line) instead")
    parser.add_argument("--kind", choices=("image", "object", "kfold"), default="image")
    parser.add_argument("--folds", type=int, default=5, help="k for --kind kfold (5)")
    parser.add_argument("--val-fraction", type=float, default=0.1, help="(0.1)")
    parser.add_argument("--seed", type=seed_value, default=0)
    parser.add_argument(
        "--object-ids",
        metavar="FILE",
        help="object ids: Cornell z.txt or JSON {stem: id or [ids]}",
    )
    parser.add_argument(
        "--object-rule",
        metavar="RULE",
        help="object ids from file names: 'jacquard' or a regex whose group 1 is the object",
    )
    parser.add_argument(
        "--object-wise",
        action="store_true",
        help="with --kind kfold: keep each object in one fold",
    )
    parser.add_argument(
        "--legacy-sequential",
        action="store_true",
        help="the reference code's split: last files in sorted order (NOT object-disjoint)",
    )
    parser.add_argument("--out", default="split.json", metavar="PATH", help="(split.json)")
    parser.add_argument("--lists", metavar="DIR", help="also write train.txt / val.txt here")
    parser.add_argument("--allow-outside-root", action="store_true")


def _stems(args: argparse.Namespace, reader) -> list[str]:
    import sys
    from pathlib import Path

    from semgrasp.core.errors import DataError
    from semgrasp.core.paths import check_name

    if args.stems:
        try:
            lines = Path(args.stems).read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as error:
            raise DataError(args.stems, None, f"cannot read ({error})") from None
        return [line.strip() for line in lines if line.strip()]
    stems = []
    for item in reader.items():
        try:
            stems.append(check_name(reader.stem(item), file=item, field="stem"))
        except DataError as error:
            print(f"warning: {error}; left out of the split", file=sys.stderr)
    return stems


def run(args: argparse.Namespace) -> int:
    import sys
    import warnings

    from semgrasp.core.errors import SemgraspError
    from semgrasp.datasets import splits
    from semgrasp.datasets.formats import reader_class

    if bool(args.stems) == bool(args.dataset):
        raise SemgraspError("give a dataset folder (with --format FORMAT) or --stems FILE")
    reader = None
    if args.dataset:
        if not args.source_format:
            raise SemgraspError("--format FORMAT is needed with a dataset folder")
        reader = reader_class(args.source_format)(
            args.dataset, allow_outside_root=args.allow_outside_root
        )
    stems = _stems(args, reader)
    wants_ids = args.kind == "object" or (args.kind == "kfold" and args.object_wise)
    object_ids = None
    source = None
    if args.object_ids:
        object_ids, source = splits.read_object_ids(args.object_ids), args.object_ids
    elif args.object_rule:
        object_ids = splits.object_ids_from_names(stems, args.object_rule)
        source = f"rule {args.object_rule}"
    elif wants_ids and not args.legacy_sequential and reader is not None:
        object_ids, source = splits.object_ids_from_samples(reader), "dataset"
    if not wants_ids:
        object_ids, source = None, None
    kind = args.kind
    scenes = {}
    if (
        not wants_ids
        and not args.legacy_sequential
        and getattr(reader, "format_name", "") == "coco"
    ):
        scenes = splits.scene_ids_from_coco(reader.json_file)
    if scenes:  # views of one scene are not independent images: keep each scene on one side
        object_ids, source = scenes, "scene"
        kind = "object" if kind == "image" else kind
        print(f"the views of each of {len(set(scenes.values()))} scenes stay together")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        folds, how = splits.make_split(
            stems,
            kind,
            val_fraction=args.val_fraction,
            folds=args.folds,
            seed=args.seed,
            object_ids=object_ids,
            legacy_sequential=args.legacy_sequential,
        )
    for warning in caught:
        print(f"warning: {warning.message}", file=sys.stderr)
    how.update(dataset=args.dataset or args.stems, format=args.source_format, object_ids=source)
    if scenes:
        how.update(split_kind=args.kind, grouped_by="scene")
    path = splits.write_split(args.out, folds, **how)
    if args.lists:
        splits.write_split_lists(args.lists, folds)
    for index, (train, val) in enumerate(folds):
        label = f"fold {index}: " if len(folds) > 1 else ""
        print(f"{label}{len(train)} train, {len(val)} val")
    print(f"split: {path}")
    return 0
