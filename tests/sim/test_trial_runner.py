"""Trial bookkeeping: Wilson intervals, shards, merging shard records (pure Python)."""

import pytest

from semgrasp.core.errors import SemgraspError
from semgrasp.sim.grasp_trials import summarise
from semgrasp.sim.trial_runner import merge_records, parse_shard, shard_indices, wilson_interval


@pytest.mark.parametrize(
    ("successes", "trials", "expected"),
    [(5, 10, (0.2366, 0.7634)), (0, 10, (0.0, 0.2775)), (91, 100, (0.8377, 0.9519))],
)
def test_wilson_interval_matches_published_values(successes, trials, expected):
    assert wilson_interval(successes, trials) == pytest.approx(expected, abs=1e-4)


def test_shards_split_the_trials_without_overlap():
    assert parse_shard(None) == (0, 1) and parse_shard("2/3") == (2, 3)
    parts = [shard_indices(10, (i, 3)) for i in range(3)]
    assert sorted(sum(parts, [])) == list(range(10))
    for bad in ("3/3", "a/b", "1", "-1/2"):
        with pytest.raises(SemgraspError, match="--shard"):
            parse_shard(bad)


def _trial(index, outcome):
    return {
        "index": index,
        "outcome": outcome,
        "success": outcome == "success",
        "detection_s": 0.1,
        "trial_s": 1.0,
    }


def _record(shard, trials):
    base = {"kind": "sim.grasp", "settings": {"preset": "dense"}, "method": "oracle", "seed": 0}
    return {**base, "trials_requested": 4, "shard": shard, "wall_s": 2.0, "trials": trials}


def test_merging_shards_recomputes_the_numbers():
    a = _record("0/2", [_trial(0, "success"), _trial(2, "slipped")])
    b = _record("1/2", [_trial(1, "success"), _trial(3, "no_grasp")])
    merged = merge_records([a, b], summarise)
    assert [t["index"] for t in merged["trials"]] == [0, 1, 2, 3]
    assert merged["successes"] == 2 and merged["trials_scored"] == 4
    assert merged["failures"]["slipped"] == 1 and merged["failures"]["no_grasp"] == 1
    assert merged["wall_s"] == 4.0 and merged["shards"] == ["0/2", "1/2"]


def test_merging_refuses_overlapping_or_different_runs():
    a = _record("0/2", [_trial(0, "success")])
    with pytest.raises(SemgraspError, match="share trials"):
        merge_records([a, a], summarise)
    other = {**_record("1/2", [_trial(1, "success")]), "seed": 1}
    with pytest.raises(SemgraspError, match="seed"):
        merge_records([a, other], summarise)
