"""semgrasp.core: The ground floor: errors, atomic writes, path confinement, locks and output
ownership, records I/O, config, image I/O and preprocessing, the Vulkan set-up. Imports
nothing else of semgrasp.
"""
