"""The FPS protocol's bookkeeping (timing values themselves are benchmarks, never asserted)."""

from __future__ import annotations

import torch
from torch import nn

from semgrasp.core.preprocessing import normalise_image
from semgrasp.eval.speed import (
    Candidate,
    ModelSpec,
    benchmark,
    count_flops,
    count_parameters,
    fps_target,
    time_alternately,
)


def test_flops_and_parameters_of_a_known_convolution():
    conv = nn.Conv2d(3, 4, 1, bias=False)
    assert count_parameters(conv) == 12
    assert count_flops(conv, (8, 8)) == 2 * 3 * 4 * 64  # a multiply-add counts 2


def test_candidates_alternate_and_every_iteration_is_recorded():
    calls = []

    def stages(name):
        return Candidate(
            name,
            lambda: calls.append(("prepare", name)),
            lambda _: calls.append(("net", name)),
            lambda _: calls.append(("finish", name)),
        )

    synced = []
    result = time_alternately(
        [stages("a"), stages("b")],
        batch=2,
        warmup=1,
        iterations=4,
        synchronize=lambda: synced.append(1),
    )
    timed = [name for mode, name in calls if mode == "net"][2:]  # after the warm-up pair
    assert timed == ["a", "b", "b", "a", "a", "b", "b", "a"]  # rotating order
    # every call runs its three stages in order: network time is measured inside end to end
    assert [mode for mode, _ in calls[:3]] == ["prepare", "net", "finish"]
    assert set(result) == {"a", "b"}
    for stats in result["a"].values():
        assert stats["iterations"] == 4
        assert stats["fps"] == 2 / stats["median_s"]
        assert stats["p90_s"] >= stats["median_s"] >= stats["min_s"]
    assert len(synced) >= 2 * 4 * 4  # around every timed stage


def test_end_to_end_can_never_be_faster_than_its_network_stage():
    import time

    slow_network = Candidate("n", lambda: None, lambda _: time.sleep(0.002), lambda _: None)
    result = time_alternately([slow_network], batch=1, warmup=0, iterations=5)["n"]
    for stat in ("median_s", "min_s", "p90_s", "mean_s"):
        assert result["end_to_end"][stat] >= result["network"][stat]
    assert result["end_to_end"]["fps"] <= result["network"]["fps"]


def test_normalise_matches_the_model_input_convention():
    images = torch.full((1, 2, 2, 3), 255, dtype=torch.uint8).numpy()
    out = normalise_image(images)
    assert out.shape == (1, 3, 2, 2)
    assert abs(out[0, 0, 0, 0] - (1 - 0.485) / 0.229) < 1e-5


def test_benchmark_record_fields_and_ratio():
    options = {"width_mult": 0.5, "decoder_channels": 16, "low_project_channels": 8}
    fields = benchmark(
        [
            ModelSpec("improved_deeplabv3plus", options),
            ModelSpec("deeplabv3plus", {**options, "backbone": "mobilenet_v2"}),
        ],
        num_classes=2,
        size=(32, 32),
        warmup=1,
        iterations=2,
        threads=1,
    )
    assert fields["protocol"]["alternated"] and fields["protocol"]["size"] == [32, 32]
    assert fields["environment"]["threads"] == 1 and fields["environment"]["dtype"] == "float32"
    assert "torch" in fields["environment"]["versions"]
    first, second = fields["models"]
    assert first["params"] > second["params"]  # CBAM and AFFM add parameters
    for model in fields["models"]:
        timing = model["timing"]
        assert timing["end_to_end"]["fps"] <= timing["network"]["fps"]
    assert (
        fields["ratio"]["network"]
        == first["timing"]["network"]["fps"] / second["timing"]["network"]["fps"]
    )


def test_the_fps_target_is_judged_on_a_gpu_only():
    def fields(fps):
        timing = {"network": {"fps": fps}}
        models = [{"model": "improved_deeplabv3plus", "timing": timing}]
        return {"protocol": {"size": [512, 512], "batch": 1}, "models": models}

    assert fps_target(fields(150.0), "cuda")["met"] is True
    assert fps_target(fields(90.0), "cuda:1")["met"] is False
    on_cpu = fps_target(fields(3.0), "cpu")
    assert on_cpu["met"] is None and "GPU" in on_cpu["note"] and on_cpu["measured_fps"] == 3.0
    other = fields(150.0)
    other["models"][0]["model"] = "deeplabv3plus"
    assert fps_target(other, "cuda") is None
