"""The one training engine every semgrasp model trains through.

The engine knows nothing about segmentation, grasps or boxes: a `Task` supplies the model, the
datasets, the loss and the metric, and the engine does the rest — phases (with frozen
modules and their own batch size), SGD/AdamW with a cosine schedule, seeds, AMP on CUDA,
DistributedDataParallel under torchrun, a progress bar, the run directory and checkpoints.

Run directory (``runs/<name>/``):

- ``config.yaml``: the resolved configuration the run used
- ``metrics.jsonl``: one JSON line per epoch (phase, lr, train loss, validation metrics, time)
- ``checkpoints/last.pt`` after every epoch, ``checkpoints/best.pt`` at the best monitored
  validation value (see `semgrasp.models.checkpoint` for their content)
- ``tensorboard/`` with ``train.tensorboard: true`` (``--tensorboard``): TensorBoard event
  files, one value per epoch (global step = the epoch number, from 1): ``train/loss``,
  ``train/lr``, ``time/epoch_seconds``, ``val/<metric>`` for every number of the metric's
  summary, and ``preview/<tag>`` images of the first ``train.tensorboard_images`` validation
  items from the task's optional ``preview`` method. Needs the ``tensorboard`` extra.

``resume=True`` continues from ``checkpoints/last.pt``: model, optimizer, AMP scaler, epoch
and step come back, and since every random choice is seeded from (seed, epoch), a resumed run
computes what the uninterrupted run would have (on the same device and thread count). A
resumed run's TensorBoard events go to a new file in the same folder, which hides what an
earlier file holds from the resumed epoch on (TensorBoard's purge step), so the curves
continue from the checkpoint's epoch.
"""

from __future__ import annotations

import contextlib
import json
import math
import random
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
import yaml
from torch import nn
from torch.utils.data import DataLoader, Dataset, DistributedSampler, Subset

from semgrasp.core.atomic import atomic_write_text, remove_stale_temporaries
from semgrasp.core.errors import SemgraspError
from semgrasp.core.locks import folder_lock
from semgrasp.core.ownership import note_written
from semgrasp.eval.metric import Metric
from semgrasp.models.checkpoint import load_checkpoint, load_weights, save_checkpoint
from semgrasp.training.distributed import (
    Distributed,
    all_reduce_sum,
    barrier,
    init_distributed,
    pick_device,
    shard_indices,
    shutdown,
)

TRAIN_DEFAULTS: dict[str, Any] = {
    "phases": [{"epochs": 1, "batch_size": 8, "freeze": []}],
    "optimizer": {"name": "sgd", "lr": 0.007, "momentum": 0.9, "weight_decay": 1e-4},
    "schedule": {"name": "cosine", "min_lr": 0.0},
    "seed": 0,
    "amp": True,
    "device": "auto",
    "num_workers": 0,
    "grad_clip": None,
    "monitor": None,
    "monitor_mode": "max",
    "init": None,  # a checkpoint (or zoo:NAME) of the same model to start from: fine-tuning
    "new_head": False,  # with init: the class-dependent layers start afresh for the data's classes
    "tensorboard": False,  # TensorBoard event files in runs/<name>/tensorboard/
    "tensorboard_images": 4,  # validation items shown as preview images each epoch (0: none)
}
TENSORBOARD_INSTALL = "pip install 'semgrasp[tensorboard]'"
# the shipped recipes, <task>-<name>.yaml (`semgrasp.core.config.task_config`)
RECIPES = resources.files("semgrasp.training") / "recipes"


