"""A score for crop rows without ground truth: CRDA against the plants' own centres.

:func:`plant_crda` judges three adjacent rows by how well they sit on the plants: in every
image row, the ExG-weighted mean column of the plants near each row stands in for the
ground truth of CRDA (:func:`agbot_lite.rows.evaluate.crda_scores`).  CAROLIF used it to
choose between RANSAC seeds (``hypotheses``) until :func:`row_confidence` replaced it (chosen
by cross-validation, see ``Carolif``'s ``hypotheses``); the joint refinement
(:mod:`agbot_lite.rows.refine`) shares the soft weights (:func:`plant_weights`) and the
running sums (:func:`running_sums`) that make every window's sum two look-ups.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.rows.base import RowCurve, rows_to_columns
from agbot_lite.rows.evaluate import crda_scores
from agbot_lite.vision.vegetation import excess_green


def plant_weights(rgb: np.ndarray, offset: float = 0.02,
                  exg: np.ndarray | None = None) -> np.ndarray:
    """Soft plant weights ``max(0, ExG - offset)``, float32 (H, W).

    Parameters
    ----------
    rgb : numpy.ndarray
        (H, W, 3) uint8 RGB image.
    offset : float, default=0.02
        ExG subtracted before flooring at 0 (ExG units: bare soil about 0).
    exg : numpy.ndarray or None, default=None
        ``excess_green(rgb)`` (H, W) float32 if already computed (e.g. by
        :func:`agbot_lite.rows.frontend.segment_mask` with ``return_exg=True``); it is
        turned into the weights in place, so pass an array nothing else uses.  None:
        computed here.

    Raises
    ------
    ValueError
        ``exg`` given but not a float32 array of ``rgb``'s (H, W).

    Returns
    -------
    numpy.ndarray
        (H, W) float32 weights >= 0 (``exg`` itself when given).
    """
    if exg is not None and (not isinstance(exg, np.ndarray) or exg.dtype != np.float32
                            or exg.shape != np.shape(rgb)[:2]):
        raise ValueError(f"exg must be the float32 (H, W) excess_green of rgb, shape "
                         f"{np.shape(rgb)[:2]}, got {getattr(exg, 'dtype', type(exg).__name__)} "
                         f"{np.shape(exg)}")
    # a new array: subtract and floor it in place (speed)
    weights = excess_green(rgb) if exg is None else exg
    weights -= offset
    return np.maximum(weights, 0.0, out=weights)


def running_sums(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Running sums along each image row of ``weights`` (H, W) and of weight * column: two
    (H, W + 1) float arrays starting with 0, so any window's sum is a difference of two.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights (:func:`plant_weights`).

    Returns
    -------
    s0, s1 : numpy.ndarray
        (H, W + 1) float64 each: ``s0[r, j]`` the sum of ``weights[r, :j]``, ``s1[r, j]``
        that of ``weights[r, c] * c`` for ``c < j``.
    """
    h, w = weights.shape
    s0, s1 = np.zeros((h, w + 1)), np.zeros((h, w + 1))
    np.cumsum(weights, axis=1, out=s0[:, 1:])
    np.cumsum(weights * np.arange(w, dtype=np.float32), axis=1, out=s1[:, 1:])
    return s0, s1


