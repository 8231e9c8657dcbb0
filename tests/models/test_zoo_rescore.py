"""Proof that the shipped weights are what the manifest says: regenerate a slice of clutter-v1's
test split from its seed, score every zoo model on it, and compare with its record."""

from __future__ import annotations

import pytest

from semgrasp.models.pretrained import DEFAULT_ZOO, zoo_entries

pytestmark = [pytest.mark.sim, pytest.mark.slow]
SLICE = 4  # scenes of the test split: the records hold `clutter-v1/test[:4]` (docs/zoo.md)


@pytest.fixture(scope="module")
def test_slice(tmp_path_factory):
    from semgrasp.sim.benchmark import make_benchmark

    out = tmp_path_factory.mktemp("zoo") / "clutter-v1-test"
    make_benchmark("clutter-v1", out, splits=["test"], limit=SLICE, workers=2)
    return out


@pytest.mark.parametrize("name", [e.name for e in zoo_entries(DEFAULT_ZOO)])
def test_each_zoo_model_matches_its_record(name, test_slice):
    from semgrasp.pipelines.zoo_scoring import TOLERANCE, differences, jsonable, score_model

    (entry,) = [e for e in zoo_entries(DEFAULT_ZOO) if e.name == name]
    recorded = entry.records[f"clutter-v1/test[:{SLICE}]"]
    measured = jsonable(score_model(f"zoo:{name}", test_slice, "test"))
    assert measured["n"] > 0
    assert differences(measured, recorded) == [], f"tolerance ± {TOLERANCE}"


def test_the_rescore_command_agrees(test_slice, capsys):
    from semgrasp.cli import main

    names = [e.name for e in zoo_entries(DEFAULT_ZOO)][:2]
    assert main(["zoo", "rescore", "--data", str(test_slice), "--models", ",".join(names)]) == 0
    assert f"{len(names)} of {len(names)} models match their records" in capsys.readouterr().out


def test_rescore_on_data_without_records_prints_what_it_measured(test_slice, tmp_path, capsys):
    import json
    import shutil

    from semgrasp.cli import main

    other = tmp_path / "other"
    shutil.copytree(test_slice, other)
    synth = json.loads((other / "synth.json").read_text())
    synth["benchmark"]["name"] = "clutter-vX"
    (other / "synth.json").write_text(json.dumps(synth))
    name = zoo_entries(DEFAULT_ZOO)[0].name
    assert main(["zoo", "rescore", "--data", str(other), "--models", name]) == 1
    printed = capsys.readouterr().out
    assert f"FAILED  {name}: no record for clutter-vX/test[:4]" in printed
    assert "measured: " in printed and "n " in printed.split("measured: ")[1]
