"""Training checkpoints: one ``torch.save`` file, written atomically, loaded weights-only.

A checkpoint is a dict of plain values and tensors (so ``torch.load(weights_only=True)`` can
read it and nothing in it can run code):

- ``format`` (``"semgrasp.checkpoint"``), ``version`` (1), ``task`` (e.g. ``"segmentation"``)
- ``builder`` (a registered model name) and ``model_options`` (its keyword options)
- ``classes`` (class names, index = label value), ``config`` (the resolved run config)
- ``state_dict`` (the model's), ``metrics`` (the latest validation numbers)
- ``epoch`` (epochs completed), ``step`` (optimizer steps), and for resuming: ``optimizer``,
  ``scaler`` (AMP), ``rng`` (torch's CPU generator state)
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from semgrasp.atomic import atomic_path
from semgrasp.errors import DataError

FORMAT = "semgrasp.checkpoint"
VERSION = 1


def save_checkpoint(path: str | os.PathLike[str], **fields: Any) -> Path:
    """Write a checkpoint atomically (temporary file, fsync, rename)."""
    import torch

    target = Path(path)
    payload = {"format": FORMAT, "version": VERSION, **fields}
    with atomic_path(target, fsync=True) as temporary:
        torch.save(payload, temporary)
    return target


def load_checkpoint(path: str | os.PathLike[str], map_location: Any = "cpu") -> dict[str, Any]:
    """Read a checkpoint with ``weights_only=True``; a foreign or broken file is a DataError.
    ``zoo:NAME`` reads the zoo's model after checking its sha256 (`semgrasp.models.pretrained`).
    """
    import torch

    from semgrasp.models.pretrained import resolve_checkpoint

    path = resolve_checkpoint(path)
    if not path.is_file():
        raise DataError(path, None, "checkpoint file not found")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as error:  # noqa: BLE001 - truncated, foreign or unsafe pickles all land here
        raise DataError(path, None, f"not a readable weights-only checkpoint ({error})") from error
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise DataError(path, "format", f"not a semgrasp checkpoint (expected format {FORMAT!r})")
    if payload.get("version") != VERSION:
        raise DataError(path, "version", f"unsupported version {payload.get('version')!r}")
    for key in ("builder", "state_dict"):
        if key not in payload:
            raise DataError(path, key, "missing")
    return payload


def record_dir(checkpoint: str | os.PathLike[str]) -> Path:
    """Where a command's records go by default for `checkpoint`: its run folder
    (``runs/<name>/checkpoints/x.pt`` → ``runs/<name>``), ``runs/zoo/<NAME>`` for ``zoo:NAME``."""
    from semgrasp.models.pretrained import ZOO_PREFIX

    text = os.fspath(checkpoint)
    if text.startswith(ZOO_PREFIX):
        return Path("runs") / "zoo" / text[len(ZOO_PREFIX) :]
    return Path(text).parent.parent


def model_from_checkpoint(path: str | os.PathLike[str], map_location: Any = "cpu"):
    """Rebuild the registered model a checkpoint names and load its weights (eval mode).

    Returns ``(model, checkpoint)``.
    """
    from semgrasp.models import build_model

    checkpoint = load_checkpoint(path, map_location)
    options = dict(checkpoint.get("model_options") or {})
    options.pop("backbone_weights", None)  # the checkpoint's own weights replace them
    classes = checkpoint.get("classes") or []
    model = build_model(checkpoint["builder"], num_classes=len(classes), **options)
    try:
        model.load_state_dict(checkpoint["state_dict"])
    except RuntimeError as error:
        raise DataError(
            path, "state_dict", f"does not fit {checkpoint['builder']}: {error}"
        ) from error
    return model.eval(), checkpoint
