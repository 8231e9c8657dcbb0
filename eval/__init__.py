"""semgrasp.eval: segmentation, grasp and detection metrics, benchmarks, reports, CI scoring."""
