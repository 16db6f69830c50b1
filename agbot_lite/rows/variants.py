"""Camera variants of a CRBD-format image and its ground truth: a stress test for detectors.

CRBD's images come from cameras that differ in pitch, height, roll, white balance and
exposure; a detector tuned on a few of them meets other cameras on unseen images.  A
:class:`Variant` imitates one such difference on an image we have, and moves the ground
truth with it, so a detector can be scored on "the same field seen by another camera":

* geometric variants are affine maps of the pixel grid ``(x', y') = M (x, y, 1)``:
  :func:`zoom` about the bottom centre (a longer / shorter focal length or a lower / higher
  camera: rows further apart or closer, the horizon moves), :func:`shift_down` (the camera
  pitched up: the horizon moves down, the bottom of the view is cut), :func:`shear` (the
  robot heading at an angle to the rows: the vanishing point moves sideways), :func:`mirror`
  and :func:`rotate` about the bottom centre (camera roll; its truth is approximate);
* photometric variants (:func:`photometric`) scale each RGB channel and add an offset
  (exposure, contrast, white balance); the truth does not move.

Every variant keeps the 320x240 frame (the CRBD settings assume it); a variant records the
frame size it is built for and refuses images and truths of another size.  Pixels that come from
outside the original image are filled with the image's soil colour (:func:`soil_colour`), not
black, so the border does not look like a strong edge, nor green on fields mostly covered
by plants.

**Ground truth.** CRBD's ``.crp`` form (:class:`~agbot_lite.datasets.crbd.CropRowTruth`) puts
crop row ``k`` at column ``W/2 + c(y) + k d(y)`` in every image row ``y`` from the first row
with visible crops down to the bottom.  :func:`transform_truth` maps the truth's rows
``k = -5..5`` point by point (each image row of each crop row), reads every mapped row off
at the new integer image rows (linear interpolation along the mapped curve) and fits
``c', d'`` per new image row by least squares over ``k = -2..2``.  Zoom, shift, shear and
mirror keep image rows horizontal, so equally spaced rows stay equally spaced and the fit is exact
(to rounding).  A roll tilts the image rows against the ground, and rows at different depths
along one new image row are no longer equally spaced; :func:`truth_fit_error` reports how
far the fitted rows are from the mapped ones (on crbd-dev with +-5 degrees: 2-15 % of the
spacing, so rolls are not in the stress test).  Below the bottom row the truth is extrapolated
linearly (a rolled frame's bottom row reaches a few pixels below the original's on one side).
Mirroring swaps rows ``k`` and ``-k``; the fit keeps ``d' > 0``.

:func:`transform_columns` maps a detection in ``.tmg`` form (three columns per image row) the
same way; scoring the original detection mapped into the variant against the variant's truth
is what a perfectly camera-independent detector would score there (the "transported" score),
the baseline a real run on the variant is compared with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.vision.checks import MAX_IMAGE_SIDE

#: Crop rows mapped by :func:`transform_truth` (CRDA compares rows -4..4 at most).
TRUTH_ROWS = tuple(range(-5, 6))
#: Rows whose mapped columns the per-row least-squares fit of ``c', d'`` uses.
FIT_ROWS = tuple(range(-2, 3))
#: Image rows of linear extrapolation below the truth's bottom row (rolled frames).
EXTRAPOLATE_ROWS = 40


@dataclass(frozen=True)
class Variant:
    """One camera variant: an affine map of the pixel grid and a photometric change.

    Parameters
    ----------
    name : str
        Label (used by ``crbd-eval --variant`` and the stress-test tables).
    matrix : numpy.ndarray, default=numpy.eye(2, 3)
        (2, 3) affine map from original to new pixel coordinates, ``(x', y') = M (x, y, 1)``,
        pixel centres at integer coordinates (OpenCV's convention).  Identity for photometric
        variants.  Stored as a read-only float copy.
    gains : tuple of float, default=(1.0, 1.0, 1.0)
        Factor per RGB channel (exposure, contrast, white balance).
    offset : float, default=0.0
        Added to every channel after the gains (0-255 scale); the result is clipped to 0-255.
    height, width : int or None, default=None
        Frame size in pixels the matrix is built for (:func:`zoom`'s centre, :func:`mirror`'s
        axis ...); images and truths of another size are refused.  None: any size (a shift,
        a photometric variant, or a matrix of one's own).

    Raises
    ------
    ValueError
        A matrix that is not a finite invertible (2, 3) map, gains that are not three
        finite numbers > 0, an offset that is not finite, or ``height`` / ``width`` neither
        None nor an integer >= 2.
    """

    name: str
    matrix: np.ndarray = field(default_factory=lambda: np.eye(2, 3))
    gains: tuple[float, float, float] = (1.0, 1.0, 1.0)
    offset: float = 0.0
    height: int | None = None
    width: int | None = None

    def __post_init__(self):
        matrix = np.array(self.matrix, dtype=float)  # a copy, read-only below
        if matrix.shape != (2, 3) or not np.all(np.isfinite(matrix)):
            raise ValueError(f"matrix must be a finite (2, 3) affine map, got {self.matrix!r}")
        if abs(np.linalg.det(matrix[:, :2])) < 1e-6:
            raise ValueError("matrix must be invertible (its 2x2 part has determinant ~0)")
        gains = tuple(float(g) for g in self.gains)
        if len(gains) != 3 or not all(math.isfinite(g) and g > 0 for g in gains):
            raise ValueError(f"gains must be three finite numbers > 0, got {self.gains!r}")
        if not math.isfinite(_number(self.offset, "offset")):
            raise ValueError(f"offset must be finite, got {self.offset!r}")
        _frame(**{k: v for k, v in (("height", self.height), ("width", self.width))
                  if v is not None})
        matrix.flags.writeable = False  # checked once: not to be made singular later
        object.__setattr__(self, "matrix", matrix)
        object.__setattr__(self, "gains", gains)

    @property
    def geometric(self) -> bool:
        """True when the variant moves pixels (and therefore the ground truth)."""
        return not np.allclose(self.matrix, np.eye(2, 3))

    def inverse(self) -> Variant:
        """The geometric inverse (photometric part dropped): maps the new frame back."""
        full = np.vstack([self.matrix, [0.0, 0.0, 1.0]])
        return Variant(f"inverse of {self.name}", np.linalg.inv(full)[:2],
                       height=self.height, width=self.width)

    def check_frame(self, height: int, width: int | None, what: str) -> None:
        """Refuse a frame of another size than the variant is built for.

        Parameters
        ----------
        height : int
            Height of the frame, pixels.
        width : int or None
            Width of the frame, pixels; None: not known (only the height is compared).
        what : str
            What the frame is (``"image"``, ``"truth"``), for the error message.

        Raises
        ------
        ValueError
            ``height`` or ``width`` differs from the variant's (where it records one).
        """
        if (self.height is not None and height != self.height) or (
                self.width is not None and width is not None and width != self.width):
            built = (f"{self.width}x{self.height}" if self.height and self.width
                     else f"height {self.height}" if self.height else f"width {self.width}")
            raise ValueError(
                f"variant {self.name!r} is built for {built} frames, the {what} is "
                f"{width if width is not None else '?'}x{height}; build it for that size "
                f"(e.g. variant_by_name(name, height={height}"
                f"{'' if width is None else f', width={width}'}))")


def _number(value, name: str) -> float:
    """``value`` as a float; one clear error naming ``name`` when it is not a real number."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a number, got {value!r}")
    return float(value)


def _positive(value: float, name: str) -> float:
    value = _number(value, name)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def _frame(**sizes: int) -> None:
    """Frame sizes (``height=``, ``width=``) of at least 2 and at most
    :data:`~agbot_lite.vision.checks.MAX_IMAGE_SIDE` pixels, as integers (10**6 was taken)."""
    for name, value in sizes.items():
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 2:
            raise ValueError(f"{name} must be an integer >= 2 (pixels), got {value!r}")
        if value > MAX_IMAGE_SIDE:
            raise ValueError(f"{name} must be at most MAX_IMAGE_SIDE = {MAX_IMAGE_SIDE} pixels, "
                             f"got {value!r}")


def _check_variant(variant) -> None:
    if not isinstance(variant, Variant):
        raise TypeError(f"variant must be a Variant (rows.variants), got "
                        f"{type(variant).__name__}")


def zoom(scale: float, *, height: int = 240, width: int = 320, name: str | None = None) -> Variant:
    """Scale the image by ``scale`` about its bottom-centre pixel (the bottom row stays).

    ``scale > 1`` crops (rows further apart, the top of the view and the sides cut: a longer
    focal length or a lower camera); ``scale < 1`` pads the top and sides (rows closer
    together, the horizon lower in the frame).

    Parameters
    ----------
    scale : float
        Zoom factor (> 0, finite).
    height, width : int, default=240, 320
        Frame size in pixels (at least 2 each).
    name : str or None, default=None
        Label of the variant; None: built from the parameters.

    Returns
    -------
    Variant
    """
    s = _positive(scale, "scale")
    _frame(height=height, width=width)
    cx, by = (width - 1) / 2, height - 1.0
    matrix = np.array([[s, 0.0, cx * (1 - s)], [0.0, s, by * (1 - s)]])
    return Variant(name or f"zoom-{s:g}", matrix, height=height, width=width)


def shift_down(pixels: float, *, name: str | None = None) -> Variant:
    """Move the image ``pixels`` down (the camera pitched up): the horizon and the far rows
    come down, the top is padded and the bottom ``pixels`` rows leave the frame.  A small
    pitch is close to a vertical shift of the image.

    Parameters
    ----------
    pixels : float
        Shift in pixels, >= 0 (so that the ground truth still reaches the bottom row).
    name : str or None, default=None
        Label of the variant; None: built from the parameters.

    Returns
    -------
    Variant
    """
    t = _number(pixels, "pixels")
    if not (math.isfinite(t) and t >= 0):
        raise ValueError(f"pixels must be a finite number >= 0, got {pixels!r}")
    return Variant(name or f"shift-down-{t:g}", np.array([[1.0, 0.0, 0.0], [0.0, 1.0, t]]))


def rotate(degrees: float, *, height: int = 240, width: int = 320,
           name: str | None = None) -> Variant:
    """Rotate the image by ``degrees`` (counter-clockwise on screen) about its bottom centre:
    camera roll.  Its truth is only approximate (:func:`truth_fit_error`).

    Parameters
    ----------
    degrees : float
        Roll in degrees, at most 20 either way (larger rolls put most of the rows' bottom
        outside the truth).
    height, width : int, default=240, 320
        Frame size in pixels (at least 2 each).
    name : str or None, default=None
        Label of the variant; None: built from the parameters.

    Returns
    -------
    Variant
    """
    a = _number(degrees, "degrees")
    _frame(height=height, width=width)
    if not (math.isfinite(a) and abs(a) <= 20):
        raise ValueError(f"degrees must be a finite number in [-20, 20], got {degrees!r}")
    centre = ((width - 1) / 2, height - 1.0)
    return Variant(name or f"rotate{a:+g}", cv2.getRotationMatrix2D(centre, a, 1.0),
                   height=height, width=width)


def shear(slope: float, *, height: int = 240, name: str | None = None) -> Variant:
    """Shift every image row sideways by ``slope * (bottom row - y)`` pixels (the bottom row
    stays): the vanishing point moves sideways, as when the robot heads at an angle to the
    rows.  Image rows stay horizontal, so equally spaced rows stay equally spaced (exact in
    the ``.crp`` form, unlike a roll).

    Parameters
    ----------
    slope : float
        Sideways pixels per image row above the bottom, in [-1, 1].
    height : int, default=240
        Frame height in pixels (at least 2).
    name : str or None, default=None
        Label of the variant; None: built from the parameters.

    Returns
    -------
    Variant
    """
    a = _number(slope, "slope")
    _frame(height=height)
    if not (math.isfinite(a) and abs(a) <= 1):
        raise ValueError(f"slope must be a finite number in [-1, 1], got {slope!r}")
    by = height - 1.0
    return Variant(name or f"shear{a:+g}", np.array([[1.0, -a, a * by], [0.0, 1.0, 0.0]]),
                   height=height)


def mirror(*, width: int = 320, name: str = "mirror") -> Variant:
    """Mirror the image left-right (rows bending left now bend right).

    Parameters
    ----------
    width : int, default=320
        Frame width in pixels (at least 2); the mirror axis is its centre column.
    name : str, default="mirror"
        Label of the variant.

    Returns
    -------
    Variant
    """
    _frame(width=width)
    return Variant(name, np.array([[-1.0, 0.0, width - 1.0], [0.0, 1.0, 0.0]]), width=width)


def photometric(gain: float = 1.0, offset: float = 0.0,
                channel_gains: tuple[float, float, float] = (1.0, 1.0, 1.0), *,
                name: str | None = None) -> Variant:
    """Exposure / contrast / white balance: ``clip(gain * channel_gains * rgb + offset)``.

    E.g. ``photometric(0.6)`` underexposed, ``photometric(0.6, 60)`` low contrast,
    ``photometric(channel_gains=(1.15, 1, 0.8))`` a warm white balance.

    Parameters
    ----------
    gain : float, default=1.0
        Factor on every channel (> 0).
    offset : float, default=0.0
        Added after the gains, on the 0-255 scale.
    channel_gains : tuple of 3 float, default=(1.0, 1.0, 1.0)
        Extra factor per R, G, B channel (> 0 each).
    name : str or None, default=None
        Label of the variant; None: built from the parameters.

    Returns
    -------
    Variant
    """
    g = _positive(gain, "gain")
    if not isinstance(channel_gains, tuple | list) or len(channel_gains) != 3:
        raise ValueError(f"channel_gains must be three numbers, got {channel_gains!r}")
    gains = tuple(g * _positive(c, "channel_gains") for c in channel_gains)
    offset = _number(offset, "offset")
    return Variant(name or f"photometric-{g:g}-{offset:g}", gains=gains, offset=offset)


def stress_variants(height: int = 240, width: int = 320) -> tuple[Variant, ...]:
    """The camera-variant stress test (docs/rows.md, "generalise"), for ``height x width``
    frames: zoom 1.2 / 0.8, a 40-pixel shift down, shears of +-0.15 (heading), the mirror,
    and three photometric changes (dark, low contrast, warm white balance).

    No roll: the ``.crp`` form has one ``(c, d)`` per image row, and along a rolled image row
    the rows are not equally spaced (+-5 degrees: the fitted truth is 2-15 % of a spacing off
    the mapped rows on crbd-dev, and CRDA's tolerance is 10 %), so :func:`rotate`'s truth is
    only approximate (:func:`truth_fit_error`).

    Parameters
    ----------
    height, width : int, default=240, 320
        Frame size in pixels.

    Returns
    -------
    tuple of Variant
        Nine variants, named as :data:`STRESS_VARIANT_NAMES`.
    """
    return (
        zoom(1.2, height=height, width=width, name="zoom-in-1.2"),
        zoom(0.8, height=height, width=width, name="zoom-out-0.8"),
        shift_down(40, name="horizon-down-40"),
        shear(0.15, height=height, name="heading+0.15"),
        shear(-0.15, height=height, name="heading-0.15"),
        mirror(width=width),
        photometric(0.6, name="dark-0.6"),
        photometric(0.6, 60, name="low-contrast"),
        photometric(channel_gains=(1.15, 1.0, 0.8), name="warm"),
    )


#: Names of :func:`stress_variants` (320x240), in order.
STRESS_VARIANT_NAMES = tuple(v.name for v in stress_variants())


def variant_by_name(name: str, height: int = 240, width: int = 320) -> Variant:
    """The stress-test variant called ``name`` (one of :data:`STRESS_VARIANT_NAMES`).

    Parameters
    ----------
    name : str
        The variant's name, e.g. ``"zoom-out-0.8"``.
    height, width : int, default=240, 320
        Frame size in pixels the variant is built for.

    Returns
    -------
    Variant

    Raises
    ------
    ValueError
        If ``name`` is not a stress-test variant.
    """
    for v in stress_variants(height, width):
        if v.name == name:
            return v
    raise ValueError(f"unknown variant {name!r}; choose from {', '.join(STRESS_VARIANT_NAMES)}")


def _check_image(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if (image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8
            or min(image.shape[:2]) < 2):
        raise ValueError(f"image must be an (H, W, 3) uint8 RGB array, got "
                         f"{image.dtype} {image.shape}")
    return image


def soil_colour(image: np.ndarray) -> tuple[float, float, float]:
    """Per-channel median RGB of the least green quarter of ``image`` (H, W, 3) uint8 (excess
    green ``2G - R - B`` up to its 25th percentile): the fill of pixels from outside the
    frame.  The median of the whole image would be green on fields mostly covered by plants.

    Parameters
    ----------
    image : numpy.ndarray
        (H, W, 3) uint8 RGB, at least 2x2.

    Returns
    -------
    tuple of float
        (R, G, B) on the 0-255 scale.

    Raises
    ------
    ValueError
        If ``image`` is not an (H, W, 3) uint8 array of at least 2x2 pixels.
    """
    pixels = _check_image(image).reshape(-1, 3).astype(float)
    exg = 2 * pixels[:, 1] - pixels[:, 0] - pixels[:, 2]
    soil = pixels[exg <= np.percentile(exg, 25)]
    return tuple(float(v) for v in np.median(soil, axis=0))


def transform_image(image: np.ndarray, variant: Variant) -> np.ndarray:
    """``image`` (H, W, 3) uint8 RGB as seen by ``variant``'s camera, same size and dtype.

    Geometric part: :func:`cv2.warpAffine` (bilinear), outside pixels :func:`soil_colour`;
    then the photometric part, clipped to 0-255.

    Parameters
    ----------
    image : numpy.ndarray
        (H, W, 3) uint8 RGB.
    variant : Variant
        The camera variant (built for this frame size, e.g. :func:`variant_by_name`).

    Returns
    -------
    numpy.ndarray
        (H, W, 3) uint8 RGB, a new array (also for a variant that changes nothing).

    Raises
    ------
    ValueError
        ``image`` not an (H, W, 3) uint8 array, or of another size than ``variant`` is
        built for.
    """
    image = _check_image(image)
    _check_variant(variant)
    variant.check_frame(image.shape[0], image.shape[1], "image")
    out = image
    if variant.geometric:
        fill = soil_colour(image)
        h, w = image.shape[:2]
        out = cv2.warpAffine(image, variant.matrix, (w, h), flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=fill)
    if variant.gains != (1.0, 1.0, 1.0) or variant.offset != 0.0:
        scaled = out.astype(np.float32) * np.array(variant.gains, np.float32) + variant.offset
        out = np.clip(np.rint(scaled), 0, 255).astype(np.uint8)
    return image.copy() if out is image else out  # a new image, also when nothing changed


def _map_curves(ys: np.ndarray, xs: np.ndarray, matrix: np.ndarray, height: int) -> np.ndarray:
    """Curves given as columns ``xs`` (n, m) at image rows ``ys`` (n,), mapped by ``matrix``
    and read off at every new integer image row: (height, m), NaN where a curve does not
    reach.  NaN inputs break a curve into the stretches where it is defined."""
    new_x = matrix[0, 0] * xs + matrix[0, 1] * ys[:, None] + matrix[0, 2]
    new_y = matrix[1, 0] * xs + matrix[1, 1] * ys[:, None] + matrix[1, 2]
    rows = np.arange(height, dtype=float)
    inverse = np.linalg.inv(np.vstack([matrix, [0.0, 0.0, 1.0]]))
    out = np.full((height, xs.shape[1]), np.nan)
    for j in range(xs.shape[1]):
        ok = np.isfinite(new_x[:, j])
        if ok.sum() < 2:
            continue
        y, x = new_y[ok, j], new_x[ok, j]
        if y[-1] < y[0]:  # a flip of the vertical axis: read the curve the other way
            y, x = y[::-1], x[::-1]
        if np.any(np.diff(y) <= 0):
            raise ValueError("the variant folds a row over itself in y (rotation too large "
                             "for rows this slanted); use a smaller rotation")
        inside = (rows >= y[0]) & (rows <= y[-1])
        vals = np.interp(rows[inside], y, x)
        if not ok.all():  # stretches between NaNs stay apart: blank what lies across a gap
            src = inverse[1, 0] * vals + inverse[1, 1] * rows[inside] + inverse[1, 2]
            lo = np.clip(np.floor(src - ys[0]).astype(int), 0, len(ys) - 1)
            hi = np.clip(lo + 1, 0, len(ys) - 1)
            vals = np.where(ok[lo] & ok[hi], vals, np.nan)
        out[inside, j] = vals
    return out


def _truth_columns(truth: CropRowTruth, ks: np.ndarray,
                   extend: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``ks``' columns at the truth's image rows, extended ``extend`` rows below the
    bottom by a straight-line fit of ``c`` and ``d`` over the last 15 rows."""
    ys = truth.rows.astype(float)
    cols = truth.columns(ks)  # (n, m)
    if extend > 0:
        tail = slice(max(0, len(ys) - 15), len(ys))
        extra = np.arange(1, extend + 1) + ys[-1]
        if len(ys) >= 2:
            pc = np.polyfit(ys[tail], truth.offset[tail], 1)
            pd = np.polyfit(ys[tail], truth.spacing[tail], 1)
            c, d = np.polyval(pc, extra), np.polyval(pd, extra)
        else:
            c = np.full(extend, truth.offset[-1])
            d = np.full(extend, truth.spacing[-1])
        cols = np.vstack([cols, truth.width / 2 + c[:, None] + ks[None, :] * d[:, None]])
        ys = np.concatenate([ys, extra])
    return ys, cols


def mapped_truth_rows(truth: CropRowTruth, variant: Variant,
                      ks: tuple[int, ...] = TRUTH_ROWS) -> np.ndarray:
    """Columns of truth rows ``ks`` in the variant's frame, every new image row, mapped
    point by point with no row model (the reference of :func:`truth_fit_error`).

    Parameters
    ----------
    truth : CropRowTruth
        The original image's ground truth.
    variant : Variant
        The camera variant (built for the image's size).
    ks : tuple of int, default=TRUTH_ROWS
        Row numbers to map (0 the central row).

    Returns
    -------
    numpy.ndarray
        (H, len(ks)) columns in pixels of the variant's frame, NaN where a row does not
        reach.

    Raises
    ------
    TypeError
        ``truth`` not a CropRowTruth or ``variant`` not a Variant.
    ValueError
        The truth's image size differs from the one ``variant`` is built for.
    """
    if not isinstance(truth, CropRowTruth):
        raise TypeError(f"truth must be a CropRowTruth, got {type(truth).__name__}")
    _check_variant(variant)
    variant.check_frame(truth.height, truth.width, "truth")
    k = np.asarray(ks, dtype=float)
    extend = EXTRAPOLATE_ROWS if variant.geometric else 0
    ys, cols = _truth_columns(truth, k, extend)
    if not variant.geometric:
        out = np.full((truth.height, len(k)), np.nan)
        out[truth.first_row:] = cols
        return out
    return _map_curves(ys, cols, variant.matrix, truth.height)


def transform_truth(truth: CropRowTruth, variant: Variant, *, min_rows: int = 10) -> CropRowTruth:
    """``truth`` in the frame of ``variant`` (same image size), as a ``.crp``-form truth.

    Rows ``k = -5..5`` are mapped point by point (:func:`mapped_truth_rows`); in every new
    image row where rows -2..2 are all defined, ``c'`` and ``d'`` are their least-squares
    line over ``k`` (``d' > 0``: a mirror swaps ``k`` and ``-k``).  The new truth starts at
    the first image row from which that holds down to the bottom.

    Parameters
    ----------
    truth : CropRowTruth
        The ground truth of the original image (``.crp`` form).
    variant : Variant
        The camera variant.
    min_rows : int, default=10
        Fewest image rows of truth the variant must leave (>= 1), and fewest of them with
        the central row inside the frame.

    Returns
    -------
    CropRowTruth
        The moved truth, same image size.

    Raises
    ------
    ValueError
        When fewer than ``min_rows`` image rows keep a truth (e.g. a shift that moves it
        out of the frame), or fewer than ``min_rows`` of them have the central row inside
        the frame (e.g. ``zoom(1e6)``, which sends every row far out of it), or the truth's
        image size differs from the one ``variant`` is built for.
    """
    if isinstance(min_rows, bool) or not isinstance(min_rows, int | np.integer) or min_rows < 1:
        raise ValueError(f"min_rows must be an integer >= 1, got {min_rows!r}")
    mapped = mapped_truth_rows(truth, variant, TRUTH_ROWS)
    fit = np.isin(TRUTH_ROWS, FIT_ROWS)
    k = np.asarray(TRUTH_ROWS, float)[fit]
    cols = mapped[:, fit]
    ok = np.all(np.isfinite(cols), axis=1)
    bad = np.flatnonzero(~ok)
    first = int(bad[-1]) + 1 if bad.size else 0
    n = truth.height - first
    if n < max(1, int(min_rows)):
        raise ValueError(f"variant {variant.name!r} leaves {n} image rows of ground truth "
                         f"(fewer than min_rows={min_rows})")
    cols = cols[first:]
    kc = k - k.mean()
    slope = (cols - cols.mean(axis=1, keepdims=True)) @ kc / (kc @ kc)  # d' per image row
    centre = cols.mean(axis=1) - slope * k.mean()
    # defined is not enough: zoom(1e6) maps every row far outside the frame (offsets of
    # 500000 px), a truth with no row to score
    n_inside = int(np.count_nonzero((centre >= 0) & (centre < truth.width)))
    if n_inside < min_rows:
        raise ValueError(f"variant {variant.name!r} leaves {n_inside} image rows of ground "
                         f"truth with the central crop row inside the {truth.width}-pixel-wide "
                         f"frame (fewer than min_rows={min_rows})")
    if np.median(slope) < 0:  # mirrored: relabel k -> -k
        slope = -slope
    return CropRowTruth(centre - truth.width / 2, slope, first, truth.height, truth.width)


def truth_fit_error(truth: CropRowTruth, variant: Variant,
                    ks: tuple[int, ...] = (-1, 0, 1)) -> float:
    """Largest distance, in spacings of the new truth, between :func:`transform_truth`'s
    equally spaced rows ``ks`` and the point-wise mapped truth rows (0 for zoom, shift,
    mirror and photometric variants, up to rounding; non-zero for rolls).

    Parameters
    ----------
    truth : CropRowTruth
        The original image's ground truth.
    variant : Variant
        The camera variant (built for the image's size).
    ks : tuple of int, default=(-1, 0, 1)
        Row numbers compared, each in -4..4 (the mirror maps row k to -k, and rows -5..5
        are mapped).

    Returns
    -------
    float
        The largest distance in row spacings of the moved truth.
    """
    if not ks or not all(isinstance(k, int | np.integer) and abs(k) <= 4 for k in ks):
        raise ValueError(f"ks must be a non-empty tuple of row numbers in -4..4, got {ks!r}")
    new = transform_truth(truth, variant)
    mapped = mapped_truth_rows(truth, variant, TRUTH_ROWS)[new.first_row:]
    k = np.asarray(ks, float)
    fitted = new.columns(k)
    index = [TRUTH_ROWS.index(int(x)) for x in ks]
    sign = 1.0 if np.median(np.diff(mapped[:, [4, 6]], axis=1)) > 0 else -1.0
    if sign < 0:  # mirrored: fitted row k is mapped row -k
        index = [TRUTH_ROWS.index(-int(x)) for x in ks]
    err = np.abs(fitted - mapped[:, index]) / new.spacing[:, None]
    return float(np.nanmax(err))


def transform_columns(columns: np.ndarray, variant: Variant) -> np.ndarray:
    """A detection in ``.tmg`` form, (H, 3) absolute columns per image row (NaN = none),
    mapped into ``variant``'s frame: (H, 3), NaN where a mapped row does not reach.

    Scoring it against :func:`transform_truth` gives what a detector that sees the same
    rows in every camera would score on the variant.

    Parameters
    ----------
    columns : numpy.ndarray
        (H, 3) columns in pixels of rows -1, 0, 1 per image row, NaN where absent.
    variant : Variant
        The camera variant.

    Returns
    -------
    numpy.ndarray
        (H, 3) columns in the variant's frame, left to right.

    Raises
    ------
    ValueError
        ``columns`` not numbers of shape (H, 3), or ``H`` not the height ``variant`` is
        built for.
    """
    _check_variant(variant)
    if np.asarray(columns).dtype.kind not in "iuf":  # strings were parsed, bools read as 0/1
        raise ValueError(f"columns must be numbers (pixels, NaN where absent), got dtype "
                         f"{np.asarray(columns).dtype}")
    columns = np.asarray(columns, dtype=float)
    if columns.ndim != 2 or columns.shape[1] != 3:
        raise ValueError(f"columns must have shape (height, 3) (the .tmg form), got "
                         f"{columns.shape}")
    variant.check_frame(columns.shape[0], None, "detection")
    if not variant.geometric:
        return columns.copy()
    ys = np.arange(columns.shape[0], dtype=float)
    out = _map_curves(ys, columns, variant.matrix, columns.shape[0])
    # a mirror reverses left and right: keep the .tmg columns in left-to-right order
    return out[:, ::-1].copy() if variant.matrix[0, 0] < 0 else out


def apply_variant(image: np.ndarray, truth: CropRowTruth,
                  variant: Variant) -> tuple[np.ndarray, CropRowTruth]:
    """``(transform_image(image, variant), transform_truth(truth, variant))``; the truth
    must belong to the image (same size).

    Parameters
    ----------
    image : numpy.ndarray
        (H, W, 3) uint8 RGB.
    truth : CropRowTruth
        The image's ground truth (``.crp`` form, H x W).
    variant : Variant
        The camera variant (built for this frame size).

    Returns
    -------
    image : numpy.ndarray
        (H, W, 3) uint8 RGB as the variant's camera sees it.
    truth : CropRowTruth
        The truth in the variant's frame.

    Raises
    ------
    ValueError
        If ``image`` is not (H, W, 3) uint8, the truth's size differs from the image's,
        ``variant`` is built for another frame size, or (from :func:`transform_truth`) too
        little truth stays in the frame.
    """
    image = _check_image(image)
    if image.shape[:2] != (truth.height, truth.width):
        raise ValueError(f"truth is for a {truth.height}x{truth.width} image, the image is "
                         f"{image.shape[0]}x{image.shape[1]}")
    _check_variant(variant)
    variant.check_frame(image.shape[0], image.shape[1], "image")
    return transform_image(image, variant), transform_truth(truth, variant)
