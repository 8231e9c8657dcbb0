"""Grasp geometry: the one source of truth for rotated grasp rectangles.

A grasp is ``(cx, cy, theta, opening, jaw)`` in pixels and radians, as defined in
``docs/conventions.md``: the closing direction is ``d = (cos θ, −sin θ)`` in image ``(x, y)``
(counter-clockwise on screen from ``+x``), θ wrapped to ``[−π/2, π/2)``; ``opening`` is measured
along ``d``, ``jaw`` across it. Many grasps are an ``(N, 5)`` float64 array.

Cornell corners are ``(N, 4, 2)`` ``(x, y)`` arrays ``p0, p1, p2, p3`` with ``p0 → p1`` the
opening edge and ``p1 → p2`` the jaw edge (the order the GG-CNN / GR-ConvNet loaders use, so
numbers stay comparable with theirs)::

    p0 = c − (opening/2)·d − (jaw/2)·n      p1 = c + (opening/2)·d − (jaw/2)·n
    p3 = c − (opening/2)·d + (jaw/2)·n      p2 = c + (opening/2)·d + (jaw/2)·n

with ``n = (sin θ, cos θ)``, ``d`` turned a quarter turn clockwise on screen.

Affine transforms are 3×3 matrices acting on homogeneous pixel coordinates ``(x, y, 1)``; the
top two rows are exactly what ``cv2.warpAffine`` takes, so one matrix moves an image and its
grasps together.
"""

from __future__ import annotations

import math

import numpy as np

from semgrasp.core.errors import DataError

HALF_PI = math.pi / 2


def grasp_array(g: object, name: str = "grasps", *, file: str | None = None) -> np.ndarray:
    """`g` as an (N, 5) float64 grasp array (one grasp of 5 numbers becomes (1, 5); empty
    input (0, 5)); otherwise a `DataError` naming `file` and the field `name`."""
    try:
        array = np.asarray([] if g is None else g, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):  # ragged rows, text, huge integers
        raise DataError(
            file, name, "grasps must be (N, 5) numbers (cx, cy, theta, opening, jaw)"
        ) from None
    if array.size == 0:
        return np.zeros((0, 5), dtype=np.float64)
    if array.ndim == 1 and array.shape[0] == 5:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 5:
        raise DataError(
            file, name, f"grasps must be (N, 5) (cx, cy, theta, opening, jaw), got {array.shape}"
        )
    return array


def wrap_angle(theta: np.ndarray | float) -> np.ndarray:
    """Angles (radians) wrapped to ``[−π/2, π/2)``: a parallel-jaw grasp is symmetric under π."""
    return (np.asarray(theta, dtype=np.float64) + HALF_PI) % math.pi - HALF_PI


def angle_diff(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """Unsigned difference of grasp angles modulo π, in ``[0, π/2]`` (radians, broadcasting).

    ``|((a − b + π/2) mod π) − π/2|``: +89° vs −89° is 2°, 0° vs 180° is 0°. For an (N, M)
    matrix pass ``a[:, None]`` and ``b[None, :]``.
    """
    delta = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    return np.abs((delta + HALF_PI) % math.pi - HALF_PI)


def to_corners(g: np.ndarray) -> np.ndarray:
    """(N, 5) grasps → (N, 4, 2) Cornell corners ``(x, y)`` in pixels (order in the docstring)."""
    g = grasp_array(g)
    cos, sin = np.cos(g[:, 2]), np.sin(g[:, 2])
    d = np.stack([cos, -sin], axis=1) * (g[:, 3:4] / 2)
    n = np.stack([sin, cos], axis=1) * (g[:, 4:5] / 2)
    c = g[:, :2]
    return np.stack([c - d - n, c + d - n, c + d + n, c - d + n], axis=1)


def from_corners(corners: np.ndarray, *, file: str | None = None) -> np.ndarray:
    """(N, 4, 2) corners ``(x, y)`` → (N, 5) grasps.

    Centre = mean of the four corners; θ and ``opening`` from the edge ``p0 → p1``; ``jaw`` =
    ``|p2 − p1|`` (as the GG-CNN / GR-ConvNet loaders read Cornell, so hand-drawn, slightly
    skewed quadrilaterals give the numbers theirs do). Either winding is accepted.
    """
    c = np.asarray(corners, dtype=np.float64)
    if c.size == 0:
        return np.zeros((0, 5), dtype=np.float64)
    if c.ndim == 2 and c.shape == (4, 2):
        c = c[None]
    if c.ndim != 3 or c.shape[1:] != (4, 2):
        raise DataError(file, "corners", f"corners must be (N, 4, 2), got shape {c.shape}")
    edge = c[:, 1] - c[:, 0]
    theta = wrap_angle(np.arctan2(-edge[:, 1], edge[:, 0]))
    opening = np.hypot(edge[:, 0], edge[:, 1])
    jaw = np.linalg.norm(c[:, 2] - c[:, 1], axis=1)
    centre = c.mean(axis=1)
    return np.column_stack([centre, theta, opening, jaw])


def polygons(g: np.ndarray) -> np.ndarray:
    """Shapely 2 polygons (an object array of N) of the full grasp rectangles."""
    import shapely

    return shapely.polygons(to_corners(g))


def grasp_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, M) exact intersection-over-union of two grasp arrays (shapely 2, vectorised).

    Full polygons are used even where they leave the image; zero-area rectangles and rows
    with a NaN or infinity score 0.
    See `paired_intersection` for how the areas are computed.
    """
    return _matrix(a, b, over="union")


def grasp_overlap_over_a(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, M) area(a ∩ b) / area(a): the original Cornell scorer's overlap (a = predicted)."""
    return _matrix(a, b, over="a")


