"""Render one RGB + depth + segmentation frame with SAPIEN and report what came out.

Run as ``python -m semgrasp.sim.render_probe`` (that is how `semgrasp doctor` runs it: in a
subprocess, since a broken Vulkan driver can crash the process). Prints one JSON line. The
scene is a red 10 cm cube on the ground under a camera 1 m up looking straight down; the probe
succeeds only when the frame shows the cube where it must be: segmented at the image centre,
at the expected depth, and redder than the ground.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import semgrasp.sim  # noqa: F401  (points Vulkan at the installed driver before sapien loads)

CAMERA_HEIGHT_M = 1.0
CUBE_HALF_SIZE_M = 0.05
LOOK_DOWN_WXYZ = [0.7071068, 0.0, 0.7071068, 0.0]  # camera +x (forward) onto world -z


def probe(width: int, height: int, frames: int, shader: str = "forward") -> dict[str, object]:
    start = time.perf_counter()
    import sapien

    from semgrasp.sim.clutter_scene import shader_dir

    sapien.render.set_camera_shader_dir(shader_dir(shader))
    scene = sapien.Scene()
    scene.set_ambient_light([0.4, 0.4, 0.4])
    scene.add_directional_light([0.3, 0.2, -1.0], [0.8, 0.8, 0.8], shadow=False)
    scene.add_ground(0.0, render_material=[0.5, 0.5, 0.5, 1.0])
    builder = scene.create_actor_builder()
    half = [CUBE_HALF_SIZE_M] * 3
    builder.add_box_collision(half_size=half)
    builder.add_box_visual(half_size=half, material=[0.9, 0.1, 0.1, 1.0])
    cube = builder.build_static(name="probe_cube")
    cube.set_pose(sapien.Pose([0.0, 0.0, CUBE_HALF_SIZE_M]))
    camera = scene.add_camera("probe_camera", width, height, np.deg2rad(60.0), 0.01, 10.0)
    camera.entity.set_pose(sapien.Pose([0.0, 0.0, CAMERA_HEIGHT_M], LOOK_DOWN_WXYZ))

    def render() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        scene.update_render()
        camera.take_picture()
        color = camera.get_picture("Color")
        position = camera.get_picture("Position")
        segmentation = camera.get_picture("Segmentation")
        return color, position, segmentation

    color, position, segmentation = render()
    first_frame_s = time.perf_counter() - start
    times = []
    for _ in range(frames):
        tick = time.perf_counter()
        color, position, segmentation = render()
        times.append(time.perf_counter() - tick)

    rgb = (np.clip(color[..., :3], 0, 1) * 255).astype(np.uint8)
    depth = -position[..., 2]
    entity_ids = segmentation[..., 1]
    centre = (height // 2, width // 2)
    cube_id = cube.per_scene_id
    cube_pixels = entity_ids == cube_id
    expected_depth = CAMERA_HEIGHT_M - 2 * CUBE_HALF_SIZE_M
    checks = {
        "cube_at_centre": bool(entity_ids[centre] == cube_id),
        "cube_depth_ok": bool(abs(float(depth[centre]) - expected_depth) < 0.01),
        "cube_is_red": bool(
            cube_pixels.any() and rgb[cube_pixels][:, 0].mean() > rgb[cube_pixels][:, 1].mean() + 40
        ),
        "ground_visible": bool((entity_ids != cube_id).any()),
    }
    return {
        "ok": all(checks.values()),
        "checks": checks,
        "sapien": sapien.__version__,
        "device": str(sapien.render.get_device_summary()).strip(),
        "size": [width, height],
        "first_frame_s": round(first_frame_s, 3),
        "frame_ms_median": round(1000 * float(np.median(times)), 2) if times else None,
        "frames": frames,
        "shader": shader,
        "cube_pixels": int(cube_pixels.sum()),
        "depth_at_centre_m": round(float(depth[centre]), 4),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=224)
    parser.add_argument("--height", type=int, default=224)
    parser.add_argument("--frames", type=int, default=5, help="frames timed after the first")
    parser.add_argument("--shader", choices=("forward", "default"), default="forward")
    args = parser.parse_args(argv)
    try:
        result = probe(args.width, args.height, args.frames, args.shader)
    except Exception as error:  # reported to the parent as data, not a traceback
        result = {"ok": False, "error": f"{type(error).__name__}: {error}"}
    print(json.dumps(result))
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
