"""The model zoo: packing, the manifest, sha256 checks, zoo:NAME wherever a checkpoint goes."""

from __future__ import annotations

import json

import pytest
import torch

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.models import build_model
from semgrasp.models.checkpoint import (
    content_checksum,
    load_checkpoint,
    model_from_checkpoint,
    save_checkpoint,
)
from semgrasp.models.pretrained import (
    DEFAULT_ZOO,
    add_to_zoo,
    load_model,
    verify_zoo,
    zoo_entries,
    zoo_entry,
)


def _grasp_checkpoint(path):
    model = build_model("grconvnet", input_channels=4, channel_size=4).eval()
    save_checkpoint(
        path,
        task="grasp",
        builder="grconvnet",
        model_options={"input_channels": 4, "channel_size": 4},
        classes=[],
        config={"train": {"seed": 0}},
        state_dict=model.state_dict(),
        grasp_view={"size": 32, "inputs": "rgbd", "mask_mode": "none", "width_scale": 150.0},
        optimizer={"state": {}, "param_groups": []},
    )
    return model


@pytest.fixture
def zoo(tmp_path, monkeypatch):
    folder = tmp_path / "zoo"
    model = _grasp_checkpoint(tmp_path / "run" / "last.pt")
    add_to_zoo(tmp_path / "run" / "last.pt", "tiny", zoo=folder, command="semgrasp train …")
    monkeypatch.setenv("SEMGRASP_ZOO", str(folder))
    return folder, model


def test_packed_weights_are_half_precision_and_load_as_the_model(zoo):
    folder, model = zoo
    (entry,) = zoo_entries()
    assert entry.name == "tiny" and entry.task == "grasp" and entry.dtype == "float16"
    assert entry.path == folder / "tiny.pt" and entry.bytes == entry.path.stat().st_size
    checkpoint = load_checkpoint("zoo:tiny")
    assert "optimizer" not in checkpoint  # slim: no training state
    assert checkpoint["state_dict"]["encoder.0.0.weight"].dtype == torch.float16
    rebuilt, _ = model_from_checkpoint("zoo:tiny")
    assert type(load_model("tiny")[0]) is type(rebuilt)
    assert rebuilt.encoder[0][0].weight.dtype == torch.float32
    x = torch.randn(1, 4, 32, 32)
    with torch.no_grad():
        torch.testing.assert_close(rebuilt(x), model(x), atol=2e-2, rtol=2e-2)
    assert [problem for _, problem in verify_zoo()] == [None]
    again = add_to_zoo(folder.parent / "run" / "last.pt", "tiny", zoo=folder)
    assert again.sha256 == entry.sha256  # packing is byte-reproducible


def test_packed_files_carry_the_checksum_of_their_content(zoo):
    checkpoint = load_checkpoint("zoo:tiny")  # the shipped files predate it: they have none
    assert checkpoint["checksum"] == content_checksum(checkpoint)


def test_a_changed_file_is_refused_before_it_is_loaded(zoo):
    folder, _ = zoo
    data = bytearray((folder / "tiny.pt").read_bytes())
    data[len(data) // 2] ^= 0x01  # one flipped bit
    (folder / "tiny.pt").write_bytes(bytes(data))
    with pytest.raises(DataError, match="sha256"):
        load_checkpoint("zoo:tiny")
    ((_, problem),) = verify_zoo()
    assert "sha256" in problem


def test_unknown_names_and_escaping_files_are_clear_errors(zoo):
    folder, _ = zoo
    with pytest.raises(SemgraspError, match=r"no such model .*models: tiny"):
        zoo_entry("nope")
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["models"][0]["file"] = "../outside.pt"
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DataError, match="plain name inside the zoo folder"):
        zoo_entries()


def test_zoo_commands_list_verify_and_fail_on_damage(zoo, capsys):
    from semgrasp.cli import main

    assert main(["zoo", "list", "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert {"name", "task", "file", "sha256", "bytes"} <= set(row)
    assert main(["zoo", "verify"]) == 0
    folder, _ = zoo
    (folder / "tiny.pt").write_bytes(b"not a checkpoint")
    assert main(["zoo", "verify"]) == 1
    assert "FAILED  tiny" in capsys.readouterr().out


def test_the_shipped_manifest_lists_every_method_default():
    """The names the methods default to (`ZOO_DEFAULTS` and per-method ones) are in the
    shipped zoo, and every shipped file matches its sha256 and loads."""
    from semgrasp.pipelines.methods import METHODS, ZOO_DEFAULTS

    names = {e.name for e in zoo_entries(DEFAULT_ZOO)}
    wanted = set(ZOO_DEFAULTS.values())
    for spec in METHODS.values():
        wanted |= set((spec.zoo or {}).values())
    assert wanted <= names
    assert sum(e.bytes for e in zoo_entries(DEFAULT_ZOO)) <= 64 * 1024 * 1024
    assert all(problem is None for _, problem in verify_zoo(DEFAULT_ZOO))


def test_methods_default_to_the_zoo_and_say_so_when_it_lacks_a_model(tmp_path, monkeypatch):
    from semgrasp.pipelines.methods import METHODS, build_method, zoo_options

    folder = tmp_path / "zoo"
    _grasp_checkpoint(tmp_path / "run" / "last.pt")
    add_to_zoo(tmp_path / "run" / "last.pt", "grconvnet", zoo=folder)
    monkeypatch.setenv("SEMGRASP_ZOO", str(folder))
    assert zoo_options(METHODS["grcnn"], {}) == {"grasp_net": "zoo:grconvnet"}
    assert zoo_options(METHODS["grcnn"], {"grasp_net": "mine.pt"}) == {}
    build_method("grcnn")  # no option: the zoo's GR-ConvNet
    with pytest.raises(SemgraspError, match=r"needs --segmenter, --grasp-net .*zoo list"):
        build_method("mask-grcnn")
