"""Vegetation segmentation: colour indices, Otsu threshold, morphology (thesis §3.2, ch. 5).

Every function takes a uint8 colour image and says its channel order explicitly
(``order="rgb"`` or ``"bgr"``); nothing guesses.

Pipeline (eq. 3.7-3.9 and 5.1-5.6): chromatic coordinates r, g, b -> an index (ExG, ExGR,
CIVE or their weighted sum GREEN) -> linear mapping to 0-255 -> Otsu's threshold ->
morphological opening and closing.  :func:`segment_vegetation` runs all of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from agbot_lite.vision.checks import Interval, check_gray_image, to_rgb, validate_params


def normalized_rgb(image: np.ndarray, order: str = "rgb") -> np.ndarray:
    """Chromatic coordinates r, g, b of eq. 3.7-3.8, shape (H, W, 3), float32, each in [0, 1].

    Each channel is first scaled to [0, 1], then divided by the pixel's channel sum; a black
    pixel (sum 0) gets r = g = b = 0 instead of a division by zero.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` float32 ``(r, g, b)``.
    """
    rgb = to_rgb(image, order).astype(np.float32) / 255.0
    total = rgb.sum(axis=2, keepdims=True)
    return np.divide(rgb, total, out=np.zeros_like(rgb), where=total > 0)


def _exg(n: np.ndarray) -> np.ndarray:
    """ExG from chromatic coordinates ``n`` (H, W, 3)."""
    return 2.0 * n[..., 1] - n[..., 0] - n[..., 2]


def _exgr(n: np.ndarray) -> np.ndarray:
    """ExGR = ExG - ExR from chromatic coordinates ``n`` (H, W, 3)."""
    return _exg(n) - (1.4 * n[..., 0] - n[..., 1])


def _cive(n: np.ndarray) -> np.ndarray:
    """CIVE from chromatic coordinates ``n`` (H, W, 3)."""
    return 0.441 * n[..., 0] - 0.811 * n[..., 1] + 0.385 * n[..., 2] + 18.78745


def excess_green(image: np.ndarray, order: str = "rgb") -> np.ndarray:
    """ExG = 2g - r - b on normalised rgb, float32 (H, W), in [-1, 2].

    Computed as ``(2G - R - B) / (R + G + B)`` on the raw channels, which is the same number
    (the scaling to [0, 1] and the channel sum cancel), with OpenCV array operations: about
    ten times faster than going through :func:`normalized_rgb`, and ExG is on the hot path
    of every row detector.  A black pixel gives 0.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32.
    """
    rgb = to_rgb(image, order)
    if rgb.shape[0] * rgb.shape[1] == 1:
        # OpenCV's arithmetic reads a 1x1 array as a scalar and returns a (4, 1) "Scalar";
        # the single pixel is computed with NumPy instead (same formula)
        r, g, b = rgb[0, 0].astype(np.float32)
        return np.full((1, 1), (2.0 * g - r - b) / max(r + g + b, 1.0), np.float32)
    r, g, b = cv2.split(rgb)
    total = cv2.add(cv2.add(r, g, dtype=cv2.CV_32F), b, dtype=cv2.CV_32F)
    numerator = cv2.subtract(cv2.multiply(g, 2.0, dtype=cv2.CV_32F),
                             cv2.add(r, b, dtype=cv2.CV_32F))
    # total is an integer sum, so max(total, 1) changes only black pixels (numerator 0 there)
    return cv2.divide(numerator, cv2.max(total, 1.0))


def to_uint8(index: np.ndarray) -> np.ndarray:
    """Map a float index image linearly onto 0-255 (its own min to 0, max to 255).

    A constant image maps to all zeros.

    Parameters
    ----------
    index : numpy.ndarray
        Float index image, any shape, non-empty.

    Returns
    -------
    numpy.ndarray
        Same shape, uint8 (rounded).

    Raises
    ------
    ValueError
        An empty image, or one with NaN or infinite values.
    """
    index = np.asarray(index, dtype=np.float32)
    if index.size == 0:
        raise ValueError("index image is empty")
    lo, hi = float(index.min()), float(index.max())
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ValueError("index image has NaN or infinite values; cannot map it to 0-255")
    if hi - lo < 1e-12:
        return np.zeros(index.shape, np.uint8)
    return np.round((index - lo) * (255.0 / (hi - lo))).astype(np.uint8)


def otsu_threshold(gray: np.ndarray) -> tuple[float, np.ndarray]:
    """Otsu's threshold of a uint8 image (``cv2.threshold``); returns (threshold, 0/255 mask).

    Parameters
    ----------
    gray : numpy.ndarray
        ``(H, W)`` uint8.

    Returns
    -------
    threshold : float
        Otsu's threshold, 0-255.
    mask : numpy.ndarray
        ``(H, W)`` uint8, 255 where ``gray > threshold``, else 0.
    """
    check_gray_image(gray, name="index image")
    threshold, mask = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return float(threshold), mask


# --------------------------------------------------------------------------- ch. 5 indices

#: Weights of the combined GREEN index, eq. 5.6 (thesis_values.json: green_index_eq_5_6_weights).
GREEN_WEIGHTS = {"ExG": 0.28, "ExGR": 0.34, "CIVE": 0.38}

#: Index names accepted by :func:`vegetation_index` and :func:`segment_vegetation`.
INDEX_NAMES = ("exg", "exgr", "cive", "green")

#: Structuring-element shapes of :func:`clean_mask` (``cv2.getStructuringElement``).
KERNEL_SHAPES = {"ellipse": cv2.MORPH_ELLIPSE, "rect": cv2.MORPH_RECT, "cross": cv2.MORPH_CROSS}

#: Default ExG floor of :func:`segment_vegetation`: ExG of bare soil is about 0, of green
#: leaves 0.1-0.7, so a pixel at or below 0.05 is never a plant, whatever Otsu says (the
#: row detectors' default too; crbd-eval lowers it to 0.03 for pale seedlings).
MIN_EXG = 0.05

#: Morphology recipes of :func:`clean_mask`: sequences of cv2.morphologyEx operations.
MORPHOLOGY = {
    None: (),
    "none": (),
    "open": (cv2.MORPH_OPEN,),
    "close": (cv2.MORPH_CLOSE,),
    "open-close": (cv2.MORPH_OPEN, cv2.MORPH_CLOSE),
    "close-open": (cv2.MORPH_CLOSE, cv2.MORPH_OPEN),
}


def excess_green_minus_red(image: np.ndarray, order: str = "rgb") -> np.ndarray:
    """ExGR = ExG - ExR with ExR = 1.4 r - g (eq. 5.4), float32 (H, W).

    The thesis prints ``ExGR = ExG - 1.4r - g``; its source (Meyer & Neto, ref. [110])
    subtracts the excess red ``ExR = 1.4r - g`` as a whole, i.e. ``ExG - 1.4r + g``, which
    is what this function computes (the literal reading would subtract green twice over).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32.
    """
    return _exgr(normalized_rgb(image, order))


def cive(image: np.ndarray, order: str = "rgb") -> np.ndarray:
    """CIVE = 0.441 r - 0.811 g + 0.385 b + 18.78745 (eq. 5.5), float32 (H, W).

    Note the sign: CIVE is *low* on vegetation (green has the negative weight), so
    segmentation keeps the pixels below the threshold (see :func:`vegetation_index`).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32.
    """
    return _cive(normalized_rgb(image, order))


def green_index(image: np.ndarray, order: str = "rgb", weights: dict | None = None) -> np.ndarray:
    """GREEN = w_ExG ExG + w_ExGR ExGR + w_CIVE CIVE (eq. 5.6), float32 (H, W).

    ``weights`` default to :data:`GREEN_WEIGHTS` (0.28, 0.34, 0.38).  The sum is taken as
    printed, CIVE with a positive weight; since CIVE falls on vegetation it partly cancels
    the other two, but the net green coefficient stays positive (r: -0.93, g: +1.27,
    b: -0.47 per unit of chromatic coordinate), so GREEN is high on plants.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.
    weights : dict of str to float or None, default=None
        ``{"ExG": w, "ExGR": w, "CIVE": w}`` (exactly these keys, each a finite real
        number); None is :data:`GREEN_WEIGHTS`.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32.

    Raises
    ------
    ValueError
        ``weights`` with other keys, or a weight that is not a finite number.
    """
    w = dict(GREEN_WEIGHTS if weights is None else weights)
    if set(w) != set(GREEN_WEIGHTS):
        raise ValueError(f"weights must have the keys {sorted(GREEN_WEIGHTS)}, got {sorted(w)}")
    # a NaN weight made the whole index NaN (and the segmentation meaningless)
    validate_params("green_index", {f"weights[{k!r}]": v for k, v in w.items()},
                    {f"weights[{k!r}]": Interval(float) for k in GREEN_WEIGHTS})
    n = normalized_rgb(image, order)
    return (w["ExG"] * _exg(n) + w["ExGR"] * _exgr(n) + w["CIVE"] * _cive(n)).astype(np.float32)


def vegetation_index(image: np.ndarray, index: str = "green", order: str = "rgb") -> np.ndarray:
    """One of :data:`INDEX_NAMES` as a float32 (H, W) image, oriented so plants are HIGH.

    ``"exg"``, ``"exgr"``, ``"green"`` are returned as defined; ``"cive"`` is returned
    negated (``-CIVE``) so every index can be mapped to 0-255 and thresholded the same way.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    index : str, default="green"
        One of :data:`INDEX_NAMES` (case-insensitive).
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32.

    Raises
    ------
    ValueError
        An unknown index.
    """
    key = str(index).lower()
    if key == "exg":
        return excess_green(image, order)
    if key == "exgr":
        return excess_green_minus_red(image, order)
    if key == "cive":
        return -cive(image, order)
    if key == "green":
        return green_index(image, order)
    raise ValueError(f"unknown vegetation index {index!r}; choose one of {INDEX_NAMES}")


def clean_mask(mask: np.ndarray, morphology: str | None = "open-close",
               kernel_size: int = 3, kernel_shape: str = "ellipse") -> np.ndarray:
    """Morphological clean-up of a binary mask with ``cv2.morphologyEx`` (thesis step 1.3).

    ``morphology``: a key of :data:`MORPHOLOGY` (opening removes specks smaller than the
    kernel, closing fills holes and gaps smaller than it); ``kernel_size``: odd size in
    pixels of the structuring element; ``kernel_shape``: a key of :data:`KERNEL_SHAPES`
    ("ellipse", a 3x3 ellipse is a cross; "rect", the full square the row detectors use).
    Returns a bool (H, W) mask.

    Parameters
    ----------
    mask : numpy.ndarray
        ``(H, W)`` binary mask (any dtype; > 0 is foreground).
    morphology : str or None, default="open-close"
        A key of :data:`MORPHOLOGY`.
    kernel_size : int, default=3
        Odd side of the structuring element, pixels, at most
        ``2 * ceil(hypot(H, W)) + 1`` (the mask's diagonal).
    kernel_shape : str, default="ellipse"
        A key of :data:`KERNEL_SHAPES`.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool.

    Raises
    ------
    ValueError
        Unknown morphology or kernel shape, an even, non-positive or too large kernel size,
        a mask that is not a non-empty 2-D array.
    """
    if morphology not in MORPHOLOGY:
        raise ValueError(f"unknown morphology {morphology!r}; choose one of "
                         f"{[k for k in MORPHOLOGY if k is not None]} or None")
    mask = np.asarray(mask)
    if mask.ndim != 2 or mask.size == 0:
        raise ValueError(f"mask must be a non-empty (H, W) array, got shape {mask.shape}")
    # NaN (and 3.0) passed these tests and OpenCV then failed with a TypeError about "ksize"
    if (isinstance(kernel_size, bool) or not isinstance(kernel_size, (int, np.integer))
            or kernel_size < 1 or kernel_size % 2 == 0):
        raise ValueError(f"kernel_size must be a positive odd integer, got {kernel_size}")
    # from every pixel such a kernel (any shape) covers the whole mask: a larger one changes
    # nothing, and 10001 on a 50x50 mask ran for over a minute
    largest = 2 * math.ceil(math.hypot(*mask.shape)) + 1
    if kernel_size > largest:
        raise ValueError(f"kernel_size must be at most {largest} px (2 * the mask's diagonal "
                         f"+ 1, beyond which nothing changes), got {kernel_size}")
    if kernel_shape not in KERNEL_SHAPES:
        raise ValueError(f"unknown kernel_shape {kernel_shape!r}; choose one of "
                         f"{sorted(KERNEL_SHAPES)}")
    out = (mask > 0).astype(np.uint8)
    kernel = cv2.getStructuringElement(KERNEL_SHAPES[kernel_shape], (kernel_size, kernel_size))
    for op in MORPHOLOGY[morphology]:
        out = cv2.morphologyEx(out, op, kernel)
    return out.astype(bool)


@dataclass(frozen=True)
class VegetationSegmentation:
    """Result of :func:`segment_vegetation`.

    ``mask`` bool (H, W), True on vegetation (after morphology); ``raw_mask`` before
    morphology; ``index`` float32 (H, W) the index, plants high; ``index_u8`` uint8 its
    linear 0-255 mapping; ``threshold`` on the 0-255 scale (Otsu's or the one given);
    ``index_name``; ``morphology``; ``min_exg`` the ExG floor used (None: none).

    Parameters
    ----------
    mask : numpy.ndarray
        ``(H, W)`` bool, after morphology.
    raw_mask : numpy.ndarray
        ``(H, W)`` bool, before morphology.
    index : numpy.ndarray
        ``(H, W)`` float32 index, plants high.
    index_u8 : numpy.ndarray
        ``(H, W)`` uint8 linear 0-255 mapping of ``index``.
    threshold : float
        On the 0-255 scale.
    index_name : str
        Lower-case index name.
    morphology : str or None
        The morphology recipe.
    min_exg : float or None, default=None
        The ExG floor used (None: none).
    """

    mask: np.ndarray
    raw_mask: np.ndarray
    index: np.ndarray
    index_u8: np.ndarray
    threshold: float
    index_name: str
    morphology: str | None
    min_exg: float | None = None

    @property
    def fraction(self) -> float:
        """Fraction of pixels segmented as vegetation."""
        return float(self.mask.mean())


def segment_vegetation(
    image: np.ndarray,
    order: str = "rgb",
    index: str = "green",
    morphology: str | None = "open-close",
    kernel_size: int = 3,
    threshold: float | None = None,
    min_exg: float | None = MIN_EXG,
    kernel_shape: str = "ellipse",
) -> VegetationSegmentation:
    """Segment plants from soil: index, linear 0-255, Otsu (or fixed), ExG floor, morphology.

    Parameters
    ----------
    image : numpy.ndarray
        uint8 (H, W, 3) in channel ``order``.
    order : str, default="rgb"
        "rgb" or "bgr" (say which).
    index : str, default="green"
        One of :data:`INDEX_NAMES`.
    morphology : str or None, default="open-close"
        A key of :data:`MORPHOLOGY`, see :func:`clean_mask`.
    kernel_size : int, default=3
        Odd side of the structuring element, pixels.
    threshold : float or None, default=None
        None for Otsu's threshold (``cv2.threshold`` on ``index_u8``) or a number in
        [0, 255] on the linearly mapped index.  Pixels whose mapped index, before rounding
        to ``index_u8``, is strictly above the threshold are vegetation.
    min_exg : float or None, default=MIN_EXG (0.05)
        Floor in ExG units (eq. 3.9): a pixel whose ExG is not above it is never vegetation.
        Otsu always splits an image in two, also one without any plant, and then calls the
        greener half of bare soil "vegetation"; the floor keeps such an image (nearly)
        empty.  With ``index="exg"`` it is a floor on the threshold itself.  None: no floor.
    kernel_shape : str, default="ellipse"
        A key of :data:`KERNEL_SHAPES`, see :func:`clean_mask`.

    Returns
    -------
    VegetationSegmentation
        The masks, the index and the threshold.

    Raises
    ------
    ValueError
        Bad ``index``, ``threshold`` not a number in [0, 255], ``min_exg`` not a finite
        number, or bad morphology settings.
    TypeError
        ``image`` not a uint8 array.
    """
    values = vegetation_index(image, index, order)
    u8 = to_uint8(values)
    if threshold is None:
        t, _ = otsu_threshold(u8)
    else:
        if not Interval(float, 0, 255)(threshold):  # ("100" was parsed, True a threshold of 1)
            raise ValueError(f"threshold must be a number in [0, 255] or None, got "
                             f"{threshold!r}")
        t = float(threshold)
    # compare the unrounded index with the threshold mapped back to index units, so the
    # rounding of index_u8 does not move the boundary (a constant index has no plant)
    lo, hi = float(values.min()), float(values.max())
    raw = values > lo + t / 255.0 * (hi - lo) if hi - lo >= 1e-12 else np.zeros(u8.shape, bool)
    if min_exg is not None:
        if not Interval(float)(min_exg):  # (True was a floor of 1, "0.1" a ufunc TypeError)
            raise ValueError(f"min_exg must be a finite ExG value or None, got {min_exg!r}")
        exg = values if str(index).lower() == "exg" else excess_green(image, order)
        raw &= exg > min_exg
    mask = clean_mask(raw, morphology, kernel_size, kernel_shape)
    return VegetationSegmentation(mask, raw, values, u8, float(t), str(index).lower(),
                                  morphology, None if min_exg is None else float(min_exg))


def _as_mask(mask: np.ndarray, name: str) -> np.ndarray:
    """``mask`` as a bool (H, W) array (non-zero is foreground); refuse what is not a mask."""
    m = np.asarray(mask)
    if m.ndim != 2 or m.size == 0:
        raise ValueError(f"{name} mask must be a non-empty (H, W) array, got shape {m.shape}")
    if m.dtype.kind not in "biuf":
        raise TypeError(f"{name} mask must be bool or numbers, got dtype {m.dtype}")
    if m.dtype.kind == "f":
        # NaN cast to True, and a probability or index map (0.2, 0.7, ...) was all True
        if not np.all(np.isfinite(m)):
            raise ValueError(f"{name} mask has NaN or infinite values")
        if not np.all((m == 0) | (m == 1)):
            raise ValueError(f"{name} mask is a float array with values other than 0 and 1 "
                             "(a probability or index map?); threshold it into a mask first")
    return m != 0


def mask_iou(predicted: np.ndarray, truth: np.ndarray) -> float:
    """Intersection over union of two binary (H, W) masks; 1.0 when both are empty.

    Parameters
    ----------
    predicted, truth : numpy.ndarray
        ``(H, W)`` masks, same shape: bool, integers (non-zero is foreground, e.g. 0/255)
        or floats that are all 0 or 1.

    Returns
    -------
    float
        IoU in [0, 1].

    Raises
    ------
    ValueError
        The shapes differ, a mask is empty or not 2-D, or a float mask holds NaN,
        infinity or values other than 0 and 1 (a probability map, not a mask).
    TypeError
        A mask that is not bool or numbers.
    """
    a, b = _as_mask(predicted, "predicted"), _as_mask(truth, "truth")
    if a.shape != b.shape:
        raise ValueError(f"mask shapes differ: {a.shape} vs {b.shape}")
    union = np.logical_or(a, b).sum()
    return 1.0 if union == 0 else float(np.logical_and(a, b).sum() / union)
