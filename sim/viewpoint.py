"""The main paper's semantic-guided viewpoint adjustment strategy (section III-B, Fig. 5).

Pure numpy over a semantic image: an H×W label map, 0 = background (and 255 = ignore, treated
as background); every other value is an object class. Image coordinates are pixels with x to
the right and y down, the centre of the top-left pixel at (0, 0) (docs/conventions.md).

One decision (`plan_move`) per semantic image, as the flowchart of Fig. 5:

1. Binarise: object pixels 1, background 0.
2. Border check: the border vector P₁ of length 2(h + w). If any object pixel lies on it,
   the camera moves from the image centre towards the target point of equation 10 (phase
   ``"border"``, the red arrow of Fig. 8a).
3. Otherwise the optimal pixel point of equation 9. If the image centre lies within
   `tolerance` pixels of it, the view is final (phase ``"final"``); else the camera moves
   from the centre towards it (phase ``"centring"``, the blue arrow of Fig. 8b).

Decisions where the paper is silent (docs/simulation.md gives the reasons):

* The border vector runs clockwise round the image from the top-left corner: the top row
  left to right, the right column top to bottom, the bottom row right to left, the left
  column bottom to top (each side's end pixel is repeated at the next side's start, so the
  length is exactly 2(h + w)). The paper lists the sides as "top, left, bottom, right" but its
  worked example puts index w at the top of the right side, (w, p_goal − w), which is this
  order; a closed loop is also what makes averaging positions meaningful.
* Equation 10 reads p_goal = Σ p_i / 2; the text says the direction comes from "the average
  of the object pixels along the boundary". We take the average over the object pixels on
  the border, Σ p_i / n (the literal "/ 2" would leave the border for any n > 2).
* An average of positions on a loop jumps across the loop's start (an object at the top-left
  corner has positions near 0 and near 2(h + w)); the loop is therefore read starting from the
  middle of its longest background run, so the object pixels never straddle the start.
* Equation 9 (the geometric median of the object pixels) has no closed form; it is solved
  with Weiszfeld's iteration with the Vardi–Zhang correction for iterates that land on a pixel
  (the cost is convex, so the iteration converges to the global minimum).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

IGNORE_LABEL = 255


@dataclass(frozen=True)
class ViewpointMove:
    """One decision of the strategy on one semantic image.

    `phase`: ``"border"`` (objects on the border: move towards `target`, equation 10),
    ``"centring"`` (none on the border: move towards the optimal pixel point, equation 9),
    ``"final"`` (centred within the tolerance: stop), ``"empty"`` (no object pixel: the
    strategy is undefined, assumption 2 of the paper is violated), ``"surrounded"`` (every
    border pixel is an object: no direction, assumption 1 is violated) or ``"blocked"`` (the
    bounded rule only: no centring move keeps every object in view). `direction`: unit
    (2,) move direction in image coordinates (x right, y down) or None; `target`: the point
    (x, y) the camera moves towards (pixels) or None; `centre`: the image centre (pixels);
    `optimal`: the optimal pixel point when it was computed, else None; `distance`: pixels
    from the centre to `target` (0.0 without one).
    """

    phase: str
    direction: np.ndarray | None
    target: np.ndarray | None
    centre: np.ndarray
    optimal: np.ndarray | None
    distance: float


def binarise(semantic: np.ndarray) -> np.ndarray:
    """The paper's binarised semantic image: True on object pixels, False on background
    (label 0) and ignored pixels (label 255)."""
    semantic = np.asarray(semantic)
    if semantic.ndim != 2:
        raise ValueError(f"semantic must be an HxW label map, got shape {semantic.shape}")
    return (semantic != 0) & (semantic != IGNORE_LABEL)


def drop_small_regions(semantic: np.ndarray, min_pixels: int) -> np.ndarray:
    """`semantic` with every 8-connected region of object pixels smaller than `min_pixels`
    set to background (0): a segmenter's specks, which the paper's rule would otherwise
    chase to the border one by one. Not part of the paper's strategy (``min_pixels`` 0)."""
    import cv2

    semantic = np.asarray(semantic)
    if min_pixels <= 0:
        return semantic
    mask = binarise(semantic)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), 8)
    small = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] < min_pixels)
    small = small[small > 0]
    if not small.size:
        return semantic
    cleaned = semantic.copy()
    cleaned[np.isin(labels, small)] = 0
    return cleaned


def border_coordinates(height: int, width: int) -> np.ndarray:
    """(2(h + w), 2) pixel coordinates (x, y) of the border vector's entries, in its order:
    top row left→right, right column top→bottom, bottom row right→left, left column
    bottom→top."""
    xs, ys = np.arange(width), np.arange(height)
    top = np.column_stack([xs, np.zeros(width, int)])
    right = np.column_stack([np.full(height, width - 1), ys])
    bottom = np.column_stack([xs[::-1], np.full(width, height - 1)])
    left = np.column_stack([np.zeros(height, int), ys[::-1]])
    return np.concatenate([top, right, bottom, left]).astype(np.float64)


