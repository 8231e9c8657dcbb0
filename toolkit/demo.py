"""The end-to-end demo: every stage of semgrasp on data it makes itself, ending in a report.

`demo_steps(out, profile)` lists the stages as ``semgrasp`` command lines (so each stage is
exactly what a user would type, and its record lands under `out`); `run_demo` runs them in
order through `semgrasp.cli.main`, timing each, and stops at the first failure with the
stage's name. Layout under `out`: ``data/`` (generated and converted datasets), ``runs/``
(trained models and every JSON record), ``report/`` (the leaderboard).
"""

from __future__ import annotations

import shlex
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from semgrasp.core.errors import SemgraspError
from semgrasp.core.ownership import output_folder
from semgrasp.core.records import make_record, write_record

MARKER = "demo.json"  # the record a finished or started demo leaves in its folder


@dataclass(frozen=True)
class DemoProfile:
    """Sizes of a demo run. `scenes`: the demo's own generated scenes (conversion, training);
    `test_scenes`: scenes of each clutter-v2 test split regenerated for scoring the zoo; pixel
    sizes are network input sides; epochs are passes over the training images; trials are
    simulated episodes (`workers` processes)."""

    scenes: int
    test_scenes: int
    seg_size: int
    scratch_epochs: int
    finetune_epochs: int
    grasp_size: int
    viewpoint_trials: int
    grasp_trials: int
    bench_iterations: int
    workers: int = 2
    batch_size: int = 8


PROFILES: dict[str, DemoProfile] = {
    # sized for ≤ 12 minutes on a 2-core laptop CPU (docs/demo.md has the timings)
    "default": DemoProfile(
        scenes=30,
        test_scenes=10,
        seg_size=96,
        scratch_epochs=8,
        finetune_epochs=2,
        grasp_size=96,
        viewpoint_trials=20,
        grasp_trials=100,
        bench_iterations=10,
    ),
    # every stage at the smallest size that still exercises it: for the tests
    "tiny": DemoProfile(
        scenes=4,
        test_scenes=2,
        seg_size=32,
        scratch_epochs=1,
        finetune_epochs=1,
        grasp_size=32,
        viewpoint_trials=1,
        grasp_trials=1,
        bench_iterations=1,
        workers=1,
        batch_size=4,
    ),
}

# The simulated methods of the demo's table, each with the zoo's models (`semgrasp zoo list`).
SIM_METHODS = (
    "oracle",
    "mask-grcnn",
    "gt-mask-grcnn",
    "box-grcnn",
    "grcnn",
    "ssd-grcnn",
    "yolo-gg",
    "rem",
)


@dataclass(frozen=True)
class DemoStep:
    title: str
    argv: list[str]


