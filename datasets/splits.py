"""Train / validation splits: image-wise, object-wise, k-fold, and the legacy sequential one.

Every split is deterministic: the stems are sorted first, then shuffled with
``numpy.random.default_rng(seed)``, so the same stems and seed give the same split on every
machine, whatever order the files were listed in. Returned lists are sorted.

* image-wise: a seeded shuffle of the images; ``round(n * val_fraction)`` go to validation
  (at least one, and at least one left for training, when there are two or more images).
* object-wise: images are grouped by the objects they show; whole groups go to one side, so no
  object is on both. An image showing several objects joins their groups (connected
  components), so multi-object scenes stay disjoint too. Groups are shuffled and taken until
  the validation side holds at least ``round(n * val_fraction)`` images.
* k-fold: every image is in exactly one validation fold; with object ids, whole groups are
  dealt (largest first, ties in seeded order) to the fold with the fewest images so far.
* legacy sequential: the last ``val_fraction`` of the sorted file list, as the GG-CNN /
  GR-ConvNet reference code does for its "object-wise" split. It is *not* object-disjoint
  (neighbouring Cornell ids often show the same object); it warns.

Split files are JSON (`write_split` / `read_split`) holding the folds and how they were made.
"""

from __future__ import annotations

import json
import os
import re
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError

Fold = tuple[list[str], list[str]]

LEGACY_WARNING = (
    "the legacy sequential split takes the last files in sorted order as validation; it is "
    "NOT object-disjoint (consecutive Cornell images often show the same object), so its "
    "scores are not object-wise results"
)

CLUTTER_SCENE_RULE = r"^(.+_\d+)_[^_]+$"
"""Object ids of our clutter data: ``<preset>_<scene>_<view>`` → ``<preset>_<scene>`` (the views
of one scene show the same objects, so an object-wise split keeps them together)."""


def _unique_sorted(stems: Iterable[str]) -> list[str]:
    ordered = sorted(set(stems))
    if not ordered:
        raise DataError(None, "stems", "no images to split")
    return ordered


def _check_fraction(val_fraction: float) -> None:
    if not 0.0 < val_fraction < 1.0:
        raise DataError(None, "val_fraction", f"must lie in (0, 1), got {val_fraction}")


def _val_count(n: int, val_fraction: float) -> int:
    if n < 2:
        return 0
    return int(min(max(round(n * val_fraction), 1), n - 1))


def image_wise_split(stems: Iterable[str], val_fraction: float, seed: int) -> Fold:
    """(train, val) stems of a seeded random image-wise split (see the module docstring)."""
    _check_fraction(val_fraction)
    ordered = _unique_sorted(stems)
    order = np.random.default_rng(seed).permutation(len(ordered))
    n_val = _val_count(len(ordered), val_fraction)
    val = {ordered[i] for i in order[:n_val]}
    return [s for s in ordered if s not in val], sorted(val)


def legacy_sequential_split(stems: Iterable[str], val_fraction: float) -> Fold:
    """(train, val): the last `val_fraction` of the sorted stems; warns (not object-disjoint)."""
    _check_fraction(val_fraction)
    warnings.warn(LEGACY_WARNING, UserWarning, stacklevel=2)
    ordered = _unique_sorted(stems)
    cut = len(ordered) - _val_count(len(ordered), val_fraction)
    return ordered[:cut], ordered[cut:]


