"""The front end every crop-row detector shares (thesis §3.2, Algorithm 1 step 1).

CAROLIF and the baselines (:mod:`agbot_lite.rows.baselines`) differ only in how they find
rows in a vegetation mask; how they get that mask, and how their rows get back into the
input image, is this module:

:func:`working_view`
    step 1.1: crop the region of interest (ROI) or warp a ground quadrilateral to a top view
    (eq. 3.1-3.6), with the 3x3 homography from input to working pixels;
:func:`segment_mask`
    steps 1.2-1.3: the binary vegetation mask of the working image;
:func:`mask_points`
    the mask's foreground pixels as (x, y) points, optionally on coarser cells (speed);
:func:`rows_to_image`
    rows from working coordinates back into the input image (inverse homography);
:func:`check_params`
    the one declarative constructor validation of every detector: a table of rules
    (:data:`FRONT_END_RULES` for the parameters they all share), one ``ValueError`` naming
    the parameter.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Callable

import cv2
import numpy as np

from agbot_lite.rows.base import RowCurve
from agbot_lite.vision.homography import TopViewWarp, check_points
from agbot_lite.vision.vegetation import MIN_EXG, segment_vegetation

#: A parameter rule: returns None when the value is acceptable, else what it must be.
Rule = Callable[[object], "str | None"]


def _is_real(value) -> bool:
    return (isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)
            and math.isfinite(float(value)))


def _is_int(value) -> bool:
    return _is_real(value) and float(value).is_integer()


def number(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
           hi_open: bool = False, integer: bool = False, optional: bool = False,
           unit: str = "") -> Rule:
    """Rule for a finite (integer) number in a range; ``optional`` also accepts None.

    Parameters
    ----------
    lo, hi : float or None, default=None
        Lower / upper bound of the range (None: unbounded on that side).
    lo_open, hi_open : bool, default=False
        Exclude the bound itself (``> lo`` / ``< hi`` instead of ``>=`` / ``<=``).
    integer : bool, default=False
        Accept only integral values (``3.0`` passes, and :func:`check_params` then stores it
        as the int 3; ``True`` / ``False`` never do).
    optional : bool, default=False
        Also accept None.
    unit : str, default=''
        Unit named in the rule's requirement text (e.g. ``"working pixels"``).

    Returns
    -------
    Rule
        Function of a value: None when it is acceptable, else the requirement text
        (e.g. ``"an integer >= 2 (working pixels)"``).
    """
    kind = "an integer" if integer else "a finite number"
    bounds = []
    if lo is not None:
        bounds.append(f"{'>' if lo_open else '>='} {lo:g}")
    if hi is not None:
        bounds.append(f"{'<' if hi_open else '<='} {hi:g}")
    need = " ".join([kind, " and ".join(bounds), f"({unit})" if unit else ""]).strip()
    need = need.replace("  ", " ") + (" or None" if optional else "")

    def rule(value):
        if value is None and optional:
            return None
        ok = _is_int(value) if integer else _is_real(value)
        if ok and lo is not None:
            ok = value > lo if lo_open else value >= lo
        if ok and hi is not None:
            ok = value < hi if hi_open else value <= hi
        return None if ok else need

    rule.integer = integer  # (check_params stores an accepted integral float as an int)
    return rule


def choice(*options: str) -> Rule:
    """Rule for one of the strings ``options``.

    Parameters
    ----------
    *options : str
        The accepted strings.

    Returns
    -------
    Rule
        None for one of ``options``, else ``"one of 'a', 'b', ..."``.
    """
    need = "one of " + ", ".join(repr(o) for o in options)
    return lambda value: None if isinstance(value, str) and value in options else need


def flag(optional: bool = False) -> Rule:
    """Rule for True/False (``optional``: or None).

    Parameters
    ----------
    optional : bool, default=False
        Also accept None.

    Returns
    -------
    Rule
        None for a Python or numpy bool (or None when ``optional``), else the requirement;
        ``0`` and ``1`` are not flags.
    """
    need = "True or False" + (" or None" if optional else "")
    return lambda value: None if isinstance(value, bool | np.bool_) or (
        optional and value is None) else need


def _numbers(value, n: int, integer: bool) -> tuple | None:
    """``value`` as a tuple of ``n`` finite (integer) numbers, or None if it is not one."""
    try:
        items = tuple(value)
    except TypeError:
        return None
    ok = len(items) == n and all((_is_int if integer else _is_real)(v) for v in items)
    return items if ok else None


def _roi(value) -> str | None:
    need = "None or four integers (x0, y0, x1, y1) with x1 > x0 >= 0 and y1 > y0 >= 0 (pixels)"
    if value is None:
        return None
    box = _numbers(value, 4, integer=True)
    return None if box is not None and box[2] > box[0] >= 0 and box[3] > box[1] >= 0 else need


def _top_view_size(value) -> str | None:
    size = _numbers(value, 2, integer=True)
    return None if size is not None and min(size) >= 4 else \
        "two integers (width, height) >= 4 (pixels)"


def _boundary_points(value) -> str | None:
    if value is None:
        return None
    try:
        pts = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        pts = np.zeros(0)
    if pts.shape != (4, 2):
        return "must be None or four (x, y) points: top-left, top-right, bottom-right, bottom-left"
    if not np.isfinite(pts).all():
        return "must be finite pixels (NaN or infinite coordinates found)"
    try:
        check_points(pts, "boundary_points")  # repeated or collinear points
        TopViewWarp(pts, (4, 4))  # its order/convexity check (the size plays no part in it)
    except ValueError as err:
        return f"are degenerate ({str(err).removeprefix('boundary_points: ')})"
    return None


def _slope_window(value) -> str | None:
    window = _numbers(value, 2, integer=False)
    return None if window is not None and 0 <= window[0] < window[1] <= 180 else \
        "(lo, hi) degrees with 0 <= lo < hi <= 180"


#: Rules of the parameters every detector shares (:func:`check_params`).
FRONT_END_RULES: dict[str, Rule] = {
    "roi": _roi,
    "boundary_points": _boundary_points,
    "top_view_size": _top_view_size,
    "row_distance": number(0, lo_open=True, unit="working pixels"),
    "slope_window": _slope_window,
    "min_exg": number(-1, 2, unit="ExG units"),
}


def check_params(owner: object, rules: dict[str, Rule]) -> None:
    """Check ``owner``'s attributes against ``rules``; one ``ValueError`` naming the first bad one.

    The message reads ``"<Class>: <parameter> must be <requirement>, got <value>"``
    (boundary points also say which points are repeated or collinear).  A value an integer
    rule (:func:`number` with ``integer=True``) accepts is stored back as a Python int: the
    rules take ``3.0``, and slices, ``range`` and NumPy's seeds need ``3``.

    Parameters
    ----------
    owner : object
        The detector; each rule's name is one of its attributes.
    rules : dict of str to Rule
        Parameter name -> rule (:func:`number`, :func:`choice`, :func:`flag`, ...), checked in
        the dict's order.

    Raises
    ------
    ValueError
        For the first attribute its rule rejects.
    """
    for name, rule in rules.items():
        value = getattr(owner, name)
        problem = rule(value)
        if problem is None:
            # (hypotheses=3.0, leaf_size=40.0, refine_row_step=2.0 or random_state=0.0 were
            # accepted here and then failed inside detect with a TypeError from range, a
            # slice, hdbscan or NumPy's SeedSequence)
            if getattr(rule, "integer", False) and value is not None and type(value) is not int:
                setattr(owner, name, int(value))
            continue
        if not problem.startswith(("must", "are")):
            problem = f"must be {problem}"
        shown = np.asarray(value).tolist() if isinstance(value, np.ndarray) else value
        raise ValueError(f"{type(owner).__name__}: {name} {problem}, got {shown!r}")


def segment_mask(image_rgb: np.ndarray, min_exg: float = MIN_EXG, *,
                 return_exg: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Binary vegetation mask of step 1.2-1.3: ExG, Otsu, 3x3 open + close; uint8 0/255.

    The one segmentation of every row detector:
    :func:`agbot_lite.vision.vegetation.segment_vegetation` with the ExG index (eq. 3.9),
    Otsu's threshold floored at ``min_exg`` (ExG units; bare soil has ExG about 0, green
    leaves 0.1-0.7, and Otsu always splits an image in two, even one without plants) and a
    full 3x3 square for the opening and closing.

    ``return_exg``: also return the ExG image the mask was thresholded from
    (:func:`agbot_lite.vision.vegetation.excess_green` of ``image_rgb``, float32 (H, W), a
    new array nothing else holds), so a caller that needs ExG of the same image does not
    compute it again (:func:`agbot_lite.rows.plant_score.plant_weights`' ``exg``).

    Parameters
    ----------
    image_rgb : numpy.ndarray
        (H, W, 3) uint8 RGB image.
    min_exg : float, default=MIN_EXG (0.05)
        Floor on Otsu's threshold, ExG units.
    return_exg : bool, default=False
        Also return the ExG image.

    Returns
    -------
    mask : numpy.ndarray
        (H, W) uint8, 255 on vegetation, 0 elsewhere.
    exg : numpy.ndarray
        Only with ``return_exg``: (H, W) float32 ExG.
    """
    seg = segment_vegetation(image_rgb, "rgb", index="exg", morphology="open-close",
                             kernel_size=3, min_exg=min_exg, kernel_shape="rect")
    mask = seg.mask.view(np.uint8) * np.uint8(255)
    return (mask, seg.index) if return_exg else mask