def border_vector(mask: np.ndarray) -> np.ndarray:
    """P₁: the binarised image's border as a 0/1 vector of length 2(h + w)
    (`border_coordinates` gives each entry's pixel)."""
    coords = border_coordinates(*mask.shape).astype(int)
    return mask[coords[:, 1], coords[:, 0]].astype(np.int64)


def border_target(mask: np.ndarray) -> np.ndarray | None:
    """The target point (x, y) on the border of equation 10, or None when no object pixel
    touches the border or every border pixel does.

    P_position = index ⊙ P₁ (positions of the border's object pixels); p_goal is their
    average (see the module docstring for the divisor and for where the loop is read from),
    and the point at position p_goal along the border is returned, linearly interpolated
    between the two entries it falls between.
    """
    p1 = border_vector(mask)
    length = p1.size
    if not p1.any() or p1.all():
        return None
    # Start reading the loop in the middle of its longest run of background entries.
    doubled = np.concatenate([p1, p1])
    best_start, best_run, run = 0, -1, 0
    for k, value in enumerate(doubled):
        run = run + 1 if value == 0 else 0
        if run > best_run and run <= length:
            best_run, best_start = run, k - run + 1
    offset = (best_start + best_run // 2) % length
    index = np.arange(length)
    position = (index - offset) % length  # each entry's position along the loop read from offset
    p_position = position * p1  # equation 10's P_position (entries off the objects are 0)
    p_goal = p_position.sum() / p1.sum()  # equation 10, averaged over the object pixels
    loop_index = (p_goal + offset) % length
    coords = border_coordinates(*mask.shape)
    low = int(np.floor(loop_index))
    fraction = loop_index - low
    return (1 - fraction) * coords[low % length] + fraction * coords[(low + 1) % length]


def geometric_median_cost(points: np.ndarray, point: np.ndarray) -> float:
    """Equation 9's objective: Σ_i ‖(u, v) − (u_i, v_i)‖ (pixels) for (N, 2) `points`."""
    return float(np.linalg.norm(np.asarray(points, float) - np.asarray(point, float), axis=1).sum())


def geometric_median(
    points: np.ndarray,
    weights: np.ndarray | None = None,
    *,
    tolerance: float = 1e-5,
    max_iterations: int = 1000,
) -> np.ndarray:
    """The point minimising Σ_i w_i ‖p − p_i‖ over the plane, for (N, 2) `points`.

    Weiszfeld's iteration from the weighted mean, with the Vardi–Zhang step when an iterate
    coincides with a data point (the plain iteration would divide by zero there, and the data
    point may or may not be the optimum). Stops when a step is shorter than `tolerance`.
    """
    points = np.asarray(points, dtype=np.float64)
    weights = np.ones(len(points)) if weights is None else np.asarray(weights, np.float64)
    if len(points) == 0:
        raise ValueError("geometric_median needs at least one point")
    estimate = (weights[:, None] * points).sum(0) / weights.sum()
    for _ in range(max_iterations):
        offsets = points - estimate
        distances = np.linalg.norm(offsets, axis=1)
        at_point = distances < 1e-12
        inverse = np.where(at_point, 0.0, weights / np.where(at_point, 1.0, distances))
        weiszfeld = (inverse[:, None] * points).sum(0) / inverse.sum()
        coincident = float(weights[at_point].sum())
        if coincident > 0:
            # Vardi–Zhang: pull towards the Weiszfeld point by how much the other points'
            # pull exceeds the weight sitting on the current point.
            pull = np.linalg.norm((inverse[:, None] * -offsets).sum(0))
            share = min(1.0, coincident / pull) if pull > 0 else 1.0
            updated = (1 - share) * weiszfeld + share * estimate
        else:
            updated = weiszfeld
        step = float(np.linalg.norm(updated - estimate))
        estimate = updated
        if step < tolerance:
            break
    return estimate


def optimal_pixel(semantic: np.ndarray) -> tuple[float, float]:
    """(u, v): the optimal pixel point of equation 9, the point (pixels, x right, y down)
    with the smallest sum of distances to the object pixels of `semantic` (HxW label map,
    0 = background). Raises ValueError when there is no object pixel."""
    mask = binarise(semantic)
    if not mask.any():
        raise ValueError("optimal_pixel: the semantic image has no object pixel")
    # Equation 9 over the object pixels (u_i, v_i).
    ys, xs = np.nonzero(mask)
    u, v = geometric_median(np.column_stack([xs, ys]))
    return float(u), float(v)


def default_tolerance(shape: tuple[int, int]) -> float:
    """The default centring tolerance: 5 % of the image's shorter side (pixels)."""
    return 0.05 * min(shape)


RULES = ("paper", "bounded")  # the centring rule: the paper's, or bounded by the view's border


def default_margin(shape: tuple[int, int]) -> float:
    """The default border margin of the bounded centring move: 2 % of the shorter side."""
    return 0.02 * min(shape)


def bounded_centring(
    mask: np.ndarray,
    offset: np.ndarray,
    margin: float,
    depth: np.ndarray | None = None,
) -> np.ndarray:
    """The camera move `offset` (2,) (pixels, x right, y down) with each component cut so
    that every object pixel of `mask` stays at least `margin` pixels inside the image.

    A camera move of c pixels along an axis shifts the picture by −c at the reference depth
    (the median depth of the object pixels, which the move is turned into metres at); a
    pixel at depth z shifts by c · z_ref / z (nearer surfaces move further), so with `depth`
    (H×W metres) each pixel's shift is scaled so. The axes are cut independently: an object
    near the bottom edge stops the vertical part of a move, not its horizontal part."""
    height, width = mask.shape
    ys, xs = np.nonzero(mask)
    scale = np.ones(len(xs))
    if depth is not None:
        z = np.asarray(depth, np.float64)[ys, xs]
        valid = np.isfinite(z) & (z > 0)
        if valid.any():
            reference = float(np.median(z[valid]))
            scale = np.where(valid, reference / np.where(valid, z, 1.0), 1.0)
    bounded = np.asarray(offset, np.float64).copy()
    for axis, coords, size in ((0, xs, width), (1, ys, height)):
        part = bounded[axis]
        if abs(part) < 1e-9 or not len(coords):
            continue
        # the picture moves towards low coordinates when the camera moves towards high ones
        room = coords - margin if part > 0 else size - 1 - margin - coords
        allowed = max(float(np.min(room / scale)), 0.0)
        bounded[axis] = math.copysign(min(abs(part), allowed), part)
    return bounded


def plan_move(
    semantic: np.ndarray,
    tolerance: float | None = None,
    *,
    rule: str = "paper",
    margin: float | None = None,
    depth: np.ndarray | None = None,
) -> ViewpointMove:
    """The strategy's decision on `semantic` (module docstring); `tolerance` in pixels
    (default `default_tolerance`).

    `rule` ``"paper"`` is the paper's strategy. ``"bounded"`` (not the paper's) cuts a
    centring move by `bounded_centring` (`margin` pixels, default `default_margin`; `depth`
    the view's depth map, metres), so centring never pushes an object that is in view onto
    the border — where the paper's rule then moves back, and the two moves can alternate
    for ever; a centring move that cannot go a pixel without doing so is ``"blocked"`` (the
    objects span the view: no centred view holds them all)."""
    if rule not in RULES:
        raise ValueError(f"rule must be one of {', '.join(RULES)}, not {rule!r}")
    mask = binarise(semantic)
    height, width = mask.shape
    centre = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
    tolerance = default_tolerance(mask.shape) if tolerance is None else float(tolerance)

    def towards(phase: str, target: np.ndarray, optimal=None) -> ViewpointMove:
        offset = target - centre
        distance = float(np.linalg.norm(offset))
        direction = offset / distance if distance > 0 else None
        return ViewpointMove(phase, direction, target, centre, optimal, distance)

    if not mask.any():
        return ViewpointMove("empty", None, None, centre, None, 0.0)
    p1 = border_vector(mask)
    if p1.all():
        return ViewpointMove("surrounded", None, None, centre, None, 0.0)
    if p1.any():
        return towards("border", border_target(mask))
    optimal = np.array(optimal_pixel(semantic))
    move = towards("centring", optimal, optimal)
    if move.distance <= tolerance or move.direction is None:
        return ViewpointMove("final", None, optimal, centre, optimal, move.distance)
    if rule == "bounded":
        margin = default_margin(mask.shape) if margin is None else float(margin)
        offset = bounded_centring(mask, optimal - centre, margin, depth)
        length = float(np.linalg.norm(offset))
        if length < 1.0:
            return ViewpointMove("blocked", None, optimal, centre, optimal, move.distance)
        return ViewpointMove("centring", offset / length, centre + offset, centre, optimal, length)
    return move


def next_move(semantic: np.ndarray, tolerance: float | None = None) -> np.ndarray | None:
    """The unit move direction (2,) in image coordinates (x right, y down) for the next
    camera step, or None when the view is final (no object on the border and the image
    centre within `tolerance` pixels of the optimal pixel point; default 5 % of the shorter
    side). Raises ValueError when the strategy has no answer: no object pixel at all, or
    objects on every border pixel (the paper's assumptions 2 and 1)."""
    move = plan_move(semantic, tolerance)
    if move.phase in ("empty", "surrounded"):
        raise ValueError(f"next_move: undefined for this image ({move.phase})")
    return move.direction
