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

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class RowCurve:
    """One detected crop row, ``x = polyval(coef, y)`` in image pixels.

    Attributes
    ----------
    coef:
        Polynomial coefficients, highest degree first (``numpy.polyval`` order); degree 1 is
        a straight line ``x = a*y + b``.
    y_min, y_max:
        Image rows (pixels) over which the curve was fitted; also the segment drawn.
    support:
        Number of pixels (or points) the fit used; 0 when unknown.
    """

    coef: np.ndarray
    y_min: float
    y_max: float
    support: int = 0

    def __post_init__(self):
        coef = np.atleast_1d(np.asarray(self.coef, dtype=float))
        if coef.ndim != 1 or coef.size < 1 or not np.all(np.isfinite(coef)):
            raise ValueError(f"row polynomial needs finite coefficients, got {self.coef!r}")
        if not (np.isfinite(self.y_min) and np.isfinite(self.y_max)) or self.y_max < self.y_min:
            raise ValueError(f"row support y_min={self.y_min}, y_max={self.y_max} is not a range")
        object.__setattr__(self, "coef", coef)

    @property
    def degree(self) -> int:
        """Polynomial degree (1 = straight line)."""
        return self.coef.size - 1

    def x_at(self, y: np.ndarray | float) -> np.ndarray:
        """Column(s) of the row at image row(s) ``y``; linear continuation outside the support."""
        y = np.asarray(y, dtype=float)
        if self.degree <= 1:
            return np.polyval(self.coef, y)
        lo, hi = self.y_min, self.y_max
        inside = np.clip(y, lo, hi)
        x = np.polyval(self.coef, inside)
        slope = np.polyval(np.polyder(self.coef), inside)
        return x + slope * (y - inside)

    def angle_deg(self, y: float | None = None) -> float:
        """Angle of the row to the image's horizontal axis, degrees in (0, 180).

        90 is a vertical row; rows leaning right at the top (x grows as y falls) are below
        90.  For a curve, the tangent at ``y`` (default: middle of the support).
        """
        y = 0.5 * (self.y_min + self.y_max) if y is None else y
        dxdy = float(np.polyval(np.polyder(self.coef), y)) if self.degree >= 1 else 0.0
        # direction of travel up the image: (dx, dy) = (-dxdy, -1) in image axes (y down);
        # in a y-up frame that is (-dxdy, +1).
        return float(np.degrees(np.arctan2(1.0, -dxdy)))

    def segment(self, n: int = 2) -> np.ndarray:
        """``n`` points (x, y) along the support, shape (n, 2), for drawing."""
        y = np.linspace(self.y_min, self.y_max, n)
        return np.column_stack([self.x_at(y), y])

    @classmethod
    def from_points(cls, x: np.ndarray, y: np.ndarray, degree: int = 1) -> RowCurve:
        """Least-squares polynomial ``x(y)`` through points (pixels); for mapped-back fits."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.shape != y.shape or x.size < degree + 1:
            raise ValueError(f"need at least {degree + 1} matching points, got {x.size}")
        return cls(np.polyfit(y, x, degree), float(y.min()), float(y.max()), int(x.size))


@dataclass(frozen=True)
class Detection:
    """What a detector's ``detect`` returns (CAROLIF and the baselines extend it).

    Attributes
    ----------
    rows:
        Detected rows, sorted left to right at the bottom of their common support.
    image_shape:
        (height, width) of the input image, pixels.
    timings:
        Milliseconds per step, in the order the steps ran.
    mask:
        The binary vegetation mask the detector worked on (ROI / top-view coordinates),
        uint8 0/255, or None.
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

        See :func:`agbot_lite.rows.evaluate.rows_to_columns` for the keyword arguments.
        """
        from agbot_lite.rows.evaluate import rows_to_columns

        return rows_to_columns(self.rows, *self.image_shape, **kwargs)


def sort_rows(rows: list[RowCurve], y: float) -> tuple[RowCurve, ...]:
    """Rows sorted by their column at image row ``y`` (left to right)."""
    return tuple(sorted(rows, key=lambda r: float(r.x_at(y))))
