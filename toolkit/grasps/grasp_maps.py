"""Dense grasp maps (GR-ConvNet / GG-CNN targets) and decoding them back into grasps.

`grasp_maps` draws each grasp over its **centre third along the opening** (a rectangle of the
grasp's centre and angle, ``opening / 3`` long and the full ``jaw`` wide), as GR-ConvNet's
targets do. A pixel is drawn when its centre lies inside that rectangle (boundary included).
Grasps are drawn in order, later ones over earlier ones. The four maps, each ``(H, W)``
float32, are:

* ``quality``: 1 inside a drawn rectangle, 0 elsewhere;
* ``cos`` / ``sin``: ``cos 2θ`` and ``sin 2θ`` of the grasp (0 outside);
* ``width``: ``opening / width_scale`` clipped to ``[0, 1]`` (0 outside).

`decode_grasps` inverts them with the **same** ``width_scale`` (one normalisation used both
ways; the reference code trains with ``/ 112`` and decodes with ``× 150``). The quality map and
the cos / sin maps are Gaussian-smoothed (σ 2 by default) before ``θ = atan2(sin, cos) / 2`` —
smoothing the vectors, not the angle, so nothing blurs across the ±π/2 wrap — and the width
map with σ 1. Peaks are local maxima of the smoothed quality above `threshold` (a flat-topped
maximum — connected pixels within `plateau_tolerance` of their neighbourhood's maximum —
counts once, at its plateau's centroid, which is sub-pixel: a drawn rectangle's smoothed
quality is flat over much of its interior), at least `min_distance` pixels apart
(Chebyshev distance), strongest first. Peaks near the border are kept (scikit-image's
``peak_local_max``, used by the reference code, drops them by default).
"""

from __future__ import annotations

import math

import numpy as np

from semgrasp.core.errors import DataError

DEFAULT_WIDTH_SCALE = 150.0
GRASP_MAP_NAMES = ("quality", "cos", "sin", "width")  # the order of the network's channels
_MAP_NAMES = ("quality", "cos", "sin", "width")
_EDGE = 1e-9  # pixel centres on the rectangle's edge count as inside despite rounding


def grasp_maps(
    grasps: np.ndarray,
    shape: tuple[int, int],
    *,
    width_scale: float = DEFAULT_WIDTH_SCALE,
    length_fraction: float = 1.0 / 3.0,
) -> dict[str, np.ndarray]:
    """Quality, cos 2θ, sin 2θ and width maps of (N, 5) `grasps` on an image of `shape`.

    `shape` is (height, width); grasps are in pixels (conventions.md). Returns a dict with keys
    ``quality``, ``cos``, ``sin``, ``width``, each (H, W) float32 (see the module docstring).
    """
    from semgrasp.grasps.geometry import grasp_array

    g = grasp_array(grasps)
    height, width = int(shape[0]), int(shape[1])
    if width_scale <= 0:
        raise DataError(None, "width_scale", f"must be positive, got {width_scale}")
    maps = {name: np.zeros((height, width), dtype=np.float32) for name in _MAP_NAMES}
    for cx, cy, theta, opening, jaw in g:
        half_u = abs(opening) * length_fraction / 2
        half_v = abs(jaw) / 2
        cos, sin = math.cos(theta), math.sin(theta)
        # bounding box of the drawn rectangle, clipped to the image
        extent_x = half_u * abs(cos) + half_v * abs(sin)
        extent_y = half_u * abs(sin) + half_v * abs(cos)
        x0 = max(math.ceil(cx - extent_x - _EDGE), 0)
        x1 = min(math.floor(cx + extent_x + _EDGE), width - 1)
        y0 = max(math.ceil(cy - extent_y - _EDGE), 0)
        y1 = min(math.floor(cy + extent_y + _EDGE), height - 1)
        if x0 > x1 or y0 > y1:
            continue
        dx = np.arange(x0, x1 + 1, dtype=np.float64)[None, :] - cx
        dy = np.arange(y0, y1 + 1, dtype=np.float64)[:, None] - cy
        u = dx * cos - dy * sin  # along the closing direction d = (cos, -sin)
        v = dx * sin + dy * cos  # across it, n = (sin, cos)
        inside = (np.abs(u) <= half_u + _EDGE) & (np.abs(v) <= half_v + _EDGE)
        window = (slice(y0, y1 + 1), slice(x0, x1 + 1))
        values = (
            1.0,
            math.cos(2 * theta),
            math.sin(2 * theta),
            min(abs(opening) / width_scale, 1.0),
        )
        for name, value in zip(_MAP_NAMES, values, strict=True):
            maps[name][window][inside] = value
    return maps


