"""Bounding boxes: IoU, boxes through a homography, and a simple honest plant detector (§7.3).

A box is ``(x0, y0, x1, y1)`` in pixels (x right, y down), ``x1 > x0`` and ``y1 > y0``,
the format the thesis uses (``[startX, startY, endX, endY]``).

IoU (intersection over union) of boxes A and B (§7.3.1)::

    IoU = area(A ∩ B) / area(A ∪ B) = I / (area A + area B - I)

A box mapped through a homography is no longer a rectangle; :func:`warp_box` returns the
axis-aligned bounding box of its four mapped corners, which is what the IoU then uses.

:class:`PlantBoxDetector` stands in for the thesis's CNN sliding-window detector: it
segments vegetation with the Excess Green index and Otsu's threshold (the vision module's
``excess_green`` / ``otsu_threshold``), keeps pixels that are green rather than red on
CIELAB's a* axis (this removes the sunlit tan floor next to the mat, which ExG also
passes), joins leaves that belong to one plant, and boxes the plant with the most
vegetation pixels.  It is a detector for green plants in front of a non-green background,
nothing more; a CNN detector can replace it wherever a box is needed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from agbot_lite.vision.checks import Check, Interval, to_rgb, validate_params
from agbot_lite.vision.homography import check_homogeneous_w, check_homography
from agbot_lite.vision.vegetation import excess_green, otsu_threshold, to_uint8


def _is_polygon(value) -> bool:
    a = np.asarray(value, dtype=np.float64) if value is not None else np.zeros(0)
    return a.ndim == 2 and a.shape[1] == 2 and len(a) >= 3 and bool(np.isfinite(a).all())


class NoPlantFound(ValueError):
    """The detector found no vegetation blob in the image (or inside its region)."""


def _coordinates(values, name: str) -> np.ndarray:
    """``values`` as float64, refusing strings and bools (parsed or read as 0/1 silently)."""
    raw = np.asarray(values)
    if raw.dtype.kind not in "iuf" and raw.size:
        shown = f"{raw.tolist()!r} " if raw.size <= 8 else ""
        raise ValueError(f"{name} must be numbers (pixel coordinates), got {shown}(dtype "
                         f"{raw.dtype})")
    return raw.astype(np.float64)


def as_box(box, *, name: str = "box") -> np.ndarray:
    """Validate a box ``(x0, y0, x1, y1)``; return it as a float array of shape (4,).

    Raises ``ValueError`` for a wrong shape, non-finite values or zero/negative area.

    Parameters
    ----------
    box : array-like
        ``(x0, y0, x1, y1)`` px.
    name : str, default="box"
        What the box is, for the error message.

    Returns
    -------
    numpy.ndarray
        ``(4,)`` float64.
    """
    b = _coordinates(box, name)
    if b.shape != (4,):
        raise ValueError(f"{name} must be (x0, y0, x1, y1), got shape {b.shape}")
    if not np.all(np.isfinite(b)):
        raise ValueError(f"{name} has non-finite coordinates: {b.tolist()}")
    if b[2] <= b[0] or b[3] <= b[1]:
        raise ValueError(
            f"{name} {b.tolist()} has zero or negative area (need x1 > x0 and y1 > y0)"
        )
    return b


def box_center(box) -> tuple[float, float]:
    """Centre ``(x, y)`` of a box, px.  ``y`` is the fuzzy system's ``*Cam_y`` input.

    Parameters
    ----------
    box : array-like
        ``(x0, y0, x1, y1)`` px.

    Returns
    -------
    tuple of float
        ``(x, y)`` px.
    """
    b = as_box(box)
    return float((b[0] + b[2]) / 2), float((b[1] + b[3]) / 2)


def as_boxes(boxes, *, name: str = "boxes") -> np.ndarray:
    """Validate K boxes ``(x0, y0, x1, y1)``; return them as a float array of shape (K, 4).

    Raises ``ValueError`` for a wrong shape, non-finite values or zero/negative area.

    Parameters
    ----------
    boxes : array-like
        ``(K, 4)`` boxes ``(x0, y0, x1, y1)`` px.
    name : str, default="boxes"
        What the boxes are, for the error message.

    Returns
    -------
    numpy.ndarray
        ``(K, 4)`` float64.
    """
    b = _coordinates(boxes, name)
    if b.ndim != 2 or b.shape[1] != 4:
        raise ValueError(f"{name} must have shape (K, 4) as x0, y0, x1, y1, got {b.shape}")
    if not np.all(np.isfinite(b)):
        raise ValueError(f"{name} has non-finite coordinates")
    bad = (b[:, 2] <= b[:, 0]) | (b[:, 3] <= b[:, 1])
    if bad.any():
        raise ValueError(
            f"{name}: box {int(np.argmax(bad))} {b[bad][0].tolist()} has zero or negative "
            "area (need x1 > x0 and y1 > y0)"
        )
    return b


def box_area(boxes) -> float | np.ndarray:
    """Area in px² of one box (4,) -> float, or of K boxes (K, 4) -> (K,).

    Parameters
    ----------
    boxes : array-like
        One box ``(4,)`` or ``(K, 4)`` boxes ``(x0, y0, x1, y1)`` px.

    Returns
    -------
    float or numpy.ndarray
        px²; ``(K,)`` for K boxes.

    Raises
    ------
    ValueError
        A malformed box.
    """
    if np.ndim(boxes) == 1:
        b = as_box(boxes)
        return float((b[2] - b[0]) * (b[3] - b[1]))
    b = as_boxes(boxes)
    return (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])


def iou(a, b) -> float | np.ndarray:
    """Intersection over union, in [0, 1] (0 for disjoint, 1 for identical).

    Parameters
    ----------
    a : array_like of shape (4,)
        One box ``(x0, y0, x1, y1)``, px.
    b : array_like of shape (4,) or (K, 4)
        One box (returns a float) or K boxes (one-to-many: returns shape (K,)).

    Returns
    -------
    float or numpy.ndarray
        IoU in [0, 1]; ``(K,)`` when ``b`` holds K boxes.

    Raises
    ------
    ValueError
        A malformed box.
    """
    a = as_box(a, name="first box")
    many = np.ndim(b) == 2
    bs = as_boxes(b, name="second boxes") if many else as_box(b, name="second box")[None]
    w = np.clip(np.minimum(a[2], bs[:, 2]) - np.maximum(a[0], bs[:, 0]), 0.0, None)
    h = np.clip(np.minimum(a[3], bs[:, 3]) - np.maximum(a[1], bs[:, 1]), 0.0, None)
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (bs[:, 2] - bs[:, 0]) * (bs[:, 3] - bs[:, 1]) - inter
    out = inter / union
    return out if many else float(out[0])


def grow_box(box, margin: float) -> np.ndarray:
    """``box`` widened by ``margin`` times its width and height on every side; shape (4,).

    Parameters
    ----------
    box : array-like
        ``(x0, y0, x1, y1)`` px.
    margin : float
        Fraction of the width/height added on each side (>= 0).

    Returns
    -------
    numpy.ndarray
        ``(4,)`` float64 px (may extend outside the image).

    Raises
    ------
    ValueError
        A malformed box, or ``margin`` not a finite number >= 0 (a bool or a string).
    """
    b = as_box(box)
    if not Interval(float, 0)(margin):  # (True was a margin of 1, "1" a numpy ufunc error)
        raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
    w, h = b[2] - b[0], b[3] - b[1]
    return b + margin * np.array([-w, -h, w, h])


def warp_box(box, H: np.ndarray) -> np.ndarray:
    """The axis-aligned bounding box of ``box``'s four corners mapped through ``H`` (3x3).

    Raises ``ValueError`` when a corner maps to infinity (the box crosses the homography's
    horizon line, where the mapping is undefined).

    Parameters
    ----------
    box : array-like
        ``(x0, y0, x1, y1)`` px in the source image.
    H : numpy.ndarray
        ``(3, 3)`` homography, source -> target pixels (finite, non-singular).

    Returns
    -------
    numpy.ndarray
        ``(4,)`` float64 box in target pixels.

    Raises
    ------
    ValueError
        A malformed box, an ``H`` that is not a finite non-singular 3x3 matrix, or a box
        on or across the horizon line
        (:func:`~agbot_lite.vision.homography.check_homogeneous_w`).
    """
    b = as_box(box)
    H = check_homography(H)  # (a singular one maps onto a line, to black)
    corners = np.array([[b[0], b[1], 1], [b[2], b[1], 1], [b[2], b[3], 1], [b[0], b[3], 1]])
    mapped = corners @ H.T
    w = mapped[:, 2]
    check_homogeneous_w(w, corners[:, :2], "box corner(s)")
    if not (np.all(w > 0) or np.all(w < 0)):
        raise ValueError("the box crosses the homography's horizon line; its image is unbounded")
    xy = mapped[:, :2] / w[:, None]
    return np.array([xy[:, 0].min(), xy[:, 1].min(), xy[:, 0].max(), xy[:, 1].max()])


def clip_box(box, width: int, height: int) -> np.ndarray:
    """The part of ``box`` inside a ``width`` x ``height`` image (error if nothing is).

    Parameters
    ----------
    box : array-like
        ``(x0, y0, x1, y1)`` px.
    width, height : int
        Image size in px, whole numbers >= 1.

    Returns
    -------
    numpy.ndarray
        ``(4,)`` float64.

    Raises
    ------
    ValueError
        A malformed box or image size, or no part of the box inside the image.
    """
    b = as_box(box)
    for name, value in (("width", width), ("height", height)):
        # a NaN width left x1 unclipped (min(x1, nan) is x1), a string was a UFuncTypeError
        if not (Interval(float, 1)(value) and float(value).is_integer()):
            raise ValueError(f"clip_box: {name} must be a whole number of pixels >= 1, got "
                             f"{value!r}")
    clipped = np.array([max(b[0], 0), max(b[1], 0), min(b[2], width), min(b[3], height)], float)
    return as_box(clipped, name=f"box {b.tolist()} clipped to the {width}x{height} image")


def fixed_size_box(center, size: tuple[float, float], image_size: tuple[int, int]) -> np.ndarray:
    """A ``size = (width, height)`` box centred on ``center``, shifted to lie inside the image.

    The thesis keeps the box size constant for both cameras (§7.3.1, 500 x 350 px) and
    places it on the detected weed; near an image border the box slides inwards rather
    than being cut, so its centre can differ from ``center``.  ``image_size`` is
    ``(width, height)``.

    Parameters
    ----------
    center : tuple of float
        ``(x, y)`` px.
    size : tuple of float
        ``(width, height)`` px, positive, at most the image size.
    image_size : tuple of int
        ``(width, height)`` px.

    Returns
    -------
    numpy.ndarray
        ``(4,)`` float64 ``(x0, y0, x1, y1)`` px.

    Raises
    ------
    ValueError
        Non-finite values, non-positive ``size`` or a box larger than the image.
    """
    bw, bh = (float(v) for v in size)
    iw, ih = (float(v) for v in image_size)
    cx, cy = (float(v) for v in center)
    for name, values in (("size", (bw, bh)), ("image_size", (iw, ih)), ("center", (cx, cy))):
        if not all(np.isfinite(values)):
            raise ValueError(f"{name} must be finite, got {values}")
    if bw <= 0 or bh <= 0:
        raise ValueError(f"box size must be positive, got {size}")
    if bw > iw or bh > ih:
        raise ValueError(f"a {bw:g}x{bh:g} box does not fit in a {iw:g}x{ih:g} image")
    x0 = min(max(cx - bw / 2, 0.0), iw - bw)
    y0 = min(max(cy - bh / 2, 0.0), ih - bh)
    return np.array([x0, y0, x0 + bw, y0 + bh])


def shift_box(box, dx: float = 0.0, dy: float = 0.0) -> np.ndarray:
    """The box moved by ``(dx, dy)`` px (to simulate a detector that is partly off).

    Parameters
    ----------
    box : array-like
        ``(x0, y0, x1, y1)`` px.
    dx, dy : float, default=0.0
        Shift in px (x right, y down).

    Returns
    -------
    numpy.ndarray
        ``(4,)`` float64.

    Raises
    ------
    ValueError
        A malformed box, or ``dx`` / ``dy`` not finite numbers (a bool or a string).
    """
    b = as_box(box)
    if not (Interval(float)(dx) and Interval(float)(dy)):  # ("1" was a numpy ufunc error)
        raise ValueError(f"shift (dx, dy) must be finite numbers, got ({dx!r}, {dy!r})")
    return b + np.array([dx, dy, dx, dy], float)


@dataclass(frozen=True)
class PlantDetection:
    """A detected plant: ``box`` (4,) px in the full image, the vegetation ``mask`` (H, W)
    bool at full size, the ExG Otsu ``threshold`` (on the 0-255 scaled index) and the
    number of vegetation pixels in the chosen plant (at the working resolution).

    Parameters
    ----------
    box : numpy.ndarray
        ``(4,)`` float ``(x0, y0, x1, y1)`` px in the full image.
    mask : numpy.ndarray
        ``(H, W)`` bool vegetation mask at full size.
    plant_mask : numpy.ndarray
        ``(H, W)`` bool, the chosen plant's vegetation pixels at full size.
    threshold : float
        Otsu threshold on the 0-255 scaled ExG index.
    pixels : int
        Vegetation pixels of the chosen plant at the working resolution.
    """

    box: np.ndarray
    mask: np.ndarray
    plant_mask: np.ndarray
    threshold: float
    pixels: int


class PlantBoxDetector:
    """Box the largest green plant: ExG + Otsu, a* < ``max_a``, leaves grouped into plants.

    Parameters
    ----------
    work_width : int, default=320
        The image is shrunk to this width (px, >= 32) for segmentation (speed; boxes are
        scaled back to full size).
    max_a : float, default=4.0
        Keep only pixels whose CIELAB a* (OpenCV's 0-255 scale minus 128) is below this:
        0 is neutral, negative green, positive red.  Leaves under the rig's warm light sit
        near a* = -2, the tan floor near +7; the default 4 separates them.
    group_px : int, default=21
        Leaves closer than this (px, at the working resolution, >= 1) count as one plant;
        :meth:`detect` refuses more than ``2 * ceil(hypot(h, w)) + 1`` for a working image
        of ``w`` x ``h`` px (that already makes one group).
    min_pixels : int, default=20
        Plants with fewer vegetation pixels (at the working resolution, >= 1) are ignored.
    region : array-like or None, default=None
        Optional polygon ``(K >= 3, 2)`` of ``(x, y)`` in full-image pixels; only vegetation
        inside it is considered (e.g. the mat region of a fixed camera).  A polygon, not a
        rectangle: in this package an ``roi`` is always a rectangle ``(x0, y0, x1, y1)``.

    Raises
    ------
    ValueError
        A parameter outside its range (one message naming it).
    """

    _parameter_constraints = {
        "work_width": Interval(int, 32),
        "max_a": Interval(float),
        "group_px": Interval(int, 1),
        "min_pixels": Interval(int, 1),
        "region": Check(_is_polygon, "a polygon of shape (K >= 3, 2)", allow_none=True),
    }

    def __init__(
        self,
        work_width: int = 320,
        max_a: float = 4.0,
        group_px: int = 21,
        min_pixels: int = 20,
        region=None,
    ) -> None:
        validate_params("PlantBoxDetector", locals(), self._parameter_constraints)
        self.work_width = int(work_width)
        self.max_a = float(max_a)
        self.group_px = int(group_px)
        self.min_pixels = int(min_pixels)
        self.region = None if region is None else np.asarray(region, dtype=np.float64)

    def vegetation_mask(
        self, image: np.ndarray, order: str = "rgb"
    ) -> tuple[np.ndarray, float, float]:
        """Vegetation mask at the working size (h, w) uint8 0/255, Otsu threshold, scale."""
        rgb = to_rgb(image, order)
        height, width = rgb.shape[:2]
        scale = self.work_width / width
        small = cv2.resize(
            np.ascontiguousarray(rgb),
            (self.work_width, max(1, round(height * scale))),
            interpolation=cv2.INTER_AREA,
        )
        index = np.clip(excess_green(small, "rgb"), 0.0, None)
        threshold, mask = otsu_threshold(to_uint8(index))
        a_star = cv2.cvtColor(small, cv2.COLOR_RGB2LAB)[..., 1].astype(np.float32) - 128.0
        mask[a_star >= self.max_a] = 0
        if self.region is not None:
            inside = np.zeros(mask.shape, np.uint8)
            cv2.fillPoly(inside, [np.round(self.region * scale).astype(np.int32)], 1)
            mask[inside == 0] = 0
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        return mask, threshold, scale

    def detect(self, image: np.ndarray, order: str = "rgb") -> PlantDetection:
        """Box the plant with the most vegetation pixels; :class:`NoPlantFound` if none
        (a ``ValueError`` for a ``group_px`` larger than the working image allows)."""
        mask, threshold, scale = self.vegetation_mask(image, order)
        # a kernel of radius at least the diagonal joins everything already; group_px=3001
        # took 14 s on a 320x240 image to say so
        largest = 2 * math.ceil(math.hypot(*mask.shape)) + 1
        if self.group_px > largest:
            raise ValueError(
                f"PlantBoxDetector: group_px must be at most {largest} px (2 * the diagonal + 1 "
                f"of the {mask.shape[1]}x{mask.shape[0]} working image, which already makes "
                f"one group), got {self.group_px}")
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (self.group_px, self.group_px))
        groups = cv2.dilate(mask, kernel)
        n, labels = cv2.connectedComponents(groups)
        veg = mask > 0
        counts = np.bincount(labels[veg].ravel(), minlength=n)
        counts[0] = 0
        if n <= 1 or counts.max() < self.min_pixels:
            largest = int(counts.max()) if n > 1 else 0
            raise NoPlantFound(
                f"no plant found: the largest vegetation group has {largest} "
                f"pixels (< min_pixels={self.min_pixels}) at width {self.work_width}"
            )
        best = int(np.argmax(counts))
        plant = veg & (labels == best)
        ys, xs = np.nonzero(plant)
        height, width = image.shape[:2]
        box = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], float) / scale
        box = np.minimum(box, [width, height, width, height])
        full = cv2.resize(mask, (width, height), interpolation=cv2.INTER_NEAREST) > 0
        full_plant = (
            cv2.resize(plant.astype(np.uint8), (width, height), interpolation=cv2.INTER_NEAREST) > 0
        )
        return PlantDetection(box, full, full_plant, threshold, int(counts[best]))


def overlap_before_after(left_box, right_box, H: np.ndarray) -> tuple[float, float]:
    """IoU of the two cameras' boxes as drawn, and after mapping the left box through
    ``H`` (left -> right) into the right image (figs. 7.6-7.7).

    Parameters
    ----------
    left_box, right_box : array-like
        ``(x0, y0, x1, y1)`` px in the left and right images.
    H : numpy.ndarray
        ``(3, 3)`` homography, left -> right image pixels.

    Returns
    -------
    tuple of float
        ``(IoU before, IoU after mapping)``, each in [0, 1].
    """
    return iou(left_box, right_box), iou(warp_box(left_box, H), right_box)


def overlap_table(boxes: dict, H: np.ndarray) -> dict[str, tuple[float, float]]:
    """``{name: (IoU before, IoU after mapping)}`` for ``{name: (left_box, right_box)}``.

    Parameters
    ----------
    boxes : dict of str to tuple of array-like
        ``{name: (left_box, right_box)}``.
    H : numpy.ndarray
        ``(3, 3)`` homography, left -> right image pixels.

    Returns
    -------
    dict of str to tuple of float
        ``{name: (IoU before, IoU after mapping)}``.
    """
    return {name: overlap_before_after(left, right, H) for name, (left, right) in boxes.items()}
