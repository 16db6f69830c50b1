"""What every crop-row detector returns: rows as curves ``x = f(y)`` in image coordinates.

All detectors of this package (CAROLIF, Hough, sliding window, cluster + least squares)
describe each detected crop row by a polynomial giving the column ``x`` (pixels, 0 = left)
as a function of the image row ``y`` (pixels, 0 = top), in the coordinates of the image that
was passed to ``detect`` (not of a cropped or warped ROI).  ``x`` as a function of ``y``
rather than the other way round because crop rows run roughly vertically in a forward
looking camera: a vertical line has no finite slope ``dy/dx`` but a perfectly fine
``dx/dy = 0``.

The curve was supported by image rows ``y_min .. y_max`` (where its pixels were); outside
that range :meth:`RowCurve.x_at` continues it along its tangent, so a quadratic does not
run away when a row is extended to the full image height.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np


def _finite(value) -> bool:
    """``numpy.isfinite`` of a row bound: ``math.isfinite`` for Python floats and ints (and
    numpy's float64, a float), numpy's own test for anything else."""
    if isinstance(value, float | int):
        return math.isfinite(value)
    return bool(np.isfinite(value))


def _polyval(coef: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``numpy.polyval(coef, y)`` for a float array ``y``: its Horner scheme from
    ``0 * y``, operation for operation, in place in one new array instead of a new array
    per coefficient and a ``zeros_like`` start (speed; the same values, bit for bit)."""
    out = y * 0.0
    out += coef[0]
    for c in coef[1:]:
        out *= y
        out += c
    return out


def _polyval_float(coef: tuple[float, ...], y: float) -> float:
    """``numpy.polyval(coef, y)`` for one float ``y``, the same operations on Python
    floats (IEEE doubles, as numpy's float64 scalars)."""
    out = y * 0.0
    out += coef[0]
    for c in coef[1:]:
        out = out * y + c
    return out


@dataclass(frozen=True)
class RowCurve:
    """One detected crop row, ``x = polyval(coef, y)`` in image pixels.

    Parameters
    ----------
    coef : array_like of float
        Polynomial coefficients, shape ``(degree + 1,)``, highest degree first
        (``numpy.polyval`` order); degree 1 is a straight line ``x = a*y + b`` (x and y in
        pixels).  Stored as a read-only float ``numpy.ndarray`` copy (a scalar becomes
        shape (1,)).
    y_min, y_max : float
        Image rows (pixels) over which the curve was fitted; also the segment drawn.
    support : int, default=0
        Number of pixels (or points) the fit used; 0 when unknown.

    Raises
    ------
    ValueError
        ``coef`` not a non-empty 1-D array of finite numbers, or ``y_min``, ``y_max`` not
        finite with ``y_min <= y_max``.
    """

    coef: np.ndarray
    y_min: float
    y_max: float
    support: int = 0

    def __post_init__(self):
        # a read-only copy: the caches below (columns, Python floats, derivative) must not
        # go stale when the caller's array changes, nor through row.coef
        coef = np.array(self.coef, dtype=float, ndmin=1)
        coef.flags.writeable = False
        # (the array method and math.isfinite: the same tests without numpy's dispatch on
        # every curve built, about 25 per frame)
        if coef.ndim != 1 or coef.size < 1 or not np.isfinite(coef).all():
            raise ValueError(f"row polynomial needs finite coefficients, got {self.coef!r}")
        if not (_finite(self.y_min) and _finite(self.y_max)) or self.y_max < self.y_min:
            raise ValueError(f"row support y_min={self.y_min}, y_max={self.y_max} is not a range")
        object.__setattr__(self, "coef", coef)

    @property
    def degree(self) -> int:
        """Polynomial degree (1 = straight line)."""
        return self.coef.size - 1

    def x_at(self, y: np.ndarray | float) -> np.ndarray:
        """Column(s) of the row at image row(s) ``y``; linear continuation outside the support.

        Parameters
        ----------
        y : float or numpy.ndarray
            Image row(s), pixels (0 = top), any shape.

        Returns
        -------
        numpy.ndarray
            Columns in pixels, the shape of ``y`` (a numpy float for a scalar ``y``).
        """
        y = np.asarray(y, dtype=float)
        if y.ndim == 0:  # one image row (sorting, centre tests): in Python floats
            return np.float64(self._x_at_scalar(float(y)))
        if self.degree <= 1:
            return _polyval(self.coef, y)
        lo, hi = self.y_min, self.y_max
        inside = np.clip(y, lo, hi)
        x = _polyval(self.coef, inside)
        slope = _polyval(self._derivative(), inside)
        return x + slope * (y - inside)

    def _x_at_scalar(self, y: float) -> float:
        """:meth:`x_at` of one float ``y``: numpy.polyval's operations on Python floats
        (IEEE doubles, as numpy's float64 scalars), without its array set-up (speed:
        rows are evaluated at one image row thousands of times per frame)."""
        coef = self._floats("_coef_floats", self.coef)
        if self.degree <= 1:
            return _polyval_float(coef, y)
        # numpy.clip of a scalar, as its C loop decides (NaN kept, ties to the bound)
        above = y if (y != y or y > self.y_min) else self.y_min
        inside = above if (above != above or above < self.y_max) else self.y_max
        x = _polyval_float(coef, inside)
        slope = _polyval_float(self._floats("_polyder_floats", self._derivative()), inside)
        return x + slope * (y - inside)

    def _floats(self, name: str, values: np.ndarray) -> tuple[float, ...]:
        """``values`` as a tuple of Python floats, kept on the curve under ``name``."""
        cached = self.__dict__.get(name)
        if cached is None:
            cached = tuple(values.tolist())
            object.__setattr__(self, name, cached)
        return cached

    def _columns(self, height: int) -> np.ndarray:
        """``x_at(numpy.arange(height, dtype=float))``, kept on the curve (read-only) for the
        last ``height`` asked: :func:`rows_to_columns` evaluates the same rows over the image
        again and again within a frame (the seed loop's stop tests, the refinement's start,
        the confidence, the plausibility and alias tests: 9 calls per curved frame, about 4
        distinct row sets), and a curve's columns do not change (speed; the same values)."""
        cached = self.__dict__.get("_columns_cache")
        if cached is None or cached[0] != height:
            columns = self.x_at(np.arange(height, dtype=float))
            columns.flags.writeable = False
            cached = (height, columns)
            object.__setattr__(self, "_columns_cache", cached)
        return cached[1]

    def _derivative(self) -> np.ndarray:
        """``numpy.polyder(coef)``, computed once per curve (rows are evaluated many times:
        following, merging, sorting, scoring)."""
        derivative = self.__dict__.get("_polyder")
        if derivative is None:
            derivative = np.polyder(self.coef)
            object.__setattr__(self, "_polyder", derivative)
        return derivative

    def angle_deg(self, y: float | None = None) -> float:
        """Angle of the row to the image's horizontal axis, degrees in (0, 180).

        90 is a vertical row; rows leaning right at the top (x grows as y falls) are below
        90.  For a curve, the tangent at ``y`` (default: middle of the support).

        Parameters
        ----------
        y : float or None, default=None
            Image row (pixels) of the tangent; None = ``(y_min + y_max) / 2``.

        Returns
        -------
        float
            Degrees in (0, 180).
        """
        y = 0.5 * (self.y_min + self.y_max) if y is None else y
        dxdy = (_polyval_float(self._floats("_polyder_floats", self._derivative()), float(y))
                if self.degree >= 1 else 0.0)
        # direction of travel up the image: (dx, dy) = (-dxdy, -1) in image axes (y down);
        # in a y-up frame that is (-dxdy, +1).
        return float(np.degrees(np.arctan2(1.0, -dxdy)))

    def segment(self, n: int = 2) -> np.ndarray:
        """``n`` points (x, y) along the support, shape (n, 2), for drawing.

        Parameters
        ----------
        n : int, default=2
            Number of points, evenly spaced from ``y_min`` to ``y_max``.

        Returns
        -------
        numpy.ndarray
            Shape (n, 2), (x, y) pixels.
        """
        y = np.linspace(self.y_min, self.y_max, n)
        return np.column_stack([self.x_at(y), y])

    @classmethod
    def from_points(cls, x: np.ndarray, y: np.ndarray, degree: int = 1) -> RowCurve:
        """Least-squares polynomial ``x(y)`` through points (pixels); for mapped-back fits.

        Parameters
        ----------
        x, y : numpy.ndarray
            Columns and image rows of the points, pixels, one shape ``(n,)``.
        degree : int, default=1
            Polynomial degree.

        Returns
        -------
        RowCurve
            Support ``y.min() .. y.max()``, ``support = n``.

        Raises
        ------
        ValueError
            ``x`` and ``y`` of different shapes, or fewer than ``degree + 1`` points.
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.shape != y.shape or x.size < degree + 1:
            raise ValueError(f"need at least {degree + 1} matching points, got {x.size}")
        return cls(np.polyfit(y, x, degree), float(y.min()), float(y.max()), int(x.size))


@dataclass(frozen=True)
class Detection:
    """What a detector's ``detect`` returns (CAROLIF and the baselines extend it).

    Parameters
    ----------
    rows : tuple of RowCurve
        Detected rows in input-image pixels, sorted left to right by their column at the
        bottom image row (``height - 1``; :func:`sort_rows`).
    image_shape : tuple of int
        (height, width) of the input image, pixels.
    timings : dict of str to float, default={}
        Milliseconds per step, in the order the steps ran.
    mask : numpy.ndarray or None, default=None
        The binary vegetation mask the detector worked on (ROI / top-view coordinates),
        (h, w) uint8 0/255, or None.
    """

    rows: tuple[RowCurve, ...]
    image_shape: tuple[int, int]
    timings: dict[str, float] = field(default_factory=dict)
    mask: np.ndarray | None = None

    @property
    def total_ms(self) -> float:
        """Sum of the per-step timings, milliseconds."""
        return float(sum(self.timings.values()))

    def columns(self, **kwargs) -> np.ndarray:
        """The three rows nearest the image centre as a (height, 3) ``.tmg`` array.

        Parameters
        ----------
        **kwargs : dict
            ``y_ref`` and ``extrapolate`` of :func:`rows_to_columns`.

        Returns
        -------
        numpy.ndarray
            Shape (height, 3), pixels, NaN where a row is missing.
        """
        return rows_to_columns(self.rows, *self.image_shape, **kwargs)


def sort_rows(rows: list[RowCurve], y: float) -> tuple[RowCurve, ...]:
    """Rows sorted by their column at image row ``y`` (left to right).

    Parameters
    ----------
    rows : list of RowCurve
        Rows in one image's coordinates.
    y : float
        Image row (pixels) at which the columns are compared.

    Returns
    -------
    tuple of RowCurve
        The same rows, left to right (a stable sort: ties keep their order).
    """
    return tuple(sorted(rows, key=lambda r: float(r.x_at(y))))


def rows_to_columns(
    rows: Sequence[RowCurve],
    height: int,
    width: int,
    *,
    y_ref: float | None = None,
    extrapolate: bool = True,
) -> np.ndarray:
    """Three adjacent detected rows nearest the image centre, one column per image row.

    Parameters
    ----------
    rows : sequence of RowCurve
        Detected rows in image coordinates (any order).
    height, width : int
        Image size, pixels.
    y_ref : float or None, default=None
        Image row at which rows are ordered and "nearest the centre" is judged; None = the
        bottom row ``height - 1`` (every ``.crp`` ground truth reaches the bottom).
    extrapolate : bool, default=True
        With exactly two detected rows, add the third one spacing further out on the side
        that keeps the middle row nearest the centre (``2 x_L - x_R`` or ``2 x_R - x_L`` per
        image row).  With False, or with a single row, missing rows are NaN.

    Returns
    -------
    numpy.ndarray
        Shape (height, 3), absolute columns (pixels) of rows -1, 0, +1 in every image row:
        the ``.tmg`` form.  NaN where a row is missing (scores 0 in
        :func:`~agbot_lite.rows.evaluate.crda`).

    Raises
    ------
    ValueError
        ``height`` or ``width`` below 1.
    """
    if height < 1 or width < 1:
        raise ValueError(f"image size must be positive, got {height}x{width}")
    y_ref = float(height - 1) if y_ref is None else float(y_ref)
    out = np.full((height, 3), np.nan)
    if len(rows) == 0:
        return out
    # each row's column at y_ref once, for the order and the centre test (stable sort by
    # the same keys: the same order)
    keyed = sorted(((float(r.x_at(y_ref)), i) for i, r in enumerate(rows)),
                   key=lambda pair: pair[0])
    order = [rows[i] for _, i in keyed]
    x_ref = np.array([x for x, _ in keyed])
    centre = width / 2.0
    if len(order) >= 3:
        middles = np.arange(1, len(order) - 1)
        m = int(middles[np.argmin(np.abs(x_ref[middles] - centre))])
        # only the three rows returned are evaluated over the image, each once per curve
        # (RowCurve._columns; speed)
        return np.column_stack([r._columns(height) for r in order[m - 1 : m + 2]])
    if len(order) == 1:
        out[:, 1] = order[0]._columns(height)
        return out
    left, right = (r._columns(height) for r in order)
    if not extrapolate:
        side = 1 if abs(x_ref[0] - centre) <= abs(x_ref[1] - centre) else 0
        out[:, side] = left
        out[:, side + 1] = right
        return out
    if abs(x_ref[0] - centre) <= abs(x_ref[1] - centre):  # left one is the middle row
        return np.column_stack([2 * left - right, left, right])
    return np.column_stack([left, right, 2 * right - left])


def rows_distance(a: np.ndarray | None, b: np.ndarray | None, min_rows: int = 10) -> float:
    """Mean distance of two (H, 3) ``.tmg``-form row sets, in row spacings of ``b``.

    Over the image rows where both are finite, ``|a - b| / d_b`` averaged over the three
    rows, with ``d_b`` half the distance of ``b``'s outer rows; ``inf`` when either is None
    or fewer than ``min_rows`` image rows are finite in both (nothing to compare).  ``a``
    and ``b`` are :func:`rows_to_columns` output.  Used by ``Carolif(same_rows=...)`` to
    tell seeds whose followed rows coincide.

    Parameters
    ----------
    a : numpy.ndarray or None
        (H, 3) columns in pixels of rows -1, 0, 1 per image row, NaN where a row is absent.
    b : numpy.ndarray or None
        (H, 3) the same for the rows compared against; its spacing is the unit.
    min_rows : int, default=10
        Fewest image rows finite in both for a finite answer.

    Returns
    -------
    float
        Mean distance in row spacings of ``b``; ``inf`` when there is nothing to compare.
    """
    if a is None or b is None:
        return float("inf")
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape != b.shape:
        raise ValueError(f"rows_distance: a and b must be (H, 3) .tmg-form arrays of one "
                         f"shape, got {a.shape} and {b.shape}")
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if int(ok.sum()) < min_rows:
        return float("inf")
    d = np.maximum(np.abs(b[ok, 2] - b[ok, 0]) / 2.0, 1e-9)
    return float(np.mean(np.abs(a[ok] - b[ok]) / d[:, None]))
