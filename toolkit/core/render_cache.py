"""The on-disk cache of what the Vulkan driver compiles for SAPIEN's renderer.

Mesa (lavapipe included) keeps compiled shaders on disk when ``MESA_SHADER_CACHE_DIR`` names
a writable folder. Before SAPIEN is imported, `configure_render_cache` points it at
semgrasp's own folder, one per driver build and SAPIEN version (``<root>/<key>``, the key
from the driver library's name, size and modification time and SAPIEN's version), so a new
driver or SAPIEN starts a fresh cache instead of trusting entries of another build. The root
is ``$SEMGRASP_RENDER_CACHE``, else ``$XDG_CACHE_HOME/semgrasp/render``, else
``~/.cache/semgrasp/render``. A user who set ``MESA_SHADER_CACHE_DIR`` or
``MESA_SHADER_CACHE_DISABLE`` keeps that choice.

What it saves is measured by ``semgrasp bench synth`` (the renderer's first-ever and cached
start, docs/synthetic-data.md): about 1 s of the ~6 s first frame on lavapipe. Most of that
first frame is not compilation but SAPIEN computing its BRDF lookup table on the device,
which no setting caches.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import MutableMapping
from pathlib import Path

ROOT_VARIABLE = "SEMGRASP_RENDER_CACHE"
MESA_VARIABLES = ("MESA_SHADER_CACHE_DIR", "MESA_SHADER_CACHE_DISABLE")


def cache_root(env: MutableMapping[str, str]) -> Path:
    """The folder holding one cache per driver build and SAPIEN version."""
    if env.get(ROOT_VARIABLE):
        return Path(env[ROOT_VARIABLE])
    base = Path(env["XDG_CACHE_HOME"]) if env.get("XDG_CACHE_HOME") else Path.home() / ".cache"
    return base / "semgrasp" / "render"


def driver_identity(manifest: str | None) -> str:
    """The driver library's file name, size and modification time (nanoseconds), from the
    first ICD manifest of `manifest`; ``system`` when none is chosen or it is unreadable."""
    if not manifest:
        return "system"
    try:
        data = json.loads(Path(manifest.split(os.pathsep)[0]).read_text(encoding="utf-8"))
        library = Path(data["ICD"]["library_path"])
        stat = library.stat()
    except (OSError, ValueError, KeyError, TypeError):
        return "system"
    return f"{library.name}:{stat.st_size}:{stat.st_mtime_ns}"


def sapien_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("sapien")
    except PackageNotFoundError:
        return "none"


def cache_key(manifest: str | None) -> str:
    """``sapien-<version>-<12 hex digits of the driver's identity>``."""
    digest = hashlib.sha256(driver_identity(manifest).encode()).hexdigest()[:12]
    return f"sapien-{sapien_version()}-{digest}"


def configure_render_cache(
    manifest: str | None, env: MutableMapping[str, str] | None = None
) -> Path | None:
    """Set ``MESA_SHADER_CACHE_DIR`` to this driver's and SAPIEN's cache folder (made if
    needed); None, changing nothing, where the user chose otherwise or it cannot be made."""
    env = os.environ if env is None else env
    if any(variable in env for variable in MESA_VARIABLES):
        return None
    folder = cache_root(env) / cache_key(manifest)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None  # a read-only home: Mesa then uses its own default, or none
    env["MESA_SHADER_CACHE_DIR"] = str(folder)
    return folder
