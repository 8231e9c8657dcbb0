"""Model builders registered by name, with metadata, in the style of torchvision's builders.

``build_model(name, num_classes=..., **options)`` returns a ``torch.nn.Module``;
``list_models(task=None)`` lists the names; ``model_info(name)`` returns the `ModelInfo`
(task, summary, expected input, reference figures: parameters and GFLOPs measured from a built
model at the reference setting, see docs/segmentation.md for the command that gives them).
Later issues register their networks here with `register_model`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from semgrasp.core.preprocessing import IMAGENET_MEAN, IMAGENET_STD

if TYPE_CHECKING:  # torch is imported only when a model is built (semgrasp.models.zoo)
    from torch import nn

RGB_INPUT = {
    "channels": 3,
    "order": "RGB",
    "range": "[0, 1] then ImageNet mean/std",
    "mean": IMAGENET_MEAN,
    "std": IMAGENET_STD,
    "reference_size": (512, 512),
    "divisible_by": 16,
}


@dataclass(frozen=True)
class ModelInfo:
    """What a registered model is: its builder, task, input, defaults and reference figures."""

    name: str
    builder: Callable[..., nn.Module]
    task: str
    summary: str
    input: dict[str, Any]
    defaults: dict[str, Any] = field(default_factory=dict)
    reference: dict[str, Any] = field(default_factory=dict)
    # grasp networks: what the output is, so training, decoding and the loss follow it —
    # "maps" (dense quality / cos 2θ / sin 2θ / width), "anchors" (semgrasp.grasps.grasp_anchors) or
    # "class_anchors" (anchors that also carry an object class: built with num_classes)
    grasp_output: str = "maps"


_REGISTRY: dict[str, ModelInfo] = {}


def register_model(
    name: str,
    *,
    task: str,
    summary: str,
    input: dict[str, Any],
    defaults: dict[str, Any] | None = None,
    reference: dict[str, Any] | None = None,
    grasp_output: str = "maps",
) -> Callable[[Callable[..., nn.Module]], Callable[..., nn.Module]]:
    """Decorator registering `builder(num_classes=..., **options)` under `name`."""

    def decorate(builder: Callable[..., nn.Module]) -> Callable[..., nn.Module]:
        if name in _REGISTRY:
            raise ValueError(f"model {name!r} is registered twice")
        _REGISTRY[name] = ModelInfo(
            name,
            builder,
            task,
            summary,
            dict(input),
            dict(defaults or {}),
            dict(reference or {}),
            grasp_output,
        )
        return builder

    return decorate


def _ensure_registered() -> None:
    # Importing the module that defines the builders registers them.
    import semgrasp.models.zoo  # noqa: F401


def list_models(task: str | None = None) -> list[str]:
    """Registered model names (optionally only those of one task), sorted."""
    _ensure_registered()
    return sorted(name for name, info in _REGISTRY.items() if task in (None, info.task))


def model_info(name: str) -> ModelInfo:
    _ensure_registered()
    if name not in _REGISTRY:
        raise KeyError(f"unknown model {name!r}; registered: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def build_model(name: str, num_classes: int | None = None, **options: Any) -> nn.Module:
    """Build the registered model `name` with `num_classes` outputs and builder options.

    Grasp networks (task ``"grasp"``) have fixed map heads and take no `num_classes`.
    """
    info = model_info(name)
    classes = {} if num_classes is None else {"num_classes": num_classes}
    return info.builder(**classes, **{**info.defaults, **options})
