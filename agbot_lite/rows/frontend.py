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
    rows from working coordinates back into the input image (inverse homography).
"""

from __future__ import annotations

import cv2
import numpy as np

from agbot_lite.rows.base import RowCurve
from agbot_lite.vision.vegetation import excess_green, to_uint8

_KERNEL = np.ones((3, 3), np.uint8)


def segment_mask(image_rgb: np.ndarray, min_exg: float = 0.05) -> np.ndarray:
    """Binary vegetation mask of step 1.2-1.3: ExG, Otsu, 3x3 open + close; uint8 0/255.

    ``min_exg`` is a floor on the threshold in ExG units (ExG of bare soil is about 0,
    of green leaves 0.1-0.7): Otsu always splits an image in two, even one with no plants.
    """
    exg = excess_green(image_rgb)
    gray = to_uint8(exg)
    lo, hi = float(exg.min()), float(exg.max())
    if hi - lo < 1e-9 or hi <= min_exg:
        return np.zeros(exg.shape, np.uint8)
    otsu, _ = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    threshold = max(lo + otsu / 255.0 * (hi - lo), min_exg)
    mask = np.where(exg > threshold, 255, 0).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _KERNEL)
    return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _KERNEL)


def mask_points(mask: np.ndarray, downscale: int = 1) -> np.ndarray:
    """Foreground points (x, y) of a 0/255 mask, float (n, 2), in the mask's pixels.

    With ``downscale`` f > 1 the mask is area-averaged to cells of f x f pixels and a cell
    counts when at least half of it is foreground; its point is the cell centre, in
    full-resolution pixels.
    """
    if downscale < 1:
        raise ValueError(f"downscale must be >= 1, got {downscale}")
    if downscale == 1:
        ys, xs = np.nonzero(mask)
        return np.column_stack([xs, ys]).astype(float)
    h, w = mask.shape
    small = cv2.resize(
        mask, (max(1, w // downscale), max(1, h // downscale)), interpolation=cv2.INTER_AREA
    )
    ys, xs = np.nonzero(small >= 128)
    centre = (downscale - 1) / 2.0
    return np.column_stack([xs * downscale + centre, ys * downscale + centre]).astype(float)


def compose(coef: np.ndarray, a: float, b: float) -> np.ndarray:
    """Coefficients (highest first, same length) of ``p(a y + b)`` for ``p = coef``.

    Horner's scheme on coefficient arrays: ``r <- r * (a y + b) + c`` for each coefficient.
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
    the quadrilateral is warped onto a ``top_view_size`` (width, height) rectangle
    (``cv2.getPerspectiveTransform``, ``cv2.warpPerspective``); otherwise the ``roi``
    (x0, y0, x1, y1) is cropped and the homography is a pure translation.
    """
    h, w = rgb.shape[:2]
    if boundary_points is not None:
        tw, th = top_view_size
        src = np.asarray(boundary_points, dtype=np.float32)
        dst = np.array([[0, 0], [tw - 1, 0], [tw - 1, th - 1], [0, th - 1]], np.float32)
        homography = cv2.getPerspectiveTransform(src, dst)
        work = cv2.warpPerspective(rgb, homography, (tw, th), flags=cv2.INTER_LINEAR)
        return work, homography
    x0, y0, x1, y1 = roi if roi is not None else (0, 0, w, h)
    x1, y1 = min(x1, w), min(y1, h)
    if x1 - x0 < 4 or y1 - y0 < 4:
        raise ValueError(f"roi {roi} leaves less than 4x4 pixels of a {w}x{h} image")
    homography = np.array([[1.0, 0, -x0], [0, 1.0, -y0], [0, 0, 1.0]])
    return np.ascontiguousarray(rgb[y0:y1, x0:x1]), homography


def rows_to_image(rows: list[RowCurve], homography: np.ndarray) -> list[RowCurve]:
    """Map rows from working coordinates back into the input image (inverse of ``homography``).

    A translation keeps every polynomial exact.  A projective map keeps straight lines
    straight (mapped through two points); a curve is sampled at 16 points, mapped and refitted
    as a cubic ``x(y)``.
    """
    homography = np.asarray(homography, dtype=float)
    inverse = np.linalg.inv(homography)
    out = []
    projective = not np.allclose(homography[2], [0, 0, 1]) or not np.allclose(
        homography[:2, :2], np.eye(2)
    )
    for row in rows:
        if not projective:  # x_img(y) = p(y - y0) + x0 with (x0, y0) the ROI corner
            x0, y0 = inverse[0, 2], inverse[1, 2]
            coef = compose(row.coef, 1.0, -y0)
            coef[-1] += x0
            out.append(RowCurve(coef, row.y_min + y0, row.y_max + y0, row.support))
            continue
        n = 2 if row.degree <= 1 else 16
        pts = row.segment(n).reshape(-1, 1, 2).astype(np.float64)
        mapped = cv2.perspectiveTransform(pts, inverse).reshape(-1, 2)
        fitted = RowCurve.from_points(mapped[:, 0], mapped[:, 1], 1 if row.degree <= 1 else 3)
        out.append(RowCurve(fitted.coef, fitted.y_min, fitted.y_max, row.support))
    return out
