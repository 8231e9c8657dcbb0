"""The `semgrasp` command line.

Subcommands are listed here by name and imported only when run, so ``semgrasp --help`` is fast
and works even when torch or SAPIEN cannot be imported. Each command module defines
``configure(parser)`` (add its arguments) and ``run(args) -> int`` (its exit code). Two-word
names (``bench convert``) form groups.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from semgrasp import __version__
from semgrasp.core.errors import SemgraspError


@dataclass(frozen=True)
class Command:
    name: str
    module: str
    summary: str


COMMANDS: tuple[Command, ...] = (
    Command(
        "doctor",
        "semgrasp.commands.doctor",
        "check the installation: versions, device, OpenCV, Vulkan driver, a render probe",
    ),
    Command("convert", "semgrasp.commands.convert", "convert a dataset between formats"),
    Command(
        "synth", "semgrasp.commands.synth", "generate cluttered scenes with SAPIEN (VOC + COCO)"
    ),
    Command("check", "semgrasp.commands.check", "find errors in a dataset (exit 1 if any)"),
    Command("stats", "semgrasp.commands.stats", "per-class counts and image sizes of a dataset"),
    Command(
        "bench convert",
        "semgrasp.commands.bench_convert",
        "conversion throughput (1 and 2 workers) against decode+encode alone",
    ),
    Command("split", "semgrasp.commands.split", "write image-wise, object-wise or k-fold splits"),
    Command(
        "eval grasp-files",
        "semgrasp.commands.eval_grasp_files",
        "score grasp prediction files (JSON, Cornell, Jacquard) with the rectangle metric",
    ),
    Command(
        "bench rectangle-metric",
        "semgrasp.commands.bench_rectangle_metric",
        "exact polygon IoU vs a rasterising IoU, and the whole rectangle metric",
    ),
    Command("train seg", "semgrasp.commands.train_seg", "train a segmentation model (VOC folder)"),
    Command("eval seg", "semgrasp.commands.eval_seg", "score a segmentation checkpoint: MIoU, MPA"),
    Command("predict seg", "semgrasp.commands.predict_seg", "label maps and overlays for images"),
    Command("export", "semgrasp.commands.export", "export a model to ONNX, checked vs PyTorch"),
    Command("bench model", "semgrasp.commands.bench_model", "FPS, params and FLOPs of one model"),
    Command("bench compare", "semgrasp.commands.bench_compare", "two models timed alternately"),
    Command("bench synth", "semgrasp.commands.bench_synth", "scenes per second of semgrasp synth"),
    Command(
        "bench labels",
        "semgrasp.commands.bench_labels",
        "validated grasp labels that execute again, nudged",
    ),
    Command(
        "bench trials",
        "semgrasp.commands.bench_trials",
        "grasp trials per minute per method, 1 and 2 workers",
    ),
    Command("augment", "semgrasp.commands.augment", "augmented copies of a dataset"),
    Command("sim viewpoint", "semgrasp.commands.sim_viewpoint", "viewpoint-adjustment trials"),
    Command("sim grasp", "semgrasp.commands.sim_grasp", "task-oriented grasp trials in SAPIEN"),
    Command("sim calibrate", "semgrasp.commands.sim_calibrate", "hand-eye calibration, AX = XB"),
    Command("sim scenes", "semgrasp.commands.sim_scenes", "store grasp trials' start states"),
    Command("sim merge", "semgrasp.commands.sim_merge", "merge the records of trial shards"),
    Command("sim agree", "semgrasp.commands.sim_agree", "how many trials two runs end alike"),
    Command("train grasp", "semgrasp.commands.train_grasp", "train GR-ConvNet / GG-CNN"),
    Command("eval grasp", "semgrasp.commands.eval_grasp", "rectangle-metric accuracy per fold"),
    Command(
        "eval task-grasp",
        "semgrasp.commands.eval_task_grasp",
        "target-object grasp accuracy in clutter: alone, box crop, mask-guided, oracle",
    ),
    Command(
        "predict grasp", "semgrasp.commands.predict_grasp", "the target's grasp as JSON + figure"
    ),
    Command(
        "demo", "semgrasp.commands.demo", "the end-to-end run on generated data, with a report"
    ),
    Command("train det", "semgrasp.commands.train_det", "train the SSDlite box detector"),
    Command(
        "eval det",
        "semgrasp.commands.eval_det",
        "score a detector: COCO mAP, precision, recall, misdetections, omissions, time",
    ),
    Command(
        "bench pipeline",
        "semgrasp.commands.bench_pipeline",
        "per-stage latency of the task-grasp pipeline against GR-ConvNet alone",
    ),
    Command("report", "semgrasp.commands.report", "leaderboard (Markdown, HTML, CSV) of records"),
    Command(
        "score", "semgrasp.commands.score", "check a suite's thresholds (JUnit XML, exit 1 on fail)"
    ),
    Command("zoo list", "semgrasp.commands.zoo_list", "the shipped trained models (zoo:NAME)"),
    Command("zoo verify", "semgrasp.commands.zoo_verify", "check every zoo file's sha256, load it"),
    Command("zoo add", "semgrasp.commands.zoo_add", "pack a training checkpoint into a zoo"),
    Command("zoo rescore", "semgrasp.commands.zoo_rescore", "re-score zoo models on their data"),
)

GROUPS: dict[str, str] = {
    "bench": "speed and throughput benchmarks, written as JSON records",
    "eval": "score models or prediction files",
    "predict": "run a trained model on images",
    "sim": "the SAPIEN eye-in-hand scene: viewpoint and grasp trials, hand-eye calibration",
    "train": "train a model with the shared engine",
    "zoo": "the model zoo: trained weights shipped with semgrasp, loaded as zoo:NAME",
}


def _top_level_names() -> dict[str, str]:
    names: dict[str, str] = {}
    for command in COMMANDS:
        head = command.name.split()[0]
        names.setdefault(
            head, GROUPS.get(head, command.summary) if " " in command.name else command.summary
        )
    return names


def _top_level_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="semgrasp",
        description="Dataset and evaluation toolkit for task-oriented robotic grasping.",
        epilog="Run 'semgrasp COMMAND --help' for a command's options.",
    )
    parser.add_argument("--version", action="version", version=f"semgrasp {__version__}")
    sub = parser.add_subparsers(title="commands", metavar="COMMAND")
    for name, summary in _top_level_names().items():
        sub.add_parser(name, help=summary, add_help=False)
    return parser


def _group_parser(group: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=f"semgrasp {group}", description=GROUPS.get(group))
    sub = parser.add_subparsers(title="commands", metavar="COMMAND")
    for command in COMMANDS:
        if command.name.split()[0] == group and " " in command.name:
            sub.add_parser(command.name.split(maxsplit=1)[1], help=command.summary, add_help=False)
    return parser


def _find(argv: Sequence[str]) -> tuple[Command | None, list[str]]:
    by_name = {command.name: command for command in COMMANDS}
    if len(argv) >= 2 and f"{argv[0]} {argv[1]}" in by_name:
        return by_name[f"{argv[0]} {argv[1]}"], list(argv[2:])
    if argv and argv[0] in by_name:
        return by_name[argv[0]], list(argv[1:])
    return None, list(argv)


@contextlib.contextmanager
def _notes(name: str) -> Iterator[None]:
    """Print the notes semgrasp raises as warnings (`semgrasp.core.class_match.ClassOrderNote`)
    as one line each, ``semgrasp NAME: note: …``, every time; other warnings as before."""
    from semgrasp.core.errors import ClassOrderNote

    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ClassOrderNote):
            print(f"semgrasp {name}: note: {message}", file=sys.stderr)
        else:
            shown(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", ClassOrderNote)
        warnings.showwarning = show
        yield


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP reached the command: it stops as on Ctrl-C (its workers taken down,
    what it finished kept for ``--resume``), and exits 128 + the signal's number."""

    def __init__(self, number: int) -> None:
        super().__init__(number)
        self.number = number