def plant_sums(rgb: np.ndarray, offset: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """:func:`running_sums` of :func:`plant_weights`, the input of :func:`plant_crda`.

    Parameters
    ----------
    rgb : numpy.ndarray
        (H, W, 3) uint8 RGB image.
    offset : float, default=0.02
        As :func:`plant_weights`.

    Returns
    -------
    s0, s1 : numpy.ndarray
        (H, W + 1) running sums of the weights and of weight * column.
    """
    return running_sums(plant_weights(rgb, offset))


def plant_crda(weight_sums: np.ndarray, moment_sums: np.ndarray, rows: list[RowCurve],
               window: float = 0.2) -> float:
    """CRDA of three adjacent rows against the plants' own centres: a score without truth.

    ``weight_sums``, ``moment_sums``: (H, W + 1) running sums along each image row of the
    plant weights ``max(0, ExG - 0.02)`` and of weight * column.  For the three rows nearest
    the image centre (:func:`agbot_lite.rows.base.rows_to_columns`), in every image row,
    the weighted mean column of the plants within ``+- window`` spacings of each row stands
    in for the ground truth, and the row scores CRDA's ``max(0, 1 - (e / (0.1 d))^2)``; a
    window without plants scores 0.  The mean over image rows and rows is in [0, 1]: rows
    centred on the plants score high, rows beside them or between them low.  Fewer than two
    rows score -inf.

    Parameters
    ----------
    weight_sums, moment_sums : numpy.ndarray
        (H, W + 1) running sums (:func:`plant_sums`).
    rows : list of RowCurve
        Detected rows, image pixels (any order).
    window : float, default=0.2
        Half-width of each row's plant window, row spacings (at least 1 pixel; the spacing
        is floored at 2 pixels).

    Returns
    -------
    float
        In [0, 1], or ``-inf`` with fewer than two rows.
    """
    if len(rows) < 2:
        return float("-inf")
    h, w = weight_sums.shape[0], weight_sums.shape[1] - 1
    x = rows_to_columns(rows, h, w)
    d = np.maximum(np.abs(x[:, 2] - x[:, 0]) / 2.0, 2.0)
    half = np.maximum(window * d, 1.0)[:, None] * np.ones((1, 3))
    centres = window_centroids(weight_sums, moment_sums, x, half, w)
    return float(crda_scores(x, centres, d).mean())


def window_bounds(x: np.ndarray, half: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel ranges ``[lo, hi)`` of the windows ``x +- half`` (columns, any shape; widened
    to whole pixels), clipped to an image ``width`` pixels wide: the entries of a running
    sum whose difference is the window's sum (:func:`window_centroids`).

    Parameters
    ----------
    x : numpy.ndarray or float
        Window centres, columns in pixels, any shape.
    half : numpy.ndarray or float
        Half-widths, pixels, broadcastable to ``x``.
    width : int
        Image width, pixels.

    Returns
    -------
    lo, hi : numpy.ndarray or int
        Integer bounds in [0, width], ``floor(x - half)`` and ``ceil(x + half) + 1``;
        ints for scalar input.  NaN centres are not checked: their bounds are
        meaningless (numpy's cast of NaN to int).
    """
    # numpy.clip's Python dispatch costs more than these two ufuncs on the small arrays
    # here (about 12 calls per refinement); the same integers (a -0.0 becomes 0 as with clip)
    lo = np.floor(x - half)
    if not isinstance(lo, np.ndarray):  # scalars: nothing to gain
        return (int(np.clip(lo, 0, width)), int(np.clip(np.ceil(x + half) + 1, 0, width)))
    hi = np.ceil(x + half)
    hi += 1
    for edge in (lo, hi):
        np.maximum(edge, 0, out=edge)
        np.minimum(edge, width, out=edge)
    return lo.astype(int), hi.astype(int)


def window_centroids(
    s0: np.ndarray, s1: np.ndarray, x: np.ndarray, half: np.ndarray, width: int,
    return_mass: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """ExG-weighted mean column inside ``x +- half`` for every image row and row; NaN if empty.

    ``s0``, ``s1``: (H, W + 1) running sums of the weights and of weight * column along each
    image row, so each window sum is a difference of two entries (all windows at once).
    With ``return_mass`` also the windows' plant weight (same shape).

    Parameters
    ----------
    s0, s1 : numpy.ndarray
        (n, W + 1) running sums (:func:`running_sums`) of the n image rows looked at (all
        ``H`` or a selection, e.g. ``s0[rows]``).
    x : numpy.ndarray
        (n, k) window centres, columns in pixels, one row per row of ``s0``.
    half : numpy.ndarray
        Half-widths, pixels, broadcastable to ``x``.
    width : int
        Image width ``W``, pixels.
    return_mass : bool, default=False
        Also return the windows' plant weight.

    Returns
    -------
    numpy.ndarray or tuple of numpy.ndarray
        (n, k) centroids in pixels (NaN where the weight is at most 1e-6); with
        ``return_mass`` ``(centroids, weight)``.
    """
    lo, hi = window_bounds(x, half, width)
    # each image row's own sums, looked up by flat index (the same entries as s0[r, hi]
    # with r the row numbers, and cheaper than that broadcast fancy index)
    start = np.arange(0, s0.shape[0] * s0.shape[1], s0.shape[1])[:, None]
    lo = lo + start
    hi = hi + start
    f0, f1 = s0.ravel(), s1.ravel()
    weight = f0.take(hi) - f0.take(lo)
    moment = f1.take(hi) - f1.take(lo)
    # divided only where there is plant weight: the same quotients without an errstate
    centroids = np.full(weight.shape, np.nan)
    np.divide(moment, weight, out=centroids, where=weight > 1e-6)
    return (centroids, weight) if return_mass else centroids


#: Default threshold on :func:`row_confidence`: below it CAROLIF reports no rows.
#: Measured (docs/rows.md): uniform green, noise and plant-free frames give 0, synthetic
#: easy frames about 0.9, crbd-dev images a median of 0.26; the three crbd-dev images
#: below 0.05 are ones whose rows were wrong anyway (CRDA under 0.2).
MIN_CONFIDENCE = 0.05


def row_confidence(weights: np.ndarray, rows: list[RowCurve], reach: float = 3.5,
                   row_step: int = 2) -> float:
    """How strongly the plants follow the detected row pattern: a confidence in [0, 1].

    The three rows nearest the image centre (:func:`rows_to_columns`) give, in every image
    row, the central row ``c`` and the spacing ``d`` (half the distance of the outer two).
    Each plant pixel within ``reach`` spacings of ``c`` gets the row phase
    ``theta = 2 pi (x - c) / d`` (0 on a detected row); the confidence is the mean
    resultant of those phases along the detected rows' own phase,
    ``max(0, Re sum w exp(i theta)) / sum w`` with the plant weights ``w``: the
    periodicity strength of :mod:`agbot_lite.rows.geometry`, counted only in so far as
    the plants sit *on* the rows.  Rows on their plants give up to about
    ``sinc(row width / d)`` (0.9 for thin synthetic rows), plants without a row pattern
    (uniform green, noise) about 0, rows half a spacing off (between the plants) 0.
    Fewer than two rows, no plant weight near them, or fewer than two of the three rows
    inside the image on most image rows of its lower half give 0: a pattern with one row in
    view does not repeat, and with all plants on that row its phases would say "on the
    rows" for any spacing (rows 300 px apart in a 320 px frame scored 0.6 and more).

    ``weights``: (H, W) plant weights (:func:`plant_weights`); every ``row_step``-th image
    row is used.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights (:func:`plant_weights`).
    rows : list of RowCurve
        Detected rows, image pixels (any order).
    reach : float, default=3.5
        Plant pixels farther than this many spacings from the central row are left out.
    row_step : int, default=2
        Use every ``row_step``-th image row (speed).

    Returns
    -------
    float
        Confidence in [0, 1].
    """
    if len(rows) < 2:
        return 0.0
    h, w = weights.shape
    cols = rows_to_columns(rows, h, w)[::row_step]
    wts = weights[::row_step]
    ok = np.isfinite(cols).all(axis=1)
    if not ok.any():
        return 0.0
    lower = cols[(h // row_step) // 2 :]  # the lower half of the image rows used
    lower = lower[np.isfinite(lower).all(axis=1)]
    in_view = ((lower >= 0) & (lower <= w - 1)).sum(axis=1)
    if len(lower) and np.count_nonzero(in_view >= 2) * 2 < len(lower):
        return 0.0  # a pattern with one row in view: no periodicity to speak of
    c = cols[ok, 1]
    d = np.maximum(np.abs(cols[ok, 2] - cols[ok, 0]) / 2.0, 1.0)
    x = np.arange(w, dtype=float)[None, :]
    offset = x - c[:, None]  # pixels from the central row (speed: once, then in place)
    near = np.abs(offset) <= reach * d[:, None]
    wn = np.where(near, wts if ok.all() else wts[ok], 0.0)
    total = float(wn.sum())
    if total <= 1e-9:
        return 0.0
    theta = np.divide(np.multiply(2 * np.pi, offset, out=offset), d[:, None], out=offset)
    # speed: numpy's float64 cosine is a scalar loop on this build, its float32 one is
    # vectorised (about 20x faster); float32 phases (|theta| <= 2 pi reach, error ~1e-6)
    # move the confidence by ~1e-6, far below any threshold it is compared with
    resultant = np.multiply(wn, np.cos(theta.astype(np.float32)), out=theta).sum()
    return float(max(0.0, float(resultant)) / total)
