"""The conversion benchmark behind ``semgrasp bench convert``.

A LabelMe dataset is built from the real labelme examples in the shared fixtures (semantic,
instance, primitives and the tutorial with embedded ``imageData``), repeated under new stems
until it holds at least `images` images. It is converted to VOC with 1 and with 2 worker
processes (the whole `convert` call is timed: listing, the label scan, worker start-up,
writing, the aggregate files), and, in the same run, the *baseline* is timed: decoding every
source image and encoding every output (the JPEG and the two label PNGs, written to files) in
one process, with no rasterisation or bookkeeping. Each is run `repeats` times, alternating.
The headline numbers use the best run of each (as `timeit` advises: other processes on a
shared machine only ever add time); medians are recorded too. Targets: conversion (1 worker)
≤ 1.5 × baseline; 2 workers ≥ 1.7 × 1 worker.

The *default* run is what a user types: ``semgrasp convert --from labelme --to voc SRC DST``
with no other option, as a fresh process (start-up, imports and ``--workers auto``
included), timed from outside. labelme's own converter is GPL and not a dependency: given its
command (`labelme_command`, e.g. ``python labelme2voc.py`` from the labelme sources), it is run
as an outside process in the same alternation (``CMD SRC DST --labels FILE --noobject
--noviz``, the labels file written from the dataset's labels), or its seconds measured
elsewhere are given (`labelme_s`); the record holds the ratio, whose target is ≥ 2.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

LABELME_EXAMPLES = ("semantic/data_annotated", "instance/data_annotated", "primitives", "tutorial")
TARGET_COST = 1.5
TARGET_SPEEDUP = 1.7
TARGET_VS_LABELME = 2.0


def build_dataset(fixtures: Path, dest: Path, images: int) -> int:
    """Copy the labelme examples under `fixtures` into `dest` until ≥ `images`; returns count."""
    sources = []
    for folder in LABELME_EXAMPLES:
        example = folder.split("/")[0]
        sources.extend((example, p) for p in sorted((fixtures / "labelme" / folder).glob("*.json")))
    if not sources:
        raise FileNotFoundError(f"no labelme examples under {fixtures / 'labelme'}")
    dest.mkdir(parents=True, exist_ok=True)
    count = 0
    copy = 0
    while count < images:
        for example, json_file in sources:
            data = json.loads(json_file.read_text(encoding="utf-8"))
            stem = f"r{copy:03d}_{example}_{json_file.stem}"
            if not data.get("imageData"):
                image = json_file.parent / data["imagePath"]
                target = dest / f"{stem}{image.suffix}"
                shutil.copyfile(image, target)
                data["imagePath"] = target.name
            (dest / f"{stem}.json").write_text(json.dumps(data), encoding="utf-8")
            count += 1
        copy += 1
    return count


def _baseline(source: Path, converted: Path, scratch: Path) -> float:
    """Seconds to decode every source image and encode every output of the conversion."""
    import numpy as np
    from PIL import Image

    from semgrasp.core.image_io import read_image, write_image
    from semgrasp.datasets.voc import write_palette_png

    jobs = []
    for json_file in sorted(source.glob("*.json")):
        data = json.loads(json_file.read_text(encoding="utf-8"))
        stem = json_file.stem
        maps = [
            np.asarray(Image.open(converted / folder / f"{stem}.png"))
            for folder in ("SegmentationClass", "SegmentationObject")
        ]
        jobs.append((json_file, data, maps))
    scratch.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    for json_file, data, maps in jobs:
        encoded = data.get("imageData")
        if encoded:
            image = read_image(base64.b64decode(encoded))
        else:
            image = read_image(json_file.parent / data["imagePath"])
        write_image(scratch / f"{json_file.stem}.jpg", image)
        for index, label in enumerate(maps):
            write_palette_png(scratch / f"{json_file.stem}_{index}.png", label)
    return time.perf_counter() - started


def _labels_file(source: Path, path: Path) -> Path:
    """labelme2voc's labels file for `source`: ``__ignore__``, ``_background_``, the rest."""
    labels: set[str] = set()
    for json_file in source.glob("*.json"):
        labels.update(s["label"] for s in json.loads(json_file.read_text("utf-8"))["shapes"])
    rest = sorted(labels - {"__ignore__", "_background_"})
    path.write_text("\n".join(["__ignore__", "_background_", *rest]) + "\n", encoding="utf-8")
    return path


def _labelme_process(command: list[str], source: Path, dest: Path, labels: Path) -> float:
    """Seconds of labelme's converter run as `command` ``SRC DST --labels L --noobject
    --noviz`` (an outside process: labelme is GPL and never imported)."""
    import subprocess

    from semgrasp.core.errors import SemgraspError

    argv = [*command, str(source), str(dest), "--labels", str(labels), "--noobject", "--noviz"]
    started = time.perf_counter()
    try:
        done = subprocess.run(argv, capture_output=True, text=True)
    except OSError as error:
        raise SemgraspError(f"cannot run labelme's converter {command[0]!r}: {error}") from None
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"]
        raise SemgraspError(
            f"labelme's converter ({' '.join(command)}) failed with exit code "
            f"{done.returncode}: {tail[0]}"
        )
    return seconds


