"""ONNX export: onnxruntime reproduces PyTorch within 1e-4, at other sizes and batches too.

Needs the 'export' extra (onnx, onnxruntime, onnxscript).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from semgrasp.models import build_model


@pytest.mark.slow
def test_onnx_runtime_matches_pytorch(tmp_path):
    from semgrasp.models.export import OnnxModel, export_onnx

    torch.manual_seed(0)
    model = build_model(
        "improved_deeplabv3plus", num_classes=3, width_mult=0.5, decoder_channels=32
    ).eval()
    path = export_onnx(model, tmp_path / "model.onnx", size=(64, 64))
    session = OnnxModel(path, threads=1)
    for shape in [(1, 3, 64, 64), (2, 3, 80, 48)]:
        x = torch.randn(*shape)
        with torch.no_grad():
            expected = model(x).numpy()
        got = session(x.numpy())
        assert got.shape == expected.shape
        assert np.abs(got - expected).max() <= 1e-4
