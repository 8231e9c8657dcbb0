import json
import subprocess
import sys

import pytest

from semgrasp import doctor
from semgrasp.doctor import FAIL, OK, check_opencv, check_package, check_render


def test_missing_package_fails_with_advice():
    check = check_package("no-such-distribution-xyz", "no_such_module", None)
    assert check.status == FAIL and "make setup" in check.detail


def test_too_old_package_fails():
    check = check_package("numpy", "numpy", "999.0")
    assert check.status == FAIL and "older than the 999.0" in check.detail


def test_broken_import_is_reported_not_raised(monkeypatch):
    monkeypatch.setitem(sys.modules, "yaml", None)
    check = check_package("PyYAML", "yaml", None)
    assert check.status == FAIL and "installed but import fails" in check.detail


def test_two_opencv_builds_fail(monkeypatch):
    real_version = doctor.metadata.version

    def fake_version(name):
        if name in ("opencv-python", "opencv-python-headless"):
            return "4.10.0"
        return real_version(name)

    monkeypatch.setattr(doctor.metadata, "version", fake_version)
    check = check_opencv()
    assert check.status == FAIL and "share the cv2 package" in check.detail


def test_this_environment_has_exactly_one_opencv():
    check = check_opencv()
    assert check.status == OK, check.detail
    assert list(check.data["distributions"]) == ["opencv-python-headless"]


def test_crashing_probe_is_reported():
    command = [sys.executable, "-c", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)"]
    check = check_render({}, timeout_s=60, command=command)
    assert check.status == FAIL and "SIGSEGV" in check.detail


def test_silent_probe_is_reported():
    check = check_render({}, timeout_s=60, command=[sys.executable, "-c", "print('hello')"])
    assert check.status == FAIL and "printed no result" in check.detail


@pytest.mark.sim
def test_render_probe_succeeds_after_setup(tmp_path):
    record_path = tmp_path / "doctor.json"
    result = subprocess.run(
        [sys.executable, "-m", "semgrasp.cli", "doctor", "--json", str(record_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    record = json.loads(record_path.read_text())
    assert record["kind"] == "doctor" and record["failed"] == []
    render = next(check for check in record["checks"] if check["name"] == "render")
    assert render["status"] == OK
    assert all(render["data"]["checks"].values())
    assert render["data"]["first_frame_s"] > 0 and render["data"]["frame_ms_median"] > 0


@pytest.mark.sim
def test_old_mesa_lavapipe_is_refused_cleanly(tmp_path):
    """Debian 12's own lavapipe (Mesa 22) lacks a feature SAPIEN needs: the probe must say so."""
    system_icd = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"
    import os

    if not os.path.exists(system_icd):
        pytest.skip(f"{system_icd} not on this machine")
    env = dict(os.environ, VK_ICD_FILENAMES=system_icd)
    check = check_render(env, timeout_s=300)
    assert check.status == FAIL
