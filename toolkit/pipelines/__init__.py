"""semgrasp.pipelines: Trained models put to work: loading them, the mask-guided, box-crop and
YOLO–GG pipelines, the one method registry of offline scoring and sim trials, zoo scoring.
"""
