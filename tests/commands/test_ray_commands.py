"""``--backend ray``: every command with independent items writes the files and records of a
local run with the same settings (timings and the worker count aside).

One private Ray instance (this machine, loopback only, its CPUs) serves the module and is
stopped at its end. The local runs use one worker: a process connected to Ray must not fork,
and a local run's output is the same for any worker count (the commands' own tests).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from semgrasp.cli import main
from tests.helpers.grasp_scenes import write_clutter_folder
from tests.helpers.labelme_folder import tree

# what differs between two runs of the same settings: when, how fast, on how many workers, and
# the paths written (the files there are compared themselves)
TIMING_KEYS = {"created", "workers", "seconds", "out", "table", "host", "figures"}
TIMING_SUFFIXES = ("_s", "_ms", "_per_minute", "method_times")


def without_timings(value: Any) -> Any:
    if isinstance(value, dict):
        return {
            key: without_timings(item)
            for key, item in value.items()
            if key not in TIMING_KEYS and not key.endswith(TIMING_SUFFIXES)
        }
    if isinstance(value, list):
        return [without_timings(item) for item in value]
    return value


def same_folders(local: Path, ray: Path, record: str | None = None) -> None:
    """Every file byte for byte, except `record` (JSON) compared without its timings."""
    first, second = tree(local), tree(ray)
    assert sorted(first) == sorted(second)
    for name in first:
        if name == record:
            assert without_timings(json.loads(first[name])) == without_timings(
                json.loads(second[name])
            )
        else:
            assert first[name] == second[name], name


@pytest.mark.slow
def test_a_cluster_started_with_ray_start_is_reached_at_its_address(tmp_path, shared_fixtures):
    """The multi-node route of docs/cluster.md on one machine: `ray start --head` (loopback),
    then a fresh `semgrasp convert --backend ray --address` process. First in the module:
    `ray stop` stops every Ray process of the machine, and no other is running yet."""
    import os
    import shutil
    import socket
    import subprocess
    import sys

    pytest.importorskip("ray", reason="Ray is the cluster extra (make setup installs it)")
    from semgrasp.datasets.convert_benchmark import build_dataset

    ray_cli = Path(sys.executable).with_name("ray")
    if not ray_cli.is_file():
        ray_cli = Path(shutil.which("ray") or "ray")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    head = [str(ray_cli), "start", "--head", f"--port={port}", "--num-cpus=2",
            "--node-ip-address=127.0.0.1", "--include-dashboard=false",
            "--disable-usage-stats"]  # fmt: skip
    subprocess.run(head, env=env, check=True, capture_output=True, timeout=120)
    try:
        build_dataset(shared_fixtures, tmp_path / "labelme", 8)
        convert = ["convert", "--from", "labelme", "--to", "voc", str(tmp_path / "labelme")]
        code = "import sys; from semgrasp.cli import main; sys.exit(main(sys.argv[1:]))"
        for name, extra in (("local", []), ("cluster", ["--address", f"127.0.0.1:{port}"])):
            argv = [*convert, str(tmp_path / name), "--backend", "ray", "--quiet", *extra]
            if name == "local":
                argv = [*convert, str(tmp_path / name), "--quiet"]
            done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True,
                                  text=True, timeout=300)  # fmt: skip
            assert done.returncode == 0, done.stderr
            assert "Traceback" not in done.stderr
    finally:
        subprocess.run([str(ray_cli), "stop", "--force"], env=env, capture_output=True, timeout=120)
    same_folders(tmp_path / "local", tmp_path / "cluster")


def test_convert_and_augment_write_the_same_files(local_ray, tmp_path, shared_fixtures):
    from semgrasp.datasets.convert_benchmark import build_dataset

    build_dataset(shared_fixtures, tmp_path / "labelme", 12)
    convert = ["convert", "--from", "labelme", "--to", "voc", str(tmp_path / "labelme")]
    assert main([*convert, str(tmp_path / "local"), "--workers", "1", "--quiet"]) == 0
    assert main([*convert, str(tmp_path / "ray"), "--backend", "ray", "--quiet"]) == 0
    same_folders(tmp_path / "local", tmp_path / "ray")  # the ledgers .semgrasp-owned too

    data = write_clutter_folder(tmp_path / "clutter", train=3, val=1)
    augment = ["augment", "--from", "coco", "--to", "coco", str(data), "--copies", "2"]
    assert main([*augment, str(tmp_path / "aug_local"), "--quiet"]) == 0
    ray_run = [*augment, str(tmp_path / "aug_ray"), "--backend", "ray", "--workers", "2"]
    assert main([*ray_run, "--quiet"]) == 0
    same_folders(tmp_path / "aug_local", tmp_path / "aug_ray")


@pytest.mark.slow
def test_eval_task_grasp_scores_the_same_queries_the_same(local_ray, tmp_path):
    from semgrasp.training.engine import Engine
    from semgrasp.training.grasp_task import GraspTask, grasp_config

    data = write_clutter_folder(tmp_path / "data", train=3, val=3)
    config = grasp_config(
        "quick",
        ["data.size=64", "model.options={channel_size: 8}", f"data.root={data}",
         "train.phases=[{epochs: 1, batch_size: 2}]", "train.device=cpu"],
    )  # fmt: skip
    Engine(config, GraspTask(config), tmp_path / "grasp").fit()
    grasp = str(tmp_path / "grasp" / "checkpoints" / "last.pt")
    records = {}
    runs = {
        "local": [],
        "spawned": ["--workers", "2"],
        "ray": ["--backend", "ray", "--workers", "2"],
    }
    for name, extra in runs.items():
        out = tmp_path / f"{name}.json"
        run = ["eval", "task-grasp", "--data", str(data), "--grasp", grasp, "--out", str(out)]
        assert main([*run, "--device", "cpu", *extra]) == 0
        records[name] = json.loads(out.read_text())
    assert records["local"]["methods"]["GR-ConvNet alone"]["n"] == 6
    for name in ("spawned", "ray"):
        assert without_timings(records["local"]) == without_timings(records[name]), name


@pytest.mark.sim
def test_synth_renders_the_same_scenes(local_ray, tmp_path):
    run = ["synth", "--preset", "demo", "--scenes", "2", "--size", "96x72", "--quiet"]
    assert main([*run, str(tmp_path / "local")]) == 0
    assert main([*run, str(tmp_path / "ray"), "--backend", "ray", "--workers", "2"]) == 0
    same_folders(tmp_path / "local", tmp_path / "ray", record="synth.json")


@pytest.mark.sim
@pytest.mark.parametrize("command", ["grasp", "viewpoint"])
def test_sim_trials_have_the_same_outcomes(local_ray, tmp_path, command):
    run = ["sim", command, "--trials", "2", "--size", "96x72", "--quiet"]
    assert main([*run, "--out", str(tmp_path / "local" / "trials.json")]) == 0
    ray_run = [*run, "--out", str(tmp_path / "ray" / "trials.json"), "--backend", "ray"]
    assert main([*ray_run, "--workers", "2"]) == 0
    local = json.loads((tmp_path / "local" / "trials.json").read_text())
    ray = json.loads((tmp_path / "ray" / "trials.json").read_text())
    assert local["trials_scored"] == 2 and ray["workers"] == 2
    assert without_timings(local) == without_timings(ray)
    same_folders(tmp_path / "local", tmp_path / "ray", record="trials.json")  # the figures


def test_address_without_the_ray_backend_is_an_error(tmp_path, capsys):
    run = ["convert", "--from", "coco", "--to", "voc", str(tmp_path), str(tmp_path / "out")]
    assert main([*run, "--address", "head:6379"]) == 1
    assert "--address: only with --backend ray" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
