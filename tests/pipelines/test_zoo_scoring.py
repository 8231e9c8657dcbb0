"""How far a rescored zoo model may be from its record: the noise of regenerating the data on
another CPU, not more."""

from semgrasp.pipelines.zoo_scoring import differences


def test_one_item_either_way_is_noise_more_is_a_difference():
    recorded = {"accuracy": 0.714286, "opening_error_mean": 0.11234, "n": 42}
    assert differences({"accuracy": 0.73, "opening_error_mean": 0.12, "n": 41}, recorded) == []
    far = differences({"accuracy": 0.60, "opening_error_mean": 0.11, "n": 38}, recorded)
    assert far == ["accuracy 0.6 ≠ recorded 0.714286 (± 0.0238)", "n 38 ≠ recorded 42 (± 2)"]


def test_a_small_record_allows_one_detection_and_missing_values_must_match():
    recorded = {"precision": 0.7, "recall": 0.12069, "map": None, "n": 12}
    assert (
        differences({"precision": 0.777778, "recall": 0.12, "map": None, "n": 12}, recorded) == []
    )
    assert differences({"precision": 0.9, "recall": 0.12, "map": 0.3, "n": 12}, recorded) == [
        "precision 0.9 ≠ recorded 0.7 (± 0.0833)",
        "map 0.3 ≠ recorded None",
    ]
