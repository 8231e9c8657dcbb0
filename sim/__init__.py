"""semgrasp.sim: the SAPIEN scene, eye-in-hand camera, viewpoint strategy and grasp trials.

Importing this package points the Vulkan loader at the software driver that `make setup`
installed (unless ``VK_ICD_FILENAMES`` is already set), so SAPIEN can render without a GPU.
"""

from semgrasp.vulkan import configure_vulkan_environment

configure_vulkan_environment()
