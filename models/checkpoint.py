"""Training checkpoints: one ``torch.save`` file, written atomically, loaded weights-only.

A checkpoint is a dict of plain values and tensors (so ``torch.load(weights_only=True)`` can
read it and nothing in it can run code):

- ``format`` (``"semgrasp.checkpoint"``), ``version`` (1), ``task`` (e.g. ``"segmentation"``)
- ``builder`` (a registered model name) and ``model_options`` (its keyword options)
- ``classes`` (class names, index = label value), ``config`` (the resolved run config)
- ``state_dict`` (the model's), ``metrics`` (the latest validation numbers)
- ``epoch`` (epochs completed), ``step`` (optimizer steps), and for resuming: ``optimizer``,
  ``scaler`` (AMP), ``rng`` (torch's CPU generator state)
- ``checksum``: `content_checksum` of everything else, checked on every load (files written
  before it existed have none and load unchecked)
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semgrasp.core.atomic import atomic_path
from semgrasp.core.errors import DataError

if TYPE_CHECKING:
    from torch import nn

FORMAT = "semgrasp.checkpoint"
VERSION = 1


def content_checksum(payload: Mapping[str, Any]) -> str:
    """sha256 (hex) of a checkpoint's content, its ``checksum`` field aside: every value in
    sorted key order, tensors by dtype, shape and raw bytes, other values by their ``repr``.
    It depends on the values only, not on how ``torch.save`` laid them out in the file."""
    digest = hashlib.sha256()
    _feed(digest, {key: value for key, value in payload.items() if key != "checksum"})
    return digest.hexdigest()


def _feed(digest: Any, value: Any) -> None:
    import torch

    if torch.is_tensor(value):
        tensor = value.detach().cpu().contiguous()
        digest.update(f"tensor {tensor.dtype} {tuple(tensor.shape)}\n".encode())
        digest.update(tensor.reshape(-1).view(torch.uint8).numpy())
    elif isinstance(value, Mapping):
        digest.update(f"mapping {len(value)}\n".encode())
        for key in sorted(value, key=repr):
            digest.update(f"{key!r}\n".encode())
            _feed(digest, value[key])
    elif isinstance(value, (list, tuple)):
        digest.update(f"sequence {len(value)}\n".encode())
        for item in value:
            _feed(digest, item)
    else:
        digest.update(f"{value!r}\n".encode())


def save_checkpoint(path: str | os.PathLike[str], **fields: Any) -> Path:
    """Write a checkpoint atomically (temporary file, fsync, rename), with its checksum."""
    import torch

    target = Path(path)
    payload = {"format": FORMAT, "version": VERSION, **fields}
    payload["checksum"] = content_checksum(payload)
    with atomic_path(target, fsync=True) as temporary:
        torch.save(payload, temporary)
    return target


def load_weights_only(path: Path, map_location: Any = "cpu", what: str = "checkpoint") -> Any:
    """``torch.load(path, weights_only=True)``; a file that cannot be read that way is a
    one-line DataError naming why (never torch's advice to load it unsafely)."""
    import re

    import torch

    try:
        return torch.load(path, map_location=map_location, weights_only=True)
    except FileNotFoundError:
        raise DataError(path, None, f"{what} file not found") from None
    except Exception as error:  # noqa: BLE001 - truncated, foreign or unsafe pickles all land here
        text = str(error)
        if "weights_only" in text or "Weights only load failed" in text:
            found = re.search(r"Unsupported \w+: (?:GLOBAL )?\S+", text)
            detail = f" ({found.group().strip()})" if found else ""
            reason = (
                f"it holds more than tensors and plain values{detail}; refused: semgrasp "
                "never unpickles code"
            )
        else:
            reason = (text.strip().splitlines() or [type(error).__name__])[0][:200]
        raise DataError(path, None, f"not a readable weights-only {what}: {reason}") from None


def load_checkpoint(path: str | os.PathLike[str], map_location: Any = "cpu") -> dict[str, Any]:
    """Read a checkpoint with ``weights_only=True``; a foreign, broken or changed file (its
    checksum differs) or one naming an unknown model builder is a DataError.
    ``zoo:NAME`` reads the zoo's model after checking its sha256 (`semgrasp.models.pretrained`).
    """

    from semgrasp.models import list_models
    from semgrasp.models.pretrained import resolve_checkpoint

    path = resolve_checkpoint(path)
    if not path.is_file():
        raise DataError(path, None, "checkpoint file not found")
    payload = load_weights_only(path, map_location)
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise DataError(path, "format", f"not a semgrasp checkpoint (expected format {FORMAT!r})")
    if payload.get("version") != VERSION:
        raise DataError(path, "version", f"unsupported version {payload.get('version')!r}")
    for key in ("builder", "state_dict"):
        if key not in payload:
            raise DataError(path, key, "missing")
    if "checksum" in payload and payload["checksum"] != content_checksum(payload):
        raise DataError(path, None, "checksum mismatch (the file is corrupt or was modified)")
    if payload["builder"] not in list_models():
        raise DataError(
            path,
            "builder",
            f"unknown model builder {payload['builder']!r} (known: {', '.join(list_models())})",
        )
    return payload


def load_weights(
    model: nn.Module, state_dict: Mapping[str, Any], path: str | os.PathLike[str]
) -> None:
    """Load `state_dict` (from checkpoint `path`) into `model`; one that does not fit is a
    DataError naming the first parameter that differs (in the model's order)."""
    expected = model.state_dict()
    missing = [key for key in expected if key not in state_dict]
    unexpected = [key for key in state_dict if key not in expected]
    if missing or unexpected:
        parts = []
        if missing:
            parts.append(f"lacks {len(missing)} of the model's tensors ({_first(missing)})")
        if unexpected:
            parts.append(f"has {len(unexpected)} the model does not ({_first(unexpected)})")
        raise DataError(
            path,
            "state_dict",
            f"does not fit the model: the file {' and '.join(parts)}; the checkpoint was made "
            "for another model",
        )
    for key, tensor in expected.items():
        found = getattr(state_dict[key], "shape", None)
        if found is not None and tuple(found) != tuple(tensor.shape):
            raise DataError(
                path,
                None,
                f"{key} has shape {tuple(found)} in the file, the model expects "
                f"{tuple(tensor.shape)}: the checkpoint was made for another model or class count",
            )
    try:
        model.load_state_dict(state_dict)
    except RuntimeError as error:  # e.g. a value that is not a tensor
        reason = str(error).strip().splitlines()[-1].strip()
        raise DataError(path, "state_dict", f"does not fit the model ({reason})") from None


def _first(keys: list[str]) -> str:
    return keys[0] if len(keys) == 1 else f"{keys[0]}, …"


def record_dir(checkpoint: str | os.PathLike[str]) -> Path:
    """Where a command's records go by default for `checkpoint`: its run folder
    (``runs/<name>/checkpoints/x.pt`` → ``runs/<name>``), ``runs/zoo/<NAME>`` for ``zoo:NAME``."""
    from semgrasp.models.pretrained import ZOO_PREFIX

    text = os.fspath(checkpoint)
    if text.startswith(ZOO_PREFIX):
        return Path("runs") / "zoo" / text[len(ZOO_PREFIX) :]
    return Path(text).parent.parent


def model_from_checkpoint(
    path: str | os.PathLike[str],
    map_location: Any = "cpu",
    *,
    task: str | None = None,
    option: str = "this command",
) -> tuple[nn.Module, dict[str, Any]]:
    """Rebuild the registered model a checkpoint names and load its weights (eval mode).

    With `task` (e.g. ``"segmentation"``), a checkpoint whose builder is a model of another
    task is refused before anything is built; `option` (e.g. ``"--segmenter"``) is what the
    message says needs the `task` checkpoint. Returns ``(model, checkpoint)``.
    """
    from semgrasp.models import build_model, model_info

    checkpoint = load_checkpoint(path, map_location)
    builder = checkpoint["builder"]
    actual = model_info(builder).task
    if task is not None and actual != task:
        raise DataError(
            path,
            None,
            f"a {actual} checkpoint (builder {builder}), {option} needs a {task} checkpoint",
        )
    options = dict(checkpoint.get("model_options") or {})
    options.pop("backbone_weights", None)  # the checkpoint's own weights replace them
    classes = checkpoint.get("classes") or []
    model = build_model(builder, num_classes=len(classes), **options)
    load_weights(model, checkpoint["state_dict"], path)
    return model.eval(), checkpoint
