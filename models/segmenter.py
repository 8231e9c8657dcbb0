"""Whole-image semantic segmentation with a trained model (PyTorch or ONNX Runtime).

`Segmenter(run, size)` takes any H×W×3 uint8 RGB image: the longer side is scaled to `size`
and the rest padded (as in evaluation), `run` maps the N×3×S×S float32 batch to
N×classes×S×S logits, the padding is cropped off, the logits are resized bilinearly back to
H×W and the arg-max is the H×W uint8 label map. So scores are computed at the label's own
resolution.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from semgrasp.core.preprocessing import letterbox, normalise_image


class Segmenter:
    def __init__(self, run: Callable[[np.ndarray], np.ndarray], size: int) -> None:
        self.run = run
        self.size = int(size)

    @classmethod
    def from_model(
        cls, model: nn.Module, size: int, device: str | torch.device = "cpu"
    ) -> Segmenter:
        model = model.eval().to(device)

        @torch.inference_mode()
        def run(batch: np.ndarray) -> np.ndarray:
            return model(torch.from_numpy(batch).to(device)).float().cpu().numpy()

        return cls(run, size)

    def logits(self, image: np.ndarray) -> np.ndarray:
        """classes×H×W float32 logits at the image's own size."""
        padded, _, (valid_h, valid_w) = letterbox(image, None, self.size)
        logits = self.run(normalise_image(padded)[None])[0, :, :valid_h, :valid_w]
        resized = F.interpolate(
            torch.from_numpy(np.ascontiguousarray(logits))[None],
            size=image.shape[:2],
            mode="bilinear",
            align_corners=False,
        )
        return resized[0].numpy()

    def __call__(self, image: np.ndarray) -> np.ndarray:
        """H×W uint8 label map."""
        return self.logits(image).argmax(0).astype(np.uint8)
