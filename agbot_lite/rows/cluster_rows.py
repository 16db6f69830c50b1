"""From clusters to rows: Algorithm 1's fit step and our row following (thesis §3.2-3.3).

What :class:`agbot_lite.rows.carolif.Carolif` does with the clusters once HDBSCAN and the
row-distance check have found them:

- :func:`full_resolution_clusters` spreads the labels of the reduced points HDBSCAN saw to
  every plant pixel of the working mask, so the fit sees every pixel, as in the thesis;
- :func:`ransac_row` is the fit step of Algorithm 1: a robust (RANSAC) polynomial ``x(y)``
  per cluster (the baselines fit with it too, ``robust=False`` for least squares);
- :func:`extend_rows` (our curved-row extension, not in the thesis) follows each fitted row
  band by band through the whole image and refits it there, on the running sums of
  :func:`band_sums`; :func:`merge_duplicate_rows` drops followed rows that landed on one
  crop row.
"""

from __future__ import annotations

import math

import numpy as np

from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.frontend import compose, mask_points


def full_resolution_clusters(
    mask: np.ndarray, clusters: list[np.ndarray], noise: np.ndarray, spacing: float,
    cell: int | None = None,
) -> tuple[list[np.ndarray], np.ndarray]:
    """Spread cluster labels from reduced points to every foreground pixel of ``mask``.

    Each pixel takes the label of its nearest reduced point (``scipy.spatial.cKDTree``) if
    that point lies within ``1.5 * spacing + 1`` pixels (``spacing``: mean distance between
    the reduced points), else it is noise; a pixel nearest to a noise point is noise.

    ``cell``: when every reduced point is the centre of a ``cell`` x ``cell`` block of the
    mask (:func:`agbot_lite.rows.frontend.mask_points` with that ``downscale``), a pixel
    inside a block that holds a point takes that point's label without a search: every
    other block centre is at least one pixel farther in x or y, so it is the pixel's unique
    nearest point (the one the tree returns), well within the distance bound.  Only the
    other pixels are looked up in the tree (speed; the same labels).

    Parameters
    ----------
    mask : numpy.ndarray
        (h, w) uint8 0/255 working mask the reduced points were taken from.
    clusters : list of numpy.ndarray
        Reduced points of each cluster, (n_i, 2) float (x, y) working pixels; at least one.
    noise : numpy.ndarray
        (m, 2) reduced points labelled noise (may be empty).
    spacing : float
        Mean distance between the reduced points, working pixels.
    cell : int or None, default=None
        Block size of the reduced points (the ``downscale`` of ``mask_points``), or None:
        every pixel is looked up in the tree.

    Returns
    -------
    clusters : list of numpy.ndarray
        Every foreground pixel of each cluster, (N_i, 2) float (x, y), same order as given.
    noise : numpy.ndarray
        (N, 2) float foreground pixels that took no cluster's label.
    """
    from scipy.spatial import cKDTree

    pixels = mask_points(mask, 1)
    sample = np.vstack([*clusters, noise]) if len(noise) else np.vstack(clusters)
    labels = np.concatenate(
        [np.full(len(c), k) for k, c in enumerate(clusters)] + [np.full(len(noise), -1)]
    )
    bound = 1.5 * spacing + 1.0
    pixel_labels = np.full(len(pixels), -1)
    search = np.ones(len(pixels), bool)
    if cell is not None and cell > 1 and (cell - 1) / math.sqrt(2.0) < bound:
        h, w = mask.shape
        blocks = np.full((h // cell + 1, w // cell + 1), -2)  # -2: no point in the block
        centre = (cell - 1) / 2.0
        bx = np.rint((sample[:, 0] - centre) / cell).astype(int)
        by = np.rint((sample[:, 1] - centre) / cell).astype(int)
        blocks[by, bx] = labels
        own = blocks[pixels[:, 1].astype(int) // cell, pixels[:, 0].astype(int) // cell]
        search = own == -2
        pixel_labels[~search] = own[~search]
    dist, idx = cKDTree(sample).query(pixels[search], distance_upper_bound=bound)
    found = np.isfinite(dist)
    searched = np.full(int(search.sum()), -1)
    searched[found] = labels[idx[found]]
    pixel_labels[search] = searched
    return [pixels[pixel_labels == k] for k in range(len(clusters))], pixels[pixel_labels < 0]


def _band_sums(fg: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, ...]:
    """Running sums along x of the plant pixels of each band of image rows.

    ``fg``: bool (H, W) mask; band ``b`` holds rows ``starts[b]`` up to the next start (the
    bands are given top-down or bottom-up, each ``starts[b]`` its first row).  Returns three
    int64 (n_bands, W + 1) arrays starting with 0: pixel counts, sums of the column and sums
    of the row within the band, so a window's count and centre are two look-ups each (and
    the same integers ``np.nonzero`` on the window would sum).
    """
    h, w = fg.shape
    order = np.argsort(starts, kind="stable")
    first = starts[order]
    pixels = fg.view(np.uint8) if fg.dtype == bool else (fg > 0).view(np.uint8)
    step = h // max(len(first), 1)
    if step >= 1 and len(first) * step == h and np.array_equal(first, np.arange(0, h, step)):
        # bands of equal height covering the image (CRBD's 240 rows in bands of 8): sums
        # over the middle axis of a reshaped view, about three times faster than reduceat
        # with its casts, and the same integers
        blocks = pixels.reshape(len(first), step, w)
        counts = blocks.sum(axis=1, dtype=np.int64)
        y_sums = (blocks * np.arange(step, dtype=np.int32)[:, None]).sum(axis=1,
                                                                        dtype=np.int64)
    else:
        band_of_row = np.searchsorted(first, np.arange(h), side="right") - 1
        rel_y = np.arange(h) - first[np.clip(band_of_row, 0, None)]
        counts = np.add.reduceat(pixels, first, axis=0, dtype=np.int64)
        y_sums = np.add.reduceat(pixels * rel_y.astype(np.int32)[:, None], first, axis=0,
                                 dtype=np.int64)
    back = np.empty_like(order)
    back[order] = np.arange(len(order))
    out = []
    for per_column in (counts, counts * np.arange(w), y_sums):
        total = np.zeros((len(first), w + 1), np.int64)
        np.cumsum(per_column[back], axis=1, out=total[:, 1:])
        out.append(total)
    return tuple(out)


def band_sums(mask: np.ndarray, band: int = 8) -> tuple[np.ndarray, ...]:
    """The running sums :func:`extend_rows` follows rows on: bands of ``band`` image rows
    from the bottom of the (H, W) 0/255 ``mask`` up (see :func:`_band_sums`).

    Parameters
    ----------
    mask : numpy.ndarray
        (H, W) vegetation mask, nonzero on plants.
    band : int, default=8
        Band height, image rows.

    Returns
    -------
    tuple of numpy.ndarray
        Three int64 (n_bands, W + 1) running sums along x (pixel counts, column sums, in-band
        row sums), bands bottom-up, ``n_bands = ceil(H / band)``.

    Raises
    ------
    ValueError
        If ``mask`` is not 2-D or ``band`` is not an integer >= 1.
    """
    if np.ndim(mask) != 2:
        raise ValueError(f"band_sums: mask must be a 2-D (H, W) array, got shape "
                         f"{np.shape(mask)}")
    if isinstance(band, bool) or not isinstance(band, int | np.integer) or band < 1:
        raise ValueError(f"band_sums: band must be an integer >= 1 (image rows), got {band!r}")
    h = mask.shape[0]
    return _band_sums(mask > 0, np.maximum(np.arange(h, 0, -band) - band, 0))


def _tangent(y: list[float], x: list[float]) -> tuple[float, float]:
    """Least-squares line ``x = slope y + intercept`` through a few points (y not constant)."""
    n = len(y)
    ym, xm = sum(y) / n, sum(x) / n
    syy = sum((v - ym) ** 2 for v in y)
    slope = sum((v - ym) * (u - xm) for v, u in zip(y, x, strict=True)) / syy
    return slope, xm - slope * ym


def extend_rows(
    rows: list[RowCurve],
    mask: np.ndarray,
    *,
    degree: int = 2,
    band: int = 8,
    window_fraction: float = 0.3,
    min_pixels: int = 3,
    recent: int = 6,
    residual_threshold: float = 3.0,
    random_state: int = 0,
    sums: tuple[np.ndarray, ...] | None = None,
) -> list[RowCurve]:
    """Follow each row through the whole image and refit it there (our curved-row extension).

    CAROLIF fits rows inside its ROI only; curved rows leave that fit above the ROI.  Here
    each row (image coordinates, sorted left to right) is followed band by band (``band``
    image rows at a time) from the bottom to the top of the full-image vegetation ``mask``:
    the plant pixels within ``window_fraction`` of the local distance to the neighbouring
    row around the current prediction give one centre point per band, and the prediction is
    the local tangent (a line through the last ``recent`` centres).  The final row is a
    RANSAC polynomial of ``degree`` through all band centres; if it strays from the seed
    row over the seed's own support (mean gap above the search half-width), the seed is
    kept.  With fewer than two rows the spacing is unknown and the rows are returned
    unchanged.  ``sums``: :func:`band_sums` of ``mask`` for this ``band``, if already
    computed (the detector shares them between its seeds); None = computed here.

    The band centres come from running sums of the plant pixels along each band
    (:func:`band_sums`, two look-ups per window instead of a search of the window's pixels),
    and the local tangent is a closed-form least-squares line: the same centres, at a
    fraction of the cost.

    Parameters
    ----------
    rows : list of RowCurve
        Seed rows, input-image pixels, sorted left to right.
    mask : numpy.ndarray
        (H, W) uint8 0/255 full-image vegetation mask.
    degree : int, default=2
        Degree of the refitted ``x(y)`` polynomial (1 = straight).
    band : int, default=8
        Image rows per followed band.
    window_fraction : float, default=0.3
        Search half-width, fraction of the local distance to the neighbouring row.
    min_pixels : int, default=3
        Fewest plant pixels in a window for its band to give a centre.
    recent : int, default=6
        Centres the local tangent is fitted through.
    residual_threshold : float, default=3.0
        RANSAC inlier residual of the refit, pixels.
    random_state : int, default=0
        RANSAC seed.
    sums : tuple of numpy.ndarray or None, default=None
        :func:`band_sums` of ``mask`` for this ``band``, or None.

    Returns
    -------
    list of RowCurve
        The followed rows (or their seeds where following failed), input-image pixels,
        sorted by their column at the bottom band (the given rows unchanged when fewer
        than two).
    """
    if len(rows) < 2:
        return list(rows)
    h, w = mask.shape
    tops = np.arange(h, 0, -band)
    centres_y = tops - band / 2.0
    xs_all = np.array([r.x_at(centres_y) for r in rows])  # (n_rows, n_bands) initial guess
    order = np.argsort(xs_all[:, 0], kind="stable")  # (equal x: given order)
    xs_all = xs_all[order]
    rows = [rows[i] for i in order]
    gaps = np.abs(np.diff(xs_all, axis=0))
    spacing = np.vstack([gaps[:1], np.minimum(gaps[:-1], gaps[1:]), gaps[-1:]]) \
        if len(rows) > 2 else np.vstack([gaps, gaps])
    starts = np.maximum(tops - band, 0)
    counts, x_sums, y_sums = band_sums(mask, band) if sums is None else sums
    out = []
    # per band: first image row and middle row, as Python numbers (the loop below is scalar)
    bands = list(zip(starts.tolist(), (0.5 * (starts + tops)).tolist(), strict=True))
    for i, row in enumerate(rows):
        px: list[float] = []
        py: list[float] = []
        line = None  # (slope, intercept) of the local tangent once there are enough centres
        # the seed row's prediction and the search half-width of every band, at once
        seed_x = np.polyval(row.coef, 0.5 * (starts + tops)).tolist()
        halves = np.maximum(2.0, window_fraction * spacing[i]).tolist()
        for b, (y_lo, y_mid) in enumerate(bands):
            x_pred = line[0] * y_mid + line[1] if line is not None else seed_x[b]
            half = halves[b]
            x0 = int(max(0, math.floor(x_pred - half)))
            x1 = int(min(w, math.ceil(x_pred + half)))
            if x1 <= x0:
                continue
            n = int(counts[b, x1] - counts[b, x0])  # plant pixels in the window (running sums)
            if n >= min_pixels:
                px.append(float(int(x_sums[b, x1] - x_sums[b, x0]) - x0 * n) / n + x0)
                py.append(float(int(y_sums[b, x1] - y_sums[b, x0])) / n + y_lo)
                if len(px) >= 4 and max(py[-recent:]) > min(py[-recent:]):
                    # predict from the local tangent of the last few centres
                    line = _tangent(py[-recent:], px[-recent:])
        fitted = None
        if len(px) >= degree + 3:
            fitted = ransac_row(np.column_stack([px, py]), degree, residual_threshold,
                                random_state=random_state)
        if fitted is not None:
            # guard: over the seed's own support the refit must stay on the seed row
            ys_seed = np.linspace(row.y_min, row.y_max, 20)
            gap = np.abs(fitted.x_at(ys_seed) - row.x_at(ys_seed)).mean()
            i_mid = int(np.clip(np.searchsorted(-tops, -row.y_max), 0, len(tops) - 1))
            if gap > window_fraction * float(spacing[i, i_mid]):
                fitted = None
        out.append(fitted if fitted is not None else row)
    return out


def merge_duplicate_rows(rows: list[RowCurve], fraction: float = 0.3) -> list[RowCurve]:
    """Drop rows that run along a neighbour (two seeds followed onto the same crop row).

    Following (:func:`extend_rows`) can pull two CAROLIF rows, e.g. two clusters of one
    row, onto the same plants.  With the rows sorted left to right, the distance of a pair of
    neighbours is their mean horizontal gap over the image rows both cover (their whole
    span if they do not overlap).  A pair closer than ``fraction`` of the median neighbour
    distance is one row: the one with the smaller support is dropped, and the test repeats.
    With fewer than three rows there is no spacing to compare with and nothing is dropped.
    Returns the kept rows sorted left to right.

    Parameters
    ----------
    rows : list of RowCurve
        Rows in one image's pixels.
    fraction : float, default=0.3
        Duplicate threshold, fraction of the median neighbour distance.

    Returns
    -------
    list of RowCurve
        The kept rows, sorted left to right.
    """
    rows = sorted(rows, key=lambda r: float(r.x_at(max(r.y_max, 0.0))))
    while len(rows) >= 3:
        gaps = []
        for a, b in zip(rows[:-1], rows[1:], strict=True):
            lo, hi = max(a.y_min, b.y_min), min(a.y_max, b.y_max)
            if hi - lo < 2:
                lo, hi = min(a.y_min, b.y_min), max(a.y_max, b.y_max)
            ys = np.linspace(lo, hi, 16)
            gaps.append(float(np.abs(b.x_at(ys) - a.x_at(ys)).mean()))
        gaps_arr = np.array(gaps)
        i = int(np.argmin(gaps_arr))
        if gaps_arr[i] >= fraction * float(np.median(gaps_arr)):
            break
        drop = i if rows[i].support < rows[i + 1].support else i + 1
        rows = rows[:drop] + rows[drop + 1 :]
    return rows


def ransac_row(
    points: np.ndarray,
    degree: int = 1,
    residual_threshold: float | None = 3.0,
    *,
    max_trials: int = 50,
    random_state: int = 0,
    robust: bool = True,
    plain: bool = False,
    stop_probability: float = 0.99,
) -> RowCurve | None:
    """Fit x as a polynomial of y through points (n, 2) = (x, y); RANSAC unless not ``robust``.

    ``residual_threshold`` is in pixels (None: sklearn's default, the median absolute
    deviation of x).  The fit is done in a centred, scaled variable for conditioning and
    converted back.  Returns None when there are too few points or no consensus.
    ``plain=True`` uses sklearn's defaults throughout (``LinearRegression`` on the features
    t, t^2, ..., full input validation), as the thesis appendix does.

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) (x, y) pixels; at least ``degree + 3`` spanning 2 or more pixels in y.
    degree : int, default=1
        Polynomial degree of ``x(y)``.
    residual_threshold : float or None, default=3.0
        RANSAC's inlier residual, pixels; None = sklearn's MAD default.
    max_trials : int, default=50
        RANSAC's ``max_trials`` (not with ``plain``).
    random_state : int, default=0
        RANSAC's seed.
    robust : bool, default=True
        RANSAC; False = one ordinary least-squares fit of all points.
    plain : bool, default=False
        sklearn's RANSAC defaults (``LinearRegression``, 100 trials, full validation).
    stop_probability : float, default=0.99
        RANSAC's ``stop_probability`` (not with ``plain``).

    Returns
    -------
    RowCurve or None
        The fitted row, its extent and ``support`` those of the inliers; None as above.
    """
    import sklearn
    from sklearn.linear_model import RANSACRegressor

    from agbot_lite.rows._estimators import PolyFit, VanderFit, seeded_random_state

    x, y = points[:, 0].astype(float), points[:, 1].astype(float)
    if len(points) < degree + 3:
        return None
    extent = float(y.max() - y.min())  # numpy.ptp, once
    if extent < 2:
        return None
    y0 = float(y.mean())
    scale = max(extent, 1.0)
    t = ((y - y0) / scale)[:, None]
    if robust and plain:
        from sklearn.linear_model import LinearRegression

        features = np.hstack([t**p for p in range(1, degree + 1)])
        ransac = RANSACRegressor(
            LinearRegression(), residual_threshold=residual_threshold, random_state=random_state
        )
        try:
            ransac.fit(features, x)
        except ValueError:
            return None
        coef_t = np.concatenate([ransac.estimator_.coef_[::-1], [ransac.estimator_.intercept_]])
        inliers = ransac.inlier_mask_
    elif robust:
        ransac = RANSACRegressor(
            VanderFit(degree),  # PolyFit on the Vandermonde matrix built once (speed)
            min_samples=degree + 1,
            residual_threshold=residual_threshold,
            max_trials=max_trials,
            stop_probability=stop_probability,
            # RandomState(random_state)'s draws without building one per fit (speed)
            random_state=seeded_random_state(random_state),
        )
        with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
            try:
                ransac.fit(np.vander(t[:, 0], degree + 1), x)
            except ValueError:  # RANSAC found no valid consensus set
                return None
        coef_t, inliers = ransac.estimator_.coef_, ransac.inlier_mask_
    else:
        coef_t, inliers = PolyFit(degree).fit(t, x).coef_, np.ones(len(x), bool)
    coef = compose(coef_t, 1.0 / scale, -y0 / scale)
    yi = y[inliers]
    return RowCurve(coef, float(yi.min()), float(yi.max()), int(inliers.sum()))