def mask_points(mask: np.ndarray, downscale: int = 1) -> np.ndarray:
    """Foreground points (x, y) of a 0/255 mask, float (n, 2), in the mask's pixels.

    With ``downscale`` f > 1 the mask is area-averaged to cells of f x f pixels and a cell
    counts when at least half of it is foreground; its point is the cell centre, in
    full-resolution pixels.

    Parameters
    ----------
    mask : numpy.ndarray
        (h, w) uint8 0/255 mask (with ``downscale`` 1 any 2-D array: nonzero is foreground).
    downscale : int, default=1
        Cell size f, pixels per side (1 = every pixel).

    Returns
    -------
    numpy.ndarray
        (n, 2) float (x, y) of the foreground pixels or cell centres, row-major order,
        full-resolution mask pixels.

    Raises
    ------
    ValueError
        If ``downscale`` is not an integer >= 1.
    """
    if isinstance(downscale, bool) or not isinstance(downscale, int | np.integer) or downscale < 1:
        raise ValueError(f"downscale must be an integer >= 1 (pixels per cell side), got "
                         f"{downscale!r}")
    if downscale == 1:
        return _nonzero_xy(mask).astype(float)
    h, w = mask.shape
    small = cv2.resize(
        mask, (max(1, w // downscale), max(1, h // downscale)), interpolation=cv2.INTER_AREA
    )
    xy = _nonzero_xy(small >= 128)
    centre = (downscale - 1) / 2.0
    return (xy * downscale + centre).astype(float)


def _nonzero_xy(mask: np.ndarray) -> np.ndarray:
    """(x, y) of the nonzero pixels of a 2-D mask in row-major order, int (n, 2): what
    ``numpy.nonzero`` gives, from ``cv2.findNonZero`` (several times faster on the
    detectors' uint8 and bool masks; the same points in the same order)."""
    if mask.dtype == bool:
        mask = mask.view(np.uint8)
    if mask.dtype != np.uint8 or mask.ndim != 2 or mask.size == 0:
        ys, xs = np.nonzero(mask)
        return np.column_stack([xs, ys])
    points = cv2.findNonZero(np.ascontiguousarray(mask))
    return np.zeros((0, 2), np.int32) if points is None else points.reshape(-1, 2)


def compose(coef: np.ndarray, a: float, b: float) -> np.ndarray:
    """Coefficients (highest first, same length) of ``p(a y + b)`` for ``p = coef``.

    Horner's scheme on coefficient arrays: ``r <- r * (a y + b) + c`` for each coefficient.

    Parameters
    ----------
    coef : array-like of float
        (d + 1,) polynomial coefficients, highest power first (numpy ``polyval`` order).
    a, b : float
        The affine substitution ``y -> a y + b``.

    Returns
    -------
    numpy.ndarray
        (d + 1,) float coefficients of the composed polynomial, highest first.
    """
    coef = np.asarray(coef, dtype=float)
    out = np.zeros(1)
    for c in coef:
        out = np.convolve(out, [a, b])
        out[-1] += c
    return out[-coef.size :]


def working_view(
    rgb: np.ndarray,
    roi: tuple[int, int, int, int] | None = None,
    boundary_points: np.ndarray | None = None,
    top_view_size: tuple[int, int] = (160, 120),
) -> tuple[np.ndarray, np.ndarray]:
    """Step 1.1: the working image (ROI crop or top view) and the 3x3 homography to it.

    With ``boundary_points`` (top-left, top-right, bottom-right, bottom-left, input pixels)
    the quadrilateral is warped onto a ``top_view_size`` (width, height) rectangle by
    :class:`agbot_lite.vision.homography.TopViewWarp` (which rejects repeated, collinear or
    misordered points); otherwise the ``roi`` (x0, y0, x1, y1) is cropped and the homography
    is a pure translation.  The quadrilateral may reach outside the image (the warp fills
    black there), so the points are not checked against the image size.

    Parameters
    ----------
    rgb : numpy.ndarray
        (H, W, 3) input image.
    roi : tuple of int or None, default=None
        (x0, y0, x1, y1) input pixels to crop; None = the whole image.  ``x1`` / ``y1`` are
        clipped to the image.  Ignored with ``boundary_points``.
    boundary_points : numpy.ndarray or None, default=None
        (4, 2) input-image (x, y) pixels of the ground quadrilateral, or None.
    top_view_size : tuple of int, default=(160, 120)
        (width, height) of the top view, working pixels.

    Returns
    -------
    work : numpy.ndarray
        The working image, (h, w, 3) of ``rgb``'s dtype (``h, w`` = the ROI's or
        ``top_view_size`` reversed).
    homography : numpy.ndarray
        (3, 3) float matrix from input-image pixels to working pixels (a new array).

    Raises
    ------
    ValueError
        If the ROI starts at a negative column or row, the clipped ROI leaves less than 4x4
        pixels, or (from ``TopViewWarp``) the boundary points are repeated, collinear or
        misordered.
    """
    h, w = rgb.shape[:2]
    if boundary_points is not None:
        points = tuple(map(tuple, np.asarray(boundary_points, dtype=float).tolist()))
        # (TopViewWarp checks the size: int() cut 160.7 to 160 silently)
        warp = _top_view(points, tuple(top_view_size))
        return warp.warp(rgb), warp.H.copy()
    x0, y0, x1, y1 = roi if roi is not None else (0, 0, w, h)
    if min(x0, y0) < 0:  # a negative start would slice from the far edge: an empty crop
        raise ValueError(f"roi {roi}: x0 and y0 must be >= 0 (pixels of a {w}x{h} image)")
    x1, y1 = min(x1, w), min(y1, h)
    if x1 - x0 < 4 or y1 - y0 < 4:
        raise ValueError(f"roi {roi} leaves less than 4x4 pixels of a {w}x{h} image")
    homography = np.array([[1.0, 0, -x0], [0, 1.0, -y0], [0, 0, 1.0]])
    return np.ascontiguousarray(rgb[y0:y1, x0:x1]), homography


@functools.lru_cache(maxsize=32)
def _top_view(points: tuple, size: tuple[int, int]) -> TopViewWarp:
    """One :class:`TopViewWarp` per quadrilateral and size: a detector sees the same ones on
    every frame, and building one (checks, eq. 3.6 solve) costs more than the warp itself."""
    return TopViewWarp(points, size)


@functools.lru_cache(maxsize=32)
def _inverse(homography: bytes) -> tuple[np.ndarray, bool]:
    """Inverse of a 3x3 float homography (given as its bytes) and whether it is projective
    (not a pure translation).  A detector maps every seed's rows through the same one or
    two homographies on every frame; the inverse and the two ``allclose`` tests cost more
    than mapping a straight row.  The returned array is shared: read it, do not write it."""
    h = np.frombuffer(homography, dtype=float).reshape(3, 3)
    inverse = np.linalg.inv(h)
    inverse.flags.writeable = False
    projective = not np.allclose(h[2], [0, 0, 1]) or not np.allclose(h[:2, :2], np.eye(2))
    return inverse, bool(projective)


def rows_to_image(rows: list[RowCurve], homography: np.ndarray) -> list[RowCurve]:
    """Map rows from working coordinates back into the input image (inverse of ``homography``).

    A translation keeps every polynomial exact.  A projective map keeps straight lines
    straight (mapped through two points); a curve is sampled at 16 points, mapped and refitted
    as a cubic ``x(y)``.

    Parameters
    ----------
    rows : list of RowCurve
        Rows ``x(y)`` in working pixels.
    homography : numpy.ndarray
        (3, 3) map from input-image pixels to working pixels (as :func:`working_view` returns).

    Returns
    -------
    list of RowCurve
        The rows in input-image pixels, same order and ``support``; ``y_min``/``y_max`` the
        mapped extent.
    """
    homography = np.asarray(homography, dtype=float)
    inverse, projective = _inverse(homography.tobytes())
    if not projective:  # x_img(y) = p(y - y0) + x0 with (x0, y0) the ROI corner
        x0, y0 = inverse[0, 2], inverse[1, 2]
        out = []
        for row in rows:
            coef = compose(row.coef, 1.0, -y0)
            coef[-1] += x0
            out.append(RowCurve(coef, row.y_min + y0, row.y_max + y0, row.support))
        return out
    if not rows:
        return []
    # every row's points through one perspectiveTransform (a per-point map: the same
    # points), then each row's least-squares fit (RowCurve.from_points' polyfit) directly
    segments = [row.segment(2 if row.degree <= 1 else 16) for row in rows]
    pts = np.concatenate(segments).reshape(-1, 1, 2).astype(np.float64)
    mapped = cv2.perspectiveTransform(pts, inverse).reshape(-1, 2)
    out, start = [], 0
    for row, segment in zip(rows, segments, strict=True):
        x, y = mapped[start : start + len(segment), 0], mapped[start : start + len(segment), 1]
        start += len(segment)
        if len(segment) == 2 and y[1] != y[0]:
            # the line through the two mapped points: numpy.polyfit's least squares of two
            # points, solved directly (its SVD costs ~17 us a row, this ~1 us; equal to ~1e-12 px)
            slope = (x[1] - x[0]) / (y[1] - y[0])
            coef = np.array([slope, x[0] - slope * y[0]])
        else:
            coef = np.polyfit(y, x, 1 if row.degree <= 1 else 3)
        out.append(RowCurve(coef, float(y.min()), float(y.max()), row.support))
    return out