def smooth_map(image: np.ndarray, sigma: float) -> np.ndarray:
    """`image` (float32) blurred by a Gaussian of `sigma` pixels, truncated at 4 σ, edges
    replicated; `sigma` ≤ 0 leaves it as it is."""
    import cv2

    image = np.asarray(image, dtype=np.float32)
    if sigma <= 0:
        return image
    radius = max(int(round(4 * sigma)), 1)  # scikit-image's default truncation (4 σ)
    size = 2 * radius + 1
    return cv2.GaussianBlur(image, (size, size), sigma, borderType=cv2.BORDER_REPLICATE)


def decode_grasps(
    quality: np.ndarray,
    cos: np.ndarray,
    sin: np.ndarray,
    width: np.ndarray,
    *,
    width_scale: float = DEFAULT_WIDTH_SCALE,
    top_k: int = 1,
    min_distance: int = 20,
    threshold: float = 0.2,
    sigma_quality: float = 2.0,
    sigma_angle: float = 2.0,
    sigma_width: float = 1.0,
    jaw_ratio: float = 0.5,
    plateau_tolerance: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray]:
    """Grasps from (H, W) maps: ``(grasps (K, 5), scores (K,))``, strongest first, K ≤ `top_k`.

    Each peak's grasp is ``(x, y, atan2(sin, cos)/2, width·width_scale, jaw)`` in pixels and
    radians, the maps read at the pixel nearest the peak, with ``jaw = jaw_ratio · opening``
    (the maps carry no jaw size; GR-ConvNet uses half the opening). Scores are the smoothed
    quality at the peak. Accepts numpy arrays (convert torch outputs with ``.numpy()``).
    """
    import cv2

    q = smooth_map(quality, sigma_quality)
    if q.ndim != 2:
        raise DataError(None, "quality", f"maps must be (H, W), got shape {q.shape}")
    for name, array in (("cos", cos), ("sin", sin), ("width", width)):
        if np.shape(array) != q.shape:
            raise DataError(None, name, f"shape {np.shape(array)} differs from quality {q.shape}")
    size = 2 * max(int(min_distance), 0) + 1
    dilated = cv2.dilate(q, np.ones((size, size), np.uint8), borderType=cv2.BORDER_REPLICATE)
    peaks = (q >= dilated - plateau_tolerance) & (q > threshold)
    # a flat-topped maximum is one peak, placed at its plateau's centroid (sub-pixel)
    count, labels, _, centroids = cv2.connectedComponentsWithStats(peaks.astype(np.uint8), 8)
    if count <= 1:
        return np.zeros((0, 5)), np.zeros(0)
    strength = np.zeros(count)
    np.maximum.at(strength, labels[peaks], q[peaks])
    order = np.argsort(-strength[1:], kind="stable") + 1
    kept: list[int] = []
    for label in order:
        if len(kept) == top_k:
            break
        if all(np.abs(centroids[label] - centroids[k]).max() > min_distance for k in kept):
            kept.append(int(label))
    xy = centroids[kept]
    cols = np.clip(np.rint(xy[:, 0]).astype(int), 0, q.shape[1] - 1)
    rows = np.clip(np.rint(xy[:, 1]).astype(int), 0, q.shape[0] - 1)
    c2 = smooth_map(cos, sigma_angle)[rows, cols]
    s2 = smooth_map(sin, sigma_angle)[rows, cols]
    theta = (np.arctan2(s2, c2) / 2 + math.pi / 2) % math.pi - math.pi / 2
    opening = smooth_map(width, sigma_width)[rows, cols].astype(np.float64) * width_scale
    grasps = np.column_stack([xy, theta, opening, opening * jaw_ratio])
    return grasps.astype(np.float64), strength[kept]