class Task(Protocol):
    """The task interface: everything the engine does not know about a model.

    `class_names` are the classes the model is trained on (``[_background_, …]``; empty for a
    model without classes), `train_source` / `val_source` the `Sample` sources behind the
    datasets: when a checkpoint to start from lists the same classes in another order, the
    engine sets `class_names` to the checkpoint's and wraps the sources so their samples carry
    its ids (`semgrasp.datasets.class_matching.MatchedSource`)."""

    name: str
    class_names: list[str]
    train_source: Any
    val_source: Any

    def build_model(self, num_classes: int | None = None) -> nn.Module:
        """The model for `class_names` (or for `num_classes` classes, to find its class
        layers)."""
        ...

    def train_dataset(self) -> Dataset: ...

    def val_dataset(self) -> Dataset | None: ...

    def forward(self, model: nn.Module, batch: Any, device: torch.device) -> tuple[Any, Any]:
        """Move `batch` to `device`, run `model`; returns (outputs, targets)."""
        ...

    def loss(self, outputs: Any, targets: Any) -> torch.Tensor: ...

    def new_metric(self) -> Metric: ...

    def update_metric(self, metric: Metric, outputs: Any, targets: Any) -> None: ...

    def checkpoint_fields(self) -> dict[str, Any]:
        """``builder``, ``model_options``, ``classes`` (and anything else worth keeping)."""
        ...

    # Optional (the engine looks it up with getattr; a task without it logs no images):
    # def preview(self, model, batch, device) -> list[tuple[str, np.ndarray]]
    #     `model` (in eval mode, under no_grad) on a batch of the first validation items;
    #     returns (tag, H×W×3 uint8 RGB picture) pairs for TensorBoard, ``preview/<tag>``.


@dataclass
class RunPaths:
    root: Path

    @property
    def config(self) -> Path:
        return self.root / "config.yaml"

    @property
    def metrics(self) -> Path:
        return self.root / "metrics.jsonl"

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def last(self) -> Path:
        return self.checkpoints / "last.pt"

    @property
    def best(self) -> Path:
        return self.checkpoints / "best.pt"

    @property
    def tensorboard(self) -> Path:
        return self.root / "tensorboard"


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)  # noqa: NPY002 - third-party code draws from the global state
    torch.manual_seed(seed)


def cosine_lr(base: float, minimum: float, progress: float) -> float:
    """Cosine decay from `base` at progress 0 to `minimum` at progress 1."""
    return minimum + (base - minimum) * 0.5 * (1.0 + math.cos(math.pi * min(progress, 1.0)))


def _phase_plan(phases: list[Mapping[str, Any]]) -> list[tuple[int, Mapping[str, Any]]]:
    """(phase index, phase) for every epoch of the run, in order."""
    plan = []
    for index, phase in enumerate(phases):
        epochs = int(phase.get("epochs", 0))
        if epochs < 1 or int(phase.get("batch_size", 0)) < 1:
            raise SemgraspError(f"train.phases[{index}]: epochs and batch_size must be ≥ 1")
        plan += [(index, phase)] * epochs
    if not plan:
        raise SemgraspError("train.phases: at least one phase is needed")
    return plan


def _build_optimizer(model: nn.Module, options: Mapping[str, Any]) -> torch.optim.Optimizer:
    name = str(options.get("name", "sgd")).lower()
    parameters = list(model.parameters())
    lr = float(options["lr"])
    decay = float(options.get("weight_decay", 0.0))
    if name == "sgd":
        return torch.optim.SGD(
            parameters, lr=lr, momentum=float(options.get("momentum", 0.9)), weight_decay=decay
        )
    if name == "adamw":
        return torch.optim.AdamW(parameters, lr=lr, weight_decay=decay)
    raise SemgraspError(f"train.optimizer.name: unknown optimizer {name!r} (sgd, adamw)")


def _freeze(model: nn.Module, names: list[str]) -> list[nn.Module]:
    """Freeze the named sub-modules (no gradients; norm layers kept in eval mode)."""
    frozen = []
    for name in names:
        try:
            module = model.get_submodule(name)
        except AttributeError as error:
            raise SemgraspError(
                f"train.phases: the model has no module {name!r} to freeze"
            ) from error
        frozen.append(module)
    for parameter in model.parameters():
        parameter.requires_grad_(True)
    for module in frozen:
        for parameter in module.parameters():
            parameter.requires_grad_(False)
    return frozen


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    return value


