"""`semgrasp doctor`: is this installation able to do everything semgrasp does?

Each check imports what it inspects inside a try block, so one broken package is reported
instead of crashing the doctor. The render probe runs in a subprocess: a broken Vulkan driver
can segfault the process that touches it.
"""

from __future__ import annotations

import importlib
import importlib.metadata as metadata
import json
import os
import platform
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from semgrasp.core.vulkan import configure_vulkan_environment, describe_icd

OK, WARN, FAIL = "ok", "warn", "fail"

# (distribution, import name, minimum version or None)
REQUIRED_PACKAGES: tuple[tuple[str, str, str | None], ...] = (
    ("numpy", "numpy", "1.24"),
    ("Pillow", "PIL", "10.0"),
    ("PyYAML", "yaml", "6.0"),
    ("shapely", "shapely", "2.0"),
    ("pandas", "pandas", "2.0"),
    ("pycocotools", "pycocotools.mask", None),
    ("matplotlib", "matplotlib", None),
    ("rich", "rich", None),
    ("timm", "timm", None),
    ("sapien", "sapien", "3.0"),
)
OPENCV_DISTRIBUTIONS = (
    "opencv-python-headless",
    "opencv-python",
    "opencv-contrib-python-headless",
    "opencv-contrib-python",
)


@dataclass
class Check:
    """One line of the doctor's report."""

    name: str
    status: str
    detail: str
    data: dict[str, Any] = field(default_factory=dict)


def _version_tuple(text: str) -> tuple[int, ...]:
    parts = []
    for piece in text.split("+")[0].split("."):
        digits = "".join(ch for ch in piece if ch.isdigit())
        if not digits:
            break
        parts.append(int(digits))
    return tuple(parts)


def _guarded(name: str, body: Callable[[], Check]) -> Check:
    try:
        return body()
    except Exception as error:  # the doctor reports every failure instead of raising
        return Check(name, FAIL, f"{type(error).__name__}: {error}")


def check_python() -> Check:
    version = platform.python_version()
    status = OK if sys.version_info >= (3, 10) else FAIL
    return Check("python", status, f"{version} ({sys.executable})", {"version": version})


def check_package(distribution: str, module: str, minimum: str | None) -> Check:
    def body() -> Check:
        try:
            version = metadata.version(distribution)
        except metadata.PackageNotFoundError:
            return Check(distribution, FAIL, "not installed (run `make setup`)")
        try:
            importlib.import_module(module)
        except ImportError as error:
            return Check(
                distribution,
                FAIL,
                f"{version} is installed but import fails: {error}",
                {"version": version},
            )
        if minimum and _version_tuple(version) < _version_tuple(minimum):
            return Check(
                distribution,
                FAIL,
                f"{version} is older than the {minimum} needed",
                {"version": version},
            )
        return Check(distribution, OK, version, {"version": version})

    return _guarded(distribution, body)


def check_torch() -> Check:
    def body() -> Check:
        import torch

        threads = torch.get_num_threads()
        data: dict[str, Any] = {
            "version": torch.__version__,
            "threads": threads,
            "cuda": torch.cuda.is_available(),
        }
        product = torch.ones(2, 2) @ torch.ones(2, 2)
        if float(product.sum()) != 8.0:
            return Check("torch", FAIL, "a 2x2 matrix product gave a wrong result", data)
        if data["cuda"]:
            names = [torch.cuda.get_device_name(i) for i in range(torch.cuda.device_count())]
            data["cuda_devices"] = names
            device = f"CUDA: {', '.join(names)}"
        else:
            device = f"CPU, {threads} threads"
        return Check("torch", OK, f"{torch.__version__} ({device})", data)

    return _guarded("torch", body)


def check_torchvision() -> Check:
    def body() -> Check:
        import torch
        import torchvision
        from torchvision.ops import nms

        # A torchvision built for another torch imports but fails here
        # ("operator torchvision::nms does not exist").
        keep = nms(torch.tensor([[0.0, 0, 10, 10], [1, 1, 11, 11]]), torch.tensor([0.9, 0.8]), 0.5)
        if keep.tolist() != [0]:
            return Check("torchvision", FAIL, f"nms gave {keep.tolist()}, expected [0]")
        return Check(
            "torchvision", OK, torchvision.__version__, {"version": torchvision.__version__}
        )

    return _guarded("torchvision", body)


