"""Joint refinement of three adjacent rows, ``x = c(y) + k d(y)`` (our step after CAROLIF).

:func:`refine_rows` fits the three rows nearest the image centre as one model, the centre
row ``c(y)`` and the spacing ``d(y)`` (straight lines through one vanishing point, or
quadratics); :func:`periodic_rows` re-estimates spacing and position of straight rows from
the periodicity of the plants about their vanishing point.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.rows._lstsq import lstsq
from agbot_lite.rows.base import RowCurve, rows_to_columns
from agbot_lite.rows.plant_score import plant_weights, running_sums, window_centroids


def _row_design(y: np.ndarray, k: np.ndarray, degree: int) -> np.ndarray:
    """Design matrix of ``x = c(y) + k d(y)`` with polynomials c, d of ``degree``: [V, k V]."""
    v = np.vander(y, degree + 1)
    return np.hstack([v, v * k[:, None]])


def _row_density(s0: np.ndarray, y: np.ndarray, coef: np.ndarray, half: np.ndarray) -> float:
    """Mean plant weight per pixel inside ``+- half`` of the straight rows -1, 0, 1.

    ``s0``: (n, W + 1) running sums of the weights of image rows ``y``; ``coef`` = (c1, c0,
    d1, d0) as in :func:`periodic_rows`; ``half``: (n,) window half-widths in pixels.
    Windows outside the image count as empty.
    """
    width = s0.shape[1] - 1
    c = coef[0] * y + coef[1]
    d = np.abs(coef[2] * y + coef[3])
    x = c[:, None] + np.array([-1.0, 0.0, 1.0])[None, :] * d[:, None]
    # two ufuncs in place rather than numpy.clip's dispatch (the same integers)
    lo = np.round(x - half[:, None])
    hi = np.round(x + half[:, None])
    hi += 1
    for edge in (lo, hi):
        np.maximum(edge, 0, out=edge)
        np.minimum(edge, width, out=edge)
    lo, hi = lo.astype(int), hi.astype(int)
    mass = np.take_along_axis(s0, hi, 1) - np.take_along_axis(s0, lo, 1)
    return float(mass.sum() / max(3.0 * float((2 * np.round(half) + 1).sum()), 1.0))


def periodic_rows(
    weights: np.ndarray, y_rows: np.ndarray, coef: np.ndarray, y0: float, *,
    lags: tuple[float, float] = (0.4, 2.5), peak: float = 0.8, bins_per_row: int = 10,
    column_step: int = 2,
) -> np.ndarray | None:
    """Spacing and offset of straight rows from the periodicity of the plants (our step).

    ``coef`` = (c1, c0, d1, d0) of the straight model ``x = c1 y + c0 + k (d1 y + d0)``.
    Its rows meet at the vanishing point ``y_v = -d0 / d1``, ``x_v = c(y_v)``; every row
    through that point has a constant ``t = (x - x_v) / (y - y_v)``, and equally spaced
    rows are equally spaced in ``t``, one ``d1`` apart.  The weighted histogram of ``t`` over
    image rows ``y0`` and below is therefore periodic; its autocorrelation's first peak
    between ``lags`` (in units of ``d1``) that reaches ``peak`` times the highest gives the
    period, and the phase of the histogram at that period the rows' positions.  This fills
    rows the clusters missed and corrects a spacing taken from two seeds that were not
    neighbours.  Returns the new ``coef`` with the centre row nearest the image centre at
    the bottom, or None when the model has no vanishing point above ``y0``.

    ``weights``: (n, W) plant weights of the image rows ``y_rows`` (pixels, increasing, the
    last one the bottom row); every ``column_step``-th column is used (speed).

    Parameters
    ----------
    weights : numpy.ndarray
        (n, W) plant weights of the image rows ``y_rows``.
    y_rows : numpy.ndarray
        (n,) image rows (pixels, increasing, the last one the bottom row).
    coef : numpy.ndarray
        (4,) start model (c1, c0, d1, d0), pixels.
    y0 : float
        Top image row (pixels) of the histogram.
    lags : tuple of float, default=(0.4, 2.5)
        Range of the autocorrelation's period search, in units of ``d1``.
    peak : float, default=0.8
        Fraction of the highest autocorrelation the first peak must reach.
    bins_per_row : int, default=10
        Histogram bins per start spacing ``d1``.
    column_step : int, default=2
        Every ``column_step``-th column is used.

    Returns
    -------
    numpy.ndarray or None
        (4,) the new (c1, c0, d1, d0), or None.
    """
    w = weights.shape[1]
    y_rows = np.asarray(y_rows, dtype=float)
    bottom = float(y_rows[-1])
    c1, c0, d1, d0 = (float(v) for v in coef)
    if d1 <= 1e-3:
        return None
    yv = -d0 / d1
    if yv > y0 - 5:
        return None
    xv = c1 * yv + c0
    below = y_rows >= y0
    cols = np.arange(0, w, column_step, dtype=float)
    weights = weights[below, ::column_step]  # one copy of the rows and columns used
    t = (cols[None, :] - xv) / (y_rows[below][:, None] - yv)
    width = d1 / bins_per_row
    index = ((t - t.min()) / width).astype(int).ravel()
    hist = np.bincount(index, weights.ravel())
    hist -= hist.mean()
    ac = np.correlate(hist, hist, "full")[len(hist) - 1:]
    lag = np.arange(len(ac))
    local = np.zeros(len(ac), bool)
    local[1:-1] = (ac[1:-1] > ac[:-2]) & (ac[1:-1] >= ac[2:])
    local &= (lag >= lags[0] * bins_per_row) & (lag <= lags[1] * bins_per_row)
    if not local.any() or ac[local].max() <= 0:
        return None
    period = float(lag[local][ac[local] >= peak * ac[local].max()].min()) * width
    angle = (2 * np.pi * t / period).astype(np.float32)  # speed: vectorised float32 sin/cos
    phase = np.arctan2((weights * np.sin(angle)).sum(), (weights * np.cos(angle)).sum())
    phase /= 2 * np.pi
    t_bottom = (w / 2.0 - xv) / (bottom - yv)
    tc = (phase + np.round(t_bottom / period - phase)) * period
    return np.array([tc, xv - yv * tc, period, -yv * period])


def refine_sums(
    weights: np.ndarray, row_step: int = 2, *, presampled: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The observed image rows' plant weights and their :func:`running_sums`, as
    :func:`refine_rows` uses them: every ``row_step``-th row of the (H, W) ``weights``,
    the bottom one included (``presampled``: ``weights`` already holds only those rows).

    They depend on the image only, so a detector with several seeds computes them once.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights of the image, or (with ``presampled``) of the observed rows only.
    row_step : int, default=2
        Every ``row_step``-th image row is observed, counted from the bottom.
    presampled : bool, default=False
        ``weights`` already holds only the observed rows.

    Returns
    -------
    tuple of numpy.ndarray
        ``(weights, s0, s1)``: the (n, W) observed rows' weights and their (n, W + 1)
        running sums of weight and of weight * column.
    """
    if not presampled:
        h = weights.shape[0]
        weights = weights[(h - 1) % row_step :: row_step]
    return (weights, *running_sums(weights))


