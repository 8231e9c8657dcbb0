import json

from semgrasp.core.vulkan import configure_vulkan_environment, describe_icd, installed_icd


def test_user_choice_is_kept():
    env = {"VK_ICD_FILENAMES": "/opt/my/icd.json"}
    assert configure_vulkan_environment(env) == "/opt/my/icd.json"
    assert env == {"VK_ICD_FILENAMES": "/opt/my/icd.json"}
    env = {"VK_DRIVER_FILES": "/x.json"}
    assert configure_vulkan_environment(env) == "/x.json"
    assert "VK_ICD_FILENAMES" not in env


def test_override_variable_points_at_a_manifest(tmp_path, monkeypatch):
    library = tmp_path / "libvulkan_lvp.so"
    library.write_bytes(b"")
    manifest = tmp_path / "icd.json"
    manifest.write_text(
        json.dumps(
            {
                "file_format_version": "1.0.0",
                "ICD": {"library_path": str(library), "api_version": "1.4"},
            }
        )
    )
    monkeypatch.setenv("SEMGRASP_VULKAN_ICD", str(manifest))
    assert installed_icd() == manifest
    env: dict[str, str] = {}
    assert configure_vulkan_environment(env) == str(manifest)
    assert env["VK_ICD_FILENAMES"] == str(manifest)
    info = describe_icd(str(manifest))
    assert info["exists"] is True and info["library"] == str(library)
    library.unlink()
    assert describe_icd(str(manifest))["exists"] is False


def test_describe_unreadable_manifest(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    assert "unreadable manifest" in describe_icd(str(bad))["note"]
    assert describe_icd(None)["manifest"] is None
