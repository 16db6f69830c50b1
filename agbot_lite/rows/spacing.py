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
rows.  The detector (``Carolif(alias_check=True)``) undoes an alias only when most of its
seeds agree the spacing is an alias (a single seed's poor rows, e.g. a centre row pulled
onto a weed, also look like one), refits the doubled start with its usual refinement and
keeps the refit only if the plants follow it at least as well (``row_confidence``: at the
true spacing the coherence is the row pattern's fundamental, at the alias its second
harmonic, which is never stronger for rows of a natural, single-peaked profile).
Measured on crbd-dev in docs/rows.md.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.rows.plant_score import running_sums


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
    sums : tuple of numpy.ndarray, optional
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
    s0 = (running_sums(weights[y_obs]) if sums is None else sums)[0]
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
    hw = half * d[sel, None]
    lo = np.clip(np.floor(x - hw), 0, w).astype(int)
    hi = np.clip(np.ceil(x + hw) + 1, 0, w).astype(int)
    r = sel[:, None]
    density = (s0[r, hi] - s0[r, lo]).sum(axis=0) / np.maximum((hi - lo).sum(axis=0), 1)
    return density[::2], density[1::2]


def alias_parity(weights: np.ndarray, columns: np.ndarray, **kwargs) -> int | None:
    """Whether rows -1, 0, 1 sit at half the true spacing, and which of them are rows.

    The central row and the outer pair (:func:`row_densities`) are the two parities; the
    spacing is an alias when the weaker parity's density is below the mean of the stronger
    one's and the gaps' (module docstring).  ``kwargs`` go to :func:`row_densities`.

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
