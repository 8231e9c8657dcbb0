"""semgrasp.models: segmentation, grasp and detection networks, registered by name."""

from semgrasp.models.registry import ModelInfo, build_model, list_models, model_info, register_model

__all__ = ["ModelInfo", "build_model", "list_models", "model_info", "register_model"]
