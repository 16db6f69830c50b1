"""Two cameras, one plane: the checkerboard homography between two image planes (§7.2).

When every world point lies on one plane, a point seen at ``x = (x, y, 1)`` in the left
image and at ``x'`` in the right image are related by a 3x3 homography, ``x' ~ H x``
(eq. 7.3); in pixels (eq. 7.4-7.5)::

    x' = (h11 x + h12 y + h13) / (h31 x + h32 y + h33)
    y' = (h21 x + h22 y + h23) / (h31 x + h32 y + h33)

Cross-multiplying gives two equations linear in the h's per point (eq. 7.6-7.7); four
points in general position fix the eight ratios, more points are solved in the least
squares sense, and robust estimators (RANSAC, LMedS, PROSAC) guard against bad points.
The checkerboard's inner corners give 49 exact correspondences (7x7 pattern).

The reprojection error of table 7.1 is the mean Euclidean distance, in pixels per point,
between the right-image corners and the left-image corners mapped through ``H``; the one
estimator (:func:`agbot_lite.vision.homography.estimate_homography`) also reports the mean
over the inliers and §7.2.1's sum of squared distances (:class:`HomographyFit`).

Everything here is OpenCV: ``cv2.findChessboardCorners`` + ``cv2.cornerSubPix`` for the
corners, ``cv2.findHomography`` for the estimators, ``cv2.perspectiveTransform`` and
``cv2.warpPerspective`` to apply the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agbot_lite.vision.checks import (
    Interval,
    check_gray_image,
    check_image_size,
    to_rgb,
    validate_params,
)
from agbot_lite.vision.homography import (  # noqa: F401  (re-exported for lesson 7)
    ESTIMATOR_LABELS,
    ESTIMATORS,
    HomographyFit,
    apply_homography,
    check_homography,
    estimate_homography,
    reprojection_errors,
)


class CheckerboardNotFound(ValueError):
    """``cv2.findChessboardCorners`` did not find the whole pattern in an image."""


#: ``cv2.findChessboardCorners`` refuses patterns with 2 or fewer inner corners either way
#: ("Both width and height of the pattern should have bigger than 2").
MIN_PATTERN = 3

#: Smallest image side, px, ``cv2.findChessboardCorners`` can search: its adaptive
#: threshold block is ``round(0.1 * min side) | 1`` px, which is 1 (an OpenCV assertion,
#: ``blockSize > 1``) below 15 px.
MIN_IMAGE_SIDE = 15


def parse_pattern(pattern: str | tuple[int, int]) -> tuple[int, int]:
    """``"7x7"`` or ``(7, 7)`` -> ``(columns, rows)`` of inner corners (each >= 3).

    Parameters
    ----------
    pattern : str or tuple of int
        ``"COLSxROWS"`` (``x`` or ``×``) or ``(cols, rows)`` inner corners.

    Returns
    -------
    tuple of int
        ``(cols, rows)``.

    Raises
    ------
    ValueError
        Unreadable text, not two whole numbers, or fewer than :data:`MIN_PATTERN` (3)
        corners either way, which ``cv2.findChessboardCorners`` refuses.
    """
    if isinstance(pattern, str):
        parts = pattern.lower().replace("×", "x").split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"pattern must look like '7x7' (inner corners), got {pattern!r}")
        pattern = (int(parts[0]), int(parts[1]))
    # (7.5, 7) was cut to (7, 7); NaN or three counts failed in int() or in unpacking
    try:
        pair = tuple(pattern)
    except TypeError:
        pair = ()
    if len(pair) != 2 or not all(Interval(float)(v) and float(v).is_integer() for v in pair):
        raise ValueError(f"pattern must be two whole numbers of inner corners (cols, rows) "
                         f"or text like '7x7', got {pattern!r}")
    cols, rows = (int(v) for v in pair)
    if cols < MIN_PATTERN or rows < MIN_PATTERN:
        # 2x2 passed here and failed inside cv2.findChessboardCorners
        raise ValueError(f"a checkerboard pattern needs at least {MIN_PATTERN}x{MIN_PATTERN} "
                         f"inner corners (OpenCV's minimum), got {pattern}")
    return cols, rows


def _gray(image: np.ndarray, order: str) -> np.ndarray:
    if isinstance(image, np.ndarray) and image.ndim == 2:
        return check_gray_image(image)
    return cv2.cvtColor(np.ascontiguousarray(to_rgb(image, order)), cv2.COLOR_RGB2GRAY)


def find_checkerboard_corners(
    image: np.ndarray,
    pattern: str | tuple[int, int] = (7, 7),
    *,
    order: str = "rgb",
    subpix_window: int = 11,
    name: str = "image",
) -> np.ndarray:
    """Inner corners of a checkerboard, refined to sub-pixel accuracy; shape (N, 2), px.

    ``image`` is a uint8 colour image in channel ``order`` or a uint8 grey image.  Corners
    come row by row in OpenCV's order.  Raises :class:`CheckerboardNotFound` naming the
    image and pattern when the full pattern is not found.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 in channel ``order``, or ``(H, W)`` uint8 grey.
    pattern : str or tuple of int, default=(7, 7)
        Inner corners (see :func:`parse_pattern`).
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of a colour ``image``.
    subpix_window : int, default=11
        Half-size of ``cv2.cornerSubPix``'s search window, px.
    name : str, default="image"
        What the image is, for the error message.

    Returns
    -------
    numpy.ndarray
        ``(cols * rows, 2)`` float64 ``(x, y)`` px.

    Raises
    ------
    ValueError
        ``subpix_window`` not an integer >= 1 (0 was an OpenCV assertion, 2.5 truncated),
        a bad pattern, or an image smaller than :data:`MIN_IMAGE_SIDE` px either way.
    CheckerboardNotFound
        No board of ``pattern`` in the image.
    """
    if isinstance(subpix_window, bool) or not isinstance(subpix_window, (int, np.integer)) \
            or subpix_window < 1:
        raise ValueError(f"subpix_window must be an integer >= 1 px, got {subpix_window!r}")
    cols, rows = parse_pattern(pattern)
    gray = _gray(image, order)
    if min(gray.shape) < MIN_IMAGE_SIDE:
        # a 1x1 or 3x3 image failed inside cv2.adaptiveThreshold ("blockSize > 1")
        raise ValueError(
            f"{name} is too small for checkerboard detection: {gray.shape[1]}x{gray.shape[0]} "
            f"px, needs at least {MIN_IMAGE_SIDE} px on each side"
        )
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH + cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, (cols, rows), flags=flags)
    if not found or corners is None or len(corners) != cols * rows:
        raise CheckerboardNotFound(
            f"no {cols}x{rows} checkerboard (inner corners) found in {name} of shape "
            f"{gray.shape}; check the pattern size and that the whole board is visible"
        )
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
    win = (int(subpix_window), int(subpix_window))
    corners = cv2.cornerSubPix(gray, corners.astype(np.float32), win, (-1, -1), criteria)
    return corners.reshape(-1, 2).astype(np.float64)


def _check_points(points: np.ndarray, name: str) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name} has non-finite coordinates")
    return points


def _grid_rotations(cols: int, rows: int) -> list[np.ndarray]:
    """Index permutations that renumber a cols x rows corner grid from another start corner.

    Only rotations (no mirror images: a camera cannot see the board mirrored): the
    identity and the half turn, plus the quarter turns when the grid is square.
    """
    grid = np.arange(cols * rows).reshape(rows, cols)
    candidates = [grid, grid[::-1, ::-1]]
    if cols == rows:
        candidates += [np.rot90(grid, 1), np.rot90(grid, 3)]
    return [c.ravel() for c in candidates]


def _direction_angles(points: np.ndarray, cols: int, rows: int) -> np.ndarray:
    """Angles (rad) of the grid's row direction and column direction, shape (2,)."""
    grid = points.reshape(rows, cols, 2)
    along_row = (grid[:, -1] - grid[:, 0]).mean(axis=0)
    along_col = (grid[-1, :] - grid[0, :]).mean(axis=0)
    return np.arctan2([along_row[1], along_col[1]], [along_row[0], along_col[0]])