def _default_process(source: Path, dest: Path) -> float:
    """Seconds of a fresh ``semgrasp convert --from labelme --to voc SRC DST`` process."""
    import subprocess
    import sys

    code = "import sys; from semgrasp.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = ["convert", "--from", "labelme", "--to", "voc", str(source), str(dest)]
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, *argv], check=True, capture_output=True)
    return time.perf_counter() - started


def run_benchmark(
    fixtures: Path,
    *,
    images: int = 240,
    repeats: int = 3,
    workers: tuple[int, ...] = (1, 2),
    labelme_s: float | None = None,
    labelme_command: list[str] | None = None,
) -> dict[str, Any]:
    """Run the benchmark (see the module docstring); returns the record's fields.
    `labelme_s`: seconds labelme's converter took on the same dataset, if measured elsewhere;
    `labelme_command`: the converter to run here instead (its argv before the arguments)."""
    from semgrasp.datasets.convert import convert

    load_before = os.getloadavg() if hasattr(os, "getloadavg") else None
    with tempfile.TemporaryDirectory(prefix="semgrasp-bench-convert-") as folder:
        root = Path(folder)
        source = root / "labelme"
        count = build_dataset(fixtures, source, images)
        timings: dict[str, list[float]] = {f"workers_{n}": [] for n in workers}
        timings["baseline"] = []
        timings["default_process"] = []
        if labelme_command:
            timings["labelme"] = []
            labels = _labels_file(source, root / "labelme_labels.txt")
        skipped = 0
        for repeat in range(repeats):
            for n in workers:
                out = root / f"voc_{n}_{repeat}"
                summary = convert(source, out, from_format="labelme", to_format="voc", workers=n)
                skipped += len(summary.skipped)
                timings[f"workers_{n}"].append(summary.seconds)
            timings["baseline"].append(
                _baseline(source, root / f"voc_{workers[0]}_{repeat}", root / f"base_{repeat}")
            )
            timings["default_process"].append(_default_process(source, root / f"default_{repeat}"))
            if labelme_command:
                dest = root / f"labelme_{repeat}"
                timings["labelme"].append(_labelme_process(labelme_command, source, dest, labels))
                shutil.rmtree(dest, ignore_errors=True)
            for n in workers:
                shutil.rmtree(root / f"voc_{n}_{repeat}")
            shutil.rmtree(root / f"base_{repeat}")
            shutil.rmtree(root / f"default_{repeat}")
    median = {key: statistics.median(values) for key, values in timings.items()}
    best = {key: min(values) for key, values in timings.items()}
    results: dict[str, Any] = {
        "images": count,
        "repeats": repeats,
        "skipped": skipped,
        "seconds": timings,
        "median_seconds": median,
        "best_seconds": best,
        "images_per_second": {key: count / value for key, value in best.items()},
        "images_per_second_median": {key: count / value for key, value in median.items()},
    }
    for name, seconds in (("", best), ("_median", median)):
        one = seconds[f"workers_{workers[0]}"]
        results[f"cost_vs_baseline{name}"] = one / seconds["baseline"]
        if len(workers) > 1:
            results[f"speedup{name}"] = {
                f"workers_{n}": one / seconds[f"workers_{n}"] for n in workers[1:]
            }
    results["target_cost_vs_baseline"] = TARGET_COST
    results["target_speedup"] = TARGET_SPEEDUP
    if labelme_command:
        labelme_s = best["labelme"]
        results["vs_labelme_median"] = median["labelme"] / median["default_process"]
    results["labelme_s"] = labelme_s
    results["labelme_command"] = labelme_command
    results["vs_labelme"] = None if labelme_s is None else labelme_s / best["default_process"]
    results["target_vs_labelme"] = TARGET_VS_LABELME
    results["meets_targets"] = bool(
        results["cost_vs_baseline"] <= TARGET_COST
        and all(value >= TARGET_SPEEDUP for value in results.get("speedup", {}).values())
        and (results["vs_labelme"] is None or results["vs_labelme"] >= TARGET_VS_LABELME)
    )
    results["load_average_before"] = list(load_before) if load_before else None
    results["load_average_after"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    results["notes"] = (
        "conversion = semgrasp convert --from labelme --to voc, whole call timed; baseline = "
        "decode each source image + encode its JPEG and two label PNGs, one process. JPEG "
        "sources without EXIF rotation are copied byte for byte after a validating decode. "
        "default_process = a fresh `semgrasp convert --from labelme --to voc SRC DST` "
        "process, default options (--workers auto), timed from outside; vs_labelme = "
        "labelme_s / its best (labelme_s: the best of labelme's converter run here as an "
        "outside process, --labelme-converter, in the same alternation; or given with "
        "--labelme-seconds, measured elsewhere)."
    )
    return results
