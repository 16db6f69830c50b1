"""Per-image row geometry: vanishing point, horizon, row spacing and a confidence.

Parallel, equally spaced crop rows on flat ground, seen by a camera without roll, cross
every image row ``y`` at equally spaced columns: row ``k`` lies at ``x = c(y) + k d(y)``.
For straight rows both are lines in ``y``, and ``d(y) = d1 (y - y_v)`` vanishes at the row
``y_v`` of the rows' common vanishing point ``(x_v, y_v)`` (the horizon, for zero roll):
every row passes through it.  So three numbers fix the whole pattern up to its phase:
the vanishing point and the spacing at the bottom row.

How we estimate them from the image alone (no fixed quad, no fixed row distance):
plant pixels of image row ``y`` with weight ``w(x, y)`` (soft ExG weights, see
:func:`agbot_lite.rows.carolif.plant_weights`) have the *row phase*
``theta = 2 pi (x - c(y)) / d(y)``; on correctly predicted rows every plant pixel has about
the same phase, between the rows the phases spread.  The mean resultant length

    R = | sum w exp(i theta) | / sum w,        0 <= R <= 1,

is the periodicity strength: 1 for infinitely thin rows exactly where the model says, about
``sinc(width / d)`` for rows ``width`` wide, near 0 for plants without a row pattern
(uniform green, noise, weeds only).  Because ``theta`` is ``2 pi x / d(y)`` minus a term that
depends on ``y`` only, each image row's contribution is its Fourier coefficient at the
frequency ``1 / d(y)`` (one ``numpy.fft.rfft`` of all image rows, zero-padded, evaluated at
any frequency by interpolation), times a phase factor.  For straight rows through one
vanishing point ``|Z|`` depends on ``(x_v, y_v, d1)`` only, and the phase of ``Z`` gives the
rows' position; we maximise ``R`` by a coarse grid over the bottom spacing, the distance
of the vanishing point above the bottom row and its column, followed by a Nelder-Mead
refinement (``scipy.optimize.minimize``).  A period twice the true one has no Fourier
component (``R`` about 0) and half the true one only the second harmonic, which is weaker
for rows narrower than half their spacing, so ``R`` also tells the correct spacing from
its aliases.

Curved rows keep the same spacing ``d(y)``; each band of image rows then gives the local
phase error of the straight model, i.e. how far all rows together are shifted sideways
there, and a quadratic through those shifts (weighted by the band's own ``R``) bends the
central row: the rows are one shape shifted by the spacing, ``x = c(y) + k d(y)``.

The estimate gives a per-image top-view quad (:meth:`RowGeometry.boundary_points`, the
quadrilateral between the rows ``-rows_each_side`` and ``+rows_each_side``) and row distance
(:meth:`RowGeometry.top_view_row_distance`) in place of fixed ones, the horizon row, and
``strength`` as the confidence of the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agbot_lite.rows.base import RowCurve
from agbot_lite.vision.checks import Interval, validate_params

#: Default confidence threshold on :attr:`RowGeometry.strength` below which there are no
#: rows (uniform green, noise and bare soil stay below it; every synthetic easy frame and
#: real CRBD images are above, see docs/rows.md).
MIN_STRENGTH = 0.2


@dataclass(frozen=True)
class RowGeometry:
    """Row pattern of one image: ``x = c(y) + k d(y)`` with ``d(y) = d1 (y - y_v)``.

    Parameters
    ----------
    centre : numpy.ndarray
        Coefficients (highest first, ``numpy.polyval`` order) of ``c(y)``, the column
        (pixels) of the row nearest the image centre at the bottom row; degree 1 for
        straight rows, 2 for curved ones.
    spacing : numpy.ndarray
        Coefficients (d1, d0) of ``d(y) = d1 y + d0``, pixels between adjacent rows.
    vanishing_point : tuple of float
        (x_v, y_v) pixels where the straight rows meet; ``y_v`` is the horizon row for a
        camera without roll (negative: above the image).
    strength : float
        Mean resultant length ``R`` of the plant phases in [0, 1], the periodicity strength
        (the confidence of the rows).
    plant_fraction : float
        Fraction of image pixels with a plant weight above 0.
    image_shape : tuple of int
        (height, width) of the image, pixels.
    """

    centre: np.ndarray
    spacing: np.ndarray
    vanishing_point: tuple[float, float]
    strength: float
    plant_fraction: float
    image_shape: tuple[int, int]

    @property
    def horizon(self) -> float:
        """Image row (pixels) of the vanishing point: the horizon for a camera without roll."""
        return float(self.vanishing_point[1])

    def spacing_at(self, y: np.ndarray | float) -> np.ndarray:
        """Row spacing ``d(y)`` in pixels at image row(s) ``y``.

        Parameters
        ----------
        y : float or numpy.ndarray
            Image row(s), pixels.

        Returns
        -------
        numpy.ndarray
            ``d(y)`` in pixels, ``y``'s shape.
        """
        return np.polyval(self.spacing, np.asarray(y, dtype=float))

    def rows(self, ks: tuple[int, ...] = (-1, 0, 1)) -> list[RowCurve]:
        """Rows ``k`` of the pattern as curves over the whole image height.

        Parameters
        ----------
        ks : tuple of int, default=(-1, 0, 1)
            Row numbers (0 = the row nearest the image centre at the bottom).

        Returns
        -------
        list of RowCurve
            One row per ``k``, ``y_min = 0``, ``y_max = H - 1``.
        """
        h = self.image_shape[0]
        n = max(self.centre.size, self.spacing.size)
        c = np.concatenate([np.zeros(n - self.centre.size), self.centre])
        d = np.concatenate([np.zeros(n - self.spacing.size), self.spacing])
        return [RowCurve(c + k * d, 0.0, float(h - 1)) for k in ks]

    def boundary_points(self, top: float | None = None, rows_each_side: float = 1.6
                        ) -> np.ndarray:
        """Top-view quad (TL, TR, BR, BL; input pixels, float (4, 2)) from the geometry.

        The sides are the straight rows ``-rows_each_side`` and ``+rows_each_side`` of the
        pattern (through the vanishing point), the top edge at image row ``top`` (default:
        a third of the way from the horizon, or the image top, to the bottom), the bottom
        edge at the bottom row.  Warped to a rectangle, the rows become vertical and
        equally spaced (see :meth:`top_view_row_distance`).

        Parameters
        ----------
        top : float or None, default=None
            Image row (pixels) of the quad's top edge; None as above.
        rows_each_side : float, default=1.6
            Distance of the quad's sides from row 0, row spacings.

        Returns
        -------
        numpy.ndarray
            (4, 2) float (x, y) input pixels, TL, TR, BR, BL.
        """
        h = self.image_shape[0]
        bottom = float(h - 1)
        if top is None:
            start = max(0.0, self.horizon)
            top = start + (bottom - start) / 3.0
        c_lin = np.polyfit([top, bottom], np.polyval(self.centre, [top, bottom]), 1)
        pts = []
        for y, k in ((top, -1), (top, 1), (bottom, 1), (bottom, -1)):
            x = float(np.polyval(c_lin, y)) + k * rows_each_side * float(self.spacing_at(y))
            pts.append([x, float(y)])
        return np.array(pts)

    def top_view_row_distance(self, width: int, rows_each_side: float = 1.6) -> float:
        """Row distance (pixels) in a top view ``width`` wide of :meth:`boundary_points`.

        Parameters
        ----------
        width : int
            Top-view width, pixels.
        rows_each_side : float, default=1.6
            As in :meth:`boundary_points`.

        Returns
        -------
        float
            ``(width - 1) / (2 rows_each_side)``, top-view pixels.
        """
        return float((width - 1) / (2.0 * rows_each_side))


#: Largest zero padding of :func:`row_spectra` (the FFT length is ``pad * W``).
MAX_SPECTRUM_PAD = 64


def row_spectra(weights: np.ndarray, pad: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Fourier coefficients of every image row of ``weights`` (H, W), mean removed.

    Returns ``(freqs, spectra)``: frequencies in cycles per pixel (n_f,) and the complex
    coefficients ``sum_x w(x, y) exp(2 pi i f x)`` (H, n_f), computed by one zero-padded
    ``numpy.fft.rfft`` (``pad`` times the width) so that any frequency can be read off by
    linear interpolation (:func:`spectrum_at`).  The row mean is removed first so that a
    uniform row has no periodic part at all.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) float plant weights.
    pad : int, default=8
        Zero padding: the FFT length is ``pad * W``; in [1, :data:`MAX_SPECTRUM_PAD`] (64).

    Returns
    -------
    freqs : numpy.ndarray
        (n_f,) frequencies, cycles per pixel (``n_f = pad * W // 2 + 1``).
    spectra : numpy.ndarray
        (H, n_f) complex coefficients.

    Raises
    ------
    ValueError
        ``weights`` not a non-empty (H, W) array of numbers (1-D was an unpacking error),
        or ``pad`` not an integer in [1, :data:`MAX_SPECTRUM_PAD`] (-1 and '8' were numpy's
        FFT errors, 2.5 was taken as an FFT length of 2.5 W cut down).
    """
    validate_params("row_spectra", {"pad": pad}, {"pad": Interval(int, 1, MAX_SPECTRUM_PAD)})
    raw = np.asarray(weights)
    if raw.ndim != 2 or raw.size == 0 or raw.dtype.kind not in "iufb":
        raise ValueError(f"row_spectra: weights must be a non-empty (H, W) array of numbers, "
                         f"got shape {raw.shape} and dtype {raw.dtype}")
    h, w = raw.shape
    centred = raw - raw.mean(axis=1, keepdims=True)
    n = int(pad * w)
    # rfft uses exp(-2 pi i f x); conjugate to get exp(+2 pi i f x)
    spectra = np.conj(np.fft.rfft(centred, n=n, axis=1))
    return np.fft.rfftfreq(n), spectra