def match_corner_order(
    src: np.ndarray, dst: np.ndarray, pattern: str | tuple[int, int]
) -> np.ndarray:
    """Renumber ``dst`` corners so that ``dst[i]`` is the same board corner as ``src[i]``.

    A checkerboard with an odd number of inner corners each way looks the same turned by
    half a turn (a square one also by quarter turns), so OpenCV may count from a different
    start corner in each image, and every such renumbering fits a homography *equally
    well*: the fit cannot tell them apart.  Two cameras of a rig see the board turned by
    much less than 45 degrees relative to each other, so the renumbering whose grid rows
    and columns point the most nearly the same way in both images is the physical one.

    Parameters
    ----------
    src, dst : numpy.ndarray
        ``(cols * rows, 2)`` corners px of the two images.
    pattern : str or tuple of int
        Inner corners (see :func:`parse_pattern`).

    Returns
    -------
    numpy.ndarray
        ``(cols * rows, 2)``, ``dst`` renumbered.

    Raises
    ------
    ValueError
        Wrong shapes or counts.
    """
    cols, rows = parse_pattern(pattern)
    src = _check_points(src, "src")
    dst = _check_points(dst, "dst")
    if len(src) != cols * rows or len(dst) != cols * rows:
        raise ValueError(f"expected {cols * rows} corners each, got {len(src)} and {len(dst)}")
    reference = _direction_angles(src, cols, rows)
    best, best_turn = dst, np.inf
    for perm in _grid_rotations(cols, rows):
        candidate = dst[perm]
        diff = np.angle(np.exp(1j * (_direction_angles(candidate, cols, rows) - reference)))
        turn = float(np.abs(diff).sum())
        if turn < best_turn:
            best, best_turn = candidate, turn
    return best


