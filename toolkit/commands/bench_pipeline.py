"""semgrasp bench pipeline: per-stage latency of the task-grasp pipeline vs GR-ConvNet alone."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument(
        "--seg",
        help="segmentation checkpoint (default: random-weight improved_deeplabv3plus, speed only)",
    )
    parser.add_argument("--grasp", help="grasp checkpoint (default: random-weight grconvnet)")
    parser.add_argument("--size", default="320x240", help="input image WxH (320x240)")
    parser.add_argument("--seg-size", default="320", help="segmentation input, N or NxN (320)")
    parser.add_argument("--grasp-size", default="224", help="grasp-net input, N or NxN (224)")
    parser.add_argument("--repeats", type=int, default=20, help="timed runs of each (20)")
    parser.add_argument("--warmup", type=int, default=3, help="untimed runs first (3)")
    parser.add_argument("--threads", type=int, help="torch threads (default: torch's)")
    add_device_argument(parser)
    parser.add_argument("--out", default="runs/bench/pipeline.json", help="JSON record")


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import torch

    from semgrasp.commands.arguments import parse_size
    from semgrasp.core.records import make_record, write_record
    from semgrasp.datasets.grasp_dataset import ViewSettings
    from semgrasp.eval.grasp_eval import latency_stats
    from semgrasp.eval.speed import environment
    from semgrasp.models import build_model
    from semgrasp.models.segmenter import Segmenter
    from semgrasp.pipelines.task_grasp import STAGES, GraspNet, TaskGraspPipeline, load_segmenter
    from semgrasp.training.distributed import pick_device

    args.device = str(pick_device(args.device))  # auto: a GPU when there is one

    if args.threads:
        torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    height, width = parse_size(args.size)
    seg_size = parse_size(args.seg_size, flag="--seg-size", square=True)[0]
    grasp_size = parse_size(args.grasp_size, flag="--grasp-size", square=True)[0]
    if args.grasp:
        net = GraspNet.from_checkpoint(args.grasp, device)
    else:
        net = GraspNet(build_model("grconvnet"), ViewSettings(size=grasp_size), device)
    if args.seg:
        segmenter, classes = load_segmenter(args.seg, device, option="--seg")
    else:
        classes = ["_background_", "target", "other"]
        seg_model = build_model("improved_deeplabv3plus", num_classes=len(classes))
        segmenter = Segmenter.from_model(seg_model, seg_size, device)
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (height, width, 3), dtype=np.uint8)
    depth = (0.5 + 0.01 * rng.random((height, width))).astype(np.float32)
    target_mask = np.zeros((height, width), bool)
    target_mask[height // 3 : 2 * height // 3, width // 3 : 2 * width // 3] = True
    labels = np.where(target_mask, 1, 0).astype(np.uint8)

    def fixed_segmenter(image):
        segmenter(image)  # the real network's cost; its random labels are replaced
        return labels

    pipelines = {
        "mask-guided (blank)": TaskGraspPipeline(
            fixed_segmenter, net, "blank", class_names=classes
        ),
        "GR-ConvNet alone": TaskGraspPipeline(None, net, "none"),
    }
    times = {name: {stage: [] for stage in STAGES} for name in pipelines}
    for repeat in range(args.warmup + args.repeats):
        for name, pipeline in pipelines.items():  # alternated, so drift hits both alike
            result = pipeline.predict(rgb, depth, classes[1])
            if repeat >= args.warmup:
                for stage in STAGES:
                    times[name][stage].append(result.times[stage])
    stats = {
        name: {s: latency_stats(v) for s, v in stages.items()} for name, stages in times.items()
    }
    record = make_record(
        "bench.pipeline",
        image_size=[height, width],
        seg_size=segmenter.size,
        grasp_size=net.view.size,
        checkpoints={"seg": args.seg, "grasp": args.grasp},
        weights="trained checkpoints" if args.seg and args.grasp else "random (speed only)",
        repeats=args.repeats,
        warmup=args.warmup,
        environment=environment(device, torch.get_num_threads(), torch.float32),
        protocol="per-stage wall time with device sync; the two pipelines alternate; median "
        "and p90 over repeats; the image is in memory (no file reading)",
        stages=stats,
    )
    write_record(Path(args.out), record)
    print(f"{'stage':<14}" + "".join(f"{name:>24}" for name in pipelines))
    for stage in STAGES:
        print(
            f"{stage:<14}" + "".join(f"{stats[n][stage]['median_ms']:>21.2f} ms" for n in pipelines)
        )
    print(f"record: {args.out}")
    return 0
