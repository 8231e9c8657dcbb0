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
            '{"kind": "sim.grasp", "shard": "9/2", "trials": []}',
            "shard: '9/2' is not i/n with 0 <= i < n",
        ),
        ('{"kind": "sim.grasp", "trials": "abc"}', "trials: not a list of trials"),
        (
            '{"kind": "sim.grasp", "trials": [{"success": true}]}',
            "trials[0].index: missing or not a whole number",
        ),
        (
            '{"kind": "sim.grasp", "shard": "1/2", "trials_requested": 4, '
            '"trials": [{"index": 2}]}',
            "trials[0].index: trial 2 is not one of shard 1/2 of 4 trials",
        ),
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


def _trial_record(path, outcomes, **fields):
    from semgrasp.core.records import make_record, write_record

    trials = [{"index": i, "outcome": o, "success": o == "success"} for i, o in outcomes]
    fields = {"method": "oracle", "seed": 0, **fields}
    write_record(path, make_record("sim.grasp", trials=trials, **fields))
    return str(path)


def test_sim_agree_counts_the_trials_that_end_alike(tmp_path, capsys):
    a = _trial_record(tmp_path / "a.json", [(0, "success"), (1, "collision"), (2, "success")])
    b = _trial_record(tmp_path / "b.json", [(0, "success"), (1, "success"), (3, "success")])
    out = tmp_path / "agree.json"
    assert main(["sim", "agree", a, b, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert (
        "1 of 2 trials end alike (50.0 %)" in printed and "trial 1: collision / success" in printed
    )
    record = json.loads(out.read_text())
    assert record["kind"] == "sim.agreement" and record["differ"] == [[1, "collision", "success"]]
    assert main(["sim", "agree", a, b, "--min-share", "0.98"]) == 1
    assert main(["sim", "agree", a, a, "--min-share", "1"]) == 0
    other = _trial_record(tmp_path / "c.json", [(0, "success")], seed=1)
    assert main(["sim", "agree", a, other]) == 1
    assert "the records differ in 'seed': not the same trials" in capsys.readouterr().err
    apart = _trial_record(tmp_path / "d.json", [(9, "success")])
    assert main(["sim", "agree", a, apart]) == 1
    assert "share no trial index" in capsys.readouterr().err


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
    assert {"success", "steps", "path_m", "trial_s", "phases", "scene_draws"} <= set(trial)
    assert trial["goal_view"] is True  # trial 0 of seed 0 has a view the trial counts a success
    assert record["settings"]["rule"] == "bounded"
    assert (tmp_path / "viewpoint_views" / "trial_00000.png").is_file()
    paper = tmp_path / "paper.json"
    assert main([*arguments, "--rule", "paper", "--out", str(paper)]) == 0
    assert json.loads(paper.read_text())["settings"]["rule"] == "paper"


@pytest.mark.sim
@pytest.mark.slow
def test_sim_scenes_then_sim_grasp_from_them(tmp_path, capsys):
    scenes = tmp_path / "scenes.json"
    common = ["--trials", "2", "--objects", "4", "--quiet"]
    assert main(["sim", "scenes", "--preset", "stacked", *common, "--out", str(scenes)]) == 0
    printed = capsys.readouterr().out
    assert "2 stacked scenes (seed 0)" in printed and "sha256" in printed
    record_path = tmp_path / "grasp.json"
    argv = ["sim", "grasp", "--scenes", str(scenes), "--trials", "2", "--quiet", "--figures", "0"]
    assert main([*argv, "--out", str(record_path)]) == 0
    record = json.loads(record_path.read_text())
    assert record["settings"]["preset"] == "stacked" and record["settings"]["objects"] == 4
    assert record["scenes"]["file"] == str(scenes) and len(record["scenes"]["sha256"]) == 64
    assert "on stacked (scenes" in capsys.readouterr().out
    # the oracle takes the scenes' stored rehearsals; executing grasps otherwise, it rehearses
    assert sum(t["rehearsals_executed"] for t in record["trials"]) == 0
    full = tmp_path / "full.json"
    assert main([*argv, "--opening", "full", "--out", str(full)]) == 0
    assert sum(t["rehearsals_executed"] for t in json.loads(full.read_text())["trials"]) >= 2
    too_many = ["sim", "grasp", "--scenes", str(scenes), "--trials", "3", "--quiet"]
    assert main([*too_many, "--out", str(tmp_path / "x.json")]) == 1
    assert "--trials 3: the scene set holds 2 trials" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()
    assert (
        main([*argv, "--preset", "dense", "--objects", "3", "--out", str(tmp_path / "x.json")]) == 1
    )
    assert "--preset, --objects: with --scenes the scene file says these" in capsys.readouterr().err


@pytest.mark.sim
@pytest.mark.slow
def test_sim_scenes_then_sim_viewpoint_from_them_and_the_shipped_sets(tmp_path, capsys):
    scenes = tmp_path / "viewpoint.json.gz"
    common = ["--trials", "2", "--quiet"]
    assert main(["sim", "scenes", "--kind", "viewpoint", *common, "--out", str(scenes)]) == 0
    assert "2 viewpoint scenes (seed 0)" in capsys.readouterr().out
    argv = ["sim", "viewpoint", "--trials", "2", "--quiet", "--figures", "0"]
    assert main([*argv, "--scenes", str(scenes), "--out", str(tmp_path / "a.json")]) == 0
    live = tmp_path / "live.json"
    assert main([*argv, "--out", str(live)]) == 0
    stored, drawn = (json.loads((tmp_path / n).read_text()) for n in ("a.json", "live.json"))
    assert stored["scenes"]["file"] == str(scenes) and drawn["scenes"] is None
    keys = ("success", "steps", "phases", "scene_draws", "goal_view", "start_valid")
    assert [[t[k] for k in keys] for t in stored["trials"]] == [
        [t[k] for k in keys] for t in drawn["trials"]
    ]
    shipped = tmp_path / "shipped.json"
    assert main([*argv, "--scenes", "clutter-v2:viewpoint-s1", "--out", str(shipped)]) == 0
    record = json.loads(shipped.read_text())
    assert record["seed"] == 1 and record["successes"] == 2  # true semantics: both centred
    assert main([*argv, "--scenes", str(scenes), "--seed", "3", "--out", str(shipped)]) == 1
    assert "--seed: with --scenes the scene file says these" in capsys.readouterr().err
    grasp = ["sim", "grasp", "--scenes", str(scenes), "--trials", "1", "--quiet"]
    assert main([*grasp, "--out", str(tmp_path / "g.json")]) == 1
    assert "not a file of grasp-trial scenes (a file of viewpoint-trial scenes)" in (
        capsys.readouterr().err
    )
    images = ["sim", "scenes", "--kind", "images", "--out", str(tmp_path / "i.json")]
    assert main(images) == 1
    assert "--benchmark NAME goes with --kind images" in capsys.readouterr().err
    assert main([*images, "--benchmark", "clutter-v2", "--trials", "5", "--seed", "2"]) == 1
    assert "--seed, --trials: the benchmark's definition says these" in capsys.readouterr().err
    tolerance = [*argv, "--scenes", str(scenes), "--tolerance", "3", "--out", str(shipped)]
    assert main(tolerance) == 1
    assert "--tolerance: with --scenes the scene file says these" in capsys.readouterr().err
    assert not (tmp_path / "g.json").exists() and not (tmp_path / "i.json").exists()


@pytest.mark.parametrize(
    "arguments",
    [["--rule", "paper", "--margin", "3"], ["--margin", "-1"]],
)
def test_sim_viewpoint_refuses_a_margin_it_cannot_use(tmp_path, capsys, arguments):
    out = tmp_path / "viewpoint.json"
    assert main(["sim", "viewpoint", "--trials", "1", *arguments, "--out", str(out)]) != 0
    assert "--margin: pixels, at least 0, with --rule bounded" in capsys.readouterr().err
    assert not out.exists()
