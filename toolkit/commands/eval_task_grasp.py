"""semgrasp eval task-grasp: target-object grasp accuracy in clutter, method against method."""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import (
        add_backend_arguments,
        add_device_argument,
        worker_count,
    )

    parser.add_argument("--data", required=True, help="clutter folder (semgrasp synth)")
    parser.add_argument("--split", default="val", help="ImageSets/Segmentation/<split>.txt")
    parser.add_argument(
        "--grasp", help="GR-ConvNet checkpoint (mask_mode none; default zoo:grconvnet)"
    )
    parser.add_argument(
        "--seg",
        help="segmentation checkpoint (rows with a predicted mask; default "
        "zoo:improved-deeplabv3plus). With no model option, every row comes from the zoo "
        "(`none` drops one); with any, only the models given are used",
    )
    parser.add_argument(
        "--blank-grasp",
        help="checkpoint trained with --mask-mode blank: an extra 'blank-trained' row (the "
        "'blank' rows feed the --grasp network, as the paper feeds a plain GR-ConvNet); "
        "default zoo:grconvnet-blank",
    )
    parser.add_argument(
        "--channel-grasp",
        help="checkpoint trained with --mask-mode channel (default zoo:grconvnet-channel)",
    )
    parser.add_argument(
        "--rem",
        help="multi-task REM checkpoint (train grasp --model rem_multitask): a row where the "
        "grasps' predicted object class selects the target, no segmenter (default "
        "zoo:rem-multitask)",
    )
    parser.add_argument(
        "--det",
        help="detector checkpoint (semgrasp train det): SSD-GRCNN and YOLO–GG rows (default "
        "zoo:ssdlite)",
    )
    parser.add_argument(
        "--yolo-gg-grasp",
        help="YOLO–GG's grasp network (e.g. a GG-CNN checkpoint; default: --grasp)",
    )
    parser.add_argument(
        "--by-objects",
        action="store_true",
        help="with --det: YOLO–GG's Table 4 (recognition accuracy and time, grasp accuracy "
        "per number of objects in the image)",
    )
    parser.add_argument(
        "--score-threshold",
        type=float,
        default=0.5,
        help="detector confidence for --by-objects recognition accuracy (default 0.5)",
    )
    parser.add_argument(
        "--mask-dilation",
        type=int,
        default=0,
        metavar="PX",
        help="grow the predicted masks by PX pixels (default 0: as segmented)",
    )
    add_device_argument(parser)
    parser.add_argument(
        "--workers",
        type=worker_count,
        default=1,
        metavar="N",
        help="processes scoring images, each loading the models (default 1: this process)",
    )
    add_backend_arguments(parser)
    parser.add_argument("--out", help="JSON record (default: beside --grasp)")
    parser.add_argument("--table", help="Markdown table (default: beside the record)")


SSD_GRCNN = "SSD-GRCNN (detector box)"
YOLO_GG = "YOLO–GG (detector centre + grasp maps, 2 threads)"
YOLO_GG_SERIAL = "YOLO–GG, the two networks one after the other (latency reference)"
REM_ROW = "multi-task REM (grasp class = target)"
BOX_OF_MASK = "GR-ConvNet on the box of the predicted mask"


def _rows(args: argparse.Namespace) -> list[tuple[str, str, dict[str, object]]]:
    """(row name, registered method, its options) of every row the given models make, in the
    table's order (`semgrasp.pipelines.methods`: the names `sim grasp` runs too)."""
    grasp = {"grasp_net": args.grasp}
    rows = [
        ("GR-ConvNet alone", "grcnn", grasp),
        ("GR-ConvNet on the ground-truth box", "gt-box-grcnn", grasp),
    ]
    if args.seg:
        rows.append((BOX_OF_MASK, "box-grcnn", {**grasp, "segmenter": args.seg}))
    # "blank": the paper's structure, the plain network on the blanked image; "blank-trained":
    # a network trained on blanked images (--blank-grasp); "channel": the mask as an input
    for mode, net in (
        ("blank", args.grasp),
        ("blank-trained", args.blank_grasp),
        ("channel", args.channel_grasp),
    ):
        if not net:
            continue
        if args.seg:
            guided = {"grasp_net": net, "segmenter": args.seg, "mask_dilation": args.mask_dilation}
            rows.append((f"mask-guided ({mode}, predicted mask)", "mask-grcnn", guided))
        oracle = f"mask-guided ({mode}, ground-truth mask: oracle)"
        rows.append((oracle, "gt-mask-grcnn", {"grasp_net": net}))
    if args.rem:
        rows.append((REM_ROW, "rem", {"grasp_net": args.rem}))
    if args.det:
        fused = {"detector": args.det, "grasp_net": args.yolo_gg_grasp or args.grasp}
        rows += [
            (SSD_GRCNN, "ssd-grcnn", {"detector": args.det, **grasp}),
            (YOLO_GG, "yolo-gg", fused),
            (YOLO_GG_SERIAL, "yolo-gg-serial", fused),
        ]
    return rows