@dataclass(frozen=True)
class TwoCameraCalibration:
    """The checkerboard pair's corners and every estimator's fit (left -> right).

    Parameters
    ----------
    pattern : tuple of int
        ``(cols, rows)`` inner corners.
    left_corners, right_corners : numpy.ndarray
        ``(N, 2)`` corners px, same board corner at the same index.
    fits : dict of str to HomographyFit
        Estimator name -> its fit (left -> right).
    """

    pattern: tuple[int, int]
    left_corners: np.ndarray
    right_corners: np.ndarray
    fits: dict[str, HomographyFit]

    @property
    def H(self) -> np.ndarray:
        """The least-squares homography (the thesis's choice with LMedS, eq. 7.8)."""
        return (
            self.fits["least_squares"].H
            if "least_squares" in self.fits
            else next(iter(self.fits.values())).H
        )

    def table(self) -> str:
        """Table 7.1 for this pair: mean error over all points (the thesis's px/point), over
        the inliers, §7.2.1's sum of squared distances, and the inlier count."""
        lines = [
            f"{'estimator':26s} {'px/point':>9s} {'inliers px':>10s} {'SSE px²':>9s} "
            f"{'inliers':>8s}"
        ]
        for name, fit in self.fits.items():
            lines.append(
                f"{ESTIMATOR_LABELS.get(name, name):26s} {fit.mean_error:9.3f} "
                f"{fit.inlier_mean_error:10.3f} {fit.sum_squared_error:9.2f} "
                f"{fit.n_inliers:5d}/{len(fit.errors)}"
            )
        return "\n".join(lines)


class TwoCameraHomography:
    """Estimate the left-to-right homography from a checkerboard seen by both cameras.

    Parameters
    ----------
    pattern : str or tuple of int, default=(7, 7)
        Inner corners, ``"7x7"`` or ``(cols, rows)``.
    estimators : tuple of str, default=tuple(ESTIMATORS)
        Names from :data:`ESTIMATORS`, at least one, each once (all four of table 7.1 by
        default).
    ransac_threshold : float, default=3.0
        Inlier distance in px for RANSAC and PROSAC (> 0).
    subpix_window : int, default=11
        Half-size ``w`` of ``cv2.cornerSubPix``'s search window (``winSize=(w, w)``, a
        ``2w+1`` px square), px.  The default 11 was chosen by measurement on the rig's
        checkerboard pair (``../shared/data/two-camera/checkerboard``, least squares, mean
        px/point): w = 3: 1.43, 5: 0.65, 7: 0.55, 9: 0.48, 11: 0.47, 13: 0.45, 15: 0.47; the
        board's inner corners are at least 19 px apart there, so w = 11 stays clear of the
        neighbouring corners.

    Raises
    ------
    ValueError
        A bad pattern, an unknown, repeated or missing estimator (or one string instead of
        a sequence) or a parameter out of range.
    """

    _parameter_constraints = {
        "ransac_threshold": Interval(float, 0, None, closed="neither"),
        "subpix_window": Interval(int, 1),
    }

    def __init__(
        self,
        pattern: str | tuple[int, int] = (7, 7),
        estimators: tuple[str, ...] = tuple(ESTIMATORS),
        ransac_threshold: float = 3.0,
        subpix_window: int = 11,
    ) -> None:
        self.pattern = parse_pattern(pattern)
        # "ransac" ran the estimators 'r', 'a', ...; () fitted nothing and .H then raised
        # StopIteration; a repeated name was fitted twice and kept once
        if isinstance(estimators, str):
            raise ValueError(f"TwoCameraHomography: estimators must be a sequence of names from "
                             f"{list(ESTIMATORS)} such as ('ransac',), got {estimators!r}")
        estimators = tuple(estimators)
        if not estimators:
            raise ValueError(f"TwoCameraHomography: estimators must name at least one of "
                             f"{list(ESTIMATORS)}, got ()")
        repeated = sorted({e for e in estimators if estimators.count(e) > 1})
        if repeated:
            raise ValueError(f"TwoCameraHomography: estimators name {repeated[0]!r} twice")
        unknown = [e for e in estimators if e not in ESTIMATORS]
        if unknown:
            raise ValueError(f"unknown estimator(s) {unknown}; choose from {list(ESTIMATORS)}")
        validate_params("TwoCameraHomography", locals(), self._parameter_constraints)
        self.estimators = tuple(estimators)
        self.ransac_threshold = float(ransac_threshold)
        self.subpix_window = int(subpix_window)

    def fit(
        self, left: np.ndarray, right: np.ndarray, order: str = "rgb"
    ) -> TwoCameraCalibration:
        """Find the corners in both images and fit every estimator (left -> right)."""
        kw = dict(order=order, subpix_window=self.subpix_window)
        left_corners = find_checkerboard_corners(left, self.pattern, name="left image", **kw)
        right_corners = find_checkerboard_corners(right, self.pattern, name="right image", **kw)
        return self.fit_corners(left_corners, right_corners)

    def fit_corners(
        self, left_corners: np.ndarray, right_corners: np.ndarray
    ) -> TwoCameraCalibration:
        """Fit every estimator to already detected corners (reordered to match)."""
        right_corners = match_corner_order(left_corners, right_corners, self.pattern)
        fits = {
            name: estimate_homography(
                left_corners, right_corners, name, ransac_threshold=self.ransac_threshold
            )
            for name in self.estimators
        }
        return TwoCameraCalibration(self.pattern, left_corners, right_corners, fits)


