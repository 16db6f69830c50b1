"""A joint model of the central crop rows and its constraints (our step).

Model.  Rows ``k = -K .. K`` around the central row lie at ``x = c(y) + k d(y)``: one
shape ``c`` (the central row) shifted by the local spacing ``d``, both polynomials in the
image row ``y`` (the form CRBD's ground truth is written in).  Straight rows on flat ground
are ``deg c = deg d = 1``: lines through one vanishing point (:mod:`agbot_lite.rows.geometry`).
Curved rows need more: a least-squares fit of this model to CRBD's ground truth itself
scores a mean CRDA of 0.77 with degrees (1, 1), 0.86 with (2, 1), 0.88 with (2, 2) and 0.92
with (3, 2) (crbd-dev, measured in this repository), so the curved option fits ``c`` as a
cubic and ``d`` as a quadratic, and raises the degrees pass by pass (1, then 2, then the
final degrees) so that the first passes only place the rows.

Fit.  :func:`fit_rows` starts from a model (e.g. :func:`~agbot_lite.rows.geometry.estimate_geometry`
or CAROLIF's rows) and alternates: the ExG-weighted mean column inside ``+- fraction d``
of each predicted row in every ``row_step``-th image row is one observation (the window is
the outlier gate), and ``c`` and ``d`` are refitted to all observations at once by weighted
least squares in units of the row spacing (CRDA's unit), with Tukey biweights of the
residuals (iteratively reweighted least squares: the robust fit RANSAC gave the
refinement before, without its random samples and its per-call overhead).  Near the
horizon a spacing is a few pixels, and a window's centroid there is the least like a
straight row (the rows blur into one band, and real rows bend most there); in spacings its
squared residual counts ``(d_near / d_far)**2`` times a near one's (a median of 43 on
crbd-dev), so the far rows would dominate a straight fit.  Residuals are therefore
divided by the spacing but by no fewer than ``spacing_floor`` pixels (eq. 3d.6 of
notebook 03d).

Constraints (:func:`check_rows`).  Inside the image the rows must keep their order and not
cross (``d(y) > 1`` pixel on every image row from the top of the plants' support to the
bottom), and the spacing must change monotonically along the image (ground rows seen in
perspective shrink towards the horizon; up to 5 % of the mean spacing of wobble).  A joint
fit that breaks them is not returned: the refinement keeps its simpler model instead
(:func:`agbot_lite.rows.refine.refine_rows` with ``joint_degrees``), and
:func:`rows_from_geometry` returns no rows.

The confidence of the rows is :func:`agbot_lite.rows.plant_score.row_confidence`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agbot_lite.rows.base import RowCurve, _polyval
from agbot_lite.rows.plant_score import window_centroids


@dataclass(frozen=True)
class JointRows:
    """Result of :func:`fit_rows`.

    Parameters
    ----------
    centre : numpy.ndarray
        Coefficients of ``c(y)`` (highest first), image pixels.
    spacing : numpy.ndarray
        Coefficients of ``d(y)`` (highest first), pixels.
    image_shape : tuple of int
        (height, width), pixels.
    n_observations : int, default=0
        Window centroids used in the last pass.
    """

    centre: np.ndarray
    spacing: np.ndarray
    image_shape: tuple[int, int]
    n_observations: int = 0

    def rows(self, ks: tuple[int, ...] = (-1, 0, 1)) -> list[RowCurve]:
        """Rows ``k`` as curves over the whole image height.

        Parameters
        ----------
        ks : tuple of int, default=(-1, 0, 1)
            Row numbers (0 = the central row).

        Returns
        -------
        list of RowCurve
            One row per ``k``, ``y_min = 0``, ``y_max = H - 1``, ``support = n_observations``.
        """
        h = self.image_shape[0]
        n = max(self.centre.size, self.spacing.size)
        c = np.concatenate([np.zeros(n - self.centre.size), self.centre])
        d = np.concatenate([np.zeros(n - self.spacing.size), self.spacing])
        return [RowCurve(c + k * d, 0.0, float(h - 1), self.n_observations) for k in ks]


def _median(values: np.ndarray) -> float:
    """``numpy.median`` of a finite 1-D float array: the middle one or the mean of the middle
    two of the same partition, ``(a + b) / 2`` as ``numpy.mean`` of two (a sum, then a
    division by 2)."""
    n = values.size
    half = n // 2
    if n % 2:
        return float(np.partition(values, half)[half])
    part = np.partition(values, (half - 1, half))
    return (float(part[half - 1]) + float(part[half])) / 2.0


def _pad(coef: np.ndarray, n: int) -> np.ndarray:
    coef = np.asarray(coef, dtype=float)
    if coef.size >= n:
        return coef[coef.size - n :]
    return np.concatenate([np.zeros(n - coef.size), coef])


def _weighted_lstsq(a: np.ndarray, b: np.ndarray, wt: np.ndarray) -> np.ndarray:
    """Least squares of ``a x = b`` with row weights ``wt`` (square roots of the IRLS weights).

    Through the normal equations (``numpy.linalg.solve``, a 7x7 system at most), several
    times cheaper than ``numpy.linalg.lstsq``'s SVD for these tall, well-conditioned
    designs (columns are powers of y / H in [0, 1], times the row index); the two agree
    to about 1e-12.  A singular system (e.g. every window of one row) falls back to lstsq.
    """
    aw = a * wt[:, None]
    try:
        coef = np.linalg.solve(aw.T @ aw, aw.T @ (b * wt))
    except np.linalg.LinAlgError:
        coef = None
    if coef is None or not np.isfinite(coef).all():  # (the method: no numpy.all dispatch)
        coef = np.linalg.lstsq(aw, b * wt, rcond=None)[0]
    return coef


def fit_rows(
    s0: np.ndarray,
    s1: np.ndarray,
    centre: np.ndarray,
    spacing: np.ndarray,
    *,
    degrees: tuple[int, int] = (1, 1),
    ks: tuple[int, ...] = (-2, -1, 0, 1, 2),
    fractions: tuple[float, ...] = (0.35, 0.3, 0.25, 0.2, 0.2, 0.2),
    row_step: int = 2,
    tukey: float = 0.15,
    rows_y: np.ndarray | None = None,
    image_shape: tuple[int, int] | None = None,
    whole_windows: bool = False,
    spacing_floor: float = 2.0,
) -> JointRows | None:
    """Fit the joint model ``x = c(y) + k d(y)`` to the plants (see module docstring).

    Parameters
    ----------
    s0, s1 : numpy.ndarray
        (H, W + 1) running sums of the plant weights and of weight * column along each
        image row (:func:`agbot_lite.rows.plant_score.running_sums`).
    centre, spacing : numpy.ndarray
        Start model: coefficients of ``c(y)`` and ``d(y)`` (highest first, pixels).
    degrees : tuple of int, default=(1, 1)
        Final degrees of ``c`` and ``d``; passes before the last two use at most
        degree 1 (then 2), so the first passes only place the rows.
    ks : tuple of int, default=(-2, -1, 0, 1, 2)
        Rows fitted together (0 = the central row).
    fractions : tuple of float, default=(0.35, 0.3, 0.25, 0.2, 0.2, 0.2)
        Window half-width per pass, in row spacings.
    row_step : int, default=2
        Every ``row_step``-th image row is observed (the bottom one always).
    tukey : float, default=0.15
        Tukey biweight cut-off in row spacings (of at least ``spacing_floor`` pixels, as
        the residuals): observations farther from the model than this get weight 0 in the
        next reweighting.
    rows_y : numpy.ndarray or None, default=None
        Image rows (pixels) that the rows of ``s0``, ``s1`` belong to, when those hold only
        some image rows; then ``row_step`` is not used and ``image_shape`` is required.
    image_shape : tuple of int or None, default=None
        (height, width) of the image, pixels: required with ``rows_y``; without
        ``rows_y`` it is not used (the shape is ``s0``'s: H, W).
    whole_windows : bool, default=False
        Observe a row only where its whole window lies inside the image.  A window cut by
        the image border holds only the inner part of its row, so its centroid is pulled
        towards the image centre (by up to half the window), which shrinks the fitted
        spacing where the outer rows leave the image.  False: windows whose centre is
        within half a spacing of the image count, clipped (the curved option's setting).
    spacing_floor : float, default=2.0
        Least spacing, pixels, that a residual is divided by (eq. 3d.6; module
        docstring): an observation where the rows are closer than this counts as much as
        one at this spacing, and its Tukey cut-off is ``tukey`` times this many pixels.
        2 = residuals in row spacings wherever the rows are apart; the straight crbd-eval
        setting is 32 (docs/rows.md, "spacing-floor").  The windows still follow the
        spacing itself.

    Returns
    -------
    JointRows or None
        None when fewer than 10 windows hold plants or the spacing collapses.

    Raises
    ------
    ValueError
        If ``rows_y`` is given without ``image_shape``, or ``spacing_floor`` is not a
        finite number > 0.
    """
    if not _positive_number(spacing_floor):
        raise ValueError(f"fit_rows: spacing_floor must be a finite number > 0 (pixels), got "
                         f"{spacing_floor!r}")
    if rows_y is None:
        h, w = s0.shape[0], s0.shape[1] - 1
        y_all = np.arange(h - 1, -1, -row_step)[::-1]
        a0, a1 = s0[y_all], s1[y_all]
    else:
        if image_shape is None:
            raise ValueError("fit_rows: rows_y needs image_shape")
        h, w = image_shape
        y_all, a0, a1 = np.asarray(rows_y), s0, s1
    y = y_all.astype(float)
    k = np.asarray(ks, dtype=float)
    dc, dd = degrees
    n_pass = len(fractions)
    c_coef, d_coef = np.asarray(centre, float), np.asarray(spacing, float)
    n_obs = 0
    # speed (the same numbers): the powers of y / h of every observed row once (a pass's
    # Vandermonde columns are those rows of them, numpy.vander builds each power by the same
    # running product), the windows' half-widths broadcast per image row, and the observed
    # windows picked by one flat index (docs/rows.md, "shared-speed")
    n_pow = max(dc, dd) + 1
    powers = np.vander(y / h, n_pow)
    n_k = len(k)
    for step, fraction in enumerate(fractions):
        left = n_pass - 1 - step  # passes still to come
        pc = min(dc, 1 if left >= 3 else 2 if left >= 1 and dc > 2 else dc)
        pd = min(dd, 1 if left >= 3 else dd)
        # (numpy.polyval's Horner scheme with one array, and the median by the partition
        # numpy.median makes: the same numbers without their Python layers, 6 per fit)
        c = _polyval(c_coef, y)
        d = _polyval(d_coef, y)
        if not np.isfinite(d).all() or _median(d) <= 1.0:
            return None
        dpos = np.maximum(np.abs(d), 2.0)
        x = c[:, None] + k[None, :] * d[:, None]
        half = fraction * dpos[:, None]  # (n, 1): the same half-width for every row k
        found, mass = window_centroids(a0, a1, x, half, w, return_mass=True)
        if whole_windows:  # a window cut by the image border has its centroid pulled inwards
            inside = (x - half >= 0) & (x + half <= w - 1)
        else:
            inside = (x > -0.5 * dpos[:, None]) & (x < w - 1 + 0.5 * dpos[:, None])
        inside &= np.isfinite(found)
        flat = np.flatnonzero(inside)
        if len(flat) < 10:
            return None
        iy = flat // n_k
        ko = k[flat - iy * n_k]
        scale = 1.0 / np.maximum(dpos[iy], spacing_floor)  # eq. 3d.6
        b = found.ravel().take(flat) * scale
        rows = powers[iy]
        a = np.hstack([rows[:, n_pow - pc - 1 :], rows[:, n_pow - pd - 1 :] * ko[:, None]])
        a *= scale[:, None]
        m = mass.ravel().take(flat)
        prior = np.sqrt(m / max(float(m.max()), 1e-12))  # plant mass of each window
        wt = prior
        coef = None
        for _ in range(3):  # IRLS with Tukey biweights
            coef = _weighted_lstsq(a, b, wt)
            r = (b - a @ coef) / tukey
            wt = prior * np.where(np.abs(r) < 1, (1 - r**2) ** 2, 0.0)
            if np.count_nonzero(wt > 0) < a.shape[1] + 2:
                break
        # back from y / h to y
        c_coef = coef[: pc + 1] / h ** np.arange(pc, -1, -1)
        d_coef = coef[pc + 1 :] / h ** np.arange(pd, -1, -1)
        n_obs = int(np.count_nonzero(wt > 0))
    return JointRows(c_coef, d_coef, image_shape or (h, w), n_obs)


def _positive_number(value) -> bool:
    return (isinstance(value, int | float | np.integer | np.floating)
            and not isinstance(value, bool) and bool(np.isfinite(value)) and value > 0)


def _check_relax_arguments(s0, s1, shrink, ks, fractions, tukey, row_step, rows_y) -> None:
    """One clear error, naming the argument, for each bad input of :func:`relax_rows`."""
    problem = None
    if np.ndim(s0) != 2 or np.shape(s0) != np.shape(s1):
        problem = (f"s0 and s1 must be (n, W + 1) arrays of one shape, got {np.shape(s0)} and "
                   f"{np.shape(s1)}")
    elif not (_positive_number(shrink) or shrink == 0):
        problem = f"shrink must be a finite number >= 0, got {shrink!r}"
    elif (not isinstance(ks, tuple | list) or not ks
          or not all(isinstance(k, int | np.integer) for k in ks)
          or list(ks) != sorted(set(ks))):
        problem = f"ks must be a non-empty increasing tuple of row numbers, got {ks!r}"
    elif (not isinstance(fractions, tuple | list) or not fractions
          or not all(_positive_number(f) and f <= 1 for f in fractions)):
        problem = f"fractions must be a non-empty tuple of numbers in (0, 1], got {fractions!r}"
    elif not _positive_number(tukey):
        problem = f"tukey must be a finite number > 0 (row spacings), got {tukey!r}"
    elif rows_y is None and not (isinstance(row_step, int | np.integer) and row_step >= 1):
        problem = f"row_step must be an integer >= 1, got {row_step!r}"
    elif rows_y is not None and np.shape(rows_y) != (np.shape(s0)[0],):
        problem = (f"rows_y must give one image row per row of s0 ({np.shape(s0)[0]}), got "
                   f"shape {np.shape(rows_y)}")
    if problem is not None:
        raise ValueError(f"relax_rows: {problem}")


def relax_rows(
    s0: np.ndarray,
    s1: np.ndarray,
    joint: JointRows,
    *,
    shrink: float = 3.0,
    ks: tuple[int, ...] = (-1, 0, 1),
    fractions: tuple[float, ...] = (0.2, 0.15, 0.1),
    tukey: float = 0.15,
    row_step: int = 2,
    rows_y: np.ndarray | None = None,
    y_top: float = 0.0,
) -> list[RowCurve]:
    """Rows ``ks`` of a straight joint model, each refitted alone as a straight line, pulled
    towards the joint model's line (free per-row lines with a prior).

    The joint model holds every row to equal spacing through one vanishing point; a row
    whose plants lie beside that pattern (a sowing error, a row pulled by weeds) cannot be
    followed by it.  Here each row ``k`` gets its own line ``x = x_k(y) + a + b y / H``
    around the joint model's line ``x_k``: ExG-weighted window centroids (whole windows
    inside the image, half-widths ``fractions`` of the joint model's spacing, narrowing
    pass by pass around the current line), Tukey-reweighted least squares in row spacings
    (CRDA's unit), and a Gaussian prior on the change ``(a, b)`` that holds ``shrink``
    times the data's own information on each of them (a ridge of ``shrink`` times the
    normal equations' diagonal, the off-diagonal unchanged): ``shrink=0`` is the free line
    (on crbd-dev it follows plants beside the annotated rows and loses 0.015 CRDA), a large
    ``shrink`` the joint line.  In between the change is shrunk, but not uniformly: ``y / H``
    runs from the image top, so a parallel offset of the plants comes out partly as a tilt
    (plants 6 px beside the line, ``shrink=3``: 1.3 px at the top, 3.0 px at the bottom;
    docs/rows.md, "straight-free").

    Parameters
    ----------
    s0, s1 : numpy.ndarray
        (n, W + 1) running sums of the plant weights and of weight * column of the observed
        image rows (as for :func:`fit_rows`).
    joint : JointRows
        The straight joint model (degrees (1, 1)) the rows start from.
    shrink : float, default=3.0
        Weight of the prior towards the joint line, relative to the data's (>= 0).
    ks : tuple of int, default=(-1, 0, 1)
        Rows refitted, in the joint model's numbering.
    fractions : tuple of float, default=(0.2, 0.15, 0.1)
        Window half-width per pass, in row spacings.
    tukey : float, default=0.15
        Tukey biweight cut-off, row spacings.
    row_step : int, default=2
        With ``rows_y=None``: ``s0`` holds every image row and every ``row_step``-th one
        from the bottom up is observed.
    rows_y : numpy.ndarray or None, default=None
        Image rows (pixels) of the rows of ``s0``, ``s1`` when those hold only some.
    y_top : float, default=0.0
        The refitted lines must keep their order (more than 1 pixel apart) from this image
        row to the bottom, else the joint model's lines are returned.

    Returns
    -------
    list of RowCurve
        One straight line per ``k`` over the whole image height.  A row observed in fewer
        than 10 windows in a pass is not updated from that pass on (it keeps the change of
        the passes before; with fewer than 10 in the first pass, its joint line).

    Raises
    ------
    ValueError
        If ``joint`` is not straight, or ``shrink``, ``ks``, ``fractions``, ``tukey``,
        ``row_step`` or ``rows_y`` is out of range (the message names it).
    """
    if joint.centre.size > 2 or joint.spacing.size > 2:
        raise ValueError("relax_rows: joint must be a straight model (degrees (1, 1)), got "
                         f"degrees ({joint.centre.size - 1}, {joint.spacing.size - 1})")
    _check_relax_arguments(s0, s1, shrink, ks, fractions, tukey, row_step, rows_y)
    h, w = joint.image_shape
    if rows_y is None:
        y_all = np.arange(s0.shape[0] - 1, -1, -row_step)[::-1]
        s0, s1 = s0[y_all], s1[y_all]
    else:
        y_all = np.asarray(rows_y)
    y = y_all.astype(float)
    d = np.maximum(np.abs(np.polyval(joint.spacing, y)), 2.0)
    rows = joint.rows(ks)
    base = np.column_stack([np.polyval(r.coef, y) for r in rows])  # (n, rows)
    # the change x = base + a + b y / h of every row, all rows at once; in row spacings the
    # design of (a, b) is (1, y / h) / d and the observation (centroid - base) / d
    u, v = 1.0 / d, y / h / d
    moments = np.column_stack([u * u, u * v, v * v])  # the normal equations' entries
    design = np.column_stack([u, v])
    change = np.zeros((2, len(rows)))
    active = np.ones(len(rows), bool)  # rows still observed (>= 10 windows)
    for fraction in fractions:
        x = base + change[0] + change[1] * (y / h)[:, None]
        half = (fraction * d)[:, None] * np.ones_like(x)
        found, mass = window_centroids(s0, s1, x, half, w, return_mass=True)
        ok = np.isfinite(found) & (x - half >= 0) & (x + half <= w - 1)
        active &= ok.sum(axis=0) >= 10
        if not active.any():
            break
        ok &= active[None, :]
        b = np.where(ok, found - base, 0.0) * u[:, None]
        m = np.where(ok, mass, 0.0)
        prior = np.sqrt(m / np.maximum(m.max(axis=0), 1e-12))  # plant mass of each window
        wt = prior
        for _ in range(3):  # IRLS with Tukey biweights; 2 x 2 normal equations per row
            s_uu, s_uv, s_vv = (wt.T @ moments).T
            t_u, t_v = ((wt * b).T @ design).T
            # the prior: shrink times the data's own information on each of a, b
            p_uu, p_vv = (1.0 + shrink) * s_uu, (1.0 + shrink) * s_vv
            det = p_uu * p_vv - s_uv**2
            good = active & (det > 1e-12 * p_uu * p_vv) & (p_uu > 0)
            with np.errstate(invalid="ignore", divide="ignore"):
                new = np.array([p_vv * t_u - s_uv * t_v, p_uu * t_v - s_uv * t_u]) / det
            change[:, good] = new[:, good]
            r = (b - design @ change) / tukey
            wt = prior * np.maximum(1.0 - r**2, 0.0) ** 2
            if np.any((wt > 0).sum(axis=0)[active] < 4):
                break
    out = [RowCurve(r.coef + np.array([change[1, j] / h, change[0, j]]), r.y_min, r.y_max,
                    r.support) for j, r in enumerate(rows)]
    yy = np.linspace(max(0.0, y_top), h - 1.0, 32)
    if np.all(np.diff([r.x_at(yy) for r in out], axis=0) > 1.0):  # ordered, not crossing
        return out
    return rows


def check_rows(rows: JointRows, y_top: float = 0.0) -> str | None:
    """Why the model breaks the field's constraints between ``y_top`` and the bottom, or None.

    The rows must not cross or swap order (``d(y) > 1`` pixel everywhere there), and the
    spacing must change monotonically along the image (its total variation may exceed
    its net change by at most 5 % of the mean spacing).

    Parameters
    ----------
    rows : JointRows
        The joint model.
    y_top : float, default=0.0
        Top image row (pixels) of the checked range; the range ends at the bottom row.

    Returns
    -------
    str or None
        What is broken (e.g. the rows cross), or None when the model holds.
    """
    h = rows.image_shape[0]
    y = np.linspace(max(0.0, y_top), h - 1.0, 64)
    d = np.polyval(rows.spacing, y)
    if not np.all(d > 1.0):
        return "rows cross inside the image (spacing <= 1 px)"
    # monotone up to 5 % of the mean spacing: the total variation may exceed the net
    # change only by that much (parallel rows wobble by a fraction of a pixel)
    if np.abs(np.diff(d)).sum() - abs(d[-1] - d[0]) > 0.05 * float(d.mean()):
        return "row spacing does not change monotonically along the image"
    return None


def rows_from_geometry(weights: np.ndarray, *, curved: bool = False,
                       min_strength: float = 0.2,
                       fit_options: dict | None = None,
                       relax: float | None = None,
                       relax_fractions: tuple[float, ...] = (0.2, 0.15, 0.1)) -> list[RowCurve]:
    """Rows -1, 0, 1 from the image alone: :func:`~agbot_lite.rows.geometry.estimate_geometry`
    as the start of :func:`fit_rows` (straight lines, or degrees (3, 2) with ``curved``).

    For when the clusters found fewer than two rows (or rows the plants do not follow,
    ``Carolif(geometry_rescue=True)``).  ``fit_options`` are extra keyword arguments of
    :func:`fit_rows`; ``relax`` (straight rows only): the rows refitted by
    :func:`relax_rows` with that ``shrink``, as the refinement does with
    ``Carolif(row_relax=...)``.  Returns [] when the plants show no row pattern (periodicity
    strength below ``min_strength``) or the fit breaks the constraints of :func:`check_rows`.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) float plant weights (:func:`~agbot_lite.rows.plant_score.plant_weights`).
    curved : bool, default=False
        Fit the curved joint model (degrees (3, 2)) instead of straight lines.
    min_strength : float, default=0.2
        Least periodicity strength of the geometry estimate, in [0, 1]; 0 = no gate.
    fit_options : dict or None, default=None
        Extra keyword arguments of :func:`fit_rows`, or None.
    relax : float or None, default=None
        :func:`relax_rows`' ``shrink`` for straight rows, or None: the joint lines.
    relax_fractions : tuple of float, default=(0.2, 0.15, 0.1)
        :func:`relax_rows`' ``fractions`` (window half-width per pass, row spacings).

    Returns
    -------
    list of RowCurve
        Rows -1, 0, 1 in image pixels, or [].
    """
    from agbot_lite.rows.geometry import estimate_geometry
    from agbot_lite.rows.plant_score import running_sums

    geometry = estimate_geometry(weights, curved=curved)
    if geometry is None or geometry.strength < min_strength:
        return []
    s0, s1 = running_sums(weights)
    joint = fit_rows(s0, s1, geometry.centre, geometry.spacing,
                     degrees=(3, 2) if curved else (1, 1), **(fit_options or {}))
    if joint is None or check_rows(joint) is not None:
        return []
    if relax is not None and not curved:
        step = (fit_options or {}).get("row_step", 2)
        return relax_rows(s0, s1, joint, shrink=relax, fractions=relax_fractions,
                          row_step=step)
    return joint.rows()