def paired_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) exact IoU of ``a[k]`` with ``b[k]`` for two (K, 5) arrays: many images' pairs in
    one vectorised call (what `grasp_iou` does for each cell of its matrix)."""
    a, b = grasp_array(a, "a"), grasp_array(b, "b")
    if a.shape != b.shape:
        raise DataError(None, "b", f"paired grasps need equal shapes, got {a.shape}, {b.shape}")
    return _ratio(a, b, paired_intersection(a, b), over="union")


def _matrix(a: np.ndarray, b: np.ndarray, *, over: str) -> np.ndarray:
    a, b = grasp_array(a, "a"), grasp_array(b, "b")
    left, right = np.repeat(a, len(b), axis=0), np.tile(b, (len(a), 1))  # row-major pairs
    inter = paired_intersection(left, right)
    return _ratio(left, right, inter, over=over).reshape(len(a), len(b))


def _ratio(a: np.ndarray, b: np.ndarray, inter: np.ndarray, *, over: str) -> np.ndarray:
    area_a = np.abs(a[:, 3] * a[:, 4])
    denominator = area_a + np.abs(b[:, 3] * b[:, 4]) - inter if over == "union" else area_a
    return np.divide(inter, denominator, out=np.zeros_like(inter), where=denominator > 0)


_SIGN_D = np.array([-1.0, 1.0, 1.0, -1.0, -1.0])  # Cornell corner order, ring closed
_SIGN_N = np.array([-1.0, -1.0, 1.0, 1.0, -1.0])


def paired_intersection(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) exact area (pixels²) of ``a[k] ∩ b[k]``.

    Each `a` rectangle is placed in the frame of its `b` partner, scaled so that `b` becomes
    the square [−1, 1]² (an affine map: areas scale by its determinant), and clipped there by
    shapely 2's ``clip_by_rect``. Pairs separated along one of the four rectangle axes
    (exact for rectangles) are 0, and a rectangle inside the other is its own area, both
    decided from the rectangles' extents without calling shapely.
    """
    import shapely

    a, b = grasp_array(a, "a"), grasp_array(b, "b")
    half_ao, half_aj = np.abs(a[:, 3]) / 2, np.abs(a[:, 4]) / 2
    half_bo, half_bj = np.abs(b[:, 3]) / 2, np.abs(b[:, 4]) / 2
    cos_a, sin_a, cos_b, sin_b = np.cos(a[:, 2]), np.sin(a[:, 2]), np.cos(b[:, 2]), np.sin(b[:, 2])
    dx, dy = a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]
    # a's centre along / across b's closing direction, and b's along / across a's
    au, av = dx * cos_b - dy * sin_b, dx * sin_b + dy * cos_b
    bu, bv = dy * sin_a - dx * cos_a, -(dx * sin_a + dy * cos_a)
    cos_d, sin_d = cos_a * cos_b + sin_a * sin_b, sin_a * cos_b - cos_a * sin_b  # Δ = θa − θb
    abs_cos, abs_sin = np.abs(cos_d), np.abs(sin_d)
    reach_au, reach_av = (
        half_ao * abs_cos + half_aj * abs_sin,
        half_ao * abs_sin + half_aj * abs_cos,
    )
    reach_bu, reach_bv = (
        half_bo * abs_cos + half_bj * abs_sin,
        half_bo * abs_sin + half_bj * abs_cos,
    )
    signed_au, signed_av = au, av
    au, av, bu, bv = np.abs(au), np.abs(av), np.abs(bu), np.abs(bv)
    finite = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    empty = ~finite | (half_ao * half_aj == 0) | (half_bo * half_bj == 0)
    apart = (au - reach_au >= half_bo) | (av - reach_av >= half_bj)
    apart |= (bu - reach_bu >= half_ao) | (bv - reach_bv >= half_aj) | empty
    a_inside = (au + reach_au <= half_bo) & (av + reach_av <= half_bj) & ~apart
    b_inside = (bu + reach_bu <= half_ao) & (bv + reach_bv <= half_aj) & ~(apart | a_inside)
    inter = np.zeros(len(a))
    inter[a_inside] = 4 * half_ao[a_inside] * half_aj[a_inside]
    inter[b_inside] = 4 * half_bo[b_inside] * half_bj[b_inside]
    rest = np.flatnonzero(~(apart | a_inside | b_inside))
    if rest.size:
        # a's corners c' ± (opening/2)(cos Δ, −sin Δ) ± (jaw/2)(sin Δ, cos Δ) in b's frame,
        # scaled so that b is [−1, 1]²
        cu, cv = signed_au[rest, None], signed_av[rest, None]
        o, j = half_ao[rest, None], half_aj[rest, None]
        c, s_ = cos_d[rest, None], sin_d[rest, None]
        u = (cu + _SIGN_D * o * c + _SIGN_N * j * s_) / half_bo[rest, None]
        v = (cv - _SIGN_D * o * s_ + _SIGN_N * j * c) / half_bj[rest, None]
        ring = np.stack([u, v], axis=-1).reshape(-1, 2)
        offsets = (np.arange(0, 5 * rest.size + 1, 5), np.arange(rest.size + 1))
        quads = shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring, offsets)
        clipped = shapely.area(shapely.clip_by_rect(quads, -1.0, -1.0, 1.0, 1.0))
        inter[rest] = clipped * half_bo[rest] * half_bj[rest]
    return inter


