"""Reading and writing images safely.

Colour images come back as HxWx3 uint8 RGB with their EXIF orientation applied (pixel
coordinates in LabelMe and most annotation tools refer to the rotated image). Images whose
pixel count exceeds a limit are refused before they are decoded, so a hostile or corrupt
header cannot make the process allocate gigabytes. The limit is `DEFAULT_MAX_PIXELS`, or the
environment variable ``SEMGRASP_MAX_IMAGE_PIXELS``, or the `max_pixels` argument.

Depth images are HxW float32 in metres, stored as 32-bit float TIFF.
"""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path

import numpy as np
from PIL import Image, ImageOps, UnidentifiedImageError

from semgrasp.core.atomic import atomic_path
from semgrasp.core.errors import DataError

DEFAULT_MAX_PIXELS = 100_000_000
MAX_PIXELS_ENV = "SEMGRASP_MAX_IMAGE_PIXELS"

# EXIF orientations 5-8 swap width and height.
_TRANSPOSING_ORIENTATIONS = {5, 6, 7, 8}

ImageSource = str | os.PathLike[str] | bytes


def max_pixels_limit(max_pixels: int | None = None) -> int:
    """The pixel limit in force: the argument, else the environment, else the default."""
    if max_pixels is not None:
        return int(max_pixels)
    value = os.environ.get(MAX_PIXELS_ENV)
    if value:
        try:
            return int(value)
        except ValueError as error:
            raise DataError(None, MAX_PIXELS_ENV, f"not an integer: {value!r}") from error
    return DEFAULT_MAX_PIXELS


def _open(source: ImageSource, name: str | None) -> tuple[Image.Image, str]:
    label = name or ("<bytes>" if isinstance(source, bytes) else str(source))
    stream = io.BytesIO(source) if isinstance(source, bytes) else source
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            return Image.open(stream), label
    except FileNotFoundError as error:
        raise DataError(label, None, "image file not found") from error
    except Image.DecompressionBombError as error:
        raise DataError(label, None, f"image refused: {error}") from error
    except (UnidentifiedImageError, OSError, ValueError) as error:
        raise DataError(label, None, f"not a readable image ({error})") from error


def _guard(image: Image.Image, label: str, max_pixels: int | None) -> None:
    limit = max_pixels_limit(max_pixels)
    width, height = image.size
    if width * height > limit:
        raise DataError(
            label,
            None,
            f"image of {width}x{height} = {width * height:,} pixels exceeds the limit of "
            f"{limit:,} (raise it with --max-pixels or {MAX_PIXELS_ENV})",
        )


def _orientation(image: Image.Image) -> int:
    try:
        return int(image.getexif().get(0x0112, 1))
    except Exception:  # a corrupt EXIF block is ignored, as every viewer does
        return 1


def read_image_size(
    source: ImageSource, *, max_pixels: int | None = None, name: str | None = None
) -> tuple[int, int]:
    """(height, width) of the image as displayed (after EXIF orientation), without decoding it."""
    image, label = _open(source, name)
    with image:
        _guard(image, label, max_pixels)
        width, height = image.size
        if _orientation(image) in _TRANSPOSING_ORIENTATIONS:
            width, height = height, width
    return height, width


def read_image(
    source: ImageSource, *, max_pixels: int | None = None, name: str | None = None
) -> np.ndarray:
    """Decode a colour image to an HxWx3 uint8 RGB array with EXIF orientation applied.

    `source` is a path or the file's bytes; `name` labels error messages for bytes sources.
    Raises `DataError` for a missing, unreadable or oversized image.
    """
    image, label = _open(source, name)
    with image:
        _guard(image, label, max_pixels)
        try:
            oriented = ImageOps.exif_transpose(image)
            if oriented.mode in ("I;16", "I;16B", "I"):
                # 16-bit greyscale: scale to 8 bits instead of clipping.
                array = np.asarray(oriented, dtype=np.float64)
                peak = float(array.max()) or 1.0
                grey = np.round(array * (255.0 / max(peak, 255.0))).astype(np.uint8)
                return np.repeat(grey[..., None], 3, axis=2)
            return np.asarray(oriented.convert("RGB"), dtype=np.uint8).copy()
        except (OSError, ValueError, SyntaxError) as error:
            raise DataError(label, None, f"image data is corrupt ({error})") from error
        except MemoryError:  # a chunk length in the file claims gigabytes
            raise DataError(
                label, None, "image data is corrupt (it claims more memory than the machine has)"
            ) from None


def write_image(path: str | os.PathLike[str], image: np.ndarray, *, quality: int = 95) -> None:
    """Write an HxWx3 (or HxW) uint8 array atomically; the format follows the suffix."""
    array = np.asarray(image)
    if array.dtype != np.uint8:
        raise ValueError(f"{path}: write_image expects uint8, got {array.dtype}")
    pil = Image.fromarray(array)
    target = Path(path)
    options = {"quality": quality} if target.suffix.lower() in (".jpg", ".jpeg") else {}
    with atomic_path(target) as temporary:
        pil.save(temporary, **options)


def read_depth(source: str | os.PathLike[str], *, max_pixels: int | None = None) -> np.ndarray:
    """Read a single-channel depth image as HxW float32 (units as stored; metres by convention)."""
    image, label = _open(source, None)
    with image:
        _guard(image, label, max_pixels)
        try:
            array = np.asarray(image)
        except (OSError, ValueError) as error:
            raise DataError(label, None, f"depth data is corrupt ({error})") from error
    if array.ndim != 2:
        raise DataError(label, None, f"depth image must have one channel, got shape {array.shape}")
    return array.astype(np.float32, copy=False)


def write_depth(path: str | os.PathLike[str], depth: np.ndarray) -> None:
    """Write an HxW float32 depth map (metres) as a 32-bit float TIFF, atomically."""
    array = np.asarray(depth, dtype=np.float32)
    if array.ndim != 2:
        raise ValueError(f"{path}: depth must be HxW, got shape {array.shape}")
    with atomic_path(path) as temporary:
        Image.fromarray(array, mode="F").save(temporary, format="TIFF")
