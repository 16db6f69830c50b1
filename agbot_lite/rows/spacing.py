"""Is the row spacing right?  A test for half-spacing aliases (our step, curved CRBD setting).

Why.  Plants at multiples of the true spacing ``D`` also sit at multiples of ``D / 2``, so
rows fitted at half the spacing still look periodic: the confidence the seeds are chosen by
(:func:`agbot_lite.rows.plant_score.row_confidence`, a phase coherence) is about as high
for them, and on crbd-dev eight of nine seeds of one image (crop_row_061, thin seedlings in
a weedy field) lock onto the half spacing.  What does tell them apart is what lies *on*
the rows: at the true spacing every row holds plants; at half the spacing every second
"row" is the gap between two crop rows.

Test (:func:`alias_parity`).  For the three central rows ``k = -1, 0, 1`` and the two gaps
half-way between them, the plant density (weight per pixel, :func:`row_densities`) in
windows of a quarter spacing, over the image rows where all five windows lie inside the
image (so every window sees the same part of the field: no depth or border bias).  The
rows split by parity into the centre row and the outer pair.  If the weaker of the two is
nearer the gaps' density than the stronger one's, i.e. ``weak < (strong + gaps) / 2``, the
weaker rows are gaps and the spacing is an alias of twice itself.  The rule has no tuned
number: on an alias the weak "rows" are true gaps and the "gaps" lie a quarter of the true
spacing from a crop row (as empty as a gap for thin rows, denser for wide ones), so ``weak
<= gaps``; at the true spacing both parities are rows, and only a row that is less than
half as dense as its neighbours (above the gap level) trips it.

:func:`doubled_columns` then gives the start at twice the spacing, centred on the strong
rows.  The detector (``Carolif(alias_check=True)``, :func:`undo_aliases`) undoes an alias
only when most of its seeds agree the spacing is an alias (a single seed's poor rows, e.g.
a centre row pulled onto a weed, also look like one), refits the doubled start with its
usual refinement and keeps the refit only if the plants follow it at least as well
(``row_confidence``: at the true spacing the coherence is the row pattern's fundamental, at
the alias its second harmonic, which is never stronger for rows of a natural, single-peaked
profile).

:func:`retry_dense` is the detector's other spacing step (``Carolif(retry_below=...)``):
when the rows found hardly follow the plants, detect again expecting denser, narrower rows.
Measured on crbd-dev in docs/rows.md.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.rows.plant_score import running_sums, window_bounds, window_centroids


def row_densities(
    weights: np.ndarray,
    columns: np.ndarray,
    *,
    half: float = 0.125,
    row_step: int = 2,
    min_fraction: float = 0.25,
    sums: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Plant density on rows -1, 0, 1 and on the two gaps between them.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights (:func:`agbot_lite.rows.plant_score.plant_weights`).
    columns : numpy.ndarray
        (H, 3) rows -1, 0, 1 (``.tmg`` form); non-finite image rows are skipped.
    half : float, default=0.125
        Window half-width in spacings (a quarter spacing wide).
    row_step : int, default=2
        Every ``row_step``-th image row from the bottom up is observed.
    min_fraction : float, default=0.25
        Fewest observed image rows (fraction, at least 4) in which all five windows must
        lie inside the image; fewer give None (too little of the pattern is visible).
    sums : tuple of numpy.ndarray or None, default=None
        :func:`agbot_lite.rows.plant_score.running_sums` of the observed image rows of
        ``weights`` (as :func:`agbot_lite.rows.refine.refine_sums` gives them); None =
        computed here.

    Returns
    -------
    tuple of numpy.ndarray or None
        (3,) plant weight per pixel on rows -1, 0, 1 and (2,) on the gaps at -1/2, +1/2
        spacing, over the same image rows; None when too few image rows see all five.
    """
    columns = np.asarray(columns, dtype=float)
    h, w = weights.shape
    if columns.shape != (h, 3):
        raise ValueError(f"columns must have shape {(h, 3)}, got {columns.shape}")
    y_obs = np.arange(h - 1, -1, -row_step)[::-1]
    s0, s1 = running_sums(weights[y_obs]) if sums is None else sums
    c = columns[y_obs, 1]
    with np.errstate(invalid="ignore"):
        d = np.maximum((columns[y_obs, 2] - columns[y_obs, 0]) / 2.0, 1.0)
        reach = (1.0 + half) * d
        inside = np.isfinite(c) & np.isfinite(d) & (c - reach >= 0) & (c + reach <= w - 1)
    sel = np.nonzero(inside)[0]
    if len(sel) < max(min_fraction * len(y_obs), 4):
        return None
    t = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
    x = c[sel, None] + t[None, :] * d[sel, None]
    hw = half * d[sel, None] * np.ones_like(x)
    lo, hi = window_bounds(x, hw, w)
    _, mass = window_centroids(s0[sel], s1[sel], x, hw, w, return_mass=True)
    density = mass.sum(axis=0) / np.maximum((hi - lo).sum(axis=0), 1)
    return density[::2], density[1::2]


