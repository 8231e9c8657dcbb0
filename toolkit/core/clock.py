"""One clock for every latency semgrasp reports: wall seconds, read after the device's queued
work has finished (``torch.cuda.synchronize`` on a CUDA device), so GPU time counts where it
is spent and not where the next host call happens to wait for it."""

from __future__ import annotations

import time
from typing import Any


def synchronize(device: Any) -> None:
    """Wait for `device`'s queued kernels (a CUDA device; nothing on the CPU)."""
    if getattr(device, "type", str(device)).startswith("cuda"):
        import torch

        torch.cuda.synchronize(device)


def device_clock(device: Any) -> float:
    """`time.perf_counter()` seconds once `device` is idle."""
    synchronize(device)
    return time.perf_counter()
