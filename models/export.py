"""ONNX export of a segmentation model and an ONNX Runtime inference path.

`export_onnx` writes the model (eval mode, fp32) with input ``image`` (N×3×H×W, normalised as
the model's input metadata says) and output ``logits`` (N×classes×H×W); the batch, height and
width axes are dynamic (heights and widths of 32-4096 px). It uses PyTorch's ``torch.export``
based exporter (the supported one; it needs ``onnxscript``), so export takes seconds to tens
of seconds. `OnnxModel` runs such a file with onnxruntime on the CPU and returns
numpy logits, so the same preprocessing serves both paths.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch
from torch import nn

from semgrasp.core.atomic import atomic_path
from semgrasp.core.errors import SemgraspError

OPSET = 18
# (name, min, max) of the dynamic input axes: batch, height, width.
DYNAMIC_DIMS = (("batch", 1, 1024), ("height", 32, 4096), ("width", 32, 4096))


def export_onnx(
    model: nn.Module,
    path: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (512, 512),
    batch: int = 1,
    opset: int = OPSET,
    dynamic: bool = True,
) -> Path:
    """Export `model` to `path` atomically; `size` is (height, width) of the traced input."""
    import importlib.util

    if importlib.util.find_spec("onnxscript") is None:
        raise SemgraspError(
            "ONNX export needs onnxscript; install the 'export' extra (pip install -e '.[export]')"
        )
    target = Path(path)
    model = model.eval()
    example = torch.zeros(batch, 3, *size)
    shapes = None
    if dynamic:
        dims = [torch.export.Dim(n, min=m, max=x) for n, m, x in DYNAMIC_DIMS]
        shapes = ({0: dims[0], 2: dims[1], 3: dims[2]},)
    with atomic_path(target) as temporary, torch.no_grad():
        torch.onnx.export(
            model,
            (example,),
            str(temporary),
            input_names=["image"],
            output_names=["logits"],
            opset_version=opset,
            dynamo=True,
            dynamic_shapes=shapes,
            external_data=False,
            verbose=False,
        )
    return target


class OnnxModel:
    """An exported model under onnxruntime: ``model(image_nchw_float32) -> logits`` (numpy)."""

    def __init__(self, path: str | os.PathLike[str], *, threads: int | None = None) -> None:
        try:
            import onnxruntime
        except ImportError as error:
            raise SemgraspError(
                "onnxruntime is not installed; install the 'export' extra "
                "(pip install -e '.[export]')"
            ) from error
        options = onnxruntime.SessionOptions()
        if threads:
            options.intra_op_num_threads = threads
            options.inter_op_num_threads = 1
        options.graph_optimization_level = onnxruntime.GraphOptimizationLevel.ORT_ENABLE_ALL
        self.path = Path(path)
        self.session = onnxruntime.InferenceSession(
            str(self.path), options, providers=["CPUExecutionProvider"]
        )
        self.input_name = self.session.get_inputs()[0].name

    @property
    def output_channels(self) -> int | None:
        """The logits' channel count (classes) the file declares, None when it is symbolic."""
        shape = self.session.get_outputs()[0].shape
        return shape[1] if len(shape) > 1 and isinstance(shape[1], int) else None

    def __call__(self, image: np.ndarray) -> np.ndarray:
        return self.session.run(None, {self.input_name: np.ascontiguousarray(image, np.float32)})[0]
