"""semgrasp.models: segmentation, grasp and detection networks, registered by name."""
