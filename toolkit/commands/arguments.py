"""Argument parsing and progress display shared by the command modules."""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import os
import re
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semgrasp.core.errors import SemgraspError

if TYPE_CHECKING:
    from semgrasp.core.parallel import Backend


def parse_size(
    text: str, *, flag: str = "--size", square: bool = False, minimum: int = 16
) -> tuple[int, int]:
    """``512`` or ``640x480`` (W×H pixels, as on every semgrasp command line) → (height,
    width). Anything else is an error naming `flag`: ``160x``, ``x120``, ``0``, ``-5``, a side
    under `minimum` pixels, or, with `square` (a network input that is square), ``96x64``."""
    match = re.fullmatch(r"\s*(\d+)(?:\s*[xX×]\s*(\d+))?\s*", text)
    if match is None:
        raise SemgraspError(f"{flag} {text}: expected N or WxH in pixels (512, 640x480)")
    width = int(match[1])
    height = int(match[2]) if match[2] is not None else width
    if width < minimum or height < minimum:
        raise SemgraspError(f"{flag} {text}: at least {minimum} pixels a side")
    if square and width != height:
        raise SemgraspError(f"{flag} {text}: this input is square; give N or NxN")
    return height, width


IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")


def folder_images(folder: Path) -> list[Path]:
    """The .jpg / .png images of `folder`, sorted; `SemgraspError` when it holds none."""
    images = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not images:
        raise SemgraspError(f"{folder}: no .jpg or .png images in it")
    return images


def add_device_argument(parser: argparse.ArgumentParser) -> None:
    """``--device``, the same on every command: ``auto`` (the GPU when there is one, else the
    CPU), ``cpu``, ``cuda``, ``cuda:1`` …; resolve it with
    `semgrasp.training.distributed.pick_device`."""
    parser.add_argument(
        "--device", default="auto", help="auto (default: a GPU when there is one), cpu, cuda …"
    )


def worker_count(text: str) -> int | str:
    """``--workers``: a whole number ≥ 1, or ``auto`` (`semgrasp.core.parallel.resolve_workers`)."""
    if text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(
            f"expected a number of processes ≥ 1 or auto, got {text!r}"
        )
    return value


MAX_SEED = 2**63 - 1


def seed_value(text: str) -> int:
    """``--seed``: a whole number from 0 to 2⁶³ − 1 (numpy's generators take no negative
    seed: refused here, before any work, not in the middle of a run)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(
            f"expected a whole number from 0 to 2**63 - 1, got {text!r}"
        )
    return value


def add_backend_arguments(parser: argparse.ArgumentParser) -> None:
    """``--backend local|ray`` and ``--address``: where the workers run (docs/cluster.md);
    read them with `backend_of`."""
    from semgrasp.core.parallel import BACKENDS

    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="where the workers run: local processes (default) or a Ray cluster (needs the "
        "cluster extra; the output folder must be on a file system every node mounts)",
    )
    parser.add_argument(
        "--address",
        metavar="ADDR",
        help="with --backend ray: the cluster's head (host:port, or ray://host:10001); "
        "default: a private Ray instance on this machine",
    )


def backend_of(args: argparse.Namespace) -> Backend:
    """The `semgrasp.core.parallel.Backend` that ``--backend`` and ``--address`` name."""
    from semgrasp.core.parallel import Backend

    if args.address and args.backend != "ray":
        raise SemgraspError("--address: only with --backend ray")
    return Backend(args.backend, args.address or None)


def print_epoch(line: Mapping[str, Any]) -> None:
    """A training epoch's metrics line on stderr (the engine's ``on_epoch``)."""
    parts = [f"epoch {line['epoch']}/{line['epochs']}", f"loss {line['train_loss']:.4f}"]
    for key, value in (line.get("val") or {}).items():
        if isinstance(value, float):
            parts.append(f"{key} {value:.4f}")
    parts.append(f"{line['seconds']:.1f}s")
    print("  ".join(parts), file=sys.stderr, flush=True)


def batch_progress(loader: Any, label: str) -> Iterator[Any]:
    """`loader`'s batches under a transient progress bar when stderr is a terminal (the
    engine's ``batches``)."""
    if not sys.stderr.isatty():
        yield from loader
        return
    from rich.progress import Progress

    with Progress(transient=True) as progress:
        bar = progress.add_task(label, total=len(loader))
        for batch in loader:
            yield batch
            progress.advance(bar)