def alias_parity(weights: np.ndarray, columns: np.ndarray, **kwargs) -> int | None:
    """Whether rows -1, 0, 1 sit at half the true spacing, and which of them are rows.

    The central row and the outer pair (:func:`row_densities`) are the two parities; the
    spacing is an alias when the weaker parity's density is below the mean of the stronger
    one's and the gaps' (module docstring).  ``kwargs`` go to :func:`row_densities`.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights.
    columns : numpy.ndarray
        (H, 3) rows -1, 0, 1 (``.tmg`` form).
    **kwargs : dict
        Keyword arguments of :func:`row_densities` (``half``, ``row_step``,
        ``min_fraction``, ``sums``).

    Returns
    -------
    int or None
        None when the spacing is not an alias (or too little is visible to tell); 0 when
        the central row is a crop row and the outer two are gaps; 1 when the outer two are
        crop rows and the central one a gap.
    """
    found = row_densities(weights, columns, **kwargs)
    if found is None:
        return None
    rows, gaps = found
    centre, outer = float(rows[1]), float(rows[[0, 2]].mean())
    strong, weak = max(centre, outer), min(centre, outer)
    if weak < 0.5 * (strong + float(gaps.mean())):
        return 0 if centre >= outer else 1
    return None


def doubled_columns(columns: np.ndarray, parity: int, width: int) -> np.ndarray:
    """Rows -1, 0, 1 at twice the spacing of ``columns`` (H, 3), centred on a crop row.

    ``parity`` from :func:`alias_parity`: 0 keeps the central row; 1 moves it one spacing
    to the side whose row is nearer the image centre (``width / 2``) in the bottom row.

    Parameters
    ----------
    columns : numpy.ndarray
        (H, 3) rows -1, 0, 1 (``.tmg`` form), pixels.
    parity : int
        0 or 1, as above.
    width : int
        Image width, pixels.

    Returns
    -------
    numpy.ndarray
        (H, 3) float columns of the doubled rows.

    Raises
    ------
    ValueError
        If ``parity`` is not 0 or 1.
    """
    columns = np.asarray(columns, dtype=float)
    c = columns[:, 1]
    d = (columns[:, 2] - columns[:, 0]) / 2.0
    if parity == 1:
        right = abs(c[-1] + d[-1] - width / 2) <= abs(c[-1] - d[-1] - width / 2)
        c = c + d if right else c - d
    elif parity != 0:
        raise ValueError(f"parity must be 0 or 1, got {parity!r}")
    return np.column_stack([c - 2 * d, c, c + 2 * d])


