"""semgrasp.datasets: the data model, one reader/writer per format, splits, augmentation."""
