"""The renderer's shader cache folder: one per driver build and SAPIEN version, the user's
own Mesa settings kept."""

from __future__ import annotations

import json
import os

from semgrasp.core.render_cache import cache_key, configure_render_cache, driver_identity


def _manifest(tmp_path, content: bytes = b"driver") -> str:
    library = tmp_path / "libvulkan_lvp.so"
    library.write_bytes(content)
    manifest = tmp_path / "icd.json"
    manifest.write_text(json.dumps({"ICD": {"library_path": str(library)}}))
    return str(manifest)


def test_the_cache_folder_is_keyed_by_the_driver_build(tmp_path):
    manifest = _manifest(tmp_path)
    env = {"SEMGRASP_RENDER_CACHE": str(tmp_path / "cache")}
    folder = configure_render_cache(manifest, env)
    assert folder is not None and folder.is_dir()
    assert env["MESA_SHADER_CACHE_DIR"] == str(folder)
    assert folder.parent == tmp_path / "cache" and folder.name.startswith("sapien-")
    before = cache_key(manifest)
    (tmp_path / "libvulkan_lvp.so").write_bytes(b"another driver build")  # size and time change
    assert cache_key(manifest) != before
    assert driver_identity(None) == driver_identity(str(tmp_path / "missing.json")) == "system"


def test_the_users_mesa_settings_are_kept(tmp_path):
    manifest = _manifest(tmp_path)
    for variable in ("MESA_SHADER_CACHE_DIR", "MESA_SHADER_CACHE_DISABLE"):
        env = {variable: "mine", "SEMGRASP_RENDER_CACHE": str(tmp_path / "cache")}
        assert configure_render_cache(manifest, env) is None
        assert env == {variable: "mine", "SEMGRASP_RENDER_CACHE": str(tmp_path / "cache")}
    assert not (tmp_path / "cache").exists()


def test_the_default_root_follows_xdg(tmp_path):
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    folder = configure_render_cache(None, env)
    assert folder is not None and folder.parent == tmp_path / "xdg" / "semgrasp" / "render"


def test_a_folder_that_cannot_be_made_changes_nothing(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    env = {"SEMGRASP_RENDER_CACHE": str(blocker / "cache")}
    assert configure_render_cache(None, env) is None
    assert "MESA_SHADER_CACHE_DIR" not in env
    assert os.path.isfile(blocker)
