"""Small LabelMe datasets written on the fly, a folder's files as a dict, and a conversion
journal's finished parts."""

from __future__ import annotations

import base64
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

FIXTURE_LABELME = Path(__file__).resolve().parents[2].parent / "shared" / "fixtures" / "labelme"


def tree(root: Path) -> dict[str, bytes]:
    """Every file under `root` (relative path → bytes)."""
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def journal_parts(parts: Path) -> list[Path]:
    """The finished part files of a conversion journal's `parts` folder: a killed run can
    leave a temporary ``.<stem>.tmp-*.json`` beside them, which is not a finished sample."""
    return [p for p in parts.glob("*.json") if not p.name.startswith(".")]


def jpeg_bytes(width: int = 64, height: int = 48, *, orientation: int | None = None) -> bytes:
    """A deterministic RGB JPEG (gradient), optionally with an EXIF orientation tag."""
    y, x = np.mgrid[0:height, 0:width]
    pixels = np.stack([x * 255 // max(width - 1, 1), y * 255 // max(height - 1, 1), 0 * x + 90], -1)
    image = Image.fromarray(pixels.astype(np.uint8))
    buffer = io.BytesIO()
    if orientation is None:
        image.save(buffer, format="JPEG", quality=90)
    else:
        exif = Image.Exif()
        exif[0x0112] = orientation
        image.save(buffer, format="JPEG", quality=90, exif=exif)
    return buffer.getvalue()


def shape(label: str, points: list, shape_type: str = "polygon", group_id=None, **extra) -> dict:
    return {
        "label": label,
        "points": points,
        "group_id": group_id,
        "shape_type": shape_type,
        "flags": {},
        **extra,
    }


def labelme_document(
    shapes: list[dict], *, image_path: str | None, width: int = 64, height: int = 48, **extra: Any
) -> dict:
    return {
        "version": "5.5.0",
        "flags": {},
        "shapes": shapes,
        "imagePath": image_path,
        "imageData": None,
        "imageHeight": height,
        "imageWidth": width,
        **extra,
    }


class LabelMeFolder:
    """Writes LabelMe JSON + JPEG pairs into one folder (tests reach the helpers through the
    `labelme_folder` fixture: ``labelme_folder.shape(...)``, ``labelme_folder.jpeg(...)``)."""

    shape = staticmethod(shape)
    jpeg = staticmethod(jpeg_bytes)

    def __init__(self, root: Path) -> None:
        self.root = root
        root.mkdir(parents=True, exist_ok=True)

    def add(
        self,
        stem: str,
        shapes: list[dict],
        *,
        width: int = 64,
        height: int = 48,
        image: bytes | None = None,
        embed: bool = False,
        **extra: Any,
    ) -> Path:
        data = image if image is not None else jpeg_bytes(width, height)
        document = labelme_document(
            shapes, image_path=f"{stem}.jpg", width=width, height=height, **extra
        )
        if embed:
            document["imageData"] = base64.b64encode(data).decode("ascii")
            document["imagePath"] = None
        else:
            (self.root / f"{stem}.jpg").write_bytes(data)
        path = self.root / f"{stem}.json"
        path.write_text(json.dumps(document, ensure_ascii=False), encoding="utf-8")
        return path

    def labels(self, *names: str) -> Path:
        path = self.root.parent / "labels.txt"
        path.write_text("\n".join(["__ignore__", "_background_", *names]) + "\n", encoding="utf-8")
        return path
