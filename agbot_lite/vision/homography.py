"""Projective transform (planar homography) for the top-view warp (thesis §3.2, eq. 3.1-3.6).

A homography ``H`` (3x3, defined up to scale, eight degrees of freedom) maps a point of one
image plane to another in homogeneous coordinates, ``x' = H x`` (eq. 3.1).  In pixels:

    x' = (h11 x + h12 y + h13) / (h31 x + h32 y + h33)      (eq. 3.2)
    y' = (h21 x + h22 y + h23) / (h31 x + h32 y + h33)      (eq. 3.3)

Multiplying out (eq. 3.4-3.5) and fixing ``h33 = 1`` gives two linear equations per point
pair; four pairs give the 8x8 system of eq. 3.6, solvable when no three of the four points
are collinear.  :func:`homography_from_4_points` solves that system directly (a teaching
re-derivation, tested equal to ``cv2.getPerspectiveTransform``); with more points,
:func:`estimate_homography` calls ``cv2.findHomography`` (least squares or a robust method).

The crop-row use (fig. 3.2): pick four *boundary points*, two on a left crop row and two on
a right one; map them to a rectangle.  The rows, which converge towards the horizon in the
camera image, become parallel vertical lines in the warped "top view".
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import cv2
import numpy as np

from agbot_lite.vision.checks import Interval, check_image_size, validate_params

#: Table 7.1's estimators and the ``cv2.findHomography`` method flag of each.
ESTIMATORS: dict[str, int] = {
    "least_squares": 0,
    "ransac": cv2.RANSAC,
    "lmeds": cv2.LMEDS,
    "prosac": cv2.USAC_PROSAC,
}

#: Names the thesis prints in table 7.1.
ESTIMATOR_LABELS: dict[str, str] = {
    "least_squares": "Least squares",
    "ransac": "RANSAC",
    "lmeds": "Least median of squares",
    "prosac": "PROSAC",
}


class DegeneratePointsError(ValueError):
    """The points cannot define a homography (repeated, collinear or outside the image)."""


class SingularFitError(DegeneratePointsError):
    """A robust estimator returned a singular homography (its ``ransac_threshold`` is so
    large that every pair is an inlier and the fit degenerates).

    Parameters
    ----------
    message : str
        The error message.
    method : str
        The estimator, a key of :data:`ESTIMATORS`.
    ransac_threshold : float
        The inlier distance it was given, px.
    """

    def __init__(self, message: str, method: str, ransac_threshold: float):
        super().__init__(message)
        self.method = method
        self.ransac_threshold = ransac_threshold


def _as_points(points, name: str, n: int | None = None) -> np.ndarray:
    """Validate an (N, 2) array of finite pixel coordinates; return it as float64."""
    kind = np.asarray(points).dtype.kind
    if kind in "bUSc":  # strings were parsed, bools read as the pixels 0 and 1, silently
        raise ValueError(f"{name} must be numbers (x, y pixel coordinates), got an array of "
                         f"dtype {np.asarray(points).dtype}")
    array = np.asarray(points, dtype=float)
    if array.ndim == 3 and array.shape[1] == 1:  # OpenCV's (N, 1, 2) layout
        array = array[:, 0, :]
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2) (x, y pixel pairs), got {array.shape}")
    if n is not None and len(array) != n:
        raise ValueError(f"{name} must hold exactly {n} points, got {len(array)}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} contains NaN or infinite coordinates")
    return array


def check_points(
    points,
    name: str = "points",
    *,
    image_size: tuple[int, int] | None = None,
    tol: float = 1e-6,
) -> np.ndarray:
    """Raise :class:`DegeneratePointsError` unless ``points`` can anchor a homography.

    Checks: at least four points; no two equal (closer than ``tol`` times the points'
    extent); no three collinear when exactly four are given (with more, at least one
    quadruple with no three collinear is needed: all points, or all but one, on one line
    are refused); and, when
    ``image_size = (width, height)`` is given, every point inside ``[0, width] x [0, height]``.
    Returns the points as an (N, 2) float64 array.

    Parameters
    ----------
    points : array-like
        ``(N, 2)`` (or OpenCV's ``(N, 1, 2)``) finite pixel coordinates ``(x, y)``.
    name : str, default="points"
        What the points are, for the error message.
    image_size : tuple of int or None, default=None
        ``(width, height)`` px of the image the points must lie in; None skips that check.
    tol : float, default=1e-6
        Two points closer than ``tol`` times the points' extent are the same point.

    Returns
    -------
    numpy.ndarray
        ``(N, 2)`` float64.

    Raises
    ------
    ValueError
        Wrong shape or non-finite coordinates.
    DegeneratePointsError
        Fewer than four points, repeated or collinear points, points outside the image.
    """
    pts = _as_points(points, name)
    if len(pts) < 4:
        raise DegeneratePointsError(f"{name}: a homography needs at least 4 points, got {len(pts)}")
    if image_size is not None:
        width, height = image_size
        outside = (pts[:, 0] < 0) | (pts[:, 0] > width) | (pts[:, 1] < 0) | (pts[:, 1] > height)
        if outside.any():
            raise DegeneratePointsError(
                f"{name}: point(s) {pts[outside].tolist()} lie outside the "
                f"{width}x{height} image"
            )
    scale = max(float(np.ptp(pts, axis=0).max()), 1e-12)
    dist = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    i, j = np.nonzero(np.triu(dist < tol * scale, k=1))
    if len(i):
        raise DegeneratePointsError(
            f"{name}: points {int(i[0])} and {int(j[0])} are the same point {pts[i[0]].tolist()}"
        )

    def area2(a, b, c):  # twice the signed triangle area
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    if len(pts) == 4:
        for a, b, c in combinations(range(4), 3):
            if abs(area2(pts[a], pts[b], pts[c])) < 1e-6 * scale**2:
                raise DegeneratePointsError(
                    f"{name}: points {a}, {b} and {c} are collinear; no three of the four "
                    "boundary points may lie on one line (eq. 3.6 becomes singular)"
                )
    else:
        centred = pts - pts.mean(axis=0)
        if np.linalg.svd(centred, compute_uv=False)[-1] < 1e-6 * scale:
            raise DegeneratePointsError(f"{name}: all {len(pts)} points lie on one line")
        # all but one on a line leaves no four points with no three collinear (the fit is
        # then not unique); two of the first three points lie on such a line, if any
        for a, b in ((0, 1), (0, 2), (1, 2)):
            ab = pts[b] - pts[a]
            dist = np.abs(area2(pts[a], pts[b], pts.T)) / np.hypot(*ab)
            on_line = int(np.sum(dist < 1e-6 * scale))
            if on_line >= len(pts) - 1:
                raise DegeneratePointsError(
                    f"{name}: {on_line} of the {len(pts)} points lie on one line; a homography "
                    "needs four points with no three on one line (eq. 3.6 becomes singular)")
    return pts


def homography_from_4_points(src, dst) -> np.ndarray:
    """Homography mapping four ``src`` points onto four ``dst`` points (eq. 3.6).

    Teaching re-derivation of ``cv2.getPerspectiveTransform``: each pair gives the rows
    ``[x, y, 1, 0, 0, 0, -x'x, -x'y] h = x'`` and ``[0, 0, 0, x, y, 1, -y'x, -y'y] h = y'``
    for ``h = (h11, h12, h13, h21, h22, h23, h31, h32)``, with ``h33 = 1``; the 8x8 system
    is solved with ``numpy.linalg.solve``.

    Parameters
    ----------
    src, dst : array-like
        ``(4, 2)`` pixel coordinates.

    Returns
    -------
    numpy.ndarray
        ``H``, ``(3, 3)`` float64, ``H[2, 2] = 1``.

    Raises
    ------
    DegeneratePointsError
        Repeated or collinear points.
    ValueError
        Not four finite points each.
    """
    src = check_points(_as_points(src, "src", 4), "src")
    dst = check_points(_as_points(dst, "dst", 4), "dst")
    A = np.zeros((8, 8))
    b = np.zeros(8)
    for i, ((x, y), (xp, yp)) in enumerate(zip(src, dst, strict=True)):
        A[2 * i] = [x, y, 1, 0, 0, 0, -xp * x, -xp * y]
        A[2 * i + 1] = [0, 0, 0, x, y, 1, -yp * x, -yp * y]
        b[2 * i], b[2 * i + 1] = xp, yp
    try:
        h = np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        raise DegeneratePointsError("the 8x8 system of eq. 3.6 is singular for these points") \
            from None
    return np.append(h, 1.0).reshape(3, 3)


def reprojection_errors(H, src, dst) -> np.ndarray:
    """Distance in px between ``dst`` and ``src`` mapped through ``H``, per point, shape (N,).

    Parameters
    ----------
    H : numpy.ndarray
        ``(3, 3)`` homography, ``src`` -> ``dst`` pixels (finite, non-singular).
    src, dst : array-like
        ``(N, 2)`` matching pixel points.

    Returns
    -------
    numpy.ndarray
        ``(N,)`` float64 px.

    Raises
    ------
    ValueError
        Mismatched shapes or a bad ``H``.
    """
    src = _as_points(src, "src")
    dst = _as_points(dst, "dst")
    if src.shape != dst.shape:
        raise ValueError(f"src and dst must match, got {src.shape} and {dst.shape}")
    return np.linalg.norm(apply_homography(H, src) - dst, axis=1)


@dataclass(frozen=True)
class HomographyFit:
    """One estimator's result: ``H`` (3, 3), ``H[2, 2] = 1``, maps ``src`` pixels to ``dst``.

    Parameters
    ----------
    method : str
        The estimator, a key of :data:`ESTIMATORS`.
    H : numpy.ndarray
        ``(3, 3)`` homography, ``H[2, 2] = 1``.
    inliers : numpy.ndarray
        ``(N,)`` bool, the pairs the estimator kept (all True for least squares).
    errors : numpy.ndarray
        ``(N,)`` reprojection error ``|H src - dst|`` of every pair, px.

    Notes
    -----
    Three summaries of ``errors``: :attr:`mean_error` (all points, px/point: how table 7.1
    reports it, "how much each corner deviates"), :attr:`inlier_mean_error` (the robust
    estimators' own view, outliers left out) and :attr:`sum_squared_error` (px², the
    quantity §7.2.1 step 3 says is minimised).
    """

    method: str
    H: np.ndarray
    inliers: np.ndarray
    errors: np.ndarray

    @property
    def mean_error(self) -> float:
        """Mean reprojection error over all points, px/point (table 7.1)."""
        return float(self.errors.mean())

    @property
    def inlier_mean_error(self) -> float:
        """Mean reprojection error over the inliers only, px/point."""
        return float(self.errors[self.inliers].mean())

    @property
    def sum_squared_error(self) -> float:
        """Sum of squared reprojection distances over all points, px² (§7.2.1)."""
        return float(np.sum(self.errors**2))

    @property
    def rms_error(self) -> float:
        """Root mean square reprojection error over all points, px."""
        return float(np.sqrt(np.mean(self.errors**2)))

    @property
    def n_inliers(self) -> int:
        return int(self.inliers.sum())


def estimate_homography(
    src, dst, method: str = "least_squares", *, ransac_threshold: float = 3.0
) -> HomographyFit:
    """Homography ``dst ~ H src`` from N >= 4 point pairs with ``cv2.findHomography``.

    Parameters
    ----------
    src, dst : array-like
        ``(N, 2)`` matching pixel points, N >= 4, not all on one line.
    method : str, default="least_squares"
        One of :data:`ESTIMATORS`: ``"least_squares"`` (all points), ``"ransac"``,
        ``"lmeds"`` or ``"prosac"`` (``cv2.USAC_PROSAC``), as in table 7.1.
    ransac_threshold : float, default=3.0
        Inlier distance in px for RANSAC and PROSAC.

    Returns
    -------
    HomographyFit
        ``H`` normalised to ``H[2, 2] = 1``, inliers and reprojection errors.

    Raises
    ------
    ValueError
        An unknown method, mismatched shapes or a ``ransac_threshold`` that is not a finite
        number > 0.
    DegeneratePointsError
        Fewer than 4 points, degenerate points, or OpenCV finds no homography or a
        singular one.
    SingularFitError
        RANSAC or PROSAC returned a singular homography (``ransac_threshold`` too large).
    """
    if method not in ESTIMATORS:
        raise ValueError(f"unknown estimator {method!r}; choose from {list(ESTIMATORS)}")
    # NaN reached OpenCV, which then found "no homography" and the error blamed the points
    # (True was a threshold of 1 px, "3" numpy's 'ufunc isfinite' TypeError)
    if not Interval(float, 0, closed="right")(ransac_threshold):
        raise ValueError(f"ransac_threshold must be a finite distance > 0 px, got "
                         f"{ransac_threshold!r}")
    src = check_points(src, "src")
    dst = check_points(dst, "dst")
    if src.shape != dst.shape:
        raise ValueError(f"src and dst must match, got {src.shape} and {dst.shape}")
    H, mask = cv2.findHomography(src, dst, ESTIMATORS[method], float(ransac_threshold))
    if H is None:
        raise DegeneratePointsError(
            f"{method}: cv2.findHomography found no homography (degenerate points?)"
        )
    H = H / H[2, 2]
    if not np.isfinite(H).all() or _is_singular(H):
        # PROSAC with ransac_threshold=1e6 returned det(H) ~ -3e-11, and the error then came
        # from reprojection_errors ("H is singular"), naming neither estimator nor threshold
        label = ESTIMATOR_LABELS[method]
        if method in ("ransac", "prosac"):
            raise SingularFitError(
                f"{label} ({method}) returned a singular homography with ransac_threshold="
                f"{ransac_threshold:g} px: every pair is an inlier and the fit degenerates; "
                "use a smaller ransac_threshold", method, float(ransac_threshold))
        raise DegeneratePointsError(f"{label} ({method}) returned a singular homography "
                                    "(degenerate points?)")
    if method == "least_squares" or mask is None:  # least squares uses every pair
        inliers = np.ones(len(src), bool)
    else:
        inliers = mask.ravel().astype(bool)
    return HomographyFit(method, H, inliers, reprojection_errors(H, src, dst))


def _is_singular(H: np.ndarray) -> bool:
    """True when the finite 3x3 ``H`` is (numerically) singular."""
    return bool(abs(np.linalg.det(H)) < 1e-12 * max(np.abs(H).max(), 1.0) ** 3)


def check_homography(H) -> np.ndarray:
    """``H`` as a float64 (3, 3) array, or one ``ValueError`` saying what it is not.

    The one check of a homography before it maps anything: OpenCV warps through a NaN or
    singular matrix to an all-black image, and a singular one maps a box onto a line.

    Parameters
    ----------
    H : array_like
        The homography, (3, 3).

    Returns
    -------
    numpy.ndarray
        ``H`` as float64, (3, 3).

    Raises
    ------
    ValueError
        Not 3x3, NaN or infinite entries, or (numerically) singular.
    """
    H = np.asarray(H, dtype=np.float64)
    if H.shape != (3, 3):
        raise ValueError(f"a homography H is a 3x3 matrix, got shape {H.shape}")
    if not np.isfinite(H).all():
        raise ValueError("the homography H has NaN or infinite entries")
    if _is_singular(H):
        raise ValueError("H is singular: it is not a projective transformation")
    return H


def check_homogeneous_w(w, points, name: str = "points") -> None:
    """Raise ``ValueError`` where a mapped point's homogeneous ``w`` is 0: it maps to infinity.

    ``w = h31 x + h32 y + h33`` is the third coordinate of ``H (x, y, 1)``; it is 0 on the
    line ``H`` sends to infinity (the homography's horizon), where eq. 3.2-3.3 divide by
    zero.  Shared by :func:`apply_homography` and
    :func:`agbot_lite.vision.boxes.warp_box`.

    Parameters
    ----------
    w : array-like
        ``(N,)`` homogeneous ``w`` of each mapped point.
    points : array-like
        ``(N, 2)`` the points before mapping, for the message.
    name : str, default="points"
        What the points are, for the message.

    Raises
    ------
    ValueError
        Some ``|w| < 1e-12``.
    """
    at_infinity = np.abs(np.asarray(w, dtype=float)) < 1e-12
    if at_infinity.any():
        bad = np.asarray(points, dtype=float)[at_infinity]
        raise ValueError(
            f"{name} {bad.tolist()} lie on the homography's horizon line (w = 0): they map "
            "to infinity, so the mapping is undefined there"
        )


def apply_homography(H, points) -> np.ndarray:
    """Map (N, 2) pixel points through H (``cv2.perspectiveTransform``); returns (N, 2).

    Points that map to infinity (on the line sent to the horizon) are refused
    (``cv2.perspectiveTransform`` alone returned them as ``(0, 0)``).

    Parameters
    ----------
    H : numpy.ndarray
        ``(3, 3)`` finite, non-singular.
    points : array-like
        ``(N, 2)`` pixel points, none on the homography's horizon line.

    Returns
    -------
    numpy.ndarray
        ``(N, 2)`` float64.

    Raises
    ------
    ValueError
        A bad ``H``, points of the wrong shape, or a point that maps to infinity
        (:func:`check_homogeneous_w`).
    """
    H = check_homography(H)
    pts = _as_points(points, "points")
    if len(pts) == 0:
        return pts.copy()
    check_homogeneous_w(pts @ H[2, :2] + H[2, 2], pts)
    return cv2.perspectiveTransform(pts[:, None, :], H)[:, 0, :]


def transform_lines(H, lines) -> np.ndarray:
    """Map image lines ``a x + b y + c = 0`` (rows of an (N, 3) array) through H.

    Points map by ``x' = H x``, so lines map by ``l' = H^-T l`` (a line is the set of
    points with ``l . x = 0``).  Returned lines are scaled so ``a**2 + b**2 = 1``.

    Parameters
    ----------
    H : numpy.ndarray
        ``(3, 3)`` point homography, finite, non-singular.
    lines : array-like
        ``(N, 3)`` lines ``(a, b, c)``.

    Returns
    -------
    numpy.ndarray
        ``(N, 3)`` float64, ``a**2 + b**2 = 1``.

    Raises
    ------
    ValueError
        A bad ``H`` or shape, NaN or infinite coefficients, or a line mapped to the line at
        infinity.
    """
    H = check_homography(H)
    lines = np.asarray(lines, dtype=float)
    if lines.ndim != 2 or lines.shape[1] != 3:
        raise ValueError(f"lines must have shape (N, 3) (a, b, c), got {lines.shape}")
    if not np.isfinite(lines).all():  # they came back as NaN lines
        raise ValueError("lines must be finite (a, b, c); got NaN or infinite coefficients")
    out = lines @ np.linalg.inv(H)
    norm = np.hypot(out[:, 0], out[:, 1])
    if np.any(norm < 1e-15):
        raise ValueError("a line maps to the line at infinity")
    return out / norm[:, None]


def line_through(p, q) -> np.ndarray:
    """The line ``(a, b, c)`` through two points, normalised so ``a**2 + b**2 = 1``.

    Parameters
    ----------
    p, q : sequence of float
        Two points ``(x, y)`` px.

    Returns
    -------
    numpy.ndarray
        ``(3,)`` float64 ``(a, b, c)``.

    Raises
    ------
    ValueError
        Not two finite ``(x, y)`` points, or the points coincide.
    """
    pq = np.asarray([p, q], dtype=float) if np.shape(p) == np.shape(q) == (2,) else None
    if pq is None or not np.isfinite(pq).all():  # NaN gave a NaN line
        raise ValueError(f"line_through: p and q must be two finite points (x, y), got {p!r} "
                         f"and {q!r}")
    l = np.cross([p[0], p[1], 1.0], [q[0], q[1], 1.0])
    n = np.hypot(l[0], l[1])
    if n < 1e-12:
        raise ValueError(f"points {p} and {q} coincide: no unique line")
    return l / n


def crop_roi(image: np.ndarray, roi: tuple[int, int, int, int]) -> np.ndarray:
    """Cut the region of interest ``roi = (x0, y0, x1, y1)`` (pixels, corners like a box and
    like ``Carolif(roi=...)``) out of ``image``.

    Works for grey and colour images; returns a copy.  The ROI must lie inside the image.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W)`` or ``(H, W, C)``, any dtype.
    roi : tuple of int
        ``(x0, y0, x1, y1)`` px, ``x1 > x0``, ``y1 > y0``, inside the image.

    Returns
    -------
    numpy.ndarray
        ``(y1 - y0, x1 - x0[, C])``, same dtype.

    Raises
    ------
    ValueError
        A bad image or ROI.
    """
    if not isinstance(image, np.ndarray) or image.ndim not in (2, 3) or image.size == 0:
        raise ValueError("image must be a non-empty (H, W) or (H, W, C) array")
    if len(roi) != 4 or not all(
            isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
            and np.isfinite(v) and int(v) == v for v in roi):
        # int() truncated (1.5, ...) silently and failed on NaN without naming roi
        raise ValueError(f"roi must be four whole pixel numbers (x0, y0, x1, y1), got {roi!r}")
    x0, y0, x1, y1 = (int(v) for v in roi)
    H, W = image.shape[:2]
    if x1 <= x0 or y1 <= y0:
        raise ValueError(
            f"roi must be (x0, y0, x1, y1) with x1 > x0 and y1 > y0 (corners, not "
            f"(x, y, width, height)), got {tuple(roi)}"
        )
    if x0 < 0 or y0 < 0 or x1 > W or y1 > H:
        raise ValueError(f"roi {(x0, y0, x1, y1)} does not fit in the {W}x{H} image")
    return image[y0:y1, x0:x1].copy()


def _check_convex_order(pts: np.ndarray) -> None:
    """The four boundary points must go round a convex quadrilateral (TL, TR, BR, BL)."""
    cross = []
    for i in range(4):
        a, b, c = pts[i], pts[(i + 1) % 4], pts[(i + 2) % 4]
        cross.append((b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]))
    if not (all(c > 0 for c in cross) or all(c < 0 for c in cross)):
        raise DegeneratePointsError(
            "the four boundary points must form a convex quadrilateral, in the order "
            "top-left, top-right, bottom-right, bottom-left"
        )


#: Dtypes ``cv2.warpPerspective`` remaps with every interpolation; other integer dtypes
#: (label images) only with ``cv2.INTER_NEAREST``, and bool masks go through uint8.
_WARP_ANY_DTYPES = ("uint8", "uint16", "int16", "float32", "float64")


def _top_view_size(out_size) -> tuple[int, int]:
    """``(width, height)`` of a top view as ints (:func:`check_image_size`, sides >= 2).

    (``int(120.7)`` used to cut a size silently, ``out_size=120`` failed in unpacking and
    ``(10**6, 10**6)`` was accepted.)
    """
    return check_image_size(out_size, "TopViewWarp: out_size", minimum=2)


class TopViewWarp:
    """Warp a camera image to a top view where the chosen crop rows are parallel.

    Parameters
    ----------
    src_points : array-like
        ``(4, 2)`` boundary points in the camera image, in the order top-left, top-right,
        bottom-right, bottom-left (e.g. two points on a left crop row and two on a right one),
        forming a convex quadrilateral.
    out_size : tuple of int, default=(120, 80)
        ``(width, height)`` of the top view in pixels (at least 2x2, at most
        :data:`~agbot_lite.vision.checks.MAX_IMAGE_SIDE` a side and
        :data:`~agbot_lite.vision.checks.MAX_IMAGE_PIXELS` in all); the points map to its
        corners.
    image_size : tuple of int or None, default=None
        ``(width, height)`` of the camera image; when given, points outside it raise and
        :meth:`warp` refuses images of another size.
    margin : float, default=0.0
        Pixels between the top view's left/right edges and the mapped points, so plants on
        the boundary rows stay whole: the points go to columns ``margin`` and
        ``width - 1 - margin`` (top and bottom stay at the edges); a number (not a bool or
        a string) in ``[0, (width - 1) / 2)``.

    Attributes
    ----------
    H : numpy.ndarray
        ``(3, 3)`` camera -> top view.
    H_inv : numpy.ndarray
        ``(3, 3)`` top view -> camera.

    Raises
    ------
    ValueError
        A bad ``out_size`` or ``margin``.
    DegeneratePointsError
        Degenerate or non-convex boundary points, or points outside the image.
    """

    def __init__(self, src_points, out_size: tuple[int, int] = (120, 80),
                 image_size: tuple[int, int] | None = None, margin: float = 0.0):
        w, h = _top_view_size(out_size)
        # margin='2' was a '<=' TypeError, True a margin of 1 px
        validate_params("TopViewWarp", {"margin": margin},
                        {"margin": Interval(float, 0, (w - 1) / 2, closed="left")})
        src = check_points(_as_points(src_points, "src_points", 4), "src_points",
                           image_size=image_size)
        _check_convex_order(src)
        self.src_points = src
        self.out_size = (w, h)
        self.image_size = image_size
        self.margin = float(margin)
        lo, hi = self.margin, w - 1 - self.margin
        self.dst_points = np.array([[lo, 0], [hi, 0], [hi, h - 1], [lo, h - 1]], float)
        self.H = homography_from_4_points(src, self.dst_points)
        self.H_inv = np.linalg.inv(self.H)
        self.H_inv /= self.H_inv[2, 2]

    def warp(self, image: np.ndarray, interpolation: int = cv2.INTER_LINEAR) -> np.ndarray:
        """The top view of ``image`` (grey or colour), shape ``(out_h, out_w[, C])``.

        Use ``interpolation=cv2.INTER_NEAREST`` for label masks.  A bool mask (as
        :func:`~agbot_lite.vision.vegetation.segment_vegetation` returns) is always warped
        with nearest-neighbour interpolation and comes back bool.

        Parameters
        ----------
        image : numpy.ndarray
            ``(H, W)`` or ``(H, W, C)``; dtype uint8, uint16, int16, float32 or float64
            with any interpolation, another integer dtype (a label image, values within
            the int32 range) with ``cv2.INTER_NEAREST`` only, or bool.
        interpolation : int, default=cv2.INTER_LINEAR
            ``cv2.warpPerspective`` flags (ignored for bool masks).

        Returns
        -------
        numpy.ndarray
            ``(out_h, out_w[, C])``, the dtype of ``image``.

        Raises
        ------
        ValueError
            Not a non-empty 2-D or 3-D array, or not the ``image_size`` the warp was built for.
        TypeError
            A dtype OpenCV cannot warp (with this interpolation), or integer labels
            outside the int32 range.
        """
        if not isinstance(image, np.ndarray) or image.ndim not in (2, 3) or image.size == 0:
            raise ValueError("image must be a non-empty (H, W) or (H, W, C) array")
        if self.image_size is not None and image.shape[1::-1] != tuple(self.image_size):
            raise ValueError(
                f"image is {image.shape[1]}x{image.shape[0]} but the warp was built for "
                f"{self.image_size[0]}x{self.image_size[1]}"
            )
        if image.dtype == bool:
            # OpenCV cannot remap bool ("nnfunc != 0"); a mask must not be blended anyway
            top = cv2.warpPerspective(image.astype(np.uint8), self.H, self.out_size,
                                      flags=cv2.INTER_NEAREST)
            return top.astype(bool)
        if image.dtype.name in _WARP_ANY_DTYPES:
            return cv2.warpPerspective(image, self.H, self.out_size, flags=interpolation)
        supported = (f"{', '.join(_WARP_ANY_DTYPES)}, bool, or an integer label image with "
                     "interpolation=cv2.INTER_NEAREST")
        if image.dtype.kind not in "iu":
            raise TypeError(f"image dtype {image.dtype} cannot be warped; supported: {supported}")
        if (int(interpolation) & cv2.INTER_MAX) != cv2.INTER_NEAREST:
            raise TypeError(
                f"image dtype {image.dtype} (a label image) can only be warped with "
                f"interpolation=cv2.INTER_NEAREST, got interpolation={interpolation}; "
                f"supported: {supported}"
            )
        if image.dtype.name == "int8":
            return cv2.warpPerspective(image, self.H, self.out_size, flags=interpolation)
        # OpenCV remaps no 64-bit or unsigned 32-bit integers: labels go through int32
        info = np.iinfo(np.int32)
        if image.min() < info.min or image.max() > info.max:
            raise TypeError(
                f"image dtype {image.dtype} holds labels outside the int32 range OpenCV can "
                f"warp ({image.min()} to {image.max()}); supported: {supported}"
            )
        top = cv2.warpPerspective(image.astype(np.int32), self.H, self.out_size,
                                  flags=interpolation)
        return top.astype(image.dtype)

    def to_top(self, points) -> np.ndarray:
        """Map (N, 2) camera-image points into the top view."""
        return apply_homography(self.H, points)

    def to_image(self, points) -> np.ndarray:
        """Map (N, 2) top-view points back into the camera image."""
        return apply_homography(self.H_inv, points)

    def lines_to_image(self, lines) -> np.ndarray:
        """Map top-view lines ``(a, b, c)`` (N, 3) back into the camera image."""
        return transform_lines(self.H_inv, lines)

    def lines_to_top(self, lines) -> np.ndarray:
        """Map camera-image lines ``(a, b, c)`` (N, 3) into the top view."""
        return transform_lines(self.H, lines)


def boundary_points_from_truth(truth, top_row: int | None = None, bottom_row: int | None = None,
                               k_left: int = -1, k_right: int = 1) -> np.ndarray:
    """Four boundary points on two crop rows of a ``.crp`` ground truth (TL, TR, BR, BL).

    ``truth`` is a :class:`agbot_lite.datasets.crbd.CropRowTruth`; rows ``k_left`` and
    ``k_right`` (relative to the central row) are sampled at image rows ``top_row`` (default:
    half-way down the ground-truth rows) and ``bottom_row`` (default: the last image row).
    A point that falls outside the image raises ``ValueError`` (choose a higher
    ``bottom_row`` or rows nearer the centre).

    Parameters
    ----------
    truth : CropRowTruth
        The ground truth.
    top_row : int or None, default=None
        Image row of the top points; None is half-way down the ground-truth rows.
    bottom_row : int or None, default=None
        Image row of the bottom points; None is the last image row.
    k_left, k_right : int, default=-1, 1
        The two crop rows, relative to the central row (0).

    Returns
    -------
    numpy.ndarray
        ``(4, 2)`` float64 ``(x, y)`` px: TL, TR, BR, BL.

    Raises
    ------
    ValueError
        Rows out of order or outside the truth, ``k_left >= k_right``, or a point outside
        the image.
    """
    rows = truth.rows
    top = rows[len(rows) // 2] if top_row is None else int(top_row)
    bottom = truth.height - 1 if bottom_row is None else int(bottom_row)
    if not (truth.first_row <= top < bottom <= truth.height - 1):
        raise ValueError(
            f"need first_row ({truth.first_row}) <= top_row ({top}) < bottom_row ({bottom}) "
            f"<= {truth.height - 1}"
        )
    if not all(isinstance(k, (int, np.integer)) and not isinstance(k, bool)
               for k in (k_left, k_right)) or k_left >= k_right:
        # k_left == k_right gave four points on one line (a degenerate quadrilateral)
        raise ValueError(f"need integer crop rows k_left < k_right, got k_left={k_left!r}, "
                         f"k_right={k_right!r}")
    cols = truth.columns(np.array([k_left, k_right]))
    t, b = top - truth.first_row, bottom - truth.first_row
    pts = np.array([[cols[t, 0], top], [cols[t, 1], top], [cols[b, 1], bottom],
                    [cols[b, 0], bottom]], float)
    outside = (pts[:, 0] < 0) | (pts[:, 0] > truth.width)
    if outside.any():
        raise ValueError(
            f"boundary point(s) {np.round(pts[outside], 1).tolist()} fall outside the "
            f"{truth.width}-pixel-wide image: raise bottom_row or use rows nearer the centre"
        )
    return pts
