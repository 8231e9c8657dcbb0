"""Numbers read from annotation files: JSON numbers only, finite, and not absurd.

One bad number must not cost the host its memory: a polygon corner at 1e300 makes a
rasteriser walk 1e300 pixels, ``10**400`` does not fit a float, NaN poisons every area and
IoU after it. Every reader passes the coordinates it reads through `json_numbers` (for JSON
formats) and `check_points` / `check_grasps`, which raise `DataError` naming file and field.

*Absurd* is a point more than 16 image sides outside the image (``x`` outside
``[-16 S, W + 16 S]`` or ``y`` outside ``[-16 S, H + 16 S]`` with ``S = max(H, W)``), or a grasp
opening or jaw longer than 16 image sides. Points outside the image are otherwise normal
(annotators click past the border, a shape can lie off the image) and are clipped by the
rasterisers, with a warning; the bound keeps what a rasteriser walks along the outline within
a fixed multiple of the image.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError

# How far outside the image (in image sides) a coordinate may lie before it is absurd.
OUTSIDE_SIDES = 16.0
# The longest grasp opening or jaw (in image sides).
LONGEST_SIDES = 16.0


def _flatten(value: Any, out: list[Any]) -> None:
    if isinstance(value, list | tuple):
        for entry in value:
            _flatten(entry, out)
    else:
        out.append(value)


def _refuse(value: Any, file: Any, field: str, integer: bool) -> None:
    """Raise the `DataError` that the leaf `value` deserves (it is not a plain number)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        kind = "a string" if isinstance(value, str) else type(value).__name__
        raise DataError(file, field, f"holds {kind} ({value!r:.40}) where a number belongs")
    if integer and not isinstance(value, int):
        raise DataError(file, field, f"holds {value!r}; whole numbers only")
    if isinstance(value, int):
        digits = int(value.bit_length() * math.log10(2)) + 1  # str() refuses > 4300 digits
        raise DataError(
            file, field, f"holds a number too large for a coordinate (~{digits} digits)"
        )
    raise DataError(file, field, f"holds a non-finite number ({value})")


def json_numbers(
    value: Any, *, file: Any, field: str, integer: bool = False, shape: tuple[int, ...] = (-1,)
) -> np.ndarray:
    """`value` (a JSON number or nested lists of them) as a float64 array (int64 with
    `integer`) of `shape`; `DataError` for strings, booleans, nulls, NaN / Infinity, numbers
    beyond 2⁵³, or nesting that does not give `shape`."""
    if isinstance(value, list) and all(type(row) is list for row in value):
        flat = [entry for row in value for entry in row]  # points: the common, fast case
    else:
        flat = []
        _flatten(value, flat)
    kinds = set(map(type, flat))
    allowed = {int} if integer else {int, float}
    if not kinds <= allowed:
        _refuse(next(v for v in flat if type(v) not in allowed), file, field, integer)
    if int in kinds and any(type(v) is int and not -(2**53) <= v <= 2**53 for v in flat):
        _refuse(next(v for v in flat if type(v) is int and abs(v) > 2**53), file, field, integer)
    array = np.asarray(flat, dtype=np.float64)
    if not np.isfinite(array).all():
        _refuse(next(v for v in flat if not math.isfinite(v)), file, field, integer)
    if integer:
        array = np.asarray(flat, dtype=np.int64)
    try:
        return array.reshape(shape)
    except ValueError:
        rows = f"rows of {shape[-1]} numbers" if len(shape) == 2 else f"shape {shape}"
        raise DataError(file, field, f"must be {rows}, got {array.size} numbers") from None


def _limit(size: tuple[int, int]) -> float:
    return OUTSIDE_SIDES * max(int(size[0]), int(size[1]), 1)


def absurd_points(points: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Bool mask over the points of ``(..., 2)`` `points`: True where a point is absurdly far
    outside an image of `size` (height, width); NaN counts as absurd."""
    height, width = size
    margin = _limit(size)
    x, y = points[..., 0], points[..., 1]
    inside = (x >= -margin) & (x <= width + margin) & (y >= -margin) & (y <= height + margin)
    return ~inside


def check_points(points: np.ndarray, *, size: tuple[int, int], file: Any, field: str) -> np.ndarray:
    """(N, 2) ``(x, y)`` pixel points; `DataError` for a non-finite or absurd one (module
    docstring). `size` is the image's (height, width)."""
    points = np.asarray(points, dtype=np.float64)
    if points.size == 0:
        return points
    flat = points.reshape(-1, 2)
    low, high = flat.min(axis=0), flat.max(axis=0)  # NaN propagates into both
    height, width = size
    margin = _limit(size)
    if not (np.isfinite(low).all() and np.isfinite(high).all()):
        raise DataError(file, field, "holds NaN or infinite coordinates")
    if (
        low[0] < -margin
        or low[1] < -margin
        or high[0] > width + margin
        or high[1] > height + margin
    ):
        bad = flat[int(np.flatnonzero(absurd_points(flat, size))[0])]
        raise DataError(
            file,
            field,
            f"point ({bad[0]:.4g}, {bad[1]:.4g}) lies absurdly far outside the {width}x{height} "
            f"image (more than {margin:.0f} px)",
        )
    return points


def check_grasps(grasps: np.ndarray, *, size: tuple[int, int], file: Any, field: str) -> np.ndarray:
    """(N, 5) grasps ``(cx, cy, theta, opening, jaw)``; `DataError` for a non-finite value, a
    centre absurdly outside the image or an absurdly long opening / jaw (module docstring)."""
    grasps = np.asarray(grasps, dtype=np.float64)
    if grasps.size == 0:
        return grasps
    if not np.isfinite(grasps).all():
        raise DataError(file, field, "holds NaN or infinite values")
    check_points(grasps[:, :2], size=size, file=file, field=field)
    longest = LONGEST_SIDES * max(int(size[0]), int(size[1]), 1)
    too_long = np.abs(grasps[:, 3:5]) > longest
    if too_long.any():
        row = int(np.flatnonzero(too_long.any(axis=1))[0])
        raise DataError(
            file,
            f"{field}[{row}]",
            f"opening {grasps[row, 3]:.4g} / jaw {grasps[row, 4]:.4g} px is absurd for a "
            f"{size[1]}x{size[0]} image (at most {longest:.0f} px)",
        )
    return grasps
