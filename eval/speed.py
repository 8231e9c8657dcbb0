"""The FPS protocol: how semgrasp times a model (docs/segmentation.md, "Speed: the FPS protocol").

- Fixed input size and batch; random weights are fine (speed does not depend on them).
- The model is in eval mode under ``torch.inference_mode()``; fp32 unless asked otherwise.
- Warm-up iterations first (not timed), then `iterations` timed ones.
- On CUDA, ``torch.cuda.synchronize()`` before every clock read, so queued kernels count.
- Two things are timed, in the **same calls**: **end to end** (an H×W×3 uint8 image →
  normalise → tensor → logits → argmax → uint8 label map on the host) and, inside it,
  **network** (the model stage alone: prepared input tensor → logits). Every call's network
  time is part of its end-to-end time, so end-to-end FPS can never exceed network FPS (the
  median of per-call values keeps that order). Data loading and decoding are outside both.
- Reported: median and p90 seconds per batch and FPS = batch / median; the device, thread
  count, dtype and library versions go into the record.
- Several candidates are timed **alternately** (one iteration each, in rotating order), so a
  change in machine load hits all of them alike; the ratio of medians is reported.
- `fps_target`: the project's speed target (≥ 100 network FPS for the improved model at 512²,
  batch 1) with its verdict, judged only on a GPU.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from semgrasp.core.clock import synchronize as synchronize_device
from semgrasp.core.preprocessing import normalise_image


def count_parameters(model: nn.Module) -> int:
    return sum(parameter.numel() for parameter in model.parameters())


def count_flops(model: nn.Module, size: tuple[int, int], batch: int = 1) -> int:
    """FLOPs of one forward pass (torch.utils.flop_counter: a multiply-add counts 2)."""
    from torch.utils.flop_counter import FlopCounterMode

    device = next(model.parameters()).device
    with torch.inference_mode(), FlopCounterMode(display=False) as counter:
        model(torch.zeros(batch, 3, *size, device=device))
    return int(counter.get_total_flops())


@dataclass
class Candidate:
    """One thing to time, as the three stages of one end-to-end call: `prepare()` (uint8
    images → model input), `network(x)` (→ logits), `finish(y)` (→ uint8 label map on the
    host)."""

    name: str
    prepare: Callable[[], Any]
    network: Callable[[Any], Any]
    finish: Callable[[Any], Any]


@dataclass(frozen=True)
class Speedups:
    """What the eager path may turn on (`semgrasp bench model`; for GPUs): `amp` autocast to
    ``bfloat16`` or ``float16`` (None: off), `channels_last` memory format for the model and
    its input, `compile` the model with ``torch.compile`` (compiled during the warm-up)."""

    amp: str | None = None
    channels_last: bool = False
    compile: bool = False

    def to_json(self) -> dict[str, Any]:
        return {"amp": self.amp, "channels_last": self.channels_last, "compile": self.compile}


def torch_candidate(
    name: str,
    model: nn.Module,
    images: np.ndarray,
    device: torch.device,
    dtype: torch.dtype,
    speedups: Speedups = Speedups(),
) -> Candidate:
    import contextlib

    model = model.eval().to(device=device, dtype=dtype)
    memory = torch.channels_last if speedups.channels_last else torch.contiguous_format
    model = model.to(memory_format=memory)
    run = torch.compile(model) if speedups.compile else model
    autocast = (
        (lambda: torch.autocast(device.type, dtype=getattr(torch, speedups.amp)))
        if speedups.amp
        else contextlib.nullcontext
    )

    def prepare() -> torch.Tensor:
        tensor = torch.from_numpy(normalise_image(images)).to(device=device, dtype=dtype)
        return tensor.contiguous(memory_format=memory)

    def network(tensor: torch.Tensor) -> torch.Tensor:
        with torch.inference_mode(), autocast():
            return run(tensor)

    def finish(logits: torch.Tensor) -> np.ndarray:
        return logits.argmax(1).to(torch.uint8).cpu().numpy()

    return Candidate(name, prepare, network, finish)


def onnx_candidate(
    name: str, session: Callable[[np.ndarray], np.ndarray], images: np.ndarray
) -> Candidate:
    return Candidate(
        name,
        lambda: normalise_image(images),
        session,
        lambda logits: logits.argmax(1).astype(np.uint8),
    )


def _stats(seconds: list[float], batch: int) -> dict[str, float]:
    values = np.asarray(seconds)
    median = float(np.median(values))
    return {
        "median_s": median,
        "p90_s": float(np.percentile(values, 90)),
        "mean_s": float(values.mean()),
        "min_s": float(values.min()),
        "fps": batch / median,
        "iterations": len(seconds),
    }


def _call(candidate: Candidate) -> Any:
    return candidate.finish(candidate.network(candidate.prepare()))


def time_alternately(
    candidates: list[Candidate],
    *,
    batch: int,
    warmup: int = 5,
    iterations: int = 30,
    synchronize: Callable[[], None] = lambda: None,
) -> dict[str, dict[str, dict[str, float]]]:
    """Time every candidate's end-to-end calls and their network stage, interleaved (one call
    each, in rotating order); stats per candidate: ``{"network": …, "end_to_end": …}``."""
    results: dict[str, dict[str, list[float]]] = {
        c.name: {"network": [], "end_to_end": []} for c in candidates
    }
    for _ in range(warmup):
        for candidate in candidates:
            _call(candidate)
    synchronize()
    for step in range(iterations):
        shift = step % len(candidates)
        for candidate in candidates[shift:] + candidates[:shift]:
            synchronize()
            start = time.perf_counter()
            prepared = candidate.prepare()
            synchronize()
            network_start = time.perf_counter()
            logits = candidate.network(prepared)
            synchronize()
            network_end = time.perf_counter()
            candidate.finish(logits)
            synchronize()
            end = time.perf_counter()
            results[candidate.name]["network"].append(network_end - network_start)
            results[candidate.name]["end_to_end"].append(end - start)
    return {
        name: {mode: _stats(seconds, batch) for mode, seconds in modes.items()}
        for name, modes in results.items()
    }


def environment(device: torch.device, threads: int, dtype: torch.dtype) -> dict[str, Any]:
    """Where and how the timing ran: device name, threads, dtype, library versions."""
    from semgrasp.core.records import device_facts

    facts: dict[str, Any] = {
        **device_facts(device),
        "threads": threads,
        "dtype": str(dtype).replace("torch.", ""),
        "versions": {"torch": torch.__version__, "numpy": np.__version__},
    }
    try:
        import onnxruntime

        facts["versions"]["onnxruntime"] = onnxruntime.__version__
    except ImportError:
        pass
    return facts


def synchronizer(device: torch.device) -> Callable[[], None]:
    return lambda: synchronize_device(device)


@dataclass
class ModelSpec:
    """A model to time: registered `name`, builder `options`, `runtime` ``eager`` or ``onnx``."""

    name: str
    options: dict[str, Any]
    runtime: str = "eager"

    @property
    def label(self) -> str:
        extra = ",".join(f"{k}={v}" for k, v in sorted(self.options.items()))
        return f"{self.name}[{extra}]" if extra else self.name


def benchmark(
    specs: list[ModelSpec],
    *,
    num_classes: int = 21,
    size: tuple[int, int] = (512, 512),
    batch: int = 1,
    device: str = "cpu",
    threads: int | None = None,
    warmup: int = 5,
    iterations: int = 30,
    dtype: str = "float32",
    work_dir: str | None = None,
    seed: int = 0,
    speedups: Speedups = Speedups(),
) -> dict[str, Any]:
    """Time `specs` alternately under the FPS protocol; returns the record's fields.
    `speedups` apply to the eager candidates.

    ONNX candidates are exported from the same eager model (same weights) into `work_dir`
    (a temporary folder when None) and run by onnxruntime on the CPU with `threads` threads.
    """
    import tempfile

    from semgrasp.models import build_model

    torch_device = torch.device(device)
    if threads:
        torch.set_num_threads(threads)
    threads = torch.get_num_threads()
    torch_dtype = getattr(torch, dtype)
    torch.manual_seed(seed)
    images = np.random.default_rng(seed).integers(0, 256, (batch, *size, 3), dtype=np.uint8)
    candidates, models, facts = [], {}, []
    with tempfile.TemporaryDirectory(dir=work_dir) as scratch:
        for index, spec in enumerate(specs):
            key = (spec.name, tuple(sorted(spec.options.items())))
            if key not in models:
                models[key] = build_model(spec.name, num_classes=num_classes, **spec.options).eval()
            model = models[key]
            label = spec.label if spec.runtime == "eager" else f"{spec.label}@{spec.runtime}"
            if label in (c.name for c in candidates):
                label = f"{label}#{index}"
            facts.append(
                {
                    "label": label,
                    "model": spec.name,
                    "options": spec.options,
                    "runtime": spec.runtime,
                    "params": count_parameters(model),
                    "flops": count_flops(model, size, batch),
                }
            )
            if spec.runtime == "eager":
                candidates.append(
                    torch_candidate(label, model, images, torch_device, torch_dtype, speedups)
                )
            elif spec.runtime == "onnx":
                from semgrasp.models.export import OnnxModel, export_onnx

                path = export_onnx(
                    model, f"{scratch}/{index}.onnx", size=size, batch=batch, dynamic=False
                )
                candidates.append(onnx_candidate(label, OnnxModel(path, threads=threads), images))
            else:
                raise ValueError(f"unknown runtime {spec.runtime!r} (eager, onnx)")
        timings = time_alternately(
            candidates,
            batch=batch,
            warmup=warmup,
            iterations=iterations,
            synchronize=synchronizer(torch_device),
        )
    for fact in facts:
        fact["timing"] = timings[fact["label"]]
    result: dict[str, Any] = {
        "protocol": {
            "size": list(size),
            "batch": batch,
            "warmup": warmup,
            "iterations": iterations,
            "alternated": len(specs) > 1,
            "timed": {
                "network": "prepared input tensor → logits (the model stage of each "
                "end-to-end call)",
                "end_to_end": "uint8 image → normalise → logits → argmax → uint8 map on host",
                "same_calls": True,
            },
            "num_classes": num_classes,
            "weights": "random (speed does not depend on them)",
            "speedups": speedups.to_json(),
        },
        "environment": environment(torch_device, threads, torch_dtype),
        "models": facts,
    }
    if len(facts) == 2:
        first, second = (f["timing"] for f in facts)
        result["ratio"] = {
            mode: first[mode]["fps"] / second[mode]["fps"] for mode in ("network", "end_to_end")
        }
        result["ratio_of"] = f"{facts[0]['label']} FPS / {facts[1]['label']} FPS"
    return result


TARGET_FPS = 100.0  # improved DeepLabV3+, 512², batch 1, an H100-class GPU


def fps_target(fields: dict[str, Any], device: str) -> dict[str, Any] | None:
    """The FPS target for the improved model at 512², batch 1, on a GPU, with its verdict
    (None where the run is not that case)."""
    protocol = fields["protocol"]
    if protocol["size"] != [512, 512] or protocol["batch"] != 1:
        return None
    improved = [f for f in fields["models"] if f["model"] == "improved_deeplabv3plus"]
    if not improved:
        return None
    fps = improved[0]["timing"]["network"]["fps"]
    on_gpu = device.startswith("cuda")
    return {
        "fps": TARGET_FPS,
        "model": "improved_deeplabv3plus",
        "applies_to": "512², batch 1, an H100-class GPU",
        "measured_fps": fps,
        "met": (fps >= TARGET_FPS) if on_gpu else None,
        "note": None if on_gpu else "run on the CPU: the target is for a GPU",
    }
