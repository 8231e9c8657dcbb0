"""`semgrasp bench synth` and `semgrasp bench trials`: their records hold what was measured,
the renderer's first-ever and cached start, and the issue's targets with a verdict each."""

from __future__ import annotations

import json

import pytest

from semgrasp.cli import main

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_bench_synth_records_rates_start_up_and_targets(tmp_path, capsys):
    out = tmp_path / "synth.json"
    args = ["bench", "synth", "--scenes", "2", "--objects", "3", "--size", "96x72"]
    assert main([*args, "--workers", "1", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["kind"] == "bench.synth"
    (run,) = record["runs"]
    assert run["workers"] == 1 and run["scenes"] == 2 and 0 < run["first_scene_s"] <= run["wall_s"]
    start = record["renderer_start"]
    assert set(start) == {"first_ever", "cached", "sapien_default"}
    for name, shader in (("first_ever", "forward"), ("sapien_default", "default")):
        assert start[name]["ok"] and start[name]["shader"] == shader
        assert 0 < start[name]["first_frame_s"] < start[name]["process_s"]
    assert record["targets"] == {
        "first_scene_s": 1.5,
        "scenes_per_s": 8.0,
        "workers": 1,
        "first_picture_s": 1.5,
    }
    met = record["meets_targets"]
    assert met["first_scene_s"] == (run["first_scene_s"] <= 1.5)
    assert met["scenes_per_s"] == (run["scenes_per_s"] >= 8.0)
    assert met["first_picture_s"] == (start["first_ever"]["first_frame_s"] <= 1.5)
    assert "renderer start, forward shaders, cached" in capsys.readouterr().out


def test_bench_trials_records_every_method_and_worker_count(tmp_path, capsys):
    out = tmp_path / "trials.json"
    args = ["bench", "trials", "--methods", "oracle", "--trials", "2", "--size", "96x72"]
    assert main([*args, "--workers", "1", "2", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["kind"] == "bench.trials" and record["size"] == [96, 72]
    assert [(r["method"], r["workers"]) for r in record["runs"]] == [("oracle", 1), ("oracle", 2)]
    one, two = record["runs"]
    assert one["successes"] == two["successes"]  # the same trials whatever the workers
    for run in record["runs"]:
        assert run["trials_per_minute"] == pytest.approx(60 * 2 / run["wall_s"], rel=0.01)
        assert 0 < run["first_trial_s"] <= run["wall_s"]
    ratio = two["trials_per_minute"] / one["trials_per_minute"]
    assert record["speedup"]["oracle"] == pytest.approx(ratio, rel=0.01)
    met = record["meets_targets"]["oracle"]
    assert met["trials_per_minute"] == (one["trials_per_minute"] >= 300)
    assert met["speedup_1_to_2"] == (record["speedup"]["oracle"] >= 1.7)
    assert "oracle: ≥ 300 trials/min on 1 worker" in capsys.readouterr().out


def test_bench_trials_refuses_an_unknown_method(tmp_path, capsys):
    out = tmp_path / "trials.json"
    assert main(["bench", "trials", "--methods", "nope", "--out", str(out)]) == 1
    assert "unknown method 'nope'" in capsys.readouterr().err and not out.exists()


def test_bench_trials_refuses_a_model_no_method_uses(tmp_path, capsys):
    out = tmp_path / "trials.json"
    args = ["bench", "trials", "--methods", "oracle", "--segmenter", "zoo:x", "--out", str(out)]
    assert main(args) == 1
    assert "--segmenter: none of the methods oracle uses it" in capsys.readouterr().err


def test_bench_trials_runs_from_a_shipped_trial_set(tmp_path):
    from semgrasp.sim.benchmark import load_benchmark

    out = tmp_path / "trials.json"
    args = ["bench", "trials", "--methods", "oracle", "--trials", "2", "--workers", "1"]
    assert main([*args, "--scenes", "clutter-v2:dense-s0", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    expected = load_benchmark("clutter-v2").trials["dense-s0"].sha256
    assert record["scenes"] == {"file": "clutter-v2:dense-s0", "sha256": expected}
    (run,) = record["runs"]
    assert run["trials"] == 2 and run["successes"] == 2  # the oracle lifts both stored targets