def demo_steps(out: Path, profile: DemoProfile, seed: int = 0) -> list[DemoStep]:
    """The demo's stages as `semgrasp` argument lists, in order: the zoo's models score the
    benchmark and run the trials; short trainings (from scratch and fine-tuning from the zoo)
    show the training path on the demo's own data."""
    data, runs = out / "data", out / "runs"
    demo, labelme, bench = data / "demo", data / "labelme", data / "clutter-v2-test"

    def phases(epochs: int, freeze: str = "") -> str:
        return (
            f"train.phases=[{{epochs: {epochs}, batch_size: {profile.batch_size}, "
            f"freeze: [{freeze}]}}]"
        )

    def train(kind: str, name: str, *options: str) -> list[str]:
        return ["train", kind, "--data", str(demo), "--name", name, "--runs-dir", str(runs)] + [
            *options
        ]

    sim = ["--seed", str(seed), "--workers", str(profile.workers), "--quiet"]

    def stored_or_drawn(stored: str, *drawn: str) -> list[str]:
        """clutter-v2's stored trial scenes `stored` (the same trials on every machine), or,
        where it has none (another seed), trials drawn here with the options `drawn`."""
        from semgrasp.sim.benchmark import load_benchmark

        if stored in load_benchmark("clutter-v2").trials:
            return ["--scenes", f"clutter-v2:{stored}", *sim[2:]]
        return [*drawn, *sim]

    steps = [
        DemoStep("doctor", ["doctor", "--json", str(runs / "doctor.json")]),
        DemoStep("check the model zoo (sha256, loading)", ["zoo", "verify"]),
        DemoStep(
            "generate the demo dataset",
            ["synth", str(demo), "--preset", "demo", "--scenes", str(profile.scenes)]
            + ["--seed", str(seed), "--overwrite", "--quiet"],
        ),
        DemoStep("check it", ["check", str(demo), "--format", "voc"]),
        DemoStep(
            "make a LabelMe sample set from it",
            ["convert", "--from", "coco", "--to", "labelme", str(demo / "annotations.json")]
            + [str(labelme), "--overwrite", "--quiet"],
        ),
        DemoStep(
            "convert LabelMe to VOC",
            ["convert", "--from", "labelme", "--to", "voc", str(labelme), str(data / "voc")]
            + ["--overwrite", "--quiet"],
        ),
        DemoStep(
            "convert LabelMe to COCO",
            ["convert", "--from", "labelme", "--to", "coco", str(labelme), str(data / "coco")]
            + ["--overwrite", "--quiet"],
        ),
        DemoStep(
            "regenerate the first scenes of clutter-v2's test splits",
            ["synth", "--benchmark", "clutter-v2", str(bench), "--splits", "test,test_iw,test_ow"]
            + ["--limit", str(profile.test_scenes), "--workers", str(profile.workers)]
            + ["--overwrite", "--quiet"],
        ),
        DemoStep(
            "train the improved DeepLabV3+ from scratch (short)",
            train("seg", "seg-scratch", "--recipe", "quick", f"data.size={profile.seg_size}")
            + [phases(profile.scratch_epochs)],
        ),
        DemoStep(
            "fine-tune the zoo's improved DeepLabV3+ on the demo data",
            # the finetune recipe (encoder frozen, a low learning rate) at the zoo's own size,
            # which --init brings: the quick recipe's lr lowered the zoo's MIoU 0.52 → 0.38
            train("seg", "seg-finetuned", "--recipe", "finetune", "--init")
            + ["zoo:improved-deeplabv3plus", phases(profile.finetune_epochs, "encoder")],
        ),
        DemoStep(
            "train GR-ConvNet from scratch (short)",
            train(
                "grasp", "grconvnet-scratch", "--recipe", "zoo", f"data.size={profile.grasp_size}"
            )
            + [phases(profile.scratch_epochs)],
        ),
        DemoStep(
            "fine-tune the zoo's GR-ConvNet on the demo data",
            train("grasp", "grconvnet-finetuned", "--recipe", "zoo", "--init", "zoo:grconvnet")
            + [phases(profile.finetune_epochs)],
        ),
    ]
    segmenters = (
        ("improved-deeplabv3plus", "improved_deeplabv3plus", []),
        ("deeplabv3plus-mobilenetv2", "deeplabv3plus", ["--option", "backbone=mobilenet_v2"]),
    )
    for zoo_name, builder, options in segmenters:
        steps += [
            DemoStep(
                f"score zoo:{zoo_name} on clutter-v2 test",
                ["eval", "seg", "--checkpoint", f"zoo:{zoo_name}", "--data", str(bench)]
                + ["--split", "test", "--device", "cpu"]
                + ["--out", str(runs / f"eval-seg-{zoo_name}.json")],
            ),
            DemoStep(
                f"time {builder}",
                ["bench", "model", builder, "--size", "160", *options]
                + ["--num-classes", str(_class_count()), "--warmup", "2"]
                + ["--iterations", str(profile.bench_iterations), "--threads", "2"]
                + ["--out", str(runs / f"bench-{zoo_name}.json")],
            ),
        ]
    steps.append(
        DemoStep(
            "score the fine-tuned segmenter on clutter-v2 test",
            ["eval", "seg", "--checkpoint", str(runs / "seg-finetuned/checkpoints/last.pt")]
            + ["--data", str(bench), "--split", "test", "--device", "cpu"]
            + ["--out", str(runs / "eval-seg-finetuned.json")],
        )
    )
    for split, kind in (("test_iw", "image"), ("test_ow", "object")):
        steps.append(
            DemoStep(
                f"score zoo:grconvnet {kind}-wise (clutter-v2 {split})",
                ["eval", "grasp", "--checkpoint", "zoo:grconvnet", "--data", str(bench)]
                + ["--split", split, "--out", str(runs / f"eval-grasp-{kind}.json")],
            )
        )
    steps += [
        DemoStep(
            "score zoo:ssdlite (the SSD-GRCNN / YOLO–GG detector) on clutter-v2 test",
            ["eval", "det", "--checkpoint", "zoo:ssdlite", "--data", str(bench), "--split", "test"]
            + ["--out", str(runs / "eval-det-ssdlite.json")],
        ),
        DemoStep(
            "task-oriented grasping in clutter (the zoo's models)",
            ["eval", "task-grasp", "--data", str(bench), "--split", "test"]
            + ["--out", str(runs / "eval-task-grasp.json")],
        ),
        DemoStep(
            "simulated viewpoint adjustment (the zoo's segmenter)",
            ["sim", "viewpoint", "--trials", str(profile.viewpoint_trials)]
            + stored_or_drawn(f"viewpoint-s{seed}")
            + ["--segmenter", "--out", str(runs / "sim-viewpoint.json")],
        ),
    ]
    for method in SIM_METHODS:
        steps.append(
            DemoStep(
                f"simulated grasp trials: {method}",
                ["sim", "grasp", "--method", method, "--trials", str(profile.grasp_trials)]
                + stored_or_drawn(f"dense-s{seed}", "--preset", "dense")
                + ["--out", str(runs / f"sim-grasp-{method}.json")],
            )
        )
    steps.append(
        DemoStep(
            "simulated grasp trials: mask-grcnn on stacked scenes",
            ["sim", "grasp", "--method", "mask-grcnn", "--trials", str(profile.grasp_trials)]
            + stored_or_drawn(f"stacked-s{seed}", "--preset", "stacked")
            + ["--out", str(runs / "sim-grasp-mask-grcnn-stacked.json")],
        )
    )
    steps.append(
        DemoStep("leaderboard report", ["report", str(runs), "--out", str(out / "report")])
    )
    return steps