def summary_writer_class() -> type:
    """`torch.utils.tensorboard.SummaryWriter`, or `SemgraspError` saying how to install it."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        raise SemgraspError(
            "train.tensorboard (--tensorboard) needs the tensorboard package: "
            f"{TENSORBOARD_INSTALL}"
        ) from None
    return SummaryWriter


def _number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def scalar_values(values: Mapping[str, Any], prefix: str) -> dict[str, float]:
    """``{prefix/key: number}`` for every finite number in `values`: nested mappings as
    ``prefix/key/sub``, a list of mappings with a ``name`` (per-class rows) as
    ``prefix/key/<name>/sub``; booleans, None (a NaN in JSON), text and other lists are left
    out."""
    scalars: dict[str, float] = {}
    for key, value in values.items():
        tag = f"{prefix}/{key}"
        if isinstance(value, Mapping):
            scalars.update(scalar_values(value, tag))
        elif (
            isinstance(value, list)
            and value
            and all(isinstance(row, Mapping) and "name" in row for row in value)
        ):
            for row in value:
                numbers = {k: v for k, v in row.items() if k not in ("name", "class")}
                scalars.update(scalar_values(numbers, f"{tag}/{row['name']}"))
        elif _number(value) and math.isfinite(float(value)):
            scalars[tag] = float(value)
    return scalars


class _Board:
    """Rank 0's TensorBoard writer of a run: per-epoch scalars and the task's previews."""

    def __init__(self, folder: Path, first_epoch: int, images: int) -> None:
        writer_class = summary_writer_class()
        folder.mkdir(parents=True, exist_ok=True)
        before = set(folder.iterdir())
        # purge_step: events an earlier file holds from this epoch on (written after the last
        # checkpoint by a killed run) are hidden, so a resumed run's curves do not double back.
        self.writer = writer_class(str(folder), purge_step=first_epoch if first_epoch > 1 else None)
        for path in sorted(set(folder.iterdir()) - before):
            note_written(path)
        self.images = images

    def log(self, line: Mapping[str, Any], pictures: list[tuple[str, np.ndarray]]) -> None:
        epoch = int(line["epoch"])
        scalars = {
            "train/loss": line["train_loss"],
            "train/lr": line["lr"],
            "time/epoch_seconds": line["seconds"],
            **scalar_values(line.get("val") or {}, "val"),
        }
        for tag, value in scalars.items():
            if _number(value) and math.isfinite(float(value)):
                self.writer.add_scalar(tag, float(value), epoch)
        for tag, picture in pictures:
            self.writer.add_image(f"preview/{tag}", picture, epoch, dataformats="HWC")
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


def class_layers(task: Task) -> list[str]:
    """The state-dict keys of `task`'s model whose shapes follow the class count (its class
    head): those of a model built for one class more that differ in shape."""
    if not task.class_names:
        return []
    ours = task.build_model().state_dict()
    wider = task.build_model(num_classes=len(task.class_names) + 1).state_dict()
    return [key for key, tensor in ours.items() if tuple(wider[key].shape) != tuple(tensor.shape)]


def init_weights(
    model: nn.Module,
    checkpoint: Mapping[str, Any],
    path: str,
    *,
    fresh: Sequence[str] = (),
) -> dict[str, Any]:
    """Load `checkpoint`'s weights (read from `path`) into `model` (fine-tuning), except the
    `fresh` keys, which keep the model's new initialisation; every other shape must agree.
    Returns what the run's checkpoints record about it (``init``)."""
    state = model.state_dict()
    weights = {key: value for key, value in checkpoint["state_dict"].items() if key not in fresh}
    load_weights(model, {**weights, **{key: state[key] for key in fresh}}, path)
    return {
        "checkpoint": str(path),
        "new_head": bool(fresh),
        "fresh": list(fresh),
        "classes": list(checkpoint.get("classes") or []),
    }


