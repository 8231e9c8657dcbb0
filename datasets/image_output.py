"""Writing a sample's image into an output dataset (JPEG), losslessly where possible.

When the source is already a JPEG (a file, or the bytes a LabelMe file embeds) whose EXIF
orientation is the identity, its bytes are copied after a decode that proves them sound: no
generation loss, and readers that ignore EXIF (torchvision, OpenCV's defaults) see the same
pixels the annotations refer to. Otherwise the pixels (EXIF orientation applied) are decoded
and encoded as JPEG. Either way a corrupt or oversized image is refused instead of being
copied silently.
"""

from __future__ import annotations

import io
from pathlib import Path

from semgrasp.core.atomic import atomic_write_bytes
from semgrasp.core.errors import DataError
from semgrasp.core.image_io import max_pixels_limit, write_image
from semgrasp.datasets.sample import Sample

JPEG_QUALITY = 95


def _copyable_jpeg(data: bytes, max_pixels: int | None) -> bool:
    """True when `data` is a sound JPEG with identity orientation within the pixel limit.

    Anything else (another format, a rotation, an unreadable or oversized file) returns False
    and is left to the decoder, which reports it.
    """
    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as image:
            if image.format != "JPEG" or int(image.getexif().get(0x0112, 1)) != 1:
                return False
            if image.width * image.height > max_pixels_limit(max_pixels):
                return False
            # Decoded at 1/8 scale: libjpeg still reads every block's entropy-coded data (so
            # truncated or corrupt data raises here) but skips most of the inverse DCT.
            image.draft(image.mode, (max(1, image.width // 8), max(1, image.height // 8)))
            image.load()
            return True
    except (OSError, ValueError, SyntaxError, DataError, Image.DecompressionBombError):
        return False


def write_sample_image(sample: Sample, target: Path, *, max_pixels: int | None = None) -> None:
    """Write the sample's RGB image to `target` (a .jpg path) atomically."""
    if sample.image is None and (sample.image_data is not None or sample.image_file is not None):
        data = sample.image_data
        if data is None:
            try:
                data = Path(sample.image_file).read_bytes()  # type: ignore[arg-type]
            except OSError:
                data = b""  # left to the decoder, which names the file and the reason
        if _copyable_jpeg(data, max_pixels):
            atomic_write_bytes(target, data)
            return
    write_image(target, sample.load_image(max_pixels=max_pixels), quality=JPEG_QUALITY)