@contextlib.contextmanager
def progress_bar(description: str, *, quiet: bool = False) -> Iterator[Callable[[int, int], None]]:
    """A rich progress bar on stderr when it is a terminal (the summary line that every
    command prints says the same in logs); yields ``progress(done, total)`` to call as work
    ends."""
    if quiet or not sys.stderr.isatty():
        yield lambda done, total: None  # and rich not imported: it is start-up time
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    from semgrasp.commands.console import SafeConsole

    bar = Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=SafeConsole(stderr=True),
    )
    task = bar.add_task(description, total=None)

    def progress(done: int, total: int) -> None:
        if not bar.live.is_started:
            bar.start()
        bar.update(task, completed=done, total=total)

    try:
        yield progress
    finally:
        bar.stop()


def training_config(args: Any, load: Callable[..., dict[str, Any]]) -> dict[str, Any]:
    """A `train …` command's config: with ``--resume`` the saved ``runs/<name>/config.yaml``,
    else ``--recipe``; ``KEY=VALUE`` overrides applied; ``--tensorboard`` turns on
    ``train.tensorboard`` (a resumed run started with it keeps it without the flag). `load` is
    the task's config loader (``load(recipe, overrides)`` / ``load(saved=…, overrides=…)``)."""
    if args.resume:
        if not args.name:
            raise SemgraspError("--resume needs the --name of the run to continue")
        saved = Path(args.runs_dir) / args.name / "config.yaml"
        config = load(saved=saved, overrides=args.overrides)
    else:
        config = load(args.recipe, args.overrides)
        if getattr(args, "new_head", False) and not getattr(args, "init", None):
            raise SemgraspError("--new-head needs --init CKPT (the checkpoint to start from)")
        if getattr(args, "init", None):
            config["train"]["init"] = str(args.init)
            config["train"]["new_head"] = bool(getattr(args, "new_head", False))
            for line in inherit_from_checkpoint(config, args):
                if os.environ.get("RANK", "0") == "0":  # once under torchrun
                    print(f"note: {line}", file=sys.stderr)
    if getattr(args, "tensorboard", False):
        config["train"]["tensorboard"] = True
    return config


# The settings a fine-tuning run takes from its --init checkpoint: config key → how to read it
# from the checkpoint. The network's input and view must be those its weights learned.
INHERITED: dict[str, Callable[[Mapping[str, Any]], Any]] = {
    "model.name": lambda checkpoint: checkpoint["builder"],
    "model.options": lambda checkpoint: {
        key: value
        for key, value in (checkpoint.get("model_options") or {}).items()
        if key not in ("backbone_weights", "input_channels")  # replaced / set by the data
    },
    "data.size": lambda checkpoint: checkpoint.get("input_size"),
    **{
        f"data.{key}": (lambda checkpoint, key=key: (checkpoint.get("grasp_view") or {}).get(key))
        for key in (
            "inputs",
            "mask_mode",
            "crop_size",
            "depth_scale",
            "legacy_gt_crop",
            "width_scale",
            "centre_on_mask",
        )
    },
}


# The train flags that set an `INHERITED` key (they win over the checkpoint, as overrides do).
FLAG_KEYS = {
    "mask_mode": ("data.mask_mode", "data.inputs"),
    "legacy_gt_crop": ("data.legacy_gt_crop",),
}


