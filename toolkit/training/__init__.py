"""semgrasp.training: the one training engine, distributed set-up, one task per model family,
the recipes.
"""
