"""A second look through the image's own camera: the geometry retry and the geometry
takeover (our steps).

Why.  CAROLIF's top view is one fixed quad and one row distance, chosen for crbd-dev's
cameras (:data:`agbot_lite.rows.benchmark.CRBD_BOUNDARY`, 30 px).  On a field seen by
another camera (rows twice as far apart, a heading at an angle to the rows, the horizon
lower) the rows in that top view are too wide, too dense or tilted beyond the slope
window, and the detector finds rows the plants hardly follow, or none.  The image itself
says where its rows converge and how far apart they are
(:func:`agbot_lite.rows.geometry.estimate_geometry`); a top view between the estimated
rows ``-sides`` and ``+sides`` makes the rows vertical and ``(width - 1) / (2 sides)``
working pixels apart whatever the camera was.

The estimate is wrong on some images (a large green patch, very dense rows; docs/rows.md,
"Rows on fields nobody tuned on"), and used on every frame it cost crbd-dev 0.02.  So it is
a retry: only a frame whose rows have a low :func:`~agbot_lite.rows.plant_score.row_confidence`
is detected again through the estimated quad, and the second rows are kept only when the
plants follow them better and they are rows a camera above flat ground can see
(:func:`agbot_lite.rows.plausible.plausible`).  Measured in docs/rows.md, section "camera".

Where the rows are dense (about 20 px apart at the bottom) the clusters of every top view
lock onto another row family: plants of neighbouring rows line up along diagonals too.
The plants' periodicity alone still finds the right pattern there, so the last step
(:func:`take_over_geometry`) returns the straight rows of the image's own geometry instead
of the detector's when the plants follow them clearly better (1.5 times the confidence in
the CRBD settings).  Measured in docs/rows.md, section "takeover10".
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from agbot_lite.rows.base import RowCurve, sort_rows
from agbot_lite.rows.geometry import RowGeometry, estimate_geometries, estimate_geometry
from agbot_lite.rows.plant_score import plant_weights, row_confidence
from agbot_lite.rows.plausible import plausible

#: Where the quad's top edge lies between the horizon (or the image top, if the horizon is
#: above it) and the bottom row: half-way, as in the fixed CRBD quad (its sides meet 318 px
#: above the bottom row, its top edge is 159 px above it).
TOP_FRACTION = 0.5

#: :func:`~agbot_lite.rows.geometry.estimate_geometries` options of the retry's geometry:
#: the candidates spread over three bands of bottom spacing and only patterns inside the
#: search ranges (a maximum on a range's edge is a trend of plants over part of the width,
#: not rows).  Measured in docs/rows.md, section "camera2".
GEOMETRY_OPTIONS: dict = {"spacing_bands": 3, "interior": True}

#: :func:`~agbot_lite.rows.geometry.estimate_geometries` options of the geometry takeover
#: (:func:`take_over_geometry`): as :data:`GEOMETRY_OPTIONS`, the bottom spacing searched down
#: to 4 % of the width (13 px at 320: dense rows, e.g. crop_row_271's 23 px, lie too near the
#: default 6 % edge to be refined there) and the strongest of three refined patterns, not the
#: first one refined (the coarse search ranks them only roughly).  Measured in docs/rows.md,
#: section "takeover10".
TAKEOVER_OPTIONS: dict = {"spacing_bands": 3, "interior": True, "bottom_spacing": (0.04, 0.5),
                          "n_results": 3}


def geometry_quad(geometry: RowGeometry, sides: float = 1.6,
                  top_fraction: float = TOP_FRACTION) -> np.ndarray:
    """Top-view quad (TL, TR, BR, BL; input pixels, float (4, 2)) from an image's geometry.

    Parameters
    ----------
    geometry : RowGeometry
        The image's row pattern (:func:`agbot_lite.rows.geometry.estimate_geometry`).
    sides : float, default=1.6
        The quad's sides are the pattern's straight rows ``-sides`` and ``+sides`` (row
        spacings from the central row), through its vanishing point.
    top_fraction : float, default=TOP_FRACTION
        The top edge lies this fraction of the way from ``max(0, horizon)`` down to the
        bottom row, in (0, 1).

    Returns
    -------
    numpy.ndarray
        (4, 2) corners; they may lie outside the image (the warp fills with black, which
        segments as soil).
    """
    if not (np.isfinite(sides) and sides > 0):
        raise ValueError(f"sides must be a finite number > 0, got {sides!r}")
    if not (np.isfinite(top_fraction) and 0 < top_fraction < 1):
        raise ValueError(f"top_fraction must be in (0, 1), got {top_fraction!r}")
    bottom = float(geometry.image_shape[0] - 1)
    start = min(max(0.0, geometry.horizon), bottom - 1.0)
    top = start + top_fraction * (bottom - start)
    return geometry.boundary_points(top=top, rows_each_side=sides)


def retry_view(detector, weights: np.ndarray) -> tuple[RowGeometry | None, np.ndarray | None,
                                                      float | None]:
    """The image's own top view as the geometry retry builds it: one place, so the retry,
    the widgets and the notebooks show the same quad.

    Parameters
    ----------
    detector : Carolif
        The detector whose ``geometry_retry_sides`` and ``top_view_size`` are used.
    weights : numpy.ndarray
        (H, W) plant weights of the image (:func:`~agbot_lite.rows.plant_score.plant_weights`).

    Returns
    -------
    geometry : RowGeometry or None
        :func:`~agbot_lite.rows.geometry.estimate_geometry` with :data:`GEOMETRY_OPTIONS`;
        None without plants.
    quad : numpy.ndarray or None
        (4, 2) :func:`geometry_quad` of it, ``geometry_retry_sides`` rows each side, input
        pixels; None without a geometry.
    row_distance : float or None
        The rows' distance in that top view,
        :meth:`~agbot_lite.rows.geometry.RowGeometry.top_view_row_distance` (working
        pixels); None without a geometry.
    """
    sides = float(detector.geometry_retry_sides)
    geometry = estimate_geometry(weights, **GEOMETRY_OPTIONS)
    if geometry is None:
        return None, None, None
    return (geometry, geometry_quad(geometry, sides),
            geometry.top_view_row_distance(int(detector.top_view_size[0]), sides))


def retry_geometry(detector, result, rgb: np.ndarray, weights: np.ndarray | None = None,
                   frame: dict | None = None):
    """``Carolif(geometry_retry_below=...)``'s step: ``result`` or, if better, the rows of a
    second run through the image's own top view (module docstring).

    The second run has every setting of ``detector`` except ``boundary_points`` (the
    :func:`geometry_quad` of the image's :func:`~agbot_lite.rows.geometry.estimate_geometry`
    (with :data:`GEOMETRY_OPTIONS`),
    ``detector.geometry_retry_sides`` rows each side), ``row_distance`` (that top view's,
    ``(width - 1) / (2 sides)``) and no further retries.  Its rows are kept when their
    confidence is higher than ``result``'s, they are at least two and
    :func:`~agbot_lite.rows.plausible.plausible`.  No geometry (no plants), or a quad the
    front end refuses (degenerate corners), keeps ``result``.  Either way the returned
    result's timings are ``result``'s plus ``"geometry_retry"``, the whole second look's
    milliseconds.

    Parameters
    ----------
    detector : Carolif
        The detector that found ``result``.
    result : CarolifResult
        Its result on ``rgb``.
    rgb : numpy.ndarray
        The uint8 (H, W, 3) RGB image.
    weights : numpy.ndarray, optional
        ``plant_weights(rgb)`` (H, W) if already computed.
    frame : dict or None, default=None
        The first run's per-frame work (``Carolif._detect``), shared with the second run
        (it looks at the same image through another quad); None: it computes its own.

    Returns
    -------
    CarolifResult
    """
    t0 = time.perf_counter()
    _, quad, row_distance = retry_view(detector, plant_weights(rgb) if weights is None else weights)
    second = None
    if quad is not None:
        params = detector.get_params()
        params.update(boundary_points=quad.tolist(), retry_below=0.0, geometry_retry_below=0.0,
                      geometry_takeover=None, row_distance=row_distance)
        try:
            other = type(detector)(**params)
        except ValueError:  # corners the front end refuses (collinear, far outside): no retry
            other = None
        if other is not None:
            second = other._detect(rgb, "rgb", {} if frame is None else frame)
    timings = {**result.timings, "geometry_retry": (time.perf_counter() - t0) * 1e3}
    if (second is not None and len(second.rows) >= 2 and second.confidence > result.confidence
            and plausible(list(second.rows), rgb.shape[:2])):
        return replace(second, timings=timings)
    return replace(result, timings=timings)


def takeover_rows(weights: np.ndarray) -> tuple[list[RowCurve], float]:
    """The rows -1, 0, 1 of the image's own geometry and how well the plants follow them.

    The strongest pattern of :func:`~agbot_lite.rows.geometry.estimate_geometries` with
    :data:`TAKEOVER_OPTIONS`, as straight lines through its vanishing point over the whole
    image height (:meth:`~agbot_lite.rows.geometry.RowGeometry.rows`).

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) plant weights of the image (:func:`~agbot_lite.rows.plant_score.plant_weights`).

    Returns
    -------
    rows : list of RowCurve
        Three rows in image pixels, or [] when the plants show no pattern or its rows are
        not :func:`~agbot_lite.rows.plausible.plausible`.
    confidence : float
        Their :func:`~agbot_lite.rows.plant_score.row_confidence` (0 without rows).
    """
    found = estimate_geometries(weights, **TAKEOVER_OPTIONS)
    if not found:
        return [], 0.0
    rows = found[0].rows()
    if not plausible(rows, weights.shape):
        return [], 0.0
    return rows, float(row_confidence(weights, rows))


# (detector and result are a Carolif and its CarolifResult, not annotated, as in
# retry_geometry: rows.carolif imports this module, and the layer contract forbids the cycle
# that importing them for the annotations would make)
def take_over_geometry(detector, result, rgb: np.ndarray, weights: np.ndarray | None = None,
                       frame: dict | None = None):
    """``Carolif(geometry_takeover=...)``'s step: ``result``, or the image's own geometry rows
    (:func:`takeover_rows`) when the plants follow those clearly better.

    Why: where the clusters lock onto another row family (dense rows, a camera the fixed
    top view does not suit) every retry through a top view fails too, while the plants'
    periodicity alone still finds the rows.  Only a frame whose rows have a confidence in
    [``detector.min_confidence``, ``detector.geometry_takeover_below``) is looked at: a
    frame without rows has no wrong row family to replace (and a field edge or green blobs
    give the geometry a pattern of nothing), and a confident frame does not pay the
    geometry search (about 25 ms).  The geometry's rows replace ``result``'s when their
    :func:`~agbot_lite.rows.plant_score.row_confidence` is at least
    ``detector.geometry_takeover`` times ``result``'s (so at least
    ``detector.min_confidence`` too) and they are
    :func:`~agbot_lite.rows.plausible.plausible`; a frame the plant-structure gate refused
    (noise), or whose top view held fewer plant points than ``detector.min_cluster_size``
    (bare soil), is never taken over.  The returned result's timings get "takeover" (ms)
    whenever the geometry was searched, and ``taken_over`` is True when its rows are the
    geometry's; every other field (clusters, working-image rows, ...) is still the
    detector's own run.

    Parameters
    ----------
    detector : Carolif
        The detector that found ``result``.
    result : CarolifResult
        Its result on ``rgb`` (after its retries).
    rgb : numpy.ndarray
        The uint8 (H, W, 3) RGB image.
    weights : numpy.ndarray or None, default=None
        ``plant_weights(rgb)`` (H, W) if already computed.
    frame : dict or None, default=None
        The per-frame work of ``Carolif._detect`` (its plant weights are used when
        ``weights`` is None); None: computed here.

    Returns
    -------
    CarolifResult
    """
    ratio = detector.geometry_takeover
    if (ratio is None
            or not detector.min_confidence <= result.confidence < detector.geometry_takeover_below
            or result.structure < detector.min_structure  # (nan: the gate is off)
            # a frame with too few plant points for one cluster has no row family to miss
            # (bare soil's few specks make a strong pattern of nothing)
            or result.n_points < detector.min_cluster_size):
        return result
    t0 = time.perf_counter()
    if weights is None:
        weights = (frame or {}).get("weights")
        weights = plant_weights(rgb) if weights is None else weights
    rows, confidence = takeover_rows(weights)
    timings = {**result.timings, "takeover": (time.perf_counter() - t0) * 1e3}
    # (ratio >= 1 and result.confidence >= min_confidence: the rows pass min_confidence too)
    if len(rows) >= 2 and confidence >= ratio * result.confidence:
        return replace(result, rows=sort_rows(rows, float(rgb.shape[0] - 1)),
                       confidence=confidence, reason="", timings=timings, taken_over=True)
    return replace(result, timings=timings)
