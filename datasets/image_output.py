"""Writing a sample's image into an output dataset (JPEG), losslessly where possible.

When the source is already a JPEG file whose EXIF orientation is the identity, its bytes are
copied after a full decode that proves them sound: no generation loss, and readers that
ignore EXIF (torchvision, OpenCV's defaults) see the same pixels the annotations refer to.
Otherwise the pixels (EXIF orientation applied) are decoded and encoded as JPEG. Either way a
corrupt or oversized image is refused instead of being copied silently.
"""

from __future__ import annotations

from pathlib import Path

from semgrasp.core.atomic import atomic_write_bytes
from semgrasp.core.errors import DataError
from semgrasp.core.image_io import max_pixels_limit, write_image
from semgrasp.datasets.sample import Sample

JPEG_QUALITY = 95


def _copyable_jpeg(path: Path, max_pixels: int | None) -> bool:
    """True when `path` is a sound JPEG with identity orientation within the pixel limit.

    Anything else (another format, a rotation, an unreadable or oversized file) returns False
    and is left to the decoder, which reports it.
    """
    from PIL import Image

    try:
        with Image.open(path) as image:
            if image.format != "JPEG" or int(image.getexif().get(0x0112, 1)) != 1:
                return False
            if image.width * image.height > max_pixels_limit(max_pixels):
                return False
            image.load()  # the full decode: truncated or corrupt data raises here
            return True
    except (OSError, ValueError, SyntaxError, DataError, Image.DecompressionBombError):
        return False


def write_sample_image(sample: Sample, target: Path, *, max_pixels: int | None = None) -> None:
    """Write the sample's RGB image to `target` (a .jpg path) atomically."""
    source = sample.image_file
    if sample.image is None and source is not None and _copyable_jpeg(Path(source), max_pixels):
        atomic_write_bytes(target, Path(source).read_bytes())
        return
    write_image(target, sample.load_image(max_pixels=max_pixels), quality=JPEG_QUALITY)
