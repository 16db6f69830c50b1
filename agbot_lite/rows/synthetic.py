"""A minimal crop-row field with exact CRBD-style ground truth, for tests and fallbacks.

The full perspective field renderer lives in :mod:`agbot_lite.synth.field`; this is a flat,
fast stand-in (green stripes on textured soil, optional weeds, gaps and curvature) whose
truth is a :class:`~agbot_lite.datasets.crbd.CropRowTruth`, so detectors and the CRDA
evaluator can be exercised without any data.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.vision.checks import Check, Interval, check_image_size, validate_params

#: Most weeds :func:`row_field` draws.
MAX_WEEDS = 10_000

SOIL_RGB = np.array([125, 95, 70], np.float32)
LEAF_RGB = np.array([60, 135, 45], np.float32)


def row_field(
    height: int = 240,
    width: int = 320,
    *,
    spacing: float = 60.0,
    offset: float = 7.0,
    tilt: float = 0.0,
    bend: float = 0.0,
    row_width: float = 10.0,
    weeds: int = 0,
    gaps: bool = False,
    seed: int = 0,
) -> tuple[np.ndarray, CropRowTruth]:
    """Render rows at ``width/2 + offset + tilt (y - bottom) + bend t^2 + k spacing``.

    ``t = (bottom - y) / bottom`` runs from 0 at the bottom image row to 1 at the top, so
    ``bend`` pixels is how far the rows curve sideways at the top.  ``weeds`` round weed
    patches are scattered at random; ``gaps`` removes every fourth 15-pixel stretch of
    every row (intermittent growth).  Returns ``(image, truth)``: image (height, width, 3)
    uint8 RGB, truth over every image row.

    Parameters
    ----------
    height : int, default=240
        Image height, pixels (at least 16).
    width : int, default=320
        Image width, pixels (at least 16).
    spacing : float, default=60.0
        Distance between adjacent rows, pixels (constant down the image: a flat top view).
    offset : float, default=7.0
        Column of the central row at the bottom image row, pixels right of ``width / 2``.
    tilt : float, default=0.0
        Sideways lean, pixels of column per image row (``x`` changes by ``tilt`` per row
        down, i.e. positive leans left towards the top).
    bend : float, default=0.0
        Sideways curve at the top image row, pixels (quadratic in ``t``).
    row_width : float, default=10.0
        Width of each plant stripe, pixels; must be below ``spacing``.
    weeds : int, default=0
        Number of round weed patches (radius 3-6 pixels) at random places.
    gaps : bool, default=False
        Remove every fourth 15-pixel stretch of every row.
    seed : int, default=0
        Seed of the soil texture, leaf shading and weed positions.

    Returns
    -------
    image : numpy.ndarray
        (height, width, 3) uint8 RGB.
    truth : CropRowTruth
        ``.crp``-form truth over all ``height`` image rows (``first_row = 0``).

    Raises
    ------
    ValueError
        ``height`` or ``width`` not an integer >= 16 (or more than
        :func:`~agbot_lite.vision.checks.check_image_size` allows), ``spacing`` or
        ``row_width`` not a finite number > 0, ``offset``, ``tilt`` or ``bend`` not
        finite, ``weeds`` not an integer in [0, :data:`MAX_WEEDS`], ``seed`` not an
        integer >= 0, ``gaps`` not a bool, or ``spacing <= row_width`` (the message names
        the argument).
    """
    validate_params("row_field", locals(), {
        "height": Interval(int, 16), "width": Interval(int, 16),
        "spacing": Interval(float, 0, closed="neither"), "offset": Interval(float),
        "tilt": Interval(float), "bend": Interval(float),
        "row_width": Interval(float, 0, closed="neither"), "weeds": Interval(int, 0),
        "gaps": Check(lambda v: isinstance(v, bool | np.bool_), "True or False"),
        "seed": Interval(int, 0)})
    # (10**6, 10**6) was taken, to need terabytes, and weeds=10**9 drew for hours
    check_image_size((width, height), "row_field: (width, height)", minimum=16)
    validate_params("row_field", {"weeds": weeds}, {"weeds": Interval(int, 0, MAX_WEEDS)})
    if spacing <= row_width:
        raise ValueError(f"spacing {spacing} must exceed the row width {row_width}")
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height, 0:width]
    bottom = height - 1.0
    shift = offset + tilt * (yy - bottom) + bend * ((bottom - yy) / bottom) ** 2
    image = SOIL_RGB + rng.normal(0, 8, (height, width, 1)).astype(np.float32)
    plant = np.zeros((height, width), bool)
    n = int(width / spacing) + 3
    for k in range(-n, n + 1):
        plant |= np.abs(xx - (width / 2 + shift + k * spacing)) < row_width / 2
    if gaps:
        plant &= (yy // 15) % 4 != 0
    for _ in range(weeds):
        cx, cy, r = rng.integers(0, width), rng.integers(0, height), rng.integers(3, 7)
        plant |= (xx - cx) ** 2 + (yy - cy) ** 2 < r**2
    leaf = LEAF_RGB * rng.uniform(0.85, 1.15, (height, width, 1)).astype(np.float32)
    image = np.clip(np.where(plant[..., None], leaf, image), 0, 255).astype(np.uint8)
    rows = np.arange(height, dtype=float)
    truth_offset = offset + tilt * (rows - bottom) + bend * ((bottom - rows) / bottom) ** 2
    truth = CropRowTruth(truth_offset, np.full(height, float(spacing)), 0, height, width)
    return image, truth


def perspective_weights(
    height: int = 240,
    width: int = 320,
    *,
    d_bottom: float = 110.0,
    horizon: float = -20.0,
    row_width: float = 0.3,
    band_rows: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plant weights of straight rows through one vanishing point, with an optional blurred
    far field: the frame of notebook 03d's eq. 3d.6 (the joint fit's spacing floor).

    Row ``k`` lies at ``x = width / 2 + k d(y)`` with ``d(y) = d_bottom (y - horizon) /
    (height - 1 - horizon)``, so every row passes through ``(width / 2, horizon)``; each is
    ``row_width`` spacings wide (weight 1 on it, 0 beside it).  The top ``band_rows`` image
    rows are replaced by one blurred band centred on the middle row (a Gaussian of standard
    deviation ``d(y)``), as the rows look near the horizon.

    Parameters
    ----------
    height : int, default=240
        Image height, pixels (at least 16).
    width : int, default=320
        Image width, pixels (at least 16).
    d_bottom : float, default=110.0
        Row spacing in the bottom image row, pixels (> 0).
    horizon : float, default=-20.0
        Image row of the vanishing point, pixels; above the image (< 0), so that every image
        row has rows apart.
    row_width : float, default=0.3
        Width of a row, in row spacings, in (0, 1).
    band_rows : int, default=0
        How many image rows from the top are one blurred band, 0 .. ``height - 1``.

    Returns
    -------
    weights : numpy.ndarray
        (height, width) float plant weights in [0, 1].
    centre : numpy.ndarray
        Coefficients of the central row ``c(y)`` (highest first): ``[0, width / 2]``.
    spacing : numpy.ndarray
        Coefficients of ``d(y)`` (highest first), pixels.

    Raises
    ------
    ValueError
        An argument out of the ranges above (the message names it).
    """
    validate_params("perspective_weights", locals(), {
        "height": Interval(int, 16), "width": Interval(int, 16),
        "d_bottom": Interval(float, 0, closed="neither"),
        "horizon": Interval(float, None, 0, closed="neither"),
        "row_width": Interval(float, 0, 1, closed="neither"),
        "band_rows": Check(lambda v: Interval(int, 0)(v) and v < height,
                           f"an integer in [0, {height}) (below height)")})
    check_image_size((width, height), "perspective_weights: (width, height)", minimum=16)
    yy, xx = np.mgrid[0:height, 0:width].astype(float)
    spacing = np.array([d_bottom, -d_bottom * horizon]) / (height - 1 - horizon)
    d = np.polyval(spacing, yy)
    phase = (xx - width / 2) / d
    weights = (np.abs(phase - np.round(phase)) < row_width / 2).astype(float)
    band = np.exp(-0.5 * ((xx - width / 2) / d) ** 2)
    weights = np.where(yy < band_rows, band, weights)
    return weights, np.array([0.0, width / 2]), spacing