def undo_aliases(detector, candidates: list[tuple], rgb: np.ndarray, weights: np.ndarray,
                 sums: tuple[np.ndarray, ...]) -> list[tuple]:
    """``Carolif(alias_check=True)``'s step: seeds' rows at half the true spacing replaced
    by a refit at twice their spacing.

    Parameters
    ----------
    detector : agbot_lite.rows.carolif.Carolif
        The detector (its ``curved``, ``perspective`` and ``random_state`` settings).
    candidates : list of tuple
        Per seed ``(kept, rejected, image_rows, seed_rows, confidence)``, as the detector
        builds them (``confidence``: the ``row_confidence`` of ``image_rows`` when already
        computed, else None).
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3).
    weights : numpy.ndarray
        (H, W) plant weights (:func:`agbot_lite.rows.plant_score.plant_weights`).
    sums : tuple of numpy.ndarray
        :func:`agbot_lite.rows.refine.refine_sums` of ``weights``.

    Returns
    -------
    list of tuple
        ``candidates``, unchanged unless more than half of the seeds' rows are aliases
        (:func:`alias_parity`: one seed's poor rows, e.g. a central row on a weed, can look
        like one; an alias of the image's evidence shows in most seeds).  Then each flagged
        seed's doubled start is refitted as a seed's rows are (joint model, then the
        perspective model if on) and replaces the alias when its ``row_confidence`` is at
        least the alias's.
    """
    from agbot_lite.rows.base import rows_to_columns
    from agbot_lite.rows.perspective import columns_to_rows
    from agbot_lite.rows.plant_score import row_confidence
    h, w = rgb.shape[:2]
    parities = []
    # seeds that took an earlier seed's rows (Carolif(same_rows=...)) hold the same list:
    # tested and refitted once (the refinement does not depend on the seed)
    tested: dict[int, int | None] = {}
    for _, _, rows, _, _ in candidates:
        if id(rows) not in tested:
            cols = rows_to_columns(rows, h, w) if len(rows) >= 2 else None
            ok = cols is not None and bool(np.isfinite(cols).all())
            tested[id(rows)] = alias_parity(weights, cols, sums=sums[1:]) if ok else None
        parities.append(tested[id(rows)])
    if 2 * sum(p is not None for p in parities) <= len(candidates):
        return candidates
    out = []
    refits: dict[int, tuple] = {}
    for k, (candidate, parity) in enumerate(zip(candidates, parities, strict=True)):
        if parity is None:
            out.append(candidate)
            continue
        kept, rejected, rows, seed_rows, known = candidate
        if id(rows) not in refits:
            start = columns_to_rows(doubled_columns(rows_to_columns(rows, h, w), parity, w),
                                    support=int(max(r.support for r in rows)))
            refit, _, refit_score = detector.refine_seed(start, rgb, weights, sums,
                                                         detector.random_state + k)
            if refit_score is None:
                refit_score = row_confidence(weights, refit)
            refits[id(rows)] = (refit, refit_score)
        refit, refit_score = refits[id(rows)]
        if refit_score >= (known if known is not None else row_confidence(weights, rows)):
            candidate = (kept, rejected, refit, seed_rows, refit_score)
        out.append(candidate)
    return out


def retry_dense(detector, result, rgb: np.ndarray, frame: dict | None = None):
    """``Carolif(retry_below=...)``'s step: ``result`` or, if the plants follow them better,
    the rows of a second run that expects rows ``retry_scale`` times as far apart and as
    wide (``row_distance`` and ``min_cluster_size`` scaled; every other setting the same,
    no further retry).

    The fixed top view and row distance suit most CRBD fields; where rows are narrower and
    denser, the row-distance check deletes the clusters of neighbouring rows and the rows
    found do not follow the plants (a low ``row_confidence``).  The second run's result is
    kept when its confidence is higher and at least ``retry_below`` (a half-spacing alias
    of the true rows is caught by the alias check, not by the confidence).  Either way the
    returned result's timings are the first run's plus ``"retry"``, the second run's total.

    Parameters
    ----------
    detector : agbot_lite.rows.carolif.Carolif
        The detector that found ``result`` (its ``retry_below`` and ``retry_scale``, which
        must be one number here: the detector runs a tuple's scales one by one).
    result : agbot_lite.rows.carolif.CarolifResult
        The first run's result.
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3) RGB.
    frame : dict or None, default=None
        The first run's per-frame work (``Carolif._detect``), shared with the second run;
        None: the second run computes its own.

    Returns
    -------
    agbot_lite.rows.carolif.CarolifResult
        The second run's result if it is kept, else ``result``; either with the timings
        above.
    """
    from dataclasses import replace

    params = detector.get_params()
    params.update(
        row_distance=detector.row_distance * detector.retry_scale,
        min_cluster_size=max(2, int(round(detector.min_cluster_size * detector.retry_scale))),
        retry_below=0.0,
        geometry_retry_below=0.0,  # the geometry retry looks at the final result, once
        geometry_takeover=None,  # and so does the takeover
    )
    second = type(detector)(**params)._detect(rgb, "rgb", {} if frame is None else frame)
    # the first run's steps, and the whole second run as one entry
    timings = {**result.timings, "retry": sum(second.timings.values())}
    # kept only when it reaches the confidence the first run missed: rows the plants follow
    # better, and not just chance clusters (noise gives dense ones, about 0.07)
    if second.confidence > result.confidence and second.confidence >= detector.retry_below:
        return replace(second, timings=timings)
    return replace(result, timings=timings)
