"""semgrasp.models: segmentation, grasp and detection networks, registered by name."""

if __name__ != "semgrasp.models":  # the folder imported by its own name (from the repository root)
    raise ImportError(
        f"{__name__!r} is the folder of semgrasp.models: import semgrasp.models instead "
        "(`pip install -e .` or `make setup` makes it importable)"
    )

from semgrasp.models.registry import ModelInfo, build_model, list_models, model_info, register_model

__all__ = ["ModelInfo", "build_model", "list_models", "model_info", "register_model"]