def inherit_from_checkpoint(config: dict[str, Any], args: Any) -> list[str]:
    """Set the `INHERITED` settings of `config` to those of the ``--init`` checkpoint, except
    where the command line sets them (``KEY=VALUE`` overrides; ``--model``); returns one line
    per value that differs from the recipe's. A checkpoint of another task is refused."""
    from semgrasp.models.checkpoint import load_checkpoint
    from semgrasp.models.registry import model_info

    checkpoint = load_checkpoint(args.init)
    wanted = model_info(checkpoint["builder"]).task
    with contextlib.suppress(KeyError):  # an unknown recipe model is reported later
        wanted = model_info(config["model"]["name"]).task
    if checkpoint.get("task") != wanted:
        raise SemgraspError(
            f"--init {args.init}: a {checkpoint.get('task')} checkpoint; this command trains "
            f"{wanted} models"
        )
    if getattr(args, "model", None) and args.model != checkpoint["builder"]:
        raise SemgraspError(
            f"--model {args.model}: --init {args.init} holds a {checkpoint['builder']} (its "
            "weights fit no other model); leave --model out"
        )
    given = [str(text).split("=", 1)[0].strip() for text in args.overrides]
    given += [key for flag, keys in FLAG_KEYS.items() if getattr(args, flag, None) for key in keys]
    lines = []
    for key, read in INHERITED.items():
        value = read(checkpoint)
        section, name = key.split(".")
        if value is None or name not in config[section]:
            continue
        if key in given:
            continue
        if key == "model.options":  # options set on the command line stay
            value = {**value, **{k: config[section][name][k] for k in _given_under(key, given)}}
        elif any(k.startswith(key + ".") for k in given):
            continue
        if config[section][name] != value:
            lines.append(
                f"{key}: {value!r} from --init {args.init} (the recipe has "
                f"{config[section][name]!r}; set {key}=… to override)"
            )
            config[section][name] = value
    return lines


def _given_under(key: str, given: list[str]) -> list[str]:
    """The sub-keys of `key` set on the command line (``model.options.backbone`` → backbone)."""
    return [k[len(key) + 1 :].split(".")[0] for k in given if k.startswith(key + ".")]


def add_init_option(parser: Any) -> None:
    """``--init CKPT`` (start from a checkpoint's weights, ``zoo:NAME`` too) and
    ``--new-head`` (its class layers start afresh for the data's classes)."""
    parser.add_argument(
        "--init",
        metavar="CKPT",
        help="start from this checkpoint's weights, e.g. zoo:grconvnet (fine-tuning); its "
        "model, input size and view settings are kept unless set with KEY=VALUE",
    )
    parser.add_argument(
        "--new-head",
        action="store_true",
        help="with --init: keep every weight but the class-dependent layers, which start "
        "afresh for the data's classes (a lab's own classes)",
    )


def add_tensorboard_option(parser: Any) -> None:
    """``--tensorboard``: the run also writes TensorBoard event files (`training_config`)."""
    parser.add_argument(
        "--tensorboard",
        action="store_true",
        help="also write TensorBoard event files to runs/<name>/tensorboard/ "
        "(train.tensorboard: true; needs pip install 'semgrasp[tensorboard]')",
    )


def run_directory(args: Any, config: dict[str, Any]) -> Path:
    """Names the run in ``config["name"]`` (``--name``, the config's, else the model and the UTC
    time) and returns ``<--runs-dir>/<name>``."""
    if not (args.name or config.get("name")) and int(os.environ.get("WORLD_SIZE", "1")) > 1:
        raise SemgraspError("under torchrun, give the run a --name (every process must agree)")
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%d-%H%M%S")
    config["name"] = args.name or config.get("name") or f"{config['model']['name']}-{stamp}"
    return Path(args.runs_dir) / config["name"]


def zoo_default(value: str | None, name: str) -> str | None:
    """A model option's value: as given; ``none`` for no model; absent, ``zoo:NAME`` when the
    zoo has `name` (`semgrasp zoo list`), else None."""
    from semgrasp.models.pretrained import has_model

    if value is not None:
        return None if value == "none" else value
    return f"zoo:{name}" if has_model(name) else None


def check_training_config(config: dict[str, Any], task: str, command: str) -> None:
    """Refuse, before anything is written, a ``model.name`` that is not registered or is not a
    `task` model, a ``train.device`` this machine does not have, and a ``data.root`` that
    does not exist."""
    from semgrasp.models.registry import list_models, model_info
    from semgrasp.training.distributed import pick_device

    pick_device(str(config["train"].get("device", "auto")))
    name = config["model"]["name"]
    fitting = list_models(task)
    try:
        info = model_info(name)
    except KeyError:
        raise SemgraspError(
            f"--model {name!r}: no such model; `{command}` trains {', '.join(fitting)}"
        ) from None
    if info.task != task:
        raise SemgraspError(
            f"--model {name!r} is a {info.task} model; `{command}` trains {', '.join(fitting)}"
        )
    root = config.get("data", {}).get("root")
    if root and not Path(root).exists():
        raise SemgraspError(f"--data {root}: no such file or folder")
