"""semgrasp.sim: the SAPIEN scene, eye-in-hand camera, viewpoint strategy and grasp trials.

Importing this package points the Vulkan loader at the software driver that `make setup`
installed (unless ``VK_ICD_FILENAMES`` is already set), so SAPIEN can render without a GPU,
and the driver's shader cache at semgrasp's folder for that driver and SAPIEN version
(`semgrasp.core.render_cache`).
"""

if __name__ != "semgrasp.sim":  # the folder imported by its own name (from the repository root)
    raise ImportError(
        f"{__name__!r} is the folder of semgrasp.sim: import semgrasp.sim instead "
        "(`pip install -e .` or `make setup` makes it importable)"
    )

from semgrasp.core.render_cache import configure_render_cache
from semgrasp.core.vulkan import configure_vulkan_environment

configure_render_cache(configure_vulkan_environment())