def run(args: argparse.Namespace) -> int:
    import functools

    from semgrasp.commands.arguments import backend_of, zoo_default
    from semgrasp.core.atomic import atomic_write_text
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import device_facts, write_record
    from semgrasp.datasets.grasp_dataset import ClutterSource
    from semgrasp.eval.task_grasp import evaluate_task_grasp
    from semgrasp.models.checkpoint import record_dir
    from semgrasp.pipelines.methods import ModelCache, build_methods, mask_mode
    from semgrasp.training.distributed import pick_device

    args.device = str(pick_device(args.device))  # auto: a GPU when there is one

    source = ClutterSource(args.data, args.split)
    options = ("grasp", "seg", "blank_grasp", "channel_grasp", "rem", "det")
    # no model named: every row from the zoo; any named: those models only
    from_zoo = all(getattr(args, option) in (None, "none") for option in options)
    for option, name in (
        ("grasp", "grconvnet"),
        ("seg", "improved-deeplabv3plus"),
        ("blank_grasp", "grconvnet-blank"),
        ("channel_grasp", "grconvnet-channel"),
        ("rem", "rem-multitask"),
        ("det", "ssdlite"),
    ):
        given = getattr(args, option)
        value = zoo_default(given, name) if from_zoo or given is not None else None
        if given is None and value and not _same_classes(value, source):
            print(f"note: {value} not used: its classes are not those of {args.data}")
            value = None
        setattr(args, option, value)
    if not args.grasp:
        raise SemgraspError("--grasp: give a GR-ConvNet checkpoint (the zoo has none)")
    models = ModelCache(
        args.device,
        flags={"segmenter": "--seg", "grasp_net": "--grasp"},
        classes=source.class_names(),
        classes_from=f"the data {args.data}",
    )
    for flag, net, wanted in (
        ("--grasp", args.grasp, "blank"),
        ("--blank-grasp", args.blank_grasp, "blank"),
        ("--channel-grasp", args.channel_grasp, "channel"),
    ):
        if net and mask_mode(models.grasp_net(net)) != wanted:
            inputs = models.grasp_net(net).view.inputs
            raise SemgraspError(
                f"{flag} {net}: the network takes {inputs!r} inputs; {flag} needs "
                + ("the mask channel (rgbd-mask)" if wanted == "channel" else "no mask channel")
            )
    backend = backend_of(args)
    rows = _rows(args)
    methods = build_methods(rows, models=models)  # fails here, before workers, on bad options
    detector = models.detector(args.det) if args.det else None
    if args.by_objects and detector is None:
        raise SemgraspError("--by-objects needs a detector (--det)")
    in_process = backend.name == "local" and args.workers == 1
    metric = evaluate_task_grasp(
        source,
        methods if in_process else functools.partial(build_methods, rows, args.device),
        workers=args.workers,
        backend=backend,
    )
    results = metric.compute()
    table4 = None
    if args.by_objects:
        from semgrasp.eval.objects_table import objects_table

        table4 = objects_table(
            source, detector, results[YOLO_GG]["per_query"], score_threshold=args.score_threshold
        )
    lines = [
        "| method | target-object accuracy | queries | no grasp | median ms |",
        "|---|---|---|---|---|",
    ]
    for name, r in results.items():
        lines.append(
            f"| {name} | {r['accuracy']:.3f} ({r['correct']}/{r['n']}) | {r['n']} | "
            f"{r['no_grasp']} | {r['median_ms']:.1f} |"
        )
    if table4 is not None:
        lines += [
            "",
            f"YOLO–GG by number of objects (recognition at score ≥ {args.score_threshold}):",
            "",
            "| objects | images | recognition accuracy | recognition ms | grasp accuracy |",
            "|---|---|---|---|---|",
        ]
        lines += [
            f"| {r['objects']} | {r['images']} | {r['recognition_accuracy']:.3f} | "
            f"{r['recognition_ms']:.1f} | {r['grasp_accuracy']:.3f} ({r['grasp_queries']}) |"
            for r in table4
        ]
    table = "\n".join(lines) + "\n"
    out = (
        Path(args.out)
        if args.out
        else record_dir(args.grasp) / f"eval-task-grasp-{args.split}.json"
    )
    table_path = Path(args.table) if args.table else out.with_suffix(".md")
    record = metric.record(
        device=device_facts(args.device),
        data=str(args.data),
        split=args.split,
        images=len(source),
        checkpoints={
            "grasp": args.grasp,
            "seg": args.seg,
            "blank": args.blank_grasp,
            "channel": args.channel_grasp,
            "det": args.det,
            "yolo_gg_grasp": args.yolo_gg_grasp,
            "rem": args.rem,
        },
        yolo_gg={
            "threads": 2,
            "fusion": "class + centre from the detector, angle, width and "
            "quality from the grasp maps near it (docs/detection.md)",
        }
        if args.det
        else None,
        by_objects=table4,
        mask_dilation_px=args.mask_dilation,
        legacy_gt_crop=False,  # queries are never cropped about the labels here
        trained_with_legacy_gt_crop=sorted(
            name
            for name, net in (
                ("grasp", args.grasp),
                ("blank", args.grasp),
                ("blank-trained", args.blank_grasp),
                ("channel", args.channel_grasp),
            )
            if net and models.grasp_net(net).legacy_gt_crop
        ),
        protocol="one query per (image, class present with grasps); correct when the top-1 "
        "grasp matches a rectangle of an instance of the target class (30°, IoU > 0.25)",
        table=str(table_path),
    )
    write_record(out, record)
    atomic_write_text(table_path, table)
    print(table + f"record: {out}\ntable: {table_path}")
    return 0


def _same_classes(checkpoint: str, source) -> bool:
    """Whether a model with classes (segmenter, detector, multi-task REM) has the data's class
    names, in any order (`semgrasp.core.class_match`: the models look targets up by name; the
    order is noted when the model loads); models without classes fit any data."""
    from semgrasp.core.class_match import ClassMismatch, ClassOrderNote, match_classes
    from semgrasp.models.checkpoint import load_checkpoint

    classes = list(load_checkpoint(checkpoint).get("classes") or [])
    if not classes:
        return True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ClassOrderNote)
        try:
            match_classes(classes, source.class_names(), expected_from="", found_from="")
        except ClassMismatch:
            return False
    return True