# --- affine transforms --------------------------------------------------------------------


def translation_matrix(tx: float, ty: float) -> np.ndarray:
    """3×3 matrix moving pixels by ``(tx, ty)``; a crop at ``(x0, y0)`` is ``(−x0, −y0)``."""
    return np.array([[1.0, 0.0, tx], [0.0, 1.0, ty], [0.0, 0.0, 1.0]])


def scale_matrix(
    sx: float, sy: float | None = None, centre: tuple[float, float] = (0, 0)
) -> np.ndarray:
    """3×3 matrix scaling by ``(sx, sy)`` about `centre` (pixels)."""
    sy = sx if sy is None else sy
    cx, cy = centre
    return np.array([[sx, 0.0, cx - sx * cx], [0.0, sy, cy - sy * cy], [0.0, 0.0, 1.0]])


def rotation_matrix(
    angle: float, centre: tuple[float, float] = (0, 0), scale: float = 1.0
) -> np.ndarray:
    """3×3 matrix rotating by `angle` radians counter-clockwise on screen about `centre`.

    Equal to ``cv2.getRotationMatrix2D(centre, degrees(angle), scale)`` plus a last row; a
    grasp's θ increases by `angle`.
    """
    a, b = scale * math.cos(angle), scale * math.sin(angle)
    cx, cy = centre
    return np.array(
        [[a, b, (1 - a) * cx - b * cy], [-b, a, b * cx + (1 - a) * cy], [0.0, 0.0, 1.0]]
    )


def flip_matrix(width: int | None = None, height: int | None = None) -> np.ndarray:
    """3×3 matrix mirroring an image `width` pixels wide left–right and/or `height` up–down.

    Pixel centres are at integers, so a left–right flip maps ``x`` to ``width − 1 − x``.
    """
    m = np.eye(3)
    if width is not None:
        m[0, 0], m[0, 2] = -1.0, width - 1.0
    if height is not None:
        m[1, 1], m[1, 2] = -1.0, height - 1.0
    return m


def transform_grasps(g: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Apply a 3×3 (or 2×3) affine `matrix` to (N, 5) grasps.

    Exact for similarity transforms and flips (rotation, uniform scale, translation, crop).
    Under a non-uniform scale a rectangle becomes a parallelogram; the result keeps the
    transformed centre and closing direction, ``opening`` scaled along it, and ``jaw`` the
    parallelogram's height across it (so the area is preserved).
    """
    g = grasp_array(g)
    m = np.asarray(matrix, dtype=np.float64)
    if m.shape not in ((3, 3), (2, 3)):
        raise DataError(None, "matrix", f"an affine transform is 3x3 or 2x3, got {m.shape}")
    linear, shift = m[:2, :2], m[:2, 2]
    centre = g[:, :2] @ linear.T + shift
    d = np.stack([np.cos(g[:, 2]), -np.sin(g[:, 2])], axis=1) @ linear.T
    length = np.hypot(d[:, 0], d[:, 1])
    theta = wrap_angle(np.arctan2(-d[:, 1], d[:, 0]))
    determinant = abs(float(np.linalg.det(linear)))
    with np.errstate(divide="ignore", invalid="ignore"):
        jaw = np.where(length > 0, g[:, 4] * determinant / length, 0.0)
    return np.column_stack([centre, theta, g[:, 3] * length, jaw])


def inside_image(g: np.ndarray, shape: tuple[int, int], *, centre_only: bool = True) -> np.ndarray:
    """(N,) bool: grasps whose centre (or, with ``centre_only=False``, all four corners) lies
    inside an image of `shape` = (height, width); for dropping rectangles after augmentation."""
    height, width = shape
    points = grasp_array(g)[:, None, :2] if centre_only else to_corners(g)
    x, y = points[..., 0], points[..., 1]
    ok = (x >= -0.5) & (x < width - 0.5) & (y >= -0.5) & (y < height - 0.5)
    return ok.all(axis=1)
