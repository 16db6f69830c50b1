"""Rows that bend towards the horizon: a perspective row model and a shift tracker (our step).

Why.  On crbd-dev the curved option scored well in the lower four fifths of the ground-truth
image rows and badly in the top fifth (mean per-row CRDA 0.47 there, 0.75-0.84 below;
measured in docs/rows.md).  Near the horizon curved rows bend sharply in the image, and a
polynomial in the image row ``y`` (the joint model of :mod:`agbot_lite.rows.joint`) is
flat there: its windows, centred on the straight-looking prediction, never see the bend.

Model.  A row on flat ground that bends with a constant curvature, ``X(Z) = X0 + a Z +
b Z^2`` (lateral position ``X`` against distance ``Z``), seen by a pinhole camera without
roll at height ``H`` appears at ``x = f X / Z`` with ``y - y_h = f H / Z`` (``y_h`` the
horizon row), so

    x(y) = alpha u + beta + gamma / u (+ delta / u^2 for a cubic ground row),   u = y - y_h,

and parallel rows ``D`` apart on the ground are ``d(y) = D u / H`` apart in the image: the
spacing is linear in ``u`` and vanishes at the horizon.  The bend terms ``1 / u`` grow near
the horizon, exactly where the polynomial is flat.  :func:`fit_perspective` fits rows
``k = -2..2`` as ``x = c(y) + k d(y)`` with ``c`` in the basis ``u, 1, 1/u, 1/u^2, ...`` and
``d`` a quadratic in ``y`` (lens distortion and a tilted ground bend it a little), by the
same window centroids and Tukey-weighted least squares as :func:`agbot_lite.rows.joint.fit_rows`.
The horizon comes from a straight-line fit of the start model's spacing (``d = 0`` there),
and is kept above the image top.  Least-squares fits of this model to CRBD's own ground
truth score a mean CRDA of 0.94 on crbd-dev (a cubic centre and quadratic spacing: 0.92).

Start.  Where the bend is larger than the fit's windows, the start has to come closer
first.  :func:`comb_response` measures, for every image row and every sideways shift of
the whole row pattern (fractions of the spacing), the plant weight in a comb of windows
at ``c + (s + k) d``.  :func:`search_bend` then chooses the shift of the form of the bend
terms, ``s(y) = a (1/u - 1/u_b) + b (1/u^2 - 1/u_b^2)`` (``u_b`` at the bottom row, where
the start is good), with ``a`` and ``b`` on a grid: one global search over two numbers
that collects the most plant weight over the whole image.  :func:`track_shift` is the
free-form alternative (the best smooth path of shifts, by dynamic programming); on
crbd-dev it followed fewer bends (docs/rows.md).

:func:`perspective_rows` chains start and fit for CAROLIF (``Carolif(perspective=True)``):
the rows come back as degree-8 polynomials of ``y`` (:class:`~agbot_lite.rows.base.RowCurve`)
fitted to the model's columns (on crbd-dev within a fraction of a pixel over most of the
image, a few pixels in the top rows of a steep bend; CRDA unchanged to 0.001).
"""

from __future__ import annotations

import numpy as np

from agbot_lite.rows._lstsq import lstsq
from agbot_lite.rows.base import RowCurve, rows_to_columns
from agbot_lite.rows.plant_score import running_sums, window_centroids


def perspective_basis(u: np.ndarray, n_terms: int) -> np.ndarray:
    """Columns ``u, 1, 1/u, 1/u^2, ...`` (the first ``n_terms``) of the centre-row basis.

    ``u``: (n,) distance below the horizon, in image heights (positive).  Returns (n,
    n_terms).

    Parameters
    ----------
    u : numpy.ndarray
        (n,) distance below the horizon, image heights (> 0).
    n_terms : int
        Number of basis columns.

    Returns
    -------
    numpy.ndarray
        (n, n_terms) float.
    """
    if not 2 <= n_terms <= 6:
        raise ValueError(f"n_terms must be in [2, 6], got {n_terms}")
    u = np.asarray(u, dtype=float)
    return np.column_stack([u ** (1 - j) for j in range(n_terms)])