def _terminate(number: int, frame) -> None:
    raise Terminated(number)


@contextlib.contextmanager
def _stopped_by_signals() -> Iterator[None]:
    """SIGTERM and SIGHUP raise `Terminated` while the block runs (in the main thread only:
    elsewhere signals cannot be handled)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    numbers = (signal.SIGTERM, signal.SIGHUP)
    before = [signal.signal(number, _terminate) for number in numbers]
    try:
        yield
    finally:
        for number, handler in zip(numbers, before, strict=True):
            signal.signal(number, handler)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command of `argv` (default ``sys.argv[1:]``); returns its exit status. What
    it prints is `semgrasp.core.terminal.shown`: text from data cannot act on the terminal.
    SIGTERM and SIGHUP stop it as Ctrl-C does, its worker processes with it."""
    from semgrasp.core.terminal import TerminalStream

    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = TerminalStream(sys.stdout), TerminalStream(sys.stderr)
    try:
        with _stopped_by_signals():
            return _main(list(sys.argv[1:] if argv is None else argv))
    finally:
        sys.stdout, sys.stderr = streams


def _main(argv: list[str]) -> int:
    command, rest = _find(argv)
    if command is None:
        if argv and argv[0] in GROUPS:
            parser = _group_parser(argv[0])
            if len(argv) > 1 and not argv[1].startswith("-"):
                parser.error(f"unknown command {argv[1]!r}")
            parser.print_help()
            return 0 if len(argv) > 1 else 2
        parser = _top_level_parser()
        parser.parse_args(argv or ["--help"])  # prints help or an "invalid choice" error
        return 2
    module = importlib.import_module(command.module)
    parser = argparse.ArgumentParser(prog=f"semgrasp {command.name}", description=command.summary)
    module.configure(parser)
    args = parser.parse_args(rest)
    try:
        with _notes(command.name):
            return int(module.run(args) or 0)
    except SemgraspError as error:
        print(f"semgrasp {command.name}: error: {error}", file=sys.stderr)
        return 1
    except Terminated as stop:
        print(f"semgrasp {command.name}: terminated (signal {stop.number})", file=sys.stderr)
        return 128 + stop.number
    except KeyboardInterrupt:
        print(f"semgrasp {command.name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
