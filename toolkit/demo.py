"""The end-to-end demo: every stage of semgrasp on data it makes itself, ending in a report.

`demo_steps(out, profile)` lists the stages as ``semgrasp`` command lines (so each stage is
exactly what a user would type, and its record lands under `out`); `run_demo` runs them in
order through `semgrasp.cli.main`, timing each, and stops at the first failure with the
stage's name. Layout under `out`: ``data/`` (generated and converted datasets), ``runs/``
(trained models and every JSON record), ``report/`` (the leaderboard).
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from semgrasp.errors import SemgraspError
from semgrasp.records import make_record, write_record

MARKER = "demo.json"  # the record a finished or started demo leaves in its folder


@dataclass(frozen=True)
class DemoProfile:
    """Sizes of a demo run. Pixel sizes are the networks' input sides; epochs are passes over
    the training images (`fold_epochs` for the k-fold networks, which see fewer images per
    epoch); trials are simulated episodes."""

    scenes: int
    seg_size: int
    seg_epochs: int
    grasp_size: int
    grasp_epochs: int
    fold_epochs: int
    folds: int
    viewpoint_trials: int
    grasp_trials: int
    sim_size: str
    bench_iterations: int
    batch_size: int = 8


PROFILES: dict[str, DemoProfile] = {
    # sized for a 2-core laptop CPU in well under 20 minutes (docs/demo.md has the timings)
    "default": DemoProfile(
        scenes=60,
        seg_size=96,
        seg_epochs=30,
        grasp_size=96,
        grasp_epochs=75,  # ≈ 900 steps: GR-ConvNet's quality head leaves 0 after ≈ 450
        fold_epochs=110,  # ≈ 900 steps on a fold's 60 images
        folds=2,
        viewpoint_trials=6,
        grasp_trials=10,
        sim_size="160x120",
        bench_iterations=10,
    ),
    # every stage at the smallest size that still exercises it: for the tests
    "tiny": DemoProfile(
        scenes=6,
        seg_size=32,
        seg_epochs=1,
        grasp_size=32,
        grasp_epochs=1,
        fold_epochs=1,
        folds=2,
        viewpoint_trials=1,
        grasp_trials=1,
        sim_size="96x72",
        bench_iterations=1,
        batch_size=4,
    ),
}


@dataclass(frozen=True)
class DemoStep:
    title: str
    argv: list[str]


def demo_steps(out: Path, profile: DemoProfile, seed: int = 0) -> list[DemoStep]:
    """The demo's stages as `semgrasp` argument lists, in order."""
    from semgrasp.datasets.splits import CLUTTER_SCENE_RULE

    data, runs = out / "data", out / "runs"
    demo, labelme = data / "demo", data / "labelme"

    def phases(epochs: int) -> str:
        return f"train.phases=[{{epochs: {epochs}, batch_size: {profile.batch_size}}}]"

    seg_common = ["--data", str(demo), "--recipe", "quick", "--runs-dir", str(runs)]
    seg_overrides = [f"data.size={profile.seg_size}", phases(profile.seg_epochs)]  # KEY=VALUE last
    grasp_epochs, fold_epochs = phases(profile.grasp_epochs), phases(profile.fold_epochs)
    improved = runs / "improved_deeplabv3plus" / "checkpoints" / "best.pt"
    baseline = runs / "deeplabv3plus" / "checkpoints" / "best.pt"
    grasp = runs / "grconvnet" / "checkpoints" / "last.pt"
    sim = ["--size", profile.sim_size, "--seed", str(seed), "--quiet"]
    steps = [
        DemoStep("doctor", ["doctor", "--json", str(runs / "doctor.json")]),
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
            "train the improved DeepLabV3+",
            ["train", "seg", *seg_common, "--name", "improved_deeplabv3plus", *seg_overrides],
        ),
        DemoStep(
            "train the DeepLabV3+ baseline (same MobileNetV2 encoder, no CBAM / AFFM)",
            ["train", "seg", *seg_common, "--name", "deeplabv3plus", "--model", "deeplabv3plus"]
            + [*seg_overrides, "model.options={backbone: mobilenet_v2}"],
        ),
        DemoStep(
            "train GR-ConvNet",
            ["train", "grasp", "--data", str(demo), "--recipe", "quick", "--name", "grconvnet"]
            + ["--runs-dir", str(runs), f"data.size={profile.grasp_size}", grasp_epochs],
        ),
    ]
    for name, checkpoint in (("improved_deeplabv3plus", improved), ("deeplabv3plus", baseline)):
        steps.append(
            DemoStep(
                f"evaluate {name}",
                ["eval", "seg", "--checkpoint", str(checkpoint), "--data", str(demo)]
                + ["--split", "val", "--device", "cpu"],
            )
        )
        options = ["--option", "backbone=mobilenet_v2"] if name == "deeplabv3plus" else []
        steps.append(
            DemoStep(
                f"time {name}",
                ["bench", "model", name, "--size", str(profile.seg_size), *options]
                + ["--num-classes", str(_class_count()), "--warmup", "2"]
                + ["--iterations", str(profile.bench_iterations), "--threads", "2"]
                + ["--out", str(runs / f"bench-{name}.json")],
            )
        )
    for split in ("image", "object"):
        # k-fold as the field reports Cornell: one network per fold, scored on its held-out
        # fold; object-wise keeps the two views of a scene (the same objects) in one fold
        split_file = runs / f"split-{split}.json"
        disjoint = ["--object-wise", "--object-rule", CLUTTER_SCENE_RULE]
        disjoint = disjoint if split == "object" else []
        steps.append(
            DemoStep(
                f"{split}-wise {profile.folds}-fold split",
                ["split", str(demo), "--format", "coco", "--kind", "kfold"]
                + ["--folds", str(profile.folds), *disjoint, "--out", str(split_file)],
            )
        )
        fold_checkpoints = []
        for fold in range(profile.folds):
            name = f"grconvnet-{split}-fold{fold}"
            fold_checkpoints.append(str(runs / name / "checkpoints" / "last.pt"))
            steps.append(
                DemoStep(
                    f"train GR-ConvNet on {split}-wise fold {fold}",
                    ["train", "grasp", "--data", str(demo), "--recipe", "quick", "--name", name]
                    + ["--split-file", str(split_file), "--fold", str(fold)]
                    + ["--runs-dir", str(runs), f"data.size={profile.grasp_size}", fold_epochs],
                )
            )
        steps.append(
            DemoStep(
                f"evaluate GR-ConvNet {split}-wise",
                ["eval", "grasp", "--checkpoint", *fold_checkpoints, "--data", str(demo)]
                + ["--split-file", str(split_file)]
                + ["--out", str(runs / f"eval-grasp-{split}.json")],
            )
        )
    steps += [
        DemoStep(
            "task-oriented grasping in clutter",
            ["eval", "task-grasp", "--data", str(demo), "--grasp", str(grasp)]
            + ["--seg", str(improved), "--out", str(runs / "eval-task-grasp.json")],
        ),
        DemoStep(
            "simulated viewpoint adjustment",
            ["sim", "viewpoint", "--trials", str(profile.viewpoint_trials), *sim]
            + ["--segmenter", str(improved), "--out", str(runs / "sim-viewpoint.json")],
        ),
    ]
    for method in ("mask-grcnn", "grcnn", "box-grcnn"):
        steps.append(
            DemoStep(
                f"simulated grasp trials: {method}",
                ["sim", "grasp", "--method", method, "--trials", str(profile.grasp_trials)]
                + ["--segmenter", str(improved), "--grasp-net", str(grasp), *sim]
                + ["--out", str(runs / f"sim-grasp-{method}.json")],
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

    prepare_out(out, overwrite)
    write_record(out / MARKER, make_record("demo", profile=asdict(profile), seed=seed))
    steps = demo_steps(out, profile, seed)
    seconds: dict[str, float] = {}
    for number, step in enumerate(steps, 1):
        announce(f"[{number}/{len(steps)}] {step.title}: semgrasp {' '.join(step.argv)}")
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


def prepare_out(out: Path, overwrite: bool) -> None:
    """Refuse a non-empty `out` unless `overwrite` and it is an earlier demo's folder (it holds
    ``demo.json``), which is then removed: the demo never deletes anything else."""
    if not out.exists() or not any(out.iterdir()):
        return
    if not overwrite:
        raise SemgraspError(f"{out} is not empty; pass --overwrite to replace an earlier demo")
    if not (out / MARKER).is_file():
        raise SemgraspError(f"{out} is not empty and holds no {MARKER}: not removing it")
    shutil.rmtree(out)