def check_opencv() -> Check:
    def body() -> Check:
        installed = {}
        for name in OPENCV_DISTRIBUTIONS:
            try:
                installed[name] = metadata.version(name)
            except metadata.PackageNotFoundError:
                continue
        data: dict[str, Any] = {"distributions": installed}
        if not installed:
            return Check("opencv", FAIL, "no OpenCV installed (need opencv-python-headless)", data)
        if len(installed) > 1:
            return Check(
                "opencv",
                FAIL,
                f"{len(installed)} OpenCV distributions share the cv2 package "
                f"({', '.join(installed)}): uninstall all, then "
                "`pip install --no-deps opencv-python-headless`",
                data,
            )
        import cv2

        build = cv2.getBuildInformation()
        gui = next(
            (
                line.split(":", 1)[1].strip()
                for line in build.splitlines()
                if line.strip().startswith("GUI:")
            ),
            "unknown",
        )
        data.update(version=cv2.__version__, gui=gui)
        (distribution,) = installed
        return Check("opencv", OK, f"{cv2.__version__} from {distribution} (GUI: {gui})", data)

    return _guarded("opencv", body)


def check_vulkan(env: dict[str, str]) -> Check:
    manifest = configure_vulkan_environment(env)
    info = describe_icd(manifest)
    if not manifest:
        return Check("vulkan", WARN, str(info["note"]), info)
    if not info["exists"]:
        return Check(
            "vulkan", FAIL, f"ICD {manifest} names a missing driver {info['library']}", info
        )
    return Check("vulkan", OK, f"ICD {manifest} -> {info['library']}", info)


def check_render(
    env: dict[str, str], timeout_s: float, size: int = 224, command: list[str] | None = None
) -> Check:
    """Run the render probe (or `command`, for tests) in a subprocess and judge its output."""
    command = command or [
        sys.executable,
        "-m",
        "semgrasp.sim.render_probe",
        "--width",
        str(size),
        "--height",
        str(size),
    ]
    start = time.perf_counter()
    try:
        completed = subprocess.run(
            command, env=env, capture_output=True, text=True, timeout=timeout_s, check=False
        )
    except subprocess.TimeoutExpired:
        return Check("render", FAIL, f"render probe did not finish in {timeout_s:.0f} s")
    wall_s = time.perf_counter() - start
    if completed.returncode < 0:
        signame = signal.Signals(-completed.returncode).name
        return Check(
            "render",
            FAIL,
            f"render probe crashed with {signame}: the Vulkan driver is broken "
            "(run `make setup`, or set VK_ICD_FILENAMES to a Mesa >= 24 lavapipe)",
            {"returncode": completed.returncode},
        )
    lines = [line for line in completed.stdout.splitlines() if line.startswith("{")]
    if not lines:
        tail = (completed.stderr or completed.stdout).strip().splitlines()[-3:]
        return Check("render", FAIL, f"render probe printed no result: {' | '.join(tail)}")
    result = json.loads(lines[-1])
    result["wall_s"] = round(wall_s, 3)
    if not result.get("ok"):
        reason = result.get("error") or f"wrong frame content: {result.get('checks')}"
        return Check("render", FAIL, f"render probe failed: {reason}", result)
    detail = (
        f"{size}x{size} RGB + depth + segmentation: first frame {result['first_frame_s']:.2f} s,"
        f" then {result['frame_ms_median']:.1f} ms a frame (sapien {result['sapien']})"
    )
    return Check("render", OK, detail, result)


def run_doctor(*, render: bool = True, render_timeout_s: float = 180.0) -> list[Check]:
    """Run every check; the render probe only when `render`."""
    checks = [check_python()]
    checks.append(check_torch())
    checks.append(check_torchvision())
    checks.extend(check_package(*spec) for spec in REQUIRED_PACKAGES)
    checks.append(check_opencv())
    env = dict(os.environ)
    checks.append(check_vulkan(env))
    if render:
        checks.append(check_render(env, render_timeout_s))
    return checks


def checks_to_json(checks: list[Check]) -> list[dict[str, Any]]:
    return [asdict(check) for check in checks]
