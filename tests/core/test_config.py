import pytest

from semgrasp.core.config import apply_overrides, load_config, parse_override
from semgrasp.core.errors import DataError

DEFAULTS = {"model": {"name": "grconvnet", "channels": 32}, "train": {"lr": 0.001, "amp": False}}


def test_override_values_are_yaml():
    assert parse_override("a.b=3") == (["a", "b"], 3)
    assert parse_override("x=0.5") == (["x"], 0.5)
    assert parse_override("flag=true") == (["flag"], True)
    assert parse_override("sizes=[64, 96]") == (["sizes"], [64, 96])
    assert parse_override("name=null") == (["name"], None)
    assert parse_override("path=a=b") == (["path"], "a=b")


@pytest.mark.parametrize("bad", ["novalue", "=3", "a..b=1"])
def test_bad_override(bad):
    with pytest.raises(DataError):
        parse_override(bad)


def test_file_then_overrides(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("model:\n  channels: 16\ntrain:\n  lr: 0.01\n")
    config = load_config(path, ["train.lr=0.1", "train.amp=true"], defaults=DEFAULTS)
    assert config == {
        "model": {"name": "grconvnet", "channels": 16},
        "train": {"lr": 0.1, "amp": True},
    }
    assert DEFAULTS["train"]["lr"] == 0.001  # defaults are not mutated


def test_unknown_key_names_it(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("train:\n  learning_rate: 0.01\n")
    with pytest.raises(DataError, match=r"c.yaml: train.learning_rate: unknown key"):
        load_config(path, defaults=DEFAULTS)
    with pytest.raises(DataError, match="train.lrr: unknown key"):
        load_config(None, ["train.lrr=1"], defaults=DEFAULTS)


def test_without_defaults_anything_goes():
    assert apply_overrides({}, ["a.b.c=1"]) == {"a": {"b": {"c": 1}}}


def test_bad_yaml_and_bad_top_level(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(DataError, match="bad.yaml: not valid YAML"):
        load_config(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(DataError, match="must be a mapping"):
        load_config(listy)
    with pytest.raises(DataError, match="config file not found"):
        load_config(tmp_path / "none.yaml")


def test_safe_loader_only(tmp_path):
    path = tmp_path / "evil.yaml"
    path.write_text("a: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(DataError, match="not valid YAML"):
        load_config(path)