def object_groups(
    stems: Iterable[str], object_ids: Mapping[str, str | Iterable[str]]
) -> list[list[str]]:
    """Group images that share an object (connected components), each group sorted.

    `object_ids` maps a stem to one object id or to several (a multi-object image). A stem
    without an entry is an error: guessing would break disjointness.
    """
    ordered = _unique_sorted(stems)
    parent = list(range(len(ordered)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[str, int] = {}
    missing = []
    for index, stem in enumerate(ordered):
        ids = object_ids.get(stem)
        if ids is None:
            missing.append(stem)
            continue
        for object_id in [ids] if isinstance(ids, str) else list(ids):
            if object_id in owner:
                parent[root(index)] = root(owner[object_id])
            else:
                owner[object_id] = index
    if missing:
        shown = ", ".join(missing[:5]) + (" …" if len(missing) > 5 else "")
        raise DataError(None, "object_ids", f"{len(missing)} images have no object id: {shown}")
    groups: dict[int, list[str]] = {}
    for index, stem in enumerate(ordered):
        groups.setdefault(root(index), []).append(stem)
    return sorted(groups.values())


def object_wise_split(
    stems: Iterable[str],
    object_ids: Mapping[str, str | Iterable[str]],
    val_fraction: float,
    seed: int,
) -> Fold:
    """(train, val) with no object on both sides (see the module docstring)."""
    _check_fraction(val_fraction)
    groups = object_groups(stems, object_ids)
    if len(groups) < 2:
        raise DataError(None, "object_ids", "an object-wise split needs at least two objects")
    n = sum(len(g) for g in groups)
    target = _val_count(n, val_fraction)
    val: list[str] = []
    for index in np.random.default_rng(seed).permutation(len(groups)):
        if len(val) >= target:
            break
        val.extend(groups[index])
    if len(val) == n:  # one group held nearly everything: keep something for training
        raise DataError(None, "object_ids", "the objects cannot be split at this val_fraction")
    chosen = set(val)
    return sorted(s for g in groups for s in g if s not in chosen), sorted(val)


def k_fold_split(
    stems: Iterable[str],
    folds: int = 5,
    seed: int = 0,
    object_ids: Mapping[str, str | Iterable[str]] | None = None,
) -> list[Fold]:
    """`folds` (train, val) pairs; each image is in exactly one val side.

    Without `object_ids` the shuffled images are cut into near-equal folds; with them whole
    object groups are dealt to folds so each object lies in one fold only.
    """
    ordered = _unique_sorted(stems)
    if folds < 2:
        raise DataError(None, "folds", f"need at least 2 folds, got {folds}")
    rng = np.random.default_rng(seed)
    if object_ids is None:
        if len(ordered) < folds:
            raise DataError(None, "folds", f"{folds} folds need at least {folds} images")
        groups = [[ordered[i]] for i in rng.permutation(len(ordered))]
    else:
        groups = object_groups(ordered, object_ids)
        if len(groups) < folds:
            raise DataError(
                None, "folds", f"{folds} folds need at least {folds} objects, got {len(groups)}"
            )
        shuffled = [groups[i] for i in rng.permutation(len(groups))]
        groups = sorted(shuffled, key=len, reverse=True)  # stable: ties keep the seeded order
    buckets: list[list[str]] = [[] for _ in range(folds)]
    for group in groups:
        smallest = min(range(folds), key=lambda k: len(buckets[k]))
        buckets[smallest].extend(group)
    return [
        (sorted(s for j, b in enumerate(buckets) if j != k for s in b), sorted(buckets[k]))
        for k in range(folds)
    ]


KINDS = ("image", "object", "kfold")


def make_split(
    stems: Iterable[str],
    kind: str,
    *,
    val_fraction: float = 0.1,
    folds: int = 5,
    seed: int = 0,
    object_ids: Mapping[str, str | Iterable[str]] | None = None,
    legacy_sequential: bool = False,
) -> tuple[list[Fold], dict[str, Any]]:
    """One entry point for every split: ``(folds, how)``; `how` describes it for the file.

    `kind` ``image`` and ``object`` give one (train, val) fold; ``kfold`` gives `folds` folds,
    object-disjoint when `object_ids` is given. ``object`` needs `object_ids` unless
    `legacy_sequential` asks for the reference code's file-order split (warns).
    """
    if kind not in KINDS:
        raise DataError(None, "kind", f"must be one of {', '.join(KINDS)}, got {kind!r}")
    stems = _unique_sorted(stems)
    how: dict[str, Any] = {"split_kind": kind, "seed": seed, "images": len(stems)}
    if legacy_sequential:
        if kind == "kfold":
            raise DataError(None, "legacy_sequential", "there is no legacy sequential k-fold")
        how.update(val_fraction=val_fraction, legacy_sequential=True, object_disjoint=False)
        how["warning"] = LEGACY_WARNING
        return [legacy_sequential_split(stems, val_fraction)], how
    if kind == "image":
        how.update(val_fraction=val_fraction, object_disjoint=False)
        return [image_wise_split(stems, val_fraction, seed)], how
    if kind == "object":
        if object_ids is None:
            raise DataError(
                None,
                "object_ids",
                "an object-wise split needs object ids (z.txt, COCO instances or a naming "
                "rule); --legacy-sequential gives the reference code's file-order split",
            )
        how.update(val_fraction=val_fraction, object_disjoint=True)
        return [object_wise_split(stems, object_ids, val_fraction, seed)], how
    how.update(fold_count=folds, object_disjoint=object_ids is not None)
    return k_fold_split(stems, folds, seed, object_ids), how


# --- object ids ---------------------------------------------------------------------------

_CORNELL_STEM = re.compile(r"^pcd(\d+)$")
_JACQUARD_STEM = re.compile(
    r"^\d+_([0-9a-zA-Z]+?)(?:_(?:RGB|mask|grasps|perfect_depth|stereo_depth))?$"
)


def cornell_stem(image_id: str | int) -> str:
    """The Cornell file stem of an image id: ``100``, ``0100`` and ``pcd0100`` give ``pcd0100``;
    any other id (a stem of another dataset written as Cornell) is kept as it is."""
    text = str(image_id).strip()
    match = _CORNELL_STEM.match(text)
    if match:
        return f"pcd{int(match.group(1)):04d}"
    return f"pcd{int(text):04d}" if re.fullmatch(r"[0-9]+", text) else text  # not "²"


def read_z_table(path: str | os.PathLike[str]) -> dict[str, tuple[str, str]]:
    """Cornell ``processedData/z.txt`` → {stem: (object id, category)}.

    One line per image, whitespace-separated; the first three fields are the image id, the
    object id and the category (further fields are ignored; a missing category is ``""``).
    Blank lines are skipped.
    """
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise DataError(path, None, f"cannot read the object-id file ({error})") from None
    table: dict[str, tuple[str, str]] = {}
    for number, line in enumerate(lines, 1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) < 2:
            raise DataError(path, f"line {number}", "expected 'image-id object-id category'")
        table[cornell_stem(fields[0])] = (fields[1], fields[2] if len(fields) > 2 else "")
    if not table:
        raise DataError(path, None, "no image lines")
    return table


def read_z_file(path: str | os.PathLike[str]) -> dict[str, str]:
    """Cornell ``processedData/z.txt`` → {stem: object id} (see `read_z_table`)."""
    return {stem: object_id for stem, (object_id, _) in read_z_table(path).items()}


def object_ids_from_names(stems: Iterable[str], rule: str = "jacquard") -> dict[str, str]:
    """Object ids from file naming rules.

    ``jacquard``: Jacquard stems are ``<view>_<object hash>[_suffix]`` and the hash names the
    object. Any other `rule` is a regular expression whose first group (or whole match) is
    the object id, e.g. ``"^(.+)_\\d+$"`` for ``mug_3``.
    """
    pattern = _JACQUARD_STEM if rule == "jacquard" else re.compile(rule)
    mapping: dict[str, str] = {}
    for stem in stems:
        match = pattern.search(stem)
        if match is None:
            raise DataError(None, "object_ids", f"stem {stem!r} does not match rule {rule!r}")
        mapping[stem] = match.group(1) if match.groups() else match.group(0)
    return mapping


def object_ids_from_coco(
    document: dict[str, Any], *, key: str = "object_id", file: str | None = None
) -> dict[str, list[str]]:
    """{image stem: object ids} from a COCO instances document: each annotation's `key`.

    The stem is the ``file_name`` stem, as the COCO reader names samples. Annotations without
    the key are skipped; images with none are left out (a split then names them).
    """
    images = document.get("images")
    annotations = document.get("annotations")
    if not isinstance(images, list) or not isinstance(annotations, list):
        raise DataError(file, None, "not a COCO instances file (images / annotations)")
    stems = {}
    for index, image in enumerate(images):
        if not isinstance(image, dict) or "id" not in image or "file_name" not in image:
            raise DataError(file, f"images[{index}]", "needs 'id' and 'file_name'")
        stems[image["id"]] = Path(str(image["file_name"]).replace("\\", "/")).stem
    mapping: dict[str, list[str]] = {}
    for index, annotation in enumerate(annotations):
        if not isinstance(annotation, dict) or key not in annotation:
            continue
        if annotation.get("image_id") not in stems:
            raise DataError(file, f"annotations[{index}].image_id", "names no image")
        ids = mapping.setdefault(stems[annotation["image_id"]], [])
        if str(annotation[key]) not in ids:
            ids.append(str(annotation[key]))
    if not mapping:
        raise DataError(file, "annotations", f"no annotation has an {key!r} key")
    return mapping


def scene_ids_from_coco(path: str | os.PathLike[str]) -> dict[str, str]:
    """{image stem: scene} from the images' ``scene`` key of a COCO instances file (the views
    `semgrasp synth` renders of one scene); {} when the file names no scene."""
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8-sig"))
    except (OSError, ValueError) as error:
        raise DataError(path, None, f"cannot read scene ids ({error})") from None
    images = document.get("images") if isinstance(document, dict) else None
    return {
        Path(str(image["file_name"]).replace("\\", "/")).stem: str(image["scene"])
        for image in images or []
        if isinstance(image, dict) and "file_name" in image and "scene" in image
    }


def read_object_ids(path: str | os.PathLike[str]) -> dict[str, str | list[str]]:
    """Object ids from a file: a COCO instances JSON (each annotation's ``object_id``), JSON
    ``{stem: id or [ids]}``, or a Cornell-style ``z.txt``."""
    path = Path(path)
    if path.suffix.lower() != ".json":
        return dict(read_z_file(path))
    try:
        document = json.loads(path.read_text(encoding="utf-8-sig"))
    except (OSError, ValueError) as error:
        raise DataError(path, None, f"cannot read object ids ({error})") from None
    if not isinstance(document, dict):
        raise DataError(path, None, "expected an object {stem: id or [ids]}")
    if "annotations" in document and "images" in document:
        return dict(object_ids_from_coco(document, file=str(path)))
    return {
        str(k): [str(i) for i in v] if isinstance(v, list) else str(v) for k, v in document.items()
    }


def object_ids_from_samples(reader: Any) -> dict[str, list[str]]:
    """Object ids a dataset carries: a reader's ``objects()`` (Cornell z.txt, Jacquard names),
    a COCO file's per-annotation ``object_id``, else each sample's ``meta["object_id"]`` and
    its instances' ``attributes["object_id"]``. Stems with none are left out (the split then
    names them)."""
    objects = getattr(reader, "objects", None)
    if callable(objects):
        return {stem: [object_id] for stem, (object_id, _) in objects().items()}
    if getattr(reader, "format_name", "") == "coco":
        return dict(read_object_ids(reader.json_file))  # type: ignore[arg-type]
    mapping: dict[str, list[str]] = {}
    for item in reader.items():
        sample = reader.read(item)
        ids = [str(sample.meta["object_id"])] if "object_id" in sample.meta else []
        ids += [
            str(instance.attributes["object_id"])
            for instance in sample.instances
            if "object_id" in instance.attributes
        ]
        if ids:
            mapping[sample.stem] = ids
    return mapping


def write_split_lists(folder: str | os.PathLike[str], folds: Sequence[Fold]) -> list[Path]:
    """``train.txt`` / ``val.txt`` (one stem a line; in ``fold<k>/`` for several folds)."""
    from semgrasp.core.atomic import atomic_write_text

    written = []
    for index, (train, val) in enumerate(folds):
        target = Path(folder) if len(folds) == 1 else Path(folder) / f"fold{index}"
        target.mkdir(parents=True, exist_ok=True)
        for name, stems in (("train", train), ("val", val)):
            atomic_write_text(target / f"{name}.txt", "".join(f"{s}\n" for s in stems))
            written.append(target / f"{name}.txt")
    return written


# --- split files ---------------------------------------------------------------------------


def split_record(folds: Sequence[Fold], **how: Any) -> dict[str, Any]:
    """The JSON split record: ``kind: "split"``, `how` (kind, seed, …) and the folds."""
    from semgrasp.core.records import make_record

    return make_record(
        "split",
        **how,
        folds=[{"train": list(train), "val": list(val)} for train, val in folds],
    )


def write_split(path: str | os.PathLike[str], folds: Sequence[Fold], **how: Any) -> Path:
    """Write a split file atomically (see `split_record`); returns the path."""
    from semgrasp.core.records import write_record

    return write_record(path, split_record(folds, **how))


def split_file_kind(path: str | os.PathLike[str]) -> str:
    """``"object"`` when a split file's folds are object-disjoint, else ``"image"``."""
    record = json.loads(Path(path).read_text(encoding="utf-8"))
    return "object" if record.get("object_disjoint") else "image"


def read_split(path: str | os.PathLike[str]) -> list[Fold]:
    """The folds of a split file written by `write_split`."""
    try:
        record = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise DataError(path, None, f"cannot read split file: {error}") from None
    if not isinstance(record, dict) or record.get("kind") != "split":
        raise DataError(path, "kind", "not a semgrasp split file")
    folds = record.get("folds")
    if not isinstance(folds, list) or not folds:
        raise DataError(path, "folds", "not a semgrasp split file")
    result = []
    for index, fold in enumerate(folds):
        try:
            result.append(([str(s) for s in fold["train"]], [str(s) for s in fold["val"]]))
        except (KeyError, TypeError):
            raise DataError(path, f"folds[{index}]", "needs 'train' and 'val' lists") from None
    return result
