"""`semgrasp sim calibrate | grasp | viewpoint | merge`."""

from __future__ import annotations

import json

import pytest

from semgrasp.cli import main


def test_sim_calibrate_writes_every_methods_errors(tmp_path, capsys):
    out = tmp_path / "hand_eye.json"
    assert main(["sim", "calibrate", "--noise", "0", "--views", "10", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["kind"] == "sim.hand_eye"
    assert set(record["methods"]) == {"tsai", "park", "horaud", "andreff", "daniilidis"}
    for result in record["methods"].values():
        assert result["translation_error_mm"] < 1.0 and result["rotation_error_deg"] < 0.5
    assert "daniilidis" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--method", "nope"], "unknown method 'nope'"),
        (["--method", "mask-grcnn"], "needs --segmenter, --grasp-net"),
        (["--trials", "0"], "--trials: at least 1"),
        (["--shard", "2/2"], "--shard"),
    ],
)
def test_sim_grasp_bad_arguments_are_clear_errors(
    tmp_path, capsys, monkeypatch, arguments, message
):
    monkeypatch.setenv("SEMGRASP_ZOO", str(tmp_path / "no-zoo"))  # no zoo models to default to
    out = tmp_path / "grasp.json"
    assert main(["sim", "grasp", *arguments, "--out", str(out), "--quiet"]) == 1
    assert message in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1, 2]", "not a semgrasp record (no 'kind')"),
        ('{"kind": "sim.grasp"}', "trials: missing: not a sim trial record"),
        (
            "[" * 100_000 + "]" * 100_000,
            "nested too deeply (more than 64 levels of arrays / objects)",
        ),
    ],
)
def test_sim_merge_refuses_a_file_that_is_not_a_record(tmp_path, capsys, text, message):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    assert main(["sim", "merge", str(bad), "--out", str(tmp_path / "m.json")]) == 1
    assert capsys.readouterr().err == f"semgrasp sim merge: error: {bad}: {message}\n"


def _trials_without_times(record):
    drop = ("method_times",)
    return [
        {k: v for k, v in t.items() if not k.endswith("_s") and k not in drop}
        for t in record["trials"]
    ]


@pytest.mark.sim
@pytest.mark.slow
def test_sim_grasp_shards_merge_into_the_full_run(tmp_path):
    common = ["sim", "grasp", "--trials", "2", "--objects", "4", "--size", "160x120", "--quiet"]
    full = tmp_path / "full.json"
    assert main([*common, "--seed", "3", "--out", str(full)]) == 0
    parts = []
    for shard in ("0/2", "1/2"):
        parts.append(tmp_path / f"part{shard[0]}.json")
        assert main([*common, "--seed", "3", "--shard", shard, "--out", str(parts[-1])]) == 0
    merged = tmp_path / "merged.json"
    assert main(["sim", "merge", *map(str, parts), "--out", str(merged)]) == 0
    a, b = json.loads(full.read_text()), json.loads(merged.read_text())
    assert a["kind"] == b["kind"] == "sim.grasp"
    assert _trials_without_times(a) == _trials_without_times(b)
    assert a["successes"] == b["successes"] and a["failures"] == b["failures"]
    assert 0.0 <= a["success_rate_ci95"][0] <= a["success_rate_ci95"][1] <= 1.0
    assert a["hand_eye"]["used"] == "tsai" and a["hand_eye"]["methods"]["tsai"]["views"] == 15
    assert (tmp_path / "full_grasps.png").is_file()


@pytest.mark.sim
@pytest.mark.slow
def test_sim_viewpoint_writes_record_and_figures(tmp_path):
    out = tmp_path / "viewpoint.json"
    arguments = ["sim", "viewpoint", "--trials", "1", "--size", "160x120", "--quiet"]
    assert main([*arguments, "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["kind"] == "sim.viewpoint" and record["trials_scored"] == 1
    trial = record["trials"][0]
    assert {"success", "steps", "path_m", "trial_s", "phases"} <= set(trial)
    assert (tmp_path / "viewpoint_views" / "trial_00000.png").is_file()
