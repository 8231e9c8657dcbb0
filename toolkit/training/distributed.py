"""DistributedDataParallel plumbing for the training engine (torchrun on one or many machines).

Under ``torchrun`` (``WORLD_SIZE`` > 1 in the environment) the process group is started with
NCCL when the process has a CUDA device and gloo on the CPU. Without torchrun everything is a
no-op and the run is a single process. Rank 0 alone writes files.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import torch
import torch.distributed as dist


@dataclass(frozen=True)
class Distributed:
    rank: int = 0
    world_size: int = 1
    local_rank: int = 0

    @property
    def enabled(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def pick_device(requested: str, local_rank: int = 0) -> torch.device:
    """``auto`` → the local CUDA device when there is one, else the CPU."""
    from semgrasp.core.errors import SemgraspError

    if requested == "auto":
        requested = "cuda" if torch.cuda.is_available() else "cpu"
    try:
        device = torch.device(requested)
    except RuntimeError:
        raise SemgraspError(
            f"--device {requested!r}: not a device (auto, cpu, cuda, cuda:1 …)"
        ) from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise SemgraspError(f"--device {requested}: no CUDA GPU here; use --device cpu or auto")
    if device.type == "cuda" and device.index is None:
        device = torch.device("cuda", local_rank)
    return device


def init_distributed(device: torch.device) -> Distributed:
    """Join the torchrun process group if there is one (gloo on CPU, NCCL on CUDA)."""
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    if world_size <= 1:
        return Distributed()
    rank = int(os.environ["RANK"])
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    if not dist.is_initialized():
        backend = "nccl" if device.type == "cuda" else "gloo"
        if device.type == "cuda":
            torch.cuda.set_device(device)
        dist.init_process_group(backend=backend)
    return Distributed(rank, world_size, local_rank)


def shutdown(info: Distributed) -> None:
    if info.enabled and dist.is_initialized():
        dist.destroy_process_group()


def barrier(info: Distributed) -> None:
    if info.enabled:
        dist.barrier()


def all_reduce_sum(
    arrays: dict[str, np.ndarray], info: Distributed, device: torch.device
) -> dict[str, np.ndarray]:
    """Sum each array over all ranks (identity in a single process)."""
    if not info.enabled:
        return arrays
    reduced = {}
    for key, array in arrays.items():
        tensor = torch.as_tensor(np.ascontiguousarray(array), device=device)
        wide = tensor.to(torch.float64 if tensor.is_floating_point() else torch.int64)
        dist.all_reduce(wide, op=dist.ReduceOp.SUM)
        reduced[key] = wide.cpu().numpy().astype(array.dtype)
    return reduced


def shard_indices(length: int, info: Distributed) -> list[int]:
    """Every rank's share of an evaluation set, without the padding DistributedSampler adds."""
    return list(range(info.rank, length, info.world_size))