class Engine:
    """Train a `Task` under a config (`TRAIN_DEFAULTS` layout under the ``train`` key).

    The engine writes nothing to the terminal: `on_epoch(line)` receives each epoch's metrics
    line (what ``metrics.jsonl`` gets) and `batches(loader, label)` may wrap an epoch's loader
    (a progress bar), both on the main process only; the train commands pass
    `semgrasp.commands.arguments.print_epoch` and `batch_progress`."""

    def __init__(
        self,
        config: Mapping[str, Any],
        task: Task,
        run_dir: str | Path,
        *,
        on_epoch: Callable[[Mapping[str, Any]], None] | None = None,
        batches: Callable[[DataLoader, str], Iterable[Any]] | None = None,
    ) -> None:
        self.on_epoch = on_epoch
        self.batches = batches
        self.config = dict(config)
        self.train_config = {**TRAIN_DEFAULTS, **dict(config.get("train", {}))}
        self.task = task
        self.paths = RunPaths(Path(run_dir))
        self.device = pick_device(str(self.train_config["device"]))
        self.dist: Distributed = init_distributed(self.device)
        if self.dist.enabled:
            self.device = pick_device(str(self.train_config["device"]), self.dist.local_rank)
        self.amp = bool(self.train_config["amp"]) and self.device.type == "cuda"
        self.init_facts: dict[str, Any] | None = None  # the checkpoints' ``init`` (fine-tuning)

    # ----------------------------------------------------------------------------------------
    def fit(self, *, resume: bool = False) -> dict[str, Any]:
        """Train to the end of the last phase; returns the last epoch's metrics line."""
        # One writer per run folder: a second `train --resume` of the same run is refused.
        lock = folder_lock(self.paths.root) if self.dist.is_main else contextlib.nullcontext()
        try:
            if self.train_config.get("tensorboard"):
                summary_writer_class()  # every rank, before anything is written
            with lock:
                return self._fit(resume)
        finally:
            shutdown(self.dist)

    def _fit(self, resume: bool) -> dict[str, Any]:
        plan = _phase_plan(list(self.train_config["phases"]))
        seed = int(self.train_config["seed"])
        # Every rank checks (so none waits at the barrier for one that gave up).
        if resume and not self.paths.last.exists():
            raise SemgraspError(f"{self.paths.last}: nothing to resume (no last checkpoint)")
        if not resume and (self.paths.last.exists() or self.paths.metrics.exists()):
            raise SemgraspError(
                f"{self.paths.root}: a run is already there; pass --resume to continue it, "
                "or another --name"
            )
        seed_everything(seed)
        start = self.paths.last if resume else self.train_config.get("init")
        checkpoint = None
        if start:  # on the CPU: the weights are copied into the model, then it is dropped
            checkpoint = load_checkpoint(start, map_location="cpu")
        new_head = not resume and bool(self.train_config.get("new_head"))
        if new_head and not start:
            raise SemgraspError("--new-head needs --init CKPT (the checkpoint to start from)")
        fresh = class_layers(self.task) if new_head else []
        if new_head and not fresh:
            raise SemgraspError(
                f"--new-head: {self.config['model']['name']} has no class layers to start afresh"
            )
        if checkpoint is not None and not new_head:
            self._pair_classes(checkpoint, start, resume)
        seed_everything(seed)
        model = self.task.build_model().to(self.device)
        optimizer = _build_optimizer(model, self.train_config["optimizer"])
        scaler = torch.amp.GradScaler("cuda", enabled=self.amp)
        start_epoch, step, best = 0, 0, None
        if resume:
            start_epoch, step, best = self._restore(model, optimizer, scaler, checkpoint)
            self.init_facts = checkpoint.get("init")
        elif checkpoint is not None:
            self.init_facts = init_weights(model, checkpoint, str(start), fresh=fresh)
        del checkpoint

        train_set = self.task.train_dataset()
        val_set = self.task.val_dataset()
        # the run folder only once the model and data are known to work: a mistake leaves none
        if not resume and self.dist.is_main:
            self._start_run_dir()
        board = None
        if self.train_config.get("tensorboard") and self.dist.is_main and start_epoch < len(plan):
            images = int(self.train_config.get("tensorboard_images") or 0)
            board = _Board(self.paths.tensorboard, start_epoch + 1, images)
        try:
            barrier(self.dist)
            return self._epochs(
                model,
                optimizer,
                scaler,
                (train_set, val_set),
                plan,
                (start_epoch, step, best),
                board,
            )
        finally:
            if board is not None:
                board.close()

    def _epochs(
        self,
        model: nn.Module,
        optimizer: torch.optim.Optimizer,
        scaler: torch.amp.GradScaler,
        datasets: tuple[Dataset, Dataset | None],
        plan: list[tuple[int, Mapping[str, Any]]],
        start: tuple[int, int, float | None],
        board: _Board | None,
    ) -> dict[str, Any]:
        """The epochs from `start` (epoch, step, best value) to the end of `plan`."""
        seed = int(self.train_config["seed"])
        train_set, val_set = datasets
        start_epoch, step, best = start
        last_line: dict[str, Any] = {}
        wrapped: nn.Module = model
        current_phase = None
        for epoch in range(start_epoch, len(plan)):
            phase_index, phase = plan[epoch]
            if phase_index != current_phase:
                frozen = _freeze(model, list(phase.get("freeze", [])))
                wrapped = self._wrap(model)
                current_phase = phase_index
            started = time.perf_counter()
            seed_everything(seed + 1000 * epoch + self.dist.rank)
            train_loss, step = self._train_epoch(
                wrapped, model, frozen, optimizer, scaler, train_set, phase, epoch, len(plan), step
            )
            line: dict[str, Any] = {
                "epoch": epoch + 1,
                "epochs": len(plan),
                "phase": phase_index,
                "step": step,
                "lr": optimizer.param_groups[0]["lr"],
                "train_loss": train_loss,
            }
            if val_set is not None:
                line["val"] = self._validate(model, val_set, int(phase["batch_size"]))
            line["seconds"] = time.perf_counter() - started
            if board is not None:  # before the checkpoint: a kill between the two is purged
                board.log(line, self._preview(model, val_set, board.images))
            best = self._end_epoch(model, optimizer, scaler, line, epoch + 1, step, best)
            last_line = line
        return last_line

    # ----------------------------------------------------------------------------------------
    def _start_run_dir(self) -> None:
        self.paths.checkpoints.mkdir(parents=True, exist_ok=True)
        atomic_write_text(
            self.paths.config, yaml.safe_dump(_jsonable(self.config), sort_keys=False)
        )

    def _pair_classes(self, checkpoint: Mapping[str, Any], start: Any, resume: bool) -> None:
        """Pair the checkpoint's classes with the training data's by name
        (`semgrasp.core.class_match`): another order trains in the checkpoint's ids (the
        sources relabeled), another set is refused."""
        from semgrasp.core.class_match import match_classes
        from semgrasp.datasets.class_matching import MatchedSource

        theirs = list(checkpoint.get("classes") or [])
        ours = list(self.task.class_names or [])
        if not theirs and not ours:
            return
        if resume:
            what = f"the run's checkpoint {start}"
            hint = "the run was trained on them; start a new run (--init CKPT --new-head)"
        else:
            what = f"--init {start}"
            hint = "add --new-head to start the class layers afresh for the data's classes"
        match = match_classes(
            theirs, ours, expected_from=what, found_from="the training data", hint=hint
        )
        if not match.identical:
            self.task.class_names = list(match.expected)
            self.task.train_source = MatchedSource(self.task.train_source, match)
            if self.task.val_source is not None:
                self.task.val_source = MatchedSource(self.task.val_source, match)

    def _restore(
        self,
        model: nn.Module,
        optimizer: torch.optim.Optimizer,
        scaler: torch.amp.GradScaler,
        checkpoint: Mapping[str, Any],
    ) -> tuple[int, int, float | None]:
        load_weights(model, checkpoint["state_dict"], self.paths.last)
        if "optimizer" in checkpoint:
            try:
                optimizer.load_state_dict(checkpoint["optimizer"])
            except (ValueError, KeyError, RuntimeError) as error:
                raise SemgraspError(
                    f"{self.paths.last}: the optimizer state does not fit this run's optimizer "
                    f"({error}); resume with the config the run was started with"
                ) from None
        if checkpoint.get("scaler"):
            scaler.load_state_dict(checkpoint["scaler"])
        epoch = int(checkpoint["epoch"])
        if self.dist.is_main:
            remove_stale_temporaries(self.paths.root)
            self._truncate_metrics(epoch)
        return epoch, int(checkpoint.get("step", 0)), checkpoint.get("best")

    def _truncate_metrics(self, epoch: int) -> None:
        """Keep the metrics lines of the epochs the checkpoint holds (drop a torn last line)."""
        if not self.paths.metrics.exists():
            return
        kept = []
        for text in self.paths.metrics.read_text(encoding="utf-8").splitlines():
            with contextlib.suppress(json.JSONDecodeError):
                if json.loads(text).get("epoch", 0) <= epoch:
                    kept.append(text)
        atomic_write_text(self.paths.metrics, "".join(f"{text}\n" for text in kept))

    def _wrap(self, model: nn.Module) -> nn.Module:
        if not self.dist.enabled:
            return model
        from torch.nn.parallel import DistributedDataParallel

        ids = [self.device.index] if self.device.type == "cuda" else None
        return DistributedDataParallel(model, device_ids=ids)

    def _loader(self, dataset: Dataset, batch_size: int, epoch: int, shuffle: bool) -> DataLoader:
        workers = int(self.train_config["num_workers"])
        if hasattr(dataset, "set_epoch"):
            dataset.set_epoch(epoch)
        sampler = None
        generator = torch.Generator().manual_seed(int(self.train_config["seed"]) + epoch)
        if shuffle and self.dist.enabled:
            sampler = DistributedSampler(
                dataset, seed=int(self.train_config["seed"]), drop_last=True
            )
            sampler.set_epoch(epoch)
        return DataLoader(
            dataset,
            batch_size=batch_size,
            shuffle=shuffle and sampler is None,
            sampler=sampler,
            generator=generator,
            num_workers=workers,
            drop_last=shuffle,  # batch norm needs more than one value per channel
            pin_memory=self.device.type == "cuda",
        )

    def _train_epoch(
        self,
        wrapped: nn.Module,
        model: nn.Module,
        frozen: list[nn.Module],
        optimizer: torch.optim.Optimizer,
        scaler: torch.amp.GradScaler,
        dataset: Dataset,
        phase: Mapping[str, Any],
        epoch: int,
        epochs: int,
        step: int,
    ) -> tuple[float, int]:
        loader = self._loader(dataset, int(phase["batch_size"]), epoch, shuffle=True)
        if len(loader) == 0:
            raise SemgraspError(
                f"the training set ({len(dataset)} items) is smaller than one batch "
                f"({phase['batch_size']} per process)"
            )
        wrapped.train()
        for module in frozen:
            module.eval()
        options = self.train_config["optimizer"]
        schedule = self.train_config["schedule"]
        clip = self.train_config["grad_clip"]
        total, count = 0.0, 0
        for index, batch in self._progress(loader, f"epoch {epoch + 1}/{epochs}"):
            lr = float(options["lr"])
            if schedule.get("name", "cosine") == "cosine":
                progress = (epoch + index / len(loader)) / epochs
                lr = cosine_lr(lr, float(schedule.get("min_lr", 0.0)), progress)
            for group in optimizer.param_groups:
                group["lr"] = lr
            with torch.autocast("cuda", dtype=torch.float16, enabled=self.amp):
                outputs, targets = self.task.forward(wrapped, batch, self.device)
                loss = self.task.loss(outputs, targets)
            if not torch.isfinite(loss):
                raise SemgraspError(f"epoch {epoch + 1}, batch {index}: the loss is {loss.item()}")
            optimizer.zero_grad(set_to_none=True)
            scaler.scale(loss).backward()
            if clip:
                scaler.unscale_(optimizer)
                nn.utils.clip_grad_norm_(model.parameters(), float(clip))
            scaler.step(optimizer)
            scaler.update()
            step += 1
            total += float(loss.detach()) * len(targets)
            count += len(targets)
        sums = all_reduce_sum(
            {"loss": np.array([total]), "count": np.array([count], np.int64)},
            self.dist,
            self.device,
        )
        return float(sums["loss"][0] / max(int(sums["count"][0]), 1)), step

    @torch.no_grad()
    def _preview(
        self, model: nn.Module, dataset: Dataset | None, count: int
    ) -> list[tuple[str, np.ndarray]]:
        """The task's preview pictures of the first `count` validation items (none without a
        ``preview`` method, a validation set or a count)."""
        preview = getattr(self.task, "preview", None)
        if preview is None or dataset is None or count < 1 or len(dataset) == 0:
            return []
        model.eval()
        items = Subset(dataset, range(min(count, len(dataset))))
        # a generator of its own: the global random state stays as training left it
        loader = DataLoader(items, batch_size=len(items), generator=torch.Generator())
        batch = next(iter(loader))
        with torch.autocast("cuda", dtype=torch.float16, enabled=self.amp):
            pictures = preview(model, batch, self.device)
        return [(str(tag), np.ascontiguousarray(picture, np.uint8)) for tag, picture in pictures]

    @torch.no_grad()
    def _validate(self, model: nn.Module, dataset: Dataset, batch_size: int) -> dict[str, Any]:
        model.eval()
        metric = self.task.new_metric()
        shard = Subset(dataset, shard_indices(len(dataset), self.dist))
        loader = DataLoader(
            shard,
            batch_size=batch_size,
            shuffle=False,
            num_workers=int(self.train_config["num_workers"]),
        )
        for batch in loader:
            with torch.autocast("cuda", dtype=torch.float16, enabled=self.amp):
                outputs, targets = self.task.forward(model, batch, self.device)
            self.task.update_metric(metric, outputs, targets)
        metric.load_state_dict(all_reduce_sum(metric.state_dict(), self.dist, self.device))
        return _jsonable(metric.summary())

    def _end_epoch(
        self,
        model: nn.Module,
        optimizer: torch.optim.Optimizer,
        scaler: torch.amp.GradScaler,
        line: dict[str, Any],
        epoch: int,
        step: int,
        best: float | None,
    ) -> float | None:
        monitor = self.train_config["monitor"]
        value = (line.get("val") or {}).get(monitor) if monitor else None
        improved = value is not None and (
            best is None
            or (value > best if self.train_config["monitor_mode"] == "max" else value < best)
        )
        if improved:
            best = value
        if self.dist.is_main:
            fields = {
                **self.task.checkpoint_fields(),
                "init": self.init_facts,
                "config": _jsonable(self.config),
                "state_dict": model.state_dict(),
                "metrics": _jsonable(line),
                "epoch": epoch,
                "step": step,
                "best": best,
            }
            if improved:
                save_checkpoint(self.paths.best, **fields)
            save_checkpoint(
                self.paths.last,
                **fields,
                optimizer=optimizer.state_dict(),
                scaler=scaler.state_dict() if self.amp else None,
            )
            first = not self.paths.metrics.exists()
            with open(self.paths.metrics, "a", encoding="utf-8") as handle:
                handle.write(json.dumps(_jsonable(line)) + "\n")
            if first:
                note_written(self.paths.metrics)
            if self.on_epoch is not None:
                self.on_epoch(line)
        barrier(self.dist)
        return best

    # ----------------------------------------------------------------------------------------
    def _progress(self, loader: DataLoader, label: str) -> Iterator[tuple[int, Any]]:
        if self.batches is None or not self.dist.is_main:
            return enumerate(loader)
        return enumerate(self.batches(loader, label))