def refine_rows(
    rgb: np.ndarray,
    rows: list[RowCurve],
    *,
    degree: int = 1,
    offset: float = 0.02,
    fractions: tuple[float, ...] = (0.4, 0.3, 0.2, 0.2),
    final_iterations: int = 2,
    threshold: float = 0.1,
    robust_iterations: int = 0,
    periodic: bool = True,
    row_step: int = 2,
    max_trials: int = 50,
    random_state: int = 0,
    check_periodic: float = 1.0,
    weights: np.ndarray | None = None,
    joint_degrees: tuple[int, int] | None = None,
    sums: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    joint_options: dict | None = None,
    relax: float | None = None,
    relax_fractions: tuple[float, ...] = (0.2, 0.15, 0.1),
) -> list[RowCurve] | None:
    """Three adjacent rows fitted jointly over the whole image (our refinement step).

    The model is the one the CRBD ground truth is written in: row ``k`` in {-1, 0, 1}
    (the three rows nearest the image centre) lies at ``x = c(y) + k d(y)``, with the centre
    row ``c`` and the local spacing ``d`` polynomials of ``degree`` in the image row ``y``.
    Straight, parallel, equally spaced rows on flat ground are straight image lines through
    one vanishing point, which is exactly ``degree=1``; ``degree=2`` lets the rows bend.
    One model for three rows shares their evidence: a row with few plants is held in place
    by its neighbours, and a missing neighbour is filled in from the spacing.

    Start: ``c`` and ``d`` fitted to the three rows of :func:`rows_to_columns` (the CAROLIF
    rows) over their support; with ``periodic``, the spacing and position of the rows are
    then re-estimated from the plants' periodicity about the rows' vanishing point
    (:func:`periodic_rows`), which fills rows the clusters missed.  With ``check_periodic``
    > 0 that estimate is kept only if its three rows hold at least ``check_periodic`` times
    the plant weight per pixel of the start rows, in windows of the same width for both
    (0.2 of the smaller of the two spacings): green between the rows (weeds, grass) can make
    the half period look periodic too, and the rows on it are emptier.

    Then ``len(fractions)`` passes whose image rows reach from the support's top up to the
    image top, and ``final_iterations`` passes over the whole image.  In each pass, the
    ExG-weighted mean column (weights ``max(0, ExG - offset)``, a soft mask that locates a
    row more precisely than the binary one) inside ``+- fraction * d`` of each predicted row
    is one observation per ``row_step``-th image row and row; the window is the outlier
    gate.  ``c`` and ``d`` are refitted by least squares on the observations divided by the
    predicted spacing, so that residuals are in row spacings, the unit of CRDA.  The last
    ``robust_iterations`` passes fit by RANSAC instead (sklearn's ``RANSACRegressor``,
    inlier ``threshold`` 0.1 spacing = CRDA's tolerance; ~2 ms of sklearn overhead each).
    The curvature (``degree=2``) is only fitted once the observations reach 60 % of the
    image height.

    Parameters
    ----------
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3) RGB.
    rows : list of RowCurve
        Detected rows in image coordinates (at least two).
    degree : int, default=1
        Degree of ``c(y)`` and ``d(y)`` in the passes (1 = straight, 2 = bending rows).
    offset : float, default=0.02
        ExG offset of the soft weights ``max(0, ExG - offset)``, ExG units (only when
        neither ``weights`` nor ``sums`` is given).
    fractions : tuple of float, default=(0.4, 0.3, 0.2, 0.2)
        Window half-width of each growing pass, row spacings.
    final_iterations : int, default=2
        Passes over the whole image after the growing ones (at ``fractions[-1]``).
    threshold : float, default=0.1
        RANSAC's inlier residual in the ``robust_iterations`` passes, row spacings.
    robust_iterations : int, default=0
        Last passes fitted by RANSAC instead of least squares.
    periodic : bool, default=True
        Re-estimate spacing and position from the plants' periodicity
        (:func:`periodic_rows`).
    row_step : int, default=2
        Every ``row_step``-th image row is observed (the bottom one always).
    max_trials : int, default=50
        RANSAC's ``max_trials`` in the robust passes.
    random_state : int, default=0
        RANSAC's seed in the robust passes.
    check_periodic : float, default=1.0
        Keep the periodic estimate only if its rows hold at least this many times the
        start rows' plant weight per pixel; 0 keeps it always.
    weights : numpy.ndarray or None, default=None
        :func:`plant_weights` of the whole image (H, W), if already computed (the
        detector shares them between its seeds); None = computed here.  Not used when
        ``sums`` is given.
    joint_degrees : tuple of int or None, default=None
        (degree of c, degree of d) of a last joint fit of rows -2..2
        (:func:`agbot_lite.rows.joint.fit_rows`, IRLS) started from the passes' result;
        kept only if it passes :func:`agbot_lite.rows.joint.check_rows`.  CAROLIF uses
        (1, 1) for straight rows and (3, 2) with ``curved=True``; None = no joint fit.
    sums : tuple of numpy.ndarray or None, default=None
        :func:`refine_sums` of ``weights`` for this ``row_step``, if already computed
        (the detector computes them once for all its seeds); None = computed here.
    joint_options : dict or None, default=None
        Extra keyword arguments of the joint fit
        (:func:`agbot_lite.rows.joint.fit_rows`, e.g. ``fractions``, ``whole_windows``);
        None = its defaults.
    relax : float or None, default=None
        With a straight joint fit (``joint_degrees=(1, 1)``), each of its rows -1, 0, 1
        refitted alone as a straight line pulled towards the joint line with this prior
        weight (:func:`agbot_lite.rows.joint.relax_rows`'s ``shrink``), kept only if they
        keep their order from the support's top to the bottom.  None = the joint lines.
    relax_fractions : tuple of float, default=(0.2, 0.15, 0.1)
        With ``relax``: :func:`~agbot_lite.rows.joint.relax_rows`' window half-width per
        pass, row spacings.

    Returns
    -------
    list of RowCurve or None
        Rows -1, 0, 1 over the whole image (``y_min = 0``, ``y_max = H - 1``); None with
        fewer than two input rows or too few observations.
    """
    from sklearn.linear_model import RANSACRegressor

    from agbot_lite.rows._estimators import LinearFit

    if len(rows) < 2:
        return None
    h, w = rgb.shape[:2]
    columns = rows_to_columns(rows, h, w)
    y_lo = int(np.clip(min(r.y_min for r in rows), 0, h - 1))
    y_hi = int(np.clip(max(r.y_max for r in rows), 0, h - 1))
    ys = np.arange(y_lo, y_hi + 1)
    ys = ys[np.isfinite(columns[ys]).all(axis=1)]
    if len(ys) < 3:
        return None
    ks = np.array([-1.0, 0.0, 1.0])
    coef = lstsq(_row_design(np.repeat(ys.astype(float), 3), np.tile(ks, len(ys)), 1),
                 columns[ys].ravel())
    y = np.arange(h - 1, -1, -row_step, dtype=float)[::-1]  # observed rows, bottom included
    if sums is None:
        start = int(y[0])
        sums = refine_sums(plant_weights(rgb[start::row_step], offset) if weights is None
                           else weights, row_step, presampled=weights is None)
    weights, s0, s1 = sums
    if periodic:
        found = periodic_rows(weights, y, coef, y_lo)
        if found is not None and check_periodic:
            # same windows for both: a fraction of the smaller of the two spacings
            yb, sb = y[y >= y_lo], s0[y >= y_lo]
            half = np.maximum(0.2 * np.minimum(np.abs(coef[2] * yb + coef[3]),
                                                np.abs(found[2] * yb + found[3])), 1.0)
            if _row_density(sb, yb, found, half) < check_periodic * _row_density(
                sb, yb, coef, half
            ):
                found = None
        if found is not None:
            coef = found
    tops = np.linspace(y_lo, 0, len(fractions) + 1)[1:]
    schedule = list(zip(tops, fractions, strict=True)) + [(0.0, fractions[-1])] * final_iterations
    current = 1
    for step, (top, fraction) in enumerate(schedule):
        v = np.vander(y, current + 1)
        c, d = v @ coef[: current + 1], v @ coef[current + 1 :]
        x = c[:, None] + ks[None, :] * d[:, None]
        # the half-width of each image row, broadcast over the three rows
        found = window_centroids(s0, s1, x, fraction * np.abs(d)[:, None], w)
        iy, ik = np.nonzero((y >= top)[:, None] & np.isfinite(found))
        if len(iy) < 10:
            break
        new = degree if (h - top) > 0.6 * h else 1
        scale = 1.0 / np.maximum(np.abs(d[iy]), 2.0)
        a = _row_design(y[iy], ks[ik], new) * scale[:, None]
        b = found[iy, ik] * scale
        coef = lstsq(a, b)
        if step >= len(schedule) - robust_iterations:
            ransac = RANSACRegressor(LinearFit(), min_samples=a.shape[1] + 2,
                                     residual_threshold=threshold, max_trials=max_trials,
                                     random_state=random_state)
            try:
                ransac.fit(a, b)
                inliers = ransac.inlier_mask_
                coef = lstsq(a[inliers], b[inliers])
            except ValueError:  # no consensus: keep the least-squares fit
                pass
        current = new
    n = current + 1
    support = int(np.isfinite(columns).sum())
    if joint_degrees is not None:
        from agbot_lite.rows.joint import check_rows, fit_rows

        joint = fit_rows(s0, s1, coef[:n], coef[n:], degrees=joint_degrees, rows_y=y,
                         image_shape=(h, w), **(joint_options or {}))
        if joint is not None and check_rows(joint, y_lo) is None:
            out = joint.rows()
            if relax is not None and joint_degrees == (1, 1):
                from agbot_lite.rows.joint import relax_rows

                out = relax_rows(s0, s1, joint, shrink=relax, fractions=relax_fractions,
                                 rows_y=y, y_top=y_lo)
            return [RowCurve(r.coef, r.y_min, r.y_max, support) for r in out]
    return [RowCurve(coef[:n] + k * coef[n:], 0.0, float(h - 1), support) for k in (-1, 0, 1)]