def estimate_geometries(
    weights: np.ndarray,
    *,
    n_results: int = 3,
    curved: bool = False,
    bottom_spacing: tuple[float, float] = (0.06, 0.5),
    horizon_distance: tuple[float, float] = (0.5, 8.0),
    scale: int = 2,
    bands: int = 12,
    candidates: int = 6,
    spacing_bands: int = 1,
    interior: bool = False,
) -> list[RowGeometry]:
    """Row patterns of one image from its plant weights, strongest first (module docstring).

    Parameters
    ----------
    weights : numpy.ndarray
        Plant weights (H, W), float, 0 for soil (e.g. ``max(0, ExG - 0.02)``).
    n_results : int, default=3
        Patterns of clearly different spacing to return (hypotheses for the joint fit).
    curved : bool, default=False
        Also bend the centre row: a quadratic ``c(y)`` through the band phase shifts.
    bottom_spacing : tuple of float, default=(0.06, 0.5)
        Search range of the row spacing at the bottom image row, as fractions of the width.
    horizon_distance : tuple of float, default=(0.5, 8.0)
        Search range of the distance from the bottom row up to the vanishing point, as
        multiples of the image height (large = nearly parallel rows, a top view).
    scale : int, default=2
        The weights are area-averaged by this factor per side first (speed).
    bands : int, default=12
        Bands of image rows for the curved shifts.
    candidates : int, default=6
        (spacing, horizon) pairs of the incoherent search that get a vanishing-point search.
    spacing_bands : int, default=1
        The bottom-spacing range is cut into this many bands of equal log width, and each
        band gets ``ceil(candidates / spacing_bands)`` of the candidates (its strongest).
        With 1 the candidates are the strongest overall, and plants covering only part of
        the width (a field edge, grass) can fill them all with low frequencies so that
        narrow rows never get the coherent search; the coherent ``R`` then decides between
        the bands.
    interior : bool, default=False
        Keep only patterns whose bottom spacing and horizon distance end inside their
        search ranges (more than a twentieth of a grid step from either end).  A maximum of
        ``R`` on the range's edge is no peak: ``R`` still grows outside the range, which is
        what a low-frequency trend does (plants over part of the width: the box's edges
        look like two parallel rows, spacing and horizon distance at their largest), and a
        pattern of rows does not.  The strongest patterns are refined until ``n_results``
        interior ones are found (at most the ``ceil(candidates / spacing_bands) *
        spacing_bands`` starts of the search).

    Returns
    -------
    list of RowGeometry
        Sorted by :attr:`RowGeometry.strength`; empty when the image has no plant weight.

    Raises
    ------
    ValueError
        If ``weights`` is not a 2-D array of finite values >= 0, ``spacing_bands`` not an
        integer >= 1 or ``interior`` not a bool.
    """
    if (isinstance(spacing_bands, bool) or not isinstance(spacing_bands, int | np.integer)
            or spacing_bands < 1):
        raise ValueError(f"spacing_bands must be an int >= 1, got {spacing_bands!r}")
    if not isinstance(interior, bool | np.bool_):
        raise ValueError(f"interior must be a bool, got {interior!r}")
    if getattr(weights, "ndim", None) != 2:
        raise ValueError(f"weights must be a 2-D (H, W) array of plant weights, got "
                         f"{getattr(weights, 'shape', type(weights).__name__)}")
    h, w = weights.shape
    total = float(weights.sum())
    if not np.isfinite(total) or float(weights.min()) < 0:  # bad input, not "no plants"
        raise ValueError("weights must be finite and >= 0 (plant weights, e.g. "
                         "max(0, ExG - 0.02))")
    if total <= 1e-9:
        return []
    plant_fraction = float((weights > 0).mean())
    small = (cv2.resize(weights.astype(np.float32), (max(1, w // scale), max(1, h // scale)),
                        interpolation=cv2.INTER_AREA) if scale > 1 else weights.astype(np.float32))
    sh, sw = small.shape
    fx, fy = w / sw, h / sh
    y = (np.arange(sh) + 0.5) * fy - 0.5  # small-grid rows in full-resolution pixels
    freqs, spectra = row_spectra(small)
    mass = float(small.sum())
    bottom = float(h - 1)
    # small-grid column j is full-resolution x = fx j + (fx - 1) / 2: the constant shifts
    # every row's phase like a shift of x_v
    x_shift = (fx - 1) / 2.0
    lo_db, hi_db = np.log(bottom_spacing[0]), np.log(bottom_spacing[1])
    lo_r, hi_r = np.log(horizon_distance[0]), np.log(horizon_distance[1])

    def lookup(log_db: np.ndarray, log_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row coefficients (n, sh) at each candidate's spacing, and the spacings (n, sh);
        rows too near the vanishing point to resolve (under 2.5 small pixels) count 0."""
        db = np.exp(log_db)[:, None] * w
        dist = np.exp(log_r)[:, None] * h
        d = db * (y[None, :] - (bottom - dist)) / dist
        d_small = d / fx
        f = 1.0 / np.maximum(d_small, 1e-6)
        pos = np.clip(f / freqs[1], 0, len(freqs) - 2)
        i = pos.astype(int)
        t = pos - i
        s = _interpolate(spectra, i, t)
        return np.where(d_small >= 2.5, s, 0.0), np.maximum(d, 1e-6)

    def resultant(log_db, log_r, xv) -> np.ndarray:
        s, d = lookup(np.asarray(log_db, float), np.asarray(log_r, float))
        return _phase_sum(s, d, xv, x_shift)

    # 1. spacing and horizon: the rows' periodic power at the predicted spacing does not
    # depend on the vanishing point's column (an incoherent sum over image rows)
    g_db, g_r = np.meshgrid(np.linspace(lo_db, hi_db, 24), np.linspace(lo_r, hi_r, 12))
    g_db, g_r = g_db.ravel(), g_r.ravel()
    power = (np.abs(lookup(g_db, g_r)[0]) ** 2).sum(axis=1)
    # 2. the column of the vanishing point, for the strongest (spacing, horizon) pairs of
    # clearly different spacings (the coherent R tells a spacing from its aliases, and low
    # frequencies also collect the power of large green areas)
    quota = -(-candidates // spacing_bands)
    band = np.minimum((spacing_bands * (g_db - lo_db) / max(hi_db - lo_db, 1e-12)).astype(int),
                      spacing_bands - 1)
    taken = np.zeros(spacing_bands, dtype=int)
    starts: list[tuple[float, np.ndarray]] = []
    for j in np.argsort(-power, kind="stable"):  # (equal power: in grid order)
        if len(starts) == quota * spacing_bands:
            break
        if taken[band[j]] == quota or any(abs(g_db[j] - q[0]) < np.log(1.15) for _, q in starts):
            continue
        taken[band[j]] += 1
        dist = np.exp(g_r[j]) * h
        db = np.exp(g_db[j]) * w
        d_top = max(db * (dist - bottom) / dist, 2.5 * fx)
        # a step that turns the top row's phase by at most one radian (an image one pixel
        # high: the top row is the bottom row, no column turns it, a step of the width)
        turn = abs(1.0 / d_top - 1.0 / db)
        step = max(1.0, 1.0 / (2 * np.pi * turn)) if turn > 0 else float(w)
        xvs = np.arange(w / 2.0 - 1.5 * dist, w / 2.0 + 1.5 * dist, step)[:600]
        # one (spacing, horizon) for every column: its lookup is one row, broadcast (the
        # same numbers as n equal rows, each element being computed alone)
        r = np.abs(_phase_sum(*lookup(g_db[j:j + 1], g_r[j:j + 1]), xvs, x_shift)) / mass
        k = int(np.argmax(r))
        starts.append((float(r[k]), np.array([g_db[j], g_r[j], xvs[k]])))
    starts.sort(key=lambda t: -t[0])
    # 3. local refinement of all three together (shrinking 5 x 5 x 5 grids), per start
    offs = _refinement_offsets()
    out: list[RowGeometry] = []
    edge = np.array([(hi_db - lo_db) / 23, (hi_r - lo_r) / 11]) / 20.0
    for _, p in starts if interior else starts[:n_results]:
        if len(out) == n_results:
            break
        steps = np.array([(hi_db - lo_db) / 23, (hi_r - lo_r) / 11,
                          max(0.5, 0.05 * np.exp(p[0]) * w * np.exp(p[1]))])
        for _ in range(5):
            cand = p[None, :] + offs * steps[None, :]
            cand[:, 0] = np.clip(cand[:, 0], lo_db, hi_db)
            cand[:, 1] = np.clip(cand[:, 1], lo_r, hi_r)
            # the 125 candidates are 25 (spacing, horizon) pairs, each with 5 columns in a
            # row: their lookup once per pair, repeated (the same numbers, row by row)
            s, d = lookup(cand[::5, 0], cand[::5, 1])
            r = np.abs(_phase_sum(np.repeat(s, 5, axis=0), np.repeat(d, 5, axis=0),
                                  cand[:, 2], x_shift)) / mass
            p = cand[int(np.argmax(r))]
            steps /= 2.0
        if interior and (np.any(p[:2] <= np.array([lo_db, lo_r]) + edge)
                         or np.any(p[:2] >= np.array([hi_db, hi_r]) - edge)):
            continue
        z = complex(resultant(p[:1], p[1:2], p[2:])[0])
        db, yv, xv = float(np.exp(p[0]) * w), float(bottom - np.exp(p[1]) * h), float(p[2])
        d1 = db / (bottom - yv)
        # the rows lie where 2 pi (x - x_v) / d(y) = arg Z (mod 2 pi), i.e. at
        # t = (x - x_v) / (y - y_v) = d1 (arg Z / 2 pi + k)
        t0 = d1 * np.angle(z) / (2 * np.pi)
        t_mid = (w / 2.0 - xv) / (bottom - yv)  # centre row: nearest the image centre
        t0 += d1 * np.round((t_mid - t0) / d1)
        centre = np.array([t0, xv - t0 * yv])
        spacing = np.array([d1, -d1 * yv])
        if curved:
            centre = _bend(small, y, fx, centre, spacing, bands)
        out.append(RowGeometry(centre, spacing, (xv, yv), abs(z) / mass, plant_fraction,
                               (h, w)))
    out.sort(key=lambda g: -g.strength)
    return out


def _refinement_offsets() -> np.ndarray:
    """The local refinement's 5 x 5 x 5 grid of (spacing, horizon, column) steps (125, 3):
    rows ``5 m .. 5 m + 4`` share their spacing and horizon steps and differ in the column
    (``meshgrid``'s last axis varies fastest)."""
    return np.array(np.meshgrid(*[np.linspace(-1, 1, 5)] * 3)).reshape(3, -1).T


def _interpolate(spectra: np.ndarray, i: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``spectra[y, i] (1 - t) + spectra[y, i + 1] t`` for every row y, with ``i`` and
    ``t`` (n, sh): the same gather through flat indices (numpy's fast one-index take
    instead of two broadcast index arrays)."""
    flat = spectra.reshape(-1)
    at = i + np.arange(spectra.shape[0]) * spectra.shape[1]
    return flat[at] * (1 - t) + flat[at + 1] * t


def _phase_sum(s: np.ndarray, d: np.ndarray, xv: np.ndarray, x_shift: float) -> np.ndarray:
    """``sum_y s(y) exp(-2 pi i (x_v - x_shift) / d(y))`` per candidate (n,): ``s`` and
    ``d`` (n, sh), or (1, sh) shared by all ``len(xv)`` candidates."""
    phase = np.exp(-2j * np.pi * (np.asarray(xv, float)[:, None] - x_shift) / d)
    return (s * phase).sum(axis=1)


def estimate_geometry(weights: np.ndarray, **kwargs) -> RowGeometry | None:
    """One pattern: :func:`estimate_geometries` with ``n_results=1`` (None without plants).

    That is the refinement of the strongest start of the coarse search (with ``interior``:
    the first start whose refinement ends inside the search ranges), not necessarily the
    strongest refined pattern: the coarse search ranks starts only roughly, and a weaker
    start can refine to a stronger pattern (crop_row_271, docs/rows.md, "takeover10").  Ask
    :func:`estimate_geometries` for several and take the first (they are sorted by
    strength) to compare refined patterns.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) float plant weights, 0 for soil.
    **kwargs : dict
        Keyword arguments of :func:`estimate_geometries` except ``n_results``.

    Returns
    -------
    RowGeometry or None
        The pattern, or None when none was found.

    Raises
    ------
    ValueError
        As :func:`estimate_geometries` (``spacing_bands``, ``interior``).
    """
    found = estimate_geometries(weights, n_results=1, **kwargs)
    return found[0] if found else None


def _bend(small: np.ndarray, y: np.ndarray, fx: float, centre: np.ndarray,
          spacing: np.ndarray, bands: int) -> np.ndarray:
    """Quadratic centre row from the phase shift of the straight model in each band."""
    sh, sw = small.shape
    x = fx * np.arange(sw) + (fx - 1) / 2.0
    c = np.polyval(centre, y)
    d = np.maximum(np.polyval(spacing, y), 1e-6)
    theta = 2 * np.pi * (x[None, :] - c[:, None]) / d[:, None]
    centred = small - small.mean(axis=1, keepdims=True)
    per_row = (centred * np.exp(1j * theta)).sum(axis=1)
    mass_row = small.sum(axis=1)
    edges = np.linspace(0, sh, bands + 1).astype(int)
    yb, shift, wt = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        if hi <= lo or mass_row[lo:hi].sum() <= 1e-9:
            continue
        z = per_row[lo:hi].sum()
        yb.append(float(y[lo:hi].mean()))
        # a positive phase means the plants sit right of the prediction
        shift.append(float(np.angle(z) / (2 * np.pi)))  # in spacings, in (-1/2, 1/2]
        wt.append(abs(z) / mass_row[lo:hi].sum())
    if len(yb) < 4:
        return centre
    yb_arr, shift_arr, wt_arr = np.array(yb), np.array(shift), np.array(wt)
    # unwrap from the bottom up: neighbouring bands shift by less than half a spacing
    order = np.argsort(-yb_arr, kind="stable")
    shift_arr[order] = np.unwrap(shift_arr[order] * 2 * np.pi) / (2 * np.pi)
    d_b = np.polyval(spacing, yb_arr)
    dx = shift_arr * d_b
    coef = np.polyfit(yb_arr, np.polyval(centre, yb_arr) + dx, 2, w=np.sqrt(wt_arr) + 1e-9)
    return coef
