"""Where the Vulkan driver SAPIEN renders with comes from.

`make setup` unpacks Mesa's lavapipe (a CPU Vulkan driver, Mesa >= 24) into the project and
copies its ICD manifest to ``<venv>/share/semgrasp/vulkan-icd.json``. Before SAPIEN is
imported, `configure_vulkan_environment` points ``VK_ICD_FILENAMES`` at that manifest unless
the user already chose a driver (``VK_ICD_FILENAMES`` or ``VK_DRIVER_FILES`` set), so a GPU
machine keeps its own driver by setting either variable.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import MutableMapping
from pathlib import Path

ICD_VARIABLES = ("VK_ICD_FILENAMES", "VK_DRIVER_FILES")
OVERRIDE_VARIABLE = "SEMGRASP_VULKAN_ICD"


def installed_icd() -> Path | None:
    """The ICD manifest semgrasp's setup installed, if any."""
    candidates = []
    if os.environ.get(OVERRIDE_VARIABLE):
        candidates.append(Path(os.environ[OVERRIDE_VARIABLE]))
    candidates.append(Path(sys.prefix) / "share" / "semgrasp" / "vulkan-icd.json")
    # A source checkout (editable install) also finds the unpacked driver directly.
    candidates.append(Path(__file__).resolve().parents[2] / ".vendor" / "vulkan" / "icd.json")
    return next((path for path in candidates if path.is_file()), None)


def configure_vulkan_environment(env: MutableMapping[str, str] | None = None) -> str | None:
    """Set ``VK_ICD_FILENAMES`` to the installed lavapipe unless a driver is already chosen.

    Returns the ICD manifest path(s) now in effect, or None when the loader will search the
    system's default locations.
    """
    env = os.environ if env is None else env
    for variable in ICD_VARIABLES:
        if env.get(variable):
            return env[variable]
    icd = installed_icd()
    if icd is None:
        return None
    env["VK_ICD_FILENAMES"] = str(icd)
    return str(icd)


def describe_icd(manifest: str | None) -> dict[str, object]:
    """What a manifest path (or ``:``-separated list) points at, for `semgrasp doctor`."""
    if not manifest:
        return {
            "manifest": None,
            "library": None,
            "exists": False,
            "note": "no ICD chosen: the Vulkan loader searches the system's default folders",
        }
    first = manifest.split(os.pathsep)[0]
    info: dict[str, object] = {"manifest": manifest, "library": None, "exists": False}
    try:
        data = json.loads(Path(first).read_text(encoding="utf-8"))
        library = data["ICD"]["library_path"]
        info.update(
            library=library,
            api_version=data["ICD"].get("api_version"),
            exists=Path(library).is_file() or "/" not in library,
        )
    except (OSError, ValueError, KeyError, TypeError) as error:
        info["note"] = f"unreadable manifest: {error}"
    return info