def warp_to_right(left: np.ndarray, H: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """The left image seen in the right camera's plane: ``cv2.warpPerspective``.

    ``size`` is the right image's ``(width, height)`` in pixels (width first, as everywhere
    in the package and in OpenCV's ``dsize``).

    Parameters
    ----------
    left : numpy.ndarray
        ``(H, W[, C])`` left image.
    H : numpy.ndarray
        ``(3, 3)`` homography, left -> right pixels (finite, non-singular).
    size : tuple of int
        ``(width, height)`` px of the output, whole numbers >= 1, at most
        :data:`~agbot_lite.vision.checks.MAX_IMAGE_SIDE` a side and
        :data:`~agbot_lite.vision.checks.MAX_IMAGE_PIXELS` in all.

    Returns
    -------
    numpy.ndarray
        ``(height, width[, C])``, ``left``'s dtype; black outside the warped image.

    Raises
    ------
    ValueError
        ``H`` not a finite, non-singular 3x3 matrix, or a bad ``size``.
    """
    H = check_homography(H)  # (a singular one maps onto a line, to black)
    # 30.7 was cut to 30 px, and (10**6, 10**6) ended in OpenCV's "Insufficient memory"
    width, height = check_image_size(size, "size")
    return cv2.warpPerspective(left, H, (width, height))


def overlay(left: np.ndarray, right: np.ndarray, H: np.ndarray, alpha: float = 0.5) -> np.ndarray:
    """Fig. 7.4: the warped left image blended over the right image (same channel order).

    Where the warped left image has no pixels the right image shows alone.

    Parameters
    ----------
    left, right : numpy.ndarray
        ``(H, W[, C])`` images, same channels and dtype (sizes may differ).
    H : numpy.ndarray
        ``(3, 3)`` homography, left -> right pixels.
    alpha : float, default=0.5
        Weight of the warped left image, in [0, 1].

    Returns
    -------
    numpy.ndarray
        The size and dtype of ``right`` (integer images rounded, float images as blended).

    Raises
    ------
    ValueError
        Mismatched channels or dtype, or ``alpha`` not a number in [0, 1].
    """
    if left.shape[2:] != right.shape[2:] or left.dtype != right.dtype:
        raise ValueError("left and right images must have the same channels and dtype")
    if not Interval(float, 0, 1)(alpha):  # ("0.5" was a '<=' TypeError, True all left)
        raise ValueError(f"alpha must be a number in [0, 1], got {alpha!r}")
    size = (right.shape[1], right.shape[0])  # (width, height)
    warped = warp_to_right(left, H, size)
    covered = warp_to_right(np.full(left.shape[:2], 255, np.uint8), H, size) > 0
    out = right.astype(np.float64)
    out[covered] = (1 - alpha) * out[covered] + alpha * warped[covered].astype(np.float64)
    if right.dtype.kind not in "iu":  # a float image keeps its values (clipping to 0-255
        return out.astype(right.dtype)  # and rounding made [0, 1] images 0s and 1s)
    info = np.iinfo(right.dtype)
    return np.clip(np.round(out), info.min, info.max).astype(right.dtype)
