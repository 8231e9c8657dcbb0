"""`semgrasp bench labels`: validated labels executed again, and its record."""

from __future__ import annotations

import json

import pytest

from semgrasp.cli import main


@pytest.mark.sim
@pytest.mark.slow
def test_bench_labels_executes_a_sample_of_kept_labels_again(tmp_path, capsys):
    out = tmp_path / "labels.json"
    argv = ["bench", "labels", "--scenes", "1", "--sample", "6", "--out", str(out)]
    assert main(argv) == 0
    record = json.loads(out.read_text())
    assert record["kind"] == "bench.labels" and record["benchmark"] == "clutter-v2"
    assert 0 < record["labels_kept"] <= record["labels_executed"]
    assert record["sample"] == 6 and 0 <= record["still_succeed"] <= 6
    share = record["still_succeed_share"]
    assert share == record["still_succeed"] / 6
    assert record["meets_targets"] == {"still_succeed_share": share >= 0.97}
    assert "executed again succeed" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--sample", "0"], "--scenes and --sample: at least 1"),
        (["--perturb", "0.5"], "--perturb: metres (and radians), from 0 to 0.001"),
        (["--split", "nope"], "clutter-v2 has no split 'nope'"),
        (["--benchmark", "nope"], "unknown benchmark 'nope'"),
    ],
)
def test_bench_labels_refuses_bad_options(tmp_path, capsys, arguments, message):
    out = tmp_path / "labels.json"
    assert main(["bench", "labels", *arguments, "--out", str(out)]) != 0
    assert message in capsys.readouterr().err and not out.exists()