def _class_count() -> int:
    """Classes of the generated data (the shipped catalogue's), background included."""
    from semgrasp.datasets.catalogue import load_catalogue

    return len(load_catalogue().class_names) + 1


def run_demo(
    out: Path,
    profile: DemoProfile,
    seed: int = 0,
    overwrite: bool = False,
    announce: Callable[[str], None] = print,
) -> dict[str, float]:
    """Run every stage; returns seconds per stage title and writes them to
    ``out/demo.json``. Raises SemgraspError naming the stage that failed."""
    from semgrasp.cli import main

    with output_folder(out, overwrite=overwrite, what="the demo folder"):
        write_record(out / MARKER, make_record("demo", profile=asdict(profile), seed=seed))
        steps = demo_steps(out, profile, seed)
        seconds: dict[str, float] = {}
        for number, step in enumerate(steps, 1):
            announce(f"[{number}/{len(steps)}] {step.title}: semgrasp {shlex.join(step.argv)}")
            started = time.perf_counter()
            code = main(step.argv)
            seconds[step.title] = time.perf_counter() - started
            if code != 0:
                raise SemgraspError(f"demo stage {step.title!r} failed (exit {code})")
        write_record(
            out / MARKER,
            make_record("demo", profile=asdict(profile), seed=seed, stage_seconds=seconds),
        )
        return seconds