def _horizon(columns: np.ndarray) -> float | None:
    """Image row where the spacing of the (H, 3) ``columns``, fitted by a straight line,
    vanishes, kept above the image top (-1 at most); None if it does not shrink upwards."""
    full = np.arange(columns.shape[0], dtype=float)
    d1, d0 = np.polyfit(full, (columns[:, 2] - columns[:, 0]) / 2.0, 1)
    if d1 <= 1e-3:  # no vanishing point above the image: not a perspective row pattern
        return None
    return min(-d0 / d1, -1.0)


def comb_response(
    weights: np.ndarray,
    columns: np.ndarray,
    *,
    n_bins: int = 24,
    half: float = 0.15,
    ks: tuple[int, ...] = (-2, -1, 0, 1, 2),
    row_step: int = 2,
    sums: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Plant weight under a comb of row windows, for every sideways shift of the row pattern.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights (:func:`agbot_lite.rows.plant_score.plant_weights`).
    columns : numpy.ndarray
        (H, 3) start rows -1, 0, 1 (the ``.tmg`` form), finite.
    n_bins : int, default=24
        Shifts per image row: ``n_bins`` fractions of the spacing in [-0.5, 0.5).
    half : float, default=0.15
        Half-width of each row's window, in spacings.
    ks : tuple of int, default=(-2, -1, 0, 1, 2)
        Rows whose windows make up the comb.
    row_step : int, default=2
        Every ``row_step``-th image row (the bottom one always) is observed.
    sums : tuple of numpy.ndarray or None, default=None
        :func:`agbot_lite.rows.plant_score.running_sums` of the observed image rows of
        ``weights`` (as :func:`agbot_lite.rows.refine.refine_sums` gives them), if already
        computed; None = computed here.

    Returns
    -------
    y_obs : numpy.ndarray
        (n,) observed image rows.
    spacing : numpy.ndarray
        (n,) the start's spacing there, pixels.
    fractions : numpy.ndarray
        (n_bins,) the shifts, in spacings.
    response : numpy.ndarray
        (n, n_bins) plant weight in the comb at each shift, normalised so that plants spread
        evenly over the shifts give 1.
    """
    columns = np.asarray(columns, dtype=float)
    h, w = weights.shape
    if columns.shape != (h, 3) or not np.isfinite(columns).all():
        raise ValueError(f"columns must be finite with shape {(h, 3)}, got {columns.shape}")
    y_obs = np.arange(h - 1, -1, -row_step)[::-1]
    s0 = (running_sums(weights[y_obs]) if sums is None else sums)[0]
    c = columns[y_obs, 1]
    d = np.maximum((columns[y_obs, 2] - columns[y_obs, 0]) / 2.0, 2.0)
    frac = (np.arange(n_bins) - n_bins // 2) / n_bins
    k = np.asarray(ks, dtype=float)
    x = c[:, None, None] + (frac[None, :, None] + k[None, None, :]) * d[:, None, None]
    hw = (half * d)[:, None, None]
    lo = np.clip(np.floor(x - hw), 0, w).astype(int)
    hi = np.clip(np.ceil(x + hw) + 1, 0, w).astype(int)
    rows = np.arange(len(y_obs))[:, None, None]
    response = (s0[rows, hi] - s0[rows, lo]).sum(axis=2)  # (n_obs, n_bins)
    response = response / np.maximum(response.sum(axis=1, keepdims=True), 1e-9) * n_bins
    return y_obs, d, frac, response


#: :func:`search_bend`'s default grid (steps of the two bend coefficients).
BEND_GRID: tuple[int, int] = (57, 29)


def search_bend(
    weights: np.ndarray,
    columns: np.ndarray,
    *,
    max_shift: float = 3.5,
    n_grid: tuple[int, int] = BEND_GRID,
    min_u: float = 0.04,
    stride: tuple[int, int] = (1, 1),
    **comb,
) -> np.ndarray:
    """Sideways shift of the row pattern in every image row (pixels) with the form of a bend.

    The shift ``s(y) = a g1(y) + b g2(y)`` (in spacings) is made of the perspective model's
    bend terms, ``g1 ~ 1/u - 1/u_bottom`` and ``g2 ~ 1/u^2 - 1/u_bottom^2`` (each scaled to 1
    in the top image row, 0 in the bottom one; ``u`` below the horizon of ``columns``'
    spacing), and ``a``, ``b`` on a grid of ``n_grid`` values in ``[-max_shift, max_shift]``
    spacings maximise the plant weight the comb collects along the whole image
    (:func:`comb_response`).  One global search over two numbers: rows that bend by more
    than the fit's windows, or where the top of the image has few plants, still get the
    bend that the rest of the image supports.  ``comb``: options of :func:`comb_response`.

    ``stride`` = (sa, sb) > 1 searches coarse to fine (speed): first every ``sa``-th value
    of ``a`` and ``sb``-th of ``b`` (both ends included), then every grid point within
    ``sa``, ``sb`` steps of the coarse best.  (1, 1), the default, is the full grid; a
    coarse grid can miss a narrow peak that falls between its points.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights (:func:`agbot_lite.rows.plant_score.plant_weights`).
    columns : numpy.ndarray
        (H, 3) start rows -1, 0, 1 (the ``.tmg`` form), finite.
    max_shift : float, default=3.5
        Largest ``|a|``, ``|b|`` searched, row spacings.
    n_grid : tuple of int, default=(57, 29)
        Grid values of ``a`` and of ``b``.
    min_u : float, default=0.04
        Smallest distance below the horizon in the bend terms, image heights.
    stride : tuple of int, default=(1, 1)
        (sa, sb) of the coarse-to-fine search.
    **comb : dict
        Keyword arguments of :func:`comb_response` (``n_bins``, ``half``, ``ks``,
        ``row_step``, ``sums``).

    Returns
    -------
    numpy.ndarray
        (H,) shift in pixels (0 without a horizon above the image).
    """
    h = weights.shape[0]
    y_obs, d, frac, response = comb_response(weights, columns, **comb)
    horizon = _horizon(np.asarray(columns, dtype=float))
    if horizon is None:
        return np.zeros(h)
    u = np.maximum(y_obs - horizon, min_u * h)
    g1 = 1 / u - 1 / u[-1]
    g2 = 1 / u**2 - 1 / u[-1] ** 2
    if g1[0] == 0 or g2[0] == 0:  # one band of observations (a strip of an image): no bend
        return np.zeros(h)
    g1, g2 = g1 / g1[0], g2 / g2[0]
    n_bins = len(frac)
    a = np.linspace(-max_shift, max_shift, n_grid[0])
    b_grid = np.linspace(-max_shift, max_shift, n_grid[1])
    flat = response.ravel()
    row_start = (np.arange(len(y_obs)) * n_bins)[None, :]

    def best_on(ia: np.ndarray, ib: np.ndarray) -> tuple[float, int, int]:
        # speed: the loop's arithmetic in place in two preallocated arrays, a * g1 once, and
        # the comb looked up by flat index (the same numbers as response[rows, index])
        a_g1 = a[ia][:, None] * g1[None, :]
        shift = np.empty_like(a_g1)
        index = np.empty(a_g1.shape, np.intp)
        best = (-np.inf, 0, 0)
        for j in ib:
            np.add(a_g1, b_grid[j] * g2[None, :], out=shift)  # (n_a, n_obs), spacings
            np.rint(np.multiply(shift, n_bins, out=shift), out=shift)  # = np.round(shift * n_bins)
            index[...] = shift
            index += n_bins // 2
            np.remainder(index, n_bins, out=index)
            index += row_start
            score = flat.take(index).sum(axis=1)
            i = int(np.argmax(score))
            if score[i] > best[0]:
                best = (float(score[i]), int(ia[i]), int(j))
        return best

    def best_at_once(ia: np.ndarray, ib: np.ndarray) -> tuple[float, int, int]:
        # the few points of a coarse or fine stage in one (n_b, n_a, n_obs) array (small
        # enough to stay in the cache); ties go to the first b, then the first a, as above
        shift = (a[ia][None, :, None] * g1 + b_grid[ib][:, None, None] * g2) * n_bins
        index = (np.rint(shift).astype(np.intp) + n_bins // 2) % n_bins + row_start
        score = flat.take(index).sum(axis=2)
        j, i = np.unravel_index(int(np.argmax(score)), score.shape)
        return float(score[j, i]), int(ia[i]), int(ib[j])

    sa, sb = (int(v) for v in stride)
    if sa < 1 or sb < 1:
        raise ValueError(f"stride must be two integers >= 1, got {stride!r}")
    if sa > 1 or sb > 1:
        best_on = best_at_once  # noqa: F811 (speed: few points, one array)

    def coarse(n: int, step: int) -> np.ndarray:
        return np.unique(np.r_[np.arange(0, n, step), n - 1])

    _, i_a, i_b = best_on(coarse(n_grid[0], sa), coarse(n_grid[1], sb))
    if sa > 1 or sb > 1:  # the full grid around the coarse best
        _, i_a, i_b = best_on(np.arange(max(0, i_a - sa), min(n_grid[0], i_a + sa + 1)),
                              np.arange(max(0, i_b - sb), min(n_grid[1], i_b + sb + 1)))
    shift = (float(a[i_a]) * g1 + float(b_grid[i_b]) * g2) * d
    return np.interp(np.arange(h), y_obs, shift)


def track_shift(
    weights: np.ndarray,
    columns: np.ndarray,
    *,
    change_cost: float = 1.0,
    anchor_cost: float = 1.0,
    smooth: int = 5,
    **comb,
) -> np.ndarray:
    """Sideways shift of the row pattern in every image row (pixels), by dynamic programming.

    The free-form alternative to :func:`search_bend`: the most plant-covered smooth path of
    shifts through :func:`comb_response` from the bottom row up (Viterbi), with a cost
    ``change_cost`` per bin of change between neighbouring observed rows and ``anchor_cost``
    per bin of shift in the bottom row (the start is good there), against a response of 1
    for evenly spread plants; the response is first averaged over about ``2 smooth + 1``
    image rows (``scipy.ndimage.uniform_filter1d``).  On crbd-dev it followed fewer bends
    than :func:`search_bend` (docs/rows.md).  ``comb``: options of :func:`comb_response`.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights.
    columns : numpy.ndarray
        (H, 3) start rows -1, 0, 1 (the ``.tmg`` form), finite.
    change_cost : float, default=1.0
        Cost per bin of change between neighbouring observed rows.
    anchor_cost : float, default=1.0
        Cost per bin of shift in the bottom row.
    smooth : int, default=5
        Half-size of the response's running mean, image rows (0 = none).
    **comb : dict
        Keyword arguments of :func:`comb_response`.

    Returns
    -------
    numpy.ndarray
        (H,) shift in pixels (positive: the rows lie to the right of ``columns``),
        unwrapped along the image so that it changes smoothly.
    """
    from scipy.ndimage import uniform_filter1d

    h = weights.shape[0]
    y_obs, d, frac, response = comb_response(weights, columns, **comb)
    row_step = int(y_obs[-1] - y_obs[-2]) if len(y_obs) > 1 else 1
    n_bins = len(frac)
    if smooth:
        size = max(1, (2 * smooth) // row_step + 1)  # about 2 smooth + 1 image rows
        response = uniform_filter1d(response, size, axis=0, mode="nearest")
    dist = np.abs(frac[:, None] - frac[None, :])
    transition = change_cost * np.minimum(dist, 1.0 - dist) * n_bins  # (to, from), circular
    # Viterbi from the bottom row up: cost of the best path ending in each bin
    n = len(y_obs)
    cost = -response[n - 1] + anchor_cost * np.abs(frac) * n_bins
    back = np.zeros((n, n_bins), dtype=int)
    for i in range(n - 2, -1, -1):
        total = cost[None, :] + transition
        back[i] = total.argmin(axis=1)
        cost = total.min(axis=1) - response[i] * row_step  # each step stands for row_step rows
    path = np.zeros(n, dtype=int)
    path[0] = int(cost.argmin())
    for i in range(n - 1):
        path[i + 1] = back[i, path[i]]
    shift = np.unwrap(frac[path][::-1] * 2 * np.pi)[::-1] / (2 * np.pi) * d
    return np.interp(np.arange(h), y_obs, shift)


def fit_perspective(
    weights: np.ndarray,
    columns: np.ndarray,
    *,
    n_terms: int = 5,
    spacing_degree: int = 2,
    fractions: tuple[float, ...] = (0.25, 0.15, 0.1),
    ks: tuple[int, ...] = (-2, -1, 0, 1, 2),
    tukey: float = 0.15,
    row_step: int = 2,
    min_u: float = 0.04,
    sums: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray | None:
    """Rows -1, 0, 1 of the perspective model fitted to the plants (module docstring).

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights.
    columns : numpy.ndarray
        (H, 3) start rows (``.tmg`` form), finite; their spacing gives the horizon.
    n_terms : int, default=5
        Terms of the centre row's basis ``u, 1, 1/u, 1/u^2, 1/u^3`` (:func:`perspective_basis`).
    spacing_degree : int, default=2
        Degree of the spacing ``d(y)``.
    fractions : tuple of float, default=(0.25, 0.15, 0.1)
        Window half-width per pass, in spacings (narrowing: chosen by cross-validation on
        crbd-dev among wider and longer schedules, docs/rows.md).
    ks : tuple of int, default=(-2, -1, 0, 1, 2)
        Rows fitted together.
    tukey : float, default=0.15
        Tukey biweight cut-off, in spacings.
    row_step : int, default=2
        Every ``row_step``-th image row is observed (the bottom one always).
    min_u : float, default=0.04
        Smallest distance below the horizon used in the basis, image heights (keeps
        ``1/u`` bounded when the horizon is just above the image).
    sums : tuple of numpy.ndarray or None, default=None
        :func:`agbot_lite.rows.plant_score.running_sums` of the observed image rows of
        ``weights`` (every ``row_step``-th from the bottom up, as
        :func:`agbot_lite.rows.refine.refine_sums` gives them), if already computed;
        None = computed here.

    Returns
    -------
    numpy.ndarray or None
        (H, 3) columns of rows -1, 0, 1; None when the start has no spacing that shrinks
        towards the top, fewer than 20 windows hold plants, or the fitted rows cross
        (spacing <= 1 px somewhere in the image).
    """
    columns = np.asarray(columns, dtype=float)
    h, w = weights.shape
    if columns.shape != (h, 3) or not np.isfinite(columns).all():
        return None
    full = np.arange(h, dtype=float)
    spacing = (columns[:, 2] - columns[:, 0]) / 2.0
    horizon = _horizon(columns)
    if horizon is None:
        return None
    y_obs = np.arange(h - 1, -1, -row_step)[::-1]
    a0, a1 = running_sums(weights[y_obs]) if sums is None else sums
    u = np.maximum((y_obs - horizon) / h, min_u)
    yn = y_obs / h
    c, d = columns[y_obs, 1], spacing[y_obs]
    k = np.asarray(ks, dtype=float)
    # both bases of every observed row, once: each pass uses some of their rows (the same
    # numbers as building them for those rows) and all of them for its prediction
    basis_c = perspective_basis(u, n_terms)
    basis_d = np.vander(yn, spacing_degree + 1)
    coef = None
    for fraction in fractions:
        dpos = np.maximum(np.abs(d), 2.0)
        x = c[:, None] + k[None, :] * d[:, None]
        found, mass = window_centroids(a0, a1, x, fraction * dpos[:, None] * np.ones_like(x),
                                       w, return_mass=True)
        # only windows wholly inside the image: a window cut by the border has its plant
        # centre pulled towards the image (the fit would follow it)
        hw = fraction * dpos[:, None]
        inside = (x - hw > 0) & (x + hw < w - 1)
        iy, ik = np.nonzero(np.isfinite(found) & inside)
        if len(iy) < 20:
            return None
        scale = 1.0 / dpos[iy]  # residuals in spacings, CRDA's unit
        b = found[iy, ik] * scale
        a = np.hstack([basis_c[iy], basis_d[iy] * k[ik][:, None]]) * scale[:, None]
        prior = np.sqrt(mass[iy, ik] / max(float(mass[iy, ik].max()), 1e-12))
        wt = prior
        for _ in range(3):  # IRLS with Tukey biweights
            coef = lstsq(a * wt[:, None], b * wt)  # (numpy's lstsq: rows._lstsq)
            r = (b - a @ coef) / tukey
            wt = prior * np.where(np.abs(r) < 1, (1 - r**2) ** 2, 0.0)
            if (wt > 0).sum() < a.shape[1] + 2:
                break
        c = basis_c @ coef[:n_terms]
        d = basis_d @ coef[n_terms:]
    uf = np.maximum((full - horizon) / h, min_u)
    cf = perspective_basis(uf, n_terms) @ coef[:n_terms]
    df = np.vander(full / h, spacing_degree + 1) @ coef[n_terms:]
    if not np.all(df > 1.0):
        return None
    return np.column_stack([cf - df, cf, cf + df])


def columns_to_rows(columns: np.ndarray, degree: int = 8, support: int = 0) -> list[RowCurve]:
    """(H, 3) columns as three :class:`RowCurve` polynomials of ``degree`` over the image.

    Fitted in ``t = y / (H - 1)`` (``numpy.polynomial.polynomial.polyfit``, all three at
    once; the scaling conditions the fit) and converted to powers of ``y``, the form a
    RowCurve holds.

    Parameters
    ----------
    columns : numpy.ndarray
        (H, 3) columns (pixels) of rows -1, 0, 1, one per image row, finite.
    degree : int, default=8
        Polynomial degree of each row.
    support : int, default=0
        ``support`` given to every row.

    Returns
    -------
    list of RowCurve
        Three rows over the image height (``y_min = 0``, ``y_max = H - 1``), in the
        columns' order.
    """
    from numpy.polynomial import polynomial

    h = columns.shape[0]
    scale = float(max(h - 1, 1))
    coef_t = polynomial.polyfit(np.arange(h) / scale, columns, degree)  # (degree + 1, 3)
    coef_y = coef_t / scale ** np.arange(degree + 1)[:, None]  # powers of y, lowest first
    return [RowCurve(coef_y[::-1, j].copy(), 0.0, float(h - 1), support) for j in range(3)]


def perspective_rows(weights: np.ndarray, rows: list[RowCurve], *, shift: str | None = "bend",
                     sums: tuple[np.ndarray, np.ndarray] | None = None,
                     shift_options: dict | None = None,
                     **kwargs) -> list[RowCurve] | None:
    """CAROLIF's last step with ``perspective=True``: the start ``rows`` (image coordinates)
    shifted by :func:`search_bend` (``shift="bend"``, default) or :func:`track_shift`
    (``"path"``) or not at all (None), then :func:`fit_perspective`.

    Returns rows -1, 0, 1 over the whole image, or None (keep ``rows``) when there are
    fewer than two rows or the fit fails.  ``sums``: running sums of every second image
    row from the bottom (:func:`agbot_lite.rows.refine.refine_sums`, shared by a
    detector's seeds), None = computed here.  ``shift_options`` go to the shift's function
    (e.g. ``{"stride": (4, 2)}`` for :func:`search_bend`), ``kwargs`` to
    :func:`fit_perspective`.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights of the image.
    rows : list of RowCurve
        Start rows in image pixels.
    shift : {'bend', 'path'} or None, default='bend'
        The shift step, as above.
    sums : tuple of numpy.ndarray or None, default=None
        Running sums of the observed image rows, or None.
    shift_options : dict or None, default=None
        Keyword arguments of the shift's function, or None.
    **kwargs : dict
        Keyword arguments of :func:`fit_perspective`.

    Returns
    -------
    list of RowCurve or None
        Rows -1, 0, 1 over the whole image, or None.

    Raises
    ------
    ValueError
        If ``shift`` is not ``'bend'``, ``'path'`` or None.
    """
    if len(rows) < 2:
        return None
    h, w = weights.shape
    columns = rows_to_columns(rows, h, w)
    if not np.isfinite(columns).all():
        return None
    if sums is None:  # shared by the tracker and the fit
        sums = running_sums(weights[np.arange(h - 1, -1, -2)[::-1]])
    if shift not in ("bend", "path", None):
        raise ValueError(f"shift must be 'bend', 'path' or None, got {shift!r}")
    if shift is not None:
        tracker = search_bend if shift == "bend" else track_shift
        columns = columns + tracker(weights, columns, sums=sums, **(shift_options or {}))[:, None]
    fitted = fit_perspective(weights, columns, sums=sums, **kwargs)
    if fitted is None:
        return None
    support = int(max(r.support for r in rows))
    return columns_to_rows(fitted, support=support)
