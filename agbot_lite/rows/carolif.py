"""CAROLIF: clustering-based robust line fitting for crop rows (thesis §3.2-3.3, Algorithm 1).

The idea in one paragraph: after segmentation, crop rows are long dense streaks of plant
pixels and weeds are scattered blobs between them.  A density-based clusterer (HDBSCAN)
turns each streak into one cluster and leaves most weed pixels unclustered ("noise").  Two
checks that use what we know about fields clean up the rest: rows are a known distance
apart, so of two clusters closer than that the smaller, shorter one is a weed patch; and a
row seen through the (top-view) camera runs roughly vertically, so a fitted line tilted
outside a slope window [70°, 110°] is rejected.  Each surviving cluster gets a robust line
(RANSAC) ``x = a y + b``, which ignores weed pixels that still stuck to the cluster.

Steps (Algorithm 1), each timed in :attr:`CarolifResult.timings` (milliseconds):

``warp``
    crop the region of interest (ROI) or, given four boundary points, warp that quadrilateral
    to a top view (eq. 3.1-3.6, ``cv2.getPerspectiveTransform`` / ``cv2.warpPerspective``).
``segment``
    ExG (eq. 3.7-3.9) scaled to 0-255, Otsu's threshold, a 3x3 opening and closing.  A floor
    on ExG (``min_exg``) keeps a plant-free image from being split in two by Otsu.
``cluster``
    HDBSCAN on the foreground pixel coordinates; while fewer clusters than ``min_rows`` are
    found, drop the points with the highest GLOSH outlier scores (``outlier_scores_``) and
    cluster again, at most ``max_iterations`` times.
``filter``
    of two clusters whose mean columns are closer than ``(1 - row_distance_tolerance) *
    row_distance``, delete the one that is both smaller and shorter (else the other).
``fit``
    RANSAC (``sklearn.linear_model.RANSACRegressor``) of x on y per cluster, or of x on
    (y, y^2) with ``curved=True``; then the slope window.
``map``
    map the rows back into the input image's coordinates (inverse homography).

Our additions (off in the thesis's configuration): ``extend`` follows each row through the
whole image (curved rows), ``refine`` fits three adjacent rows jointly, and ``hypotheses``
repeats the random steps with several RANSAC seeds and keeps the rows with the highest
:func:`agbot_lite.rows.plant_score.row_confidence` (``select``; the seed loop and the
refinement of each seed's rows are :mod:`agbot_lite.rows.hypotheses`).  The front end these steps
share with the baselines is :mod:`agbot_lite.rows.frontend`; the fit step's RANSAC and the
row following are :mod:`agbot_lite.rows.cluster_rows`; the joint model is
:mod:`agbot_lite.rows.refine`.

Speed.  The thesis spends over 90 % of its 108 ms in HDBSCAN on every foreground pixel.
Here the mask is first reduced by ``downscale`` (``cv2.resize`` with area averaging, a cell
is foreground when at least half of it is), so HDBSCAN sees ``downscale**2`` times fewer
points, and coarser cells are taken until at most ``max_points`` remain;
``min_cluster_size`` is given in full-resolution pixels (the thesis's unit) and divided by
the pixels per point, so the clusters mean the same thing.  HDBSCAN runs with a
KD-tree Prim's algorithm on one core (no worker pool start-up per frame), and RANSAC gets a
pixel residual threshold instead of sklearn's median-absolute-deviation default.
:meth:`Carolif.reference` builds the plain appendix-style configuration (every pixel,
default HDBSCAN and RANSAC) that the benchmark compares against.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from agbot_lite.rows import hypotheses as seed_loop
from agbot_lite.rows.base import Detection, RowCurve, sort_rows
from agbot_lite.rows.cluster_rows import band_sums, full_resolution_clusters, ransac_row
from agbot_lite.rows.frontend import (
    FRONT_END_RULES,
    check_params,
    choice,
    flag,
    mask_points,
    number,
    segment_mask,
    working_view,
)
from agbot_lite.rows.perspective import BEND_GRID
from agbot_lite.rows.plant_score import MIN_CONFIDENCE, plant_weights, row_confidence
from agbot_lite.rows.refine import refine_sums
from agbot_lite.rows.structure import MIN_STRUCTURE, plant_coherence
from agbot_lite.vision.checks import to_rgb
from agbot_lite.vision.vegetation import MIN_EXG


@dataclass(frozen=True)
class CarolifResult(Detection):
    """Output of :meth:`Carolif.detect`; all intermediates of Algorithm 1.

    Coordinates in ``clusters``, ``noise``, ``deleted`` and ``work_rows`` are (x, y) pixels
    of the *working* image (the cropped ROI or the top view, ``work_image``); ``rows`` are in
    the input image's coordinates.  ``homography`` maps input-image pixels to working pixels.

    Parameters
    ----------
    rows : tuple of RowCurve
        As in :class:`~agbot_lite.rows.base.Detection`: the rows found, input-image pixels.
    image_shape : tuple of int
        (height, width) of the input image, pixels.
    timings : dict of str to float, default={}
        Milliseconds per step of Algorithm 1, in the order the steps ran.
    mask : numpy.ndarray or None, default=None
        The binary vegetation mask of the working image, (h, w) uint8 0/255.
    work_image : numpy.ndarray or None, default=None
        The cropped / warped colour image, (h, w, 3) uint8 RGB.
    homography : numpy.ndarray, default=np.eye(3)
        (3, 3) matrix mapping input-image pixels to working pixels (identity without
        a ROI or top view; a translation for a ROI).
    clusters : tuple of numpy.ndarray, default=()
        Points (n_i, 2) of every cluster that survived the row-distance check.
    deleted : tuple of numpy.ndarray, default=()
        Points of the clusters the row-distance check removed.
    noise : numpy.ndarray, default=np.zeros((0, 2))
        Points HDBSCAN labelled as noise or the outlier iteration dropped, (n, 2).
    work_rows : tuple of RowCurve, default=()
        Fitted rows in working coordinates, after the slope window.
    rejected_rows : tuple of RowCurve, default=()
        Fitted rows the slope window removed (working coordinates).
    iterations : int, default=0
        Outlier-removal re-clusterings that were needed (0 in the easy case).
    n_points : int, default=0
        Foreground points of the mask at ``downscale`` (before ``max_points``).
    seed_rows : tuple of RowCurve, default=()
        With ``refine=True``: the rows (image coordinates) before the joint refinement,
        i.e. what the thesis's steps (and the curved extension) found; else ().
    hypothesis_scores : tuple of float, default=()
        With ``hypotheses > 1``: :func:`agbot_lite.rows.plant_score.row_confidence` of each
        seed's rows (the highest won); else ().
    confidence : float, default=0.0
        :func:`agbot_lite.rows.plant_score.row_confidence` of the rows found (before the
        ``min_confidence`` gate), in [0, 1]; 0 with fewer than two rows.
    reason : str, default=''
        Why ``rows`` is empty ('' when rows were found).
    seeds_skipped : int, default=0
        Of the ``hypotheses`` seeds, how many the seed loop's stops left unrefined or unrun
        (``same_rows``, ``stop_moved``, ``stop_confidence``); 0 without them.
    structure : float, default=nan
        :func:`agbot_lite.rows.structure.plant_coherence` of the input image's plant
        weights (the ``min_structure`` gate's statistic); nan with the gate off.
    taken_over : bool, default=False
        True when ``rows`` are the image's own geometry rows of the ``geometry_takeover``
        step (:func:`agbot_lite.rows.camera.take_over_geometry`), not the detector's; every
        other field is then still the detector's own run.
    """

    work_image: np.ndarray | None = None
    homography: np.ndarray = field(default_factory=lambda: np.eye(3))
    clusters: tuple[np.ndarray, ...] = ()
    deleted: tuple[np.ndarray, ...] = ()
    noise: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    work_rows: tuple[RowCurve, ...] = ()
    rejected_rows: tuple[RowCurve, ...] = ()
    iterations: int = 0
    n_points: int = 0
    seed_rows: tuple[RowCurve, ...] = ()
    hypothesis_scores: tuple[float, ...] = ()
    confidence: float = 0.0
    reason: str = ""
    seeds_skipped: int = 0
    structure: float = float("nan")
    taken_over: bool = False


#: The keyword arguments of :func:`agbot_lite.rows.joint.fit_rows` that
#: ``Carolif(joint_options=...)`` may set, each with its rule (the refinement passes the
#: model, the observed rows, the degrees and the rows -2..2 itself).
JOINT_OPTION_RULES = {
    "fractions": lambda v: None if (isinstance(v, tuple | list) and len(v) > 0 and all(
        number(0, 1, lo_open=True)(f) is None for f in v)) else (
        "a non-empty tuple of window half-widths in (0, 1] (row spacings)"),
    "row_step": number(1, integer=True, unit="image rows"),
    "spacing_floor": number(0, lo_open=True, unit="pixels"),
    "tukey": number(0, lo_open=True, unit="row spacings of at least spacing_floor px"),
    "whole_windows": flag(),
}


def _joint_options(value) -> str | None:
    """Rule for ``joint_options``: None or a dict of :data:`JOINT_OPTION_RULES` entries."""
    if value is None:
        return None
    if not isinstance(value, dict):
        return "None or a dict"
    for key, option in value.items():
        if key not in JOINT_OPTION_RULES:
            return (f"a dict with keys from {', '.join(JOINT_OPTION_RULES)} (keyword arguments "
                    f"of rows.joint.fit_rows), not {key!r}")
        problem = JOINT_OPTION_RULES[key](option)
        if problem is not None:
            return f"a dict whose {key!r} is {problem}"
    return None


def _retry_scale(value) -> str | None:
    """Rule for ``retry_scale``: a number in (0, 1) or a non-empty tuple of them."""
    rule = number(0, 1, lo_open=True, hi_open=True)
    values = value if isinstance(value, tuple | list) else (value,)
    if len(values) > 0 and all(rule(v) is None for v in values):
        return None
    return "a finite number in (0, 1) or a non-empty tuple of them"


def _relax_fractions(value) -> str | None:
    """Rule for ``relax_fractions``: a non-empty tuple of numbers in (0, 1]."""
    rule = number(0, 1, lo_open=True)
    if isinstance(value, tuple | list) and len(value) > 0 and all(rule(v) is None
                                                                  for v in value):
        return None
    return "a non-empty tuple of numbers in (0, 1] (row spacings)"


class Carolif:
    """CAROLIF crop-row detector (thesis Algorithm 1), scikit-learn style.

    Parameters
    ----------
    roi : tuple of int or None, default=None
        (x0, y0, x1, y1) pixels of the input image to work in; None = the whole image.
        Ignored when ``boundary_points`` are given.
    boundary_points : array-like of shape (4, 2) or None, default=None
        Four (x, y) input-image points, top-left, top-right, bottom-right, bottom-left, of a
        ground quadrilateral whose sides follow the crop rows; it is warped to a
        ``top_view_size`` rectangle so the rows become parallel (fig. 3.2).
    top_view_size : tuple of int, default=(160, 120)
        (width, height) of the top view, pixels.
    min_cluster_size : int, default=50
        HDBSCAN's smallest cluster, in full-resolution working pixels (table 3.1: 50-200).
    min_samples : int or None, default=None
        HDBSCAN's density smoothing (full-resolution pixels); None = ``min_cluster_size``
        as in HDBSCAN's own default.
    min_rows : int, default=3
        Fewest clusters expected in the ROI; fewer triggers the outlier iteration.
    row_distance : float, default=25.0
        Expected distance between adjacent rows in working pixels (table 3.1: 15-30 for
        the 120x80 ROI).
    row_distance_tolerance : float, default=0.3
        Clusters closer than ``(1 - tolerance) * row_distance`` are duplicates (thesis: 0.3).
    slope_window : tuple of float, default=(70.0, 110.0)
        Allowed row angle to the horizontal, degrees, in working coordinates.
    ransac_threshold : float, 'auto' or None, default='auto'
        RANSAC's inlier residual, working pixels; ``"auto"`` = a quarter of the row
        distance (about a row's half-width); None = sklearn's default (MAD of x).
    curved : bool, default=False
        Curved rows (our option, not in the thesis): each cluster's straight RANSAC line is
        only the seed; the row is followed through the whole image and refitted as a
        robust (RANSAC) quadratic ``x = a y^2 + b y + c``
        (:func:`~agbot_lite.rows.cluster_rows.extend_rows`); followed rows that land on one
        crop row are merged (:func:`~agbot_lite.rows.cluster_rows.merge_duplicate_rows`).
        The curvature is fitted on the followed rows, not on the ROI cluster: a short
        cluster pins it down poorly, and it matters most above the ROI (measurements:
        ``docs/rows.md``).
    extend : bool or None, default=None
        Follow and refit rows through the whole image; None (default) = same as ``curved``.
        ``extend=True`` with ``curved=False`` refits straight lines on the followed rows.
    refine : bool, default=False
        Our last step (not in the thesis), :func:`agbot_lite.rows.refine.refine_rows`:
        replace the rows by the three rows nearest the image centre fitted jointly over the
        whole image as ``x = c(y) + k d(y)`` (straight lines through one vanishing point;
        quadratics with ``curved=True``), on the soft ExG weights.  ``result.rows`` are then
        those three rows and ``result.seed_rows`` the rows before.  Off by default; the CRBD
        settings (:data:`agbot_lite.rows.benchmark.METHOD_SETTINGS`) turn it on.
    extend_window : float, default=0.3
        Search half-width of the row following, as a fraction of the local row spacing.
    downscale : int, default=2
        Cluster on a mask reduced by this factor per side (1 = every pixel).
    max_iterations : int, default=3
        Outlier iteration: at most this many re-clusterings (thesis: 3).
    keep_quantile : float, default=0.85
        Outlier iteration: each re-clustering keeps the points whose outlier score is at
        most this quantile of the scores (thesis: 0.85).
    min_exg : float, default=MIN_EXG (0.05)
        Floor on the segmentation threshold in ExG units
        (:func:`agbot_lite.rows.frontend.segment_mask`).
    hdbscan_algorithm : str, default='prims_kdtree'
        HDBSCAN's ``algorithm`` (``'best'``, ``'generic'``, ``'prims_kdtree'``,
        ``'prims_balltree'``, ``'boruvka_kdtree'``, ``'boruvka_balltree'``); speed only.
    leaf_size : int, default=40
        HDBSCAN's tree leaf size; speed only.
    ransac_max_trials : int, default=50
        RANSAC's ``max_trials`` per fit; speed only.
    max_points : int or None, default=600
        Cluster at most this many points (None = all); how they are chosen is ``subsample``.
    fit_full_resolution : bool, default=True
        After clustering the reduced points, give every full-resolution plant pixel the
        label of its nearest clustered point (within about two point spacings; others are
        noise), so the checks and RANSAC see every pixel, as in the thesis.
    max_fit_points : int or None, default=None
        RANSAC sees at most this many (seeded random) pixels of a cluster; None = all.
    plain_ransac : bool, default=False
        Use sklearn's default RANSAC (``LinearRegression``, full validation, 100 trials).
    random_state : int, default=0
        Seed of RANSAC's sampling, for repeatable results.
    subsample : {'random', 'grid'}, default='random'
        How ``max_points`` are chosen.  ``"random"`` (default): a seeded random subsample of
        the ``downscale`` cells.  ``"grid"``: coarser and coarser cells (``downscale + 1``,
        ``+ 2``, ... pixels per side, a cell counts when half of it is plant) until at most
        ``max_points`` remain; deterministic, and 2-3 ms faster per CRBD frame.
        ``min_cluster_size`` is scaled by the pixels each point stands for either way.
        crbd-eval uses the grid; the default stays random because coarse cells drop thin
        rows (why, measured: ``docs/rows.md``, "Speed").
    ransac_stop_probability : float, default=0.99
        sklearn's ``stop_probability``: RANSAC stops once a sample free of outliers has
        been drawn with this probability (0.99: a handful of trials for a clean cluster).
    hypotheses : int, default=1
        Our addition against RANSAC's luck: the random steps (fit, follow, refine) run with
        ``hypotheses`` seeds (``random_state``, ``+ 1``, ...) on the same clusters, and the
        result whose rows have the highest
        :func:`agbot_lite.rows.plant_score.row_confidence` (how strongly the plants follow
        the rows' pattern) is kept.  On hard CRBD images one seed's rows land on the plants
        and another's between them; the score tells them apart without ground truth (it
        replaced :func:`~agbot_lite.rows.plant_score.plant_crda`: curved option on
        crbd-dev, seeds 0, 10, 20, 0.740 against 0.738, chosen by cross-validation; see
        docs/rows.md).  Costs ``hypotheses`` times those steps (fewer with ``stop_moved``,
        ``stop_confidence`` and ``same_rows``, which the curved CRBD setting uses: there most
        frames run one seed); scores in ``result.hypothesis_scores``, one per seed run.
    min_confidence : float, default=MIN_CONFIDENCE (0.05)
        Below this :func:`agbot_lite.rows.plant_score.row_confidence` of the rows found
        (the periodicity of the plants about them, in [0, 1]) ``detect`` returns no rows,
        with ``result.reason`` saying why (default
        :data:`agbot_lite.rows.plant_score.MIN_CONFIDENCE`); 0 turns the gate off.
    min_structure : float, default=MIN_STRUCTURE (0.3)
        Below this :func:`agbot_lite.rows.structure.plant_coherence` of the image's plant
        weights (their neighbour-to-neighbour correlation: about 0 for independent pixel
        noise, 0.65 or more on every real frame we have) ``detect`` returns no rows before
        any row is fitted, with ``result.reason`` saying why (default
        :data:`agbot_lite.rows.structure.MIN_STRUCTURE`); 0 turns the gate off.  Random
        noise passes the ``min_confidence`` gate on a few images in a hundred; this one it
        does not (docs/rows.md, section "norows7").
    geometry_fallback : bool, default=False
        When the clusters give fewer than two rows, start the joint model from the image's
        own geometry instead (:func:`agbot_lite.rows.joint.rows_from_geometry`; the rows
        then pass the same ``min_confidence`` gate).  Off by default; the CRBD settings
        turn it on.
    geometry_rescue : bool, default=False
        Also start from the image's geometry when the clusters' rows would fail the
        ``min_confidence`` gate or their spacing grows towards the image top (impossible
        for rows on flat ground below the horizon): the clusters locked onto a wrong
        pattern.  The geometry's rows (through the joint model with ``joint_options``,
        without the geometry's own strength gate) are kept when their
        :func:`~agbot_lite.rows.plant_score.row_confidence` is higher; they then pass the
        same gate.  With ``geometry_fallback`` too, the fewer-than-two-rows case goes the
        same way (no strength gate either).  A step of our refinement: only with
        ``refine=True`` (without it, e.g. the thesis's steps alone, it does nothing).
        Costs the geometry search (about 25 ms) on the frames that need it only (3 of 57
        crbd-dev frames, seed 0).  Off by default; on in the straight CRBD setting.
    joint_options : dict or None, default=None
        Extra keyword arguments of the joint model's fit
        (:func:`agbot_lite.rows.joint.fit_rows`: ``fractions``, ``whole_windows``, ...)
        in the refinement and the geometry rescue; None = its defaults.  The straight CRBD
        setting uses whole windows and windows narrowing to 0.1 spacing (docs/rows.md,
        "rows-straight").
    perspective : bool or 'selected', default=False
        After the refinement, refit each seed's rows with the perspective row model
        (:func:`agbot_lite.rows.perspective.perspective_rows`: a shift tracker, then
        ``x = c(y) + k d(y)`` with ``c`` in the basis ``u, 1, 1/u, ...`` of the distance
        ``u`` below the horizon), which follows rows that bend near the horizon; the refit
        replaces the seed's rows when its :func:`~agbot_lite.rows.plant_score.row_confidence`
        is at least theirs.  ``"selected"``: only the rows of the seed that won the
        ``hypotheses`` selection are refitted (about a third of the cost with three seeds;
        on crbd-dev 0.002 lower, docs/rows.md).  Needs ``refine=True``; off by default, True
        in the curved CRBD setting (chosen by cross-validation).
    alias_check : bool, default=False
        After the seeds' rows are found (before the selection), test each for a half-spacing
        alias (:func:`agbot_lite.rows.spacing.alias_parity`: every second row is as empty
        as the gaps); when most seeds' rows are aliases, refit those at twice their spacing
        and keep a refit the plants follow at least as well.  Needs ``refine=True``; off by
        default, True in the curved CRBD setting (docs/rows.md).
    retry_below : float, default=0.0
        When the rows found have a :func:`~agbot_lite.rows.plant_score.row_confidence` below
        ``retry_below``, detect again expecting rows ``retry_scale`` times as far apart and
        as wide (``row_distance`` and ``min_cluster_size`` scaled) and keep those rows if
        their confidence is higher and at least ``retry_below``: for dense, narrow rows,
        which the fixed row distance merges or deletes.  ``retry_below=0`` (default)
        never retries; the curved CRBD setting retries below 0.1 with half the row
        distance and cluster size (chosen by cross-validation, docs/rows.md).  A frame
        that retries costs about twice the time (on crbd-dev 5 % of the frames).
        ``retry_scale`` may be a tuple: each scale is tried on the first run's result and
        the most confident run kept (the straight CRBD setting: below 0.15, half and a
        third of the row distance, 7-8 of 57 crbd-dev frames; docs/rows.md,
        "straight-free").
    retry_scale : float or tuple of float, default=0.5
        Factor (or factors, each tried) in (0, 1) by which the ``retry_below`` retry scales
        ``row_distance`` and ``min_cluster_size``; see ``retry_below``.
    row_relax : float or None, default=None
        Straight rows only (``curved=False``, ``refine=True``): after the joint model, each
        of rows -1, 0, 1 is refitted alone as a straight line, pulled towards the joint
        model's line by a prior of ``row_relax`` times the data's information
        (:func:`agbot_lite.rows.joint.relax_rows`; 0 = free lines); also the geometry
        rescue's rows.  For a row whose plants lie beside the equal spacing.  None
        (default) keeps the joint lines; the straight CRBD setting uses 3 (+0.003 CRDA on
        crbd-dev, about 1.2 ms more per frame at the median; free lines lose 0.015 there,
        docs/rows.md, "straight-free").
    relax_fractions : tuple of float, default=(0.2, 0.15, 0.1)
        With ``row_relax``: the window half-width of each of the free lines' passes, row
        spacings, each in (0, 1] (:func:`agbot_lite.rows.joint.relax_rows`' ``fractions``),
        also in the geometry rescue; without ``row_relax`` there are no free lines and it
        is not used (so ``make_detector("carolif", row_relax=None)`` still works).  Each
        pass costs about 0.13 ms; the straight CRBD setting uses one pass, ``(0.1,)``
        (docs/rows.md, "speed13").
    stop_confidence : float or None, default=None
        Speed of the ``hypotheses`` loop: stop after the first seed whose rows reach this
        :func:`~agbot_lite.rows.plant_score.row_confidence` (in [0, 1]) and are not a
        half-spacing alias (:func:`agbot_lite.rows.spacing.alias_parity`, only with
        ``alias_check``); the seeds left would only be kept if they scored higher.  None
        (default) always runs every seed.  Needs ``refine=True``.
    same_rows : float or None, default=None
        Speed of the ``hypotheses`` loop: a seed whose followed rows (before the
        refinement) lie within this mean distance of an earlier seed's, in row spacings
        (:func:`~agbot_lite.rows.base.rows_distance`), takes that seed's refined rows and
        score instead of refining again (the refinement is deterministic and converges from
        nearby starts alike).  None (default) refines every seed.  Needs ``refine=True``.
    stop_moved : float or None, default=None
        Speed of the ``hypotheses`` loop: stop after the first seed whose refinement moved
        its followed rows by at most this mean distance
        (:func:`~agbot_lite.rows.base.rows_distance`, row spacings) and whose rows are not a
        half-spacing alias: the followed rows already lay where the plants hold the refined
        model, so other seeds, which start near them, end there too (on crbd-dev the extra
        seeds help where the refinement moved the start far: there the result depends on
        the start).  None (default): no such stop.  Needs ``refine=True``.
    stop_on_same : bool, default=False
        With ``same_rows``: stop the ``hypotheses`` loop at the first seed whose followed
        rows coincide with an earlier seed's (two seeds that agree: the rows are stable
        under RANSAC's sampling, the other seeds are not run).  Off by default.
    bend_stride : tuple of int, default=(1, 1)
        (sa, sb): the perspective refit's bend search
        (:func:`agbot_lite.rows.perspective.search_bend`) coarse to fine, every ``sa``-th /
        ``sb``-th grid value first (speed); (1, 1) (default) searches the whole grid.
    bend_grid : tuple of int, default=BEND_GRID (57, 29)
        (na, nb): values of the bend search's two coefficients ``a``, ``b`` (its
        ``n_grid``: na and nb values in [-3.5, 3.5] row spacings).  A coarser grid
        evaluates fewer bends (speed); the curved CRBD setting uses (29, 15), a step of
        0.25 / 0.5 spacings (docs/rows.md, "fast8c").
    plausible_selection : bool, default=False
        With ``hypotheses > 1``, choose only among the seeds whose rows' spacing does not
        grow towards the image top (rows on flat ground converge towards the horizon; see
        :func:`agbot_lite.rows.plausible.plausible_best`), unless no seed's rows pass.
        Off by default (docs/rows.md, "generalise").
    geometry_retry_below : float, default=0.0
        When the rows found (after the ``retry_below`` retry) have a
        :func:`~agbot_lite.rows.plant_score.row_confidence` below ``geometry_retry_below``,
        detect again through the image's own top view: the quad between the rows
        ``-geometry_retry_sides`` and ``+geometry_retry_sides`` of the image's
        :func:`~agbot_lite.rows.geometry.estimate_geometry` (row spacings; the top view's row
        distance follows from it) and keep those rows if the plants follow them better and
        they are :func:`~agbot_lite.rows.plausible.plausible`
        (:func:`agbot_lite.rows.camera.retry_geometry`): for cameras whose pitch, heading or
        row spacing the fixed quad does not suit.  ``0`` (default) never retries; the curved
        CRBD setting retries below 0.15 with 1.3 rows each side (docs/rows.md, "camera").
    geometry_retry_sides : float, default=1.6
        Half-width of the ``geometry_retry_below`` retry's quad, in row spacings of the
        image's estimated geometry (rows ``-sides`` to ``+sides``); see ``geometry_retry_below``.
    refine_row_step : int, default=2
        The refinement (``refine=True``: the joint model, its periodicity start, the free
        per-row lines) observes every ``refine_row_step``-th image row, the bottom one
        included (:func:`agbot_lite.rows.refine.refine_rows`'s ``row_step``).  Larger
        steps are faster (fewer windows per pass; the plant weights' running sums cover
        fewer rows) and see fewer plants per row; the straight CRBD setting uses 6
        (speed, with no loss of CRDA on crbd-dev, docs/rows.md, "fast8s").
    geometry_takeover : float or None, default=None
        Last step, after every retry: when the rows found have a confidence of at least
        ``min_confidence`` and below ``geometry_takeover_below``, the straight rows -1, 0, 1
        of the image's own geometry
        (:func:`agbot_lite.rows.camera.takeover_rows`) replace them if the plants follow
        those at least ``geometry_takeover`` times as well (ratio of
        :func:`~agbot_lite.rows.plant_score.row_confidence`, >= 1) and they are plausible
        (:func:`agbot_lite.rows.camera.take_over_geometry`; the result's ``taken_over`` is
        then True): for frames where the clusters locked onto another row
        family.  A frame without rows is left alone.  None (default) never; both CRBD
        settings use 1.5 (docs/rows.md, "takeover10").
    geometry_takeover_below : float, default=0.15
        Confidence below which ``geometry_takeover`` looks at the image's geometry (the
        search costs about 25 ms a frame, so only weak frames pay it).
    """

    def __init__(
        self,
        roi: tuple[int, int, int, int] | None = None,
        boundary_points: np.ndarray | None = None,
        top_view_size: tuple[int, int] = (160, 120),
        *,
        min_cluster_size: int = 50,
        min_samples: int | None = None,
        min_rows: int = 3,
        row_distance: float = 25.0,
        row_distance_tolerance: float = 0.3,
        slope_window: tuple[float, float] = (70.0, 110.0),
        ransac_threshold: float | str | None = "auto",
        curved: bool = False,
        extend: bool | None = None,
        refine: bool = False,
        extend_window: float = 0.3,
        downscale: int = 2,
        max_iterations: int = 3,
        keep_quantile: float = 0.85,
        min_exg: float = MIN_EXG,
        hdbscan_algorithm: str = "prims_kdtree",
        leaf_size: int = 40,
        ransac_max_trials: int = 50,
        max_points: int | None = 600,
        fit_full_resolution: bool = True,
        max_fit_points: int | None = None,
        plain_ransac: bool = False,
        random_state: int = 0,
        subsample: str = "random",
        ransac_stop_probability: float = 0.99,
        hypotheses: int = 1,
        min_confidence: float = MIN_CONFIDENCE,
        min_structure: float = MIN_STRUCTURE,
        geometry_fallback: bool = False,
        geometry_rescue: bool = False,
        joint_options: dict | None = None,
        perspective: bool | str = False,
        alias_check: bool = False,
        retry_below: float = 0.0,
        retry_scale: float | tuple[float, ...] = 0.5,
        row_relax: float | None = None,
        relax_fractions: tuple[float, ...] = (0.2, 0.15, 0.1),
        stop_confidence: float | None = None,
        same_rows: float | None = None,
        stop_moved: float | None = None,
        stop_on_same: bool = False,
        bend_stride: tuple[int, int] = (1, 1),
        bend_grid: tuple[int, int] = BEND_GRID,
        plausible_selection: bool = False,
        geometry_retry_below: float = 0.0,
        geometry_retry_sides: float = 1.6,
        refine_row_step: int = 2,
        geometry_takeover: float | None = None,
        geometry_takeover_below: float = 0.15,
    ):
        self.roi = roi
        self.boundary_points = boundary_points
        self.top_view_size = top_view_size
        self.min_cluster_size = min_cluster_size
        self.min_samples = min_samples
        self.min_rows = min_rows
        self.row_distance = row_distance
        self.row_distance_tolerance = row_distance_tolerance
        self.slope_window = slope_window
        self.ransac_threshold = ransac_threshold
        self.curved = curved
        self.extend = extend
        self.refine = refine
        self.extend_window = extend_window
        self.downscale = downscale
        self.max_iterations = max_iterations
        self.keep_quantile = keep_quantile
        self.min_exg = min_exg
        self.hdbscan_algorithm = hdbscan_algorithm
        self.leaf_size = leaf_size
        self.ransac_max_trials = ransac_max_trials
        self.max_points = max_points
        self.fit_full_resolution = fit_full_resolution
        self.max_fit_points = max_fit_points
        self.plain_ransac = plain_ransac
        self.random_state = random_state
        self.subsample = subsample
        self.ransac_stop_probability = ransac_stop_probability
        self.hypotheses = hypotheses
        self.min_confidence = min_confidence
        self.min_structure = min_structure
        self.geometry_fallback = geometry_fallback
        self.geometry_rescue = geometry_rescue
        self.joint_options = joint_options
        self.perspective = perspective
        self.alias_check = alias_check
        self.retry_below = retry_below
        self.retry_scale = retry_scale
        self.row_relax = row_relax
        self.relax_fractions = relax_fractions
        self.stop_confidence = stop_confidence
        self.same_rows = same_rows
        self.stop_moved = stop_moved
        self.stop_on_same = stop_on_same
        self.bend_stride = bend_stride
        self.bend_grid = bend_grid
        self.plausible_selection = plausible_selection
        self.geometry_retry_below = geometry_retry_below
        self.geometry_retry_sides = geometry_retry_sides
        self.refine_row_step = refine_row_step
        self.geometry_takeover = geometry_takeover
        self.geometry_takeover_below = geometry_takeover_below
        self._check_params()

    # ------------------------------------------------------------------ parameters
    #: One rule per constructor parameter (:func:`agbot_lite.rows.frontend.check_params`).
    RULES = {
        **FRONT_END_RULES,
        "min_cluster_size": number(2, integer=True, unit="working pixels"),
        "min_samples": number(1, integer=True, optional=True),
        "min_rows": number(1, integer=True),
        "row_distance_tolerance": number(0, 1, hi_open=True),
        "ransac_threshold": lambda v: None if v in ("auto", None) or (
            number(0, lo_open=True)(v) is None) else "'auto', None or a finite number > 0",
        "curved": flag(),
        "extend": flag(optional=True),
        "refine": flag(),
        "extend_window": number(0, lo_open=True),
        "downscale": number(1, integer=True),
        "max_iterations": number(0, integer=True),
        "keep_quantile": number(0, 1, lo_open=True, hi_open=True),
        "hdbscan_algorithm": choice("best", "generic", "prims_kdtree", "prims_balltree",
                                    "boruvka_kdtree", "boruvka_balltree"),
        "leaf_size": number(1, integer=True),
        "ransac_max_trials": number(1, integer=True),
        "max_points": number(1, integer=True, optional=True),
        "fit_full_resolution": flag(),
        "max_fit_points": number(1, integer=True, optional=True),
        "plain_ransac": flag(),
        "random_state": number(0, integer=True),
        "subsample": choice("grid", "random"),
        "ransac_stop_probability": number(0, 1, lo_open=True),
        "hypotheses": number(1, integer=True),
        "min_confidence": number(0, 1),
        "min_structure": number(0, 1),
        "geometry_fallback": flag(),
        "geometry_rescue": flag(),
        "joint_options": lambda v: _joint_options(v),
        "perspective": lambda v: None if flag()(v) is None or (
            isinstance(v, str) and v == "selected") else "True, False or 'selected'",
        "alias_check": flag(),
        "retry_below": number(0, 1),
        "retry_scale": lambda v: _retry_scale(v),
        "row_relax": number(0, optional=True),
        "relax_fractions": lambda v: _relax_fractions(v),
        "stop_confidence": number(0, 1, optional=True),
        "same_rows": number(0, optional=True, unit="row spacings"),
        "stop_moved": number(0, optional=True, unit="row spacings"),
        "stop_on_same": flag(),
        "bend_stride": lambda v: None if (isinstance(v, tuple | list) and len(v) == 2 and all(
            number(1, integer=True)(x) is None for x in v)) else "two integers >= 1",
        "bend_grid": lambda v: None if (isinstance(v, tuple | list) and len(v) == 2 and all(
            number(2, integer=True)(x) is None for x in v)) else "two integers >= 2",
        "plausible_selection": flag(),
        "geometry_retry_below": number(0, 1),
        "geometry_retry_sides": number(0, lo_open=True, unit="row spacings"),
        "refine_row_step": number(1, integer=True, unit="image rows"),
        "geometry_takeover": number(1, optional=True, unit="a ratio of confidences"),
        "geometry_takeover_below": number(0, 1),
    }

    def _check_params(self) -> None:
        check_params(self, self.RULES)
        if self.perspective and not self.refine:  # the perspective fit starts from the joint model
            raise ValueError("Carolif: perspective=True needs refine=True (it refits the joint "
                             "model's rows), got refine=False")
        if self.alias_check and not self.refine:  # a doubled start is refitted by it
            raise ValueError("Carolif: alias_check=True needs refine=True (the doubled rows "
                             "are refitted by the joint model), got refine=False")
        if self.geometry_rescue and not self.refine:  # it restarts the joint model
            raise ValueError("Carolif: geometry_rescue=True needs refine=True (it restarts the "
                             "joint model from the image's geometry), got refine=False")
        if self.row_relax is not None and (self.curved or not self.refine):
            raise ValueError("Carolif: row_relax needs curved=False and refine=True (it "
                             f"refits the straight joint model's rows), got curved={self.curved}, "
                             f"refine={self.refine}")
        for name in ("stop_confidence", "same_rows", "stop_moved"):  # they use refined seeds
            if getattr(self, name) is not None and not self.refine:
                raise ValueError(f"Carolif: {name}={getattr(self, name)!r} needs refine=True "
                                 "(it skips seeds' refinements), got refine=False")
        if self.stop_on_same and self.same_rows is None:
            raise ValueError("Carolif: stop_on_same=True needs same_rows (the distance at "
                             "which two seeds' rows coincide), got same_rows=None")

    def get_params(self) -> dict:
        """Constructor parameters (for printing the settings used)."""
        names = self.__init__.__code__.co_varnames[1 : self.__init__.__code__.co_argcount
                                                    + self.__init__.__code__.co_kwonlyargcount]
        params = {n: getattr(self, n) for n in names}
        if params.get("boundary_points") is not None:
            params["boundary_points"] = np.asarray(params["boundary_points"]).tolist()
        return params

    def __repr__(self) -> str:
        return f"Carolif({', '.join(f'{k}={v!r}' for k, v in self.get_params().items())})"

    @classmethod
    def reference(cls, **kwargs) -> Carolif:
        """The plain appendix-style configuration: HDBSCAN on every foreground pixel with
        its default algorithm, sklearn's default RANSAC threshold.  Same steps otherwise."""
        settings = dict(
            downscale=1,
            max_points=None,
            hdbscan_algorithm="best",
            ransac_threshold=None,
            plain_ransac=True,
            max_fit_points=None,
        )
        settings.update(kwargs)
        return cls(**settings)

    # ------------------------------------------------------------------ steps
    def _warp(self, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return working_view(rgb, self.roi, self.boundary_points, self.top_view_size)

    def _hdbscan(self, points: np.ndarray, factor: float):
        import hdbscan

        if self.hdbscan_algorithm == "best" and factor == 1.0 and self.min_samples is None:
            # the appendix call: HDBSCAN's defaults apart from min_cluster_size
            return hdbscan.HDBSCAN(min_cluster_size=self.min_cluster_size).fit(points)

        mcs = max(2, int(round(self.min_cluster_size / factor)))
        ms = self.min_samples if self.min_samples is not None else self.min_cluster_size
        ms = max(1, int(round(ms / factor)))
        clusterer = hdbscan.HDBSCAN(
            min_cluster_size=mcs,
            min_samples=min(ms, max(1, len(points) - 1)),
            algorithm=self.hdbscan_algorithm,
            leaf_size=self.leaf_size,
            core_dist_n_jobs=1,
        )
        clusterer.fit(points)
        return clusterer

    def _cluster(
        self, points: np.ndarray, factor: float
    ) -> tuple[list[np.ndarray], np.ndarray, int]:
        """Clusters (list of (n_i, 2)), noise points (n, 2) and iterations used.

        ``factor`` is how many full-resolution pixels one point stands for.
        """
        mcs = max(2, int(round(self.min_cluster_size / factor)))
        if len(points) < mcs:
            return [], points, 0
        dropped = []
        current = points
        clusterer = self._hdbscan(current, factor)
        iterations = 0
        while clusterer.labels_.max() + 1 < self.min_rows and iterations < self.max_iterations:
            scores = np.nan_to_num(clusterer.outlier_scores_, nan=1.0)
            keep = scores <= np.quantile(scores, self.keep_quantile)
            if keep.all() or keep.sum() < mcs:
                break
            dropped.append(current[~keep])
            current = current[keep]
            clusterer = self._hdbscan(current, factor)
            iterations += 1
        labels = clusterer.labels_
        clusters = [current[labels == k] for k in range(labels.max() + 1)]
        noise = np.concatenate([current[labels < 0], *dropped]) if dropped else current[labels < 0]
        return clusters, noise, iterations

    def _distance_check(
        self, clusters: list[np.ndarray]
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Delete the smaller/shorter of every pair of clusters closer than the row distance."""
        limit = (1.0 - self.row_distance_tolerance) * self.row_distance
        centres = [float(c[:, 0].mean()) for c in clusters]
        sizes = [len(c) for c in clusters]
        heights = [float(np.ptp(c[:, 1])) for c in clusters]
        deleted: set[int] = set()
        for i in range(len(clusters)):
            for j in range(i + 1, len(clusters)):
                if i in deleted or j in deleted or abs(centres[i] - centres[j]) >= limit:
                    continue
                if heights[i] >= heights[j] and sizes[i] >= sizes[j]:
                    deleted.add(j)
                else:
                    deleted.add(i)
        keep = [c for k, c in enumerate(clusters) if k not in deleted]
        gone = [c for k, c in enumerate(clusters) if k in deleted]
        return keep, gone

    def _fit(self, cluster: np.ndarray, seed: int | None = None) -> RowCurve | None:
        """Robust x(y) fit of one cluster's points, or None when it cannot be fitted."""
        degree = 1
        threshold = self.ransac_threshold
        if threshold == "auto":
            threshold = 0.25 * self.row_distance
        seed = self.random_state if seed is None else seed
        if self.max_fit_points is not None and len(cluster) > self.max_fit_points:
            rng = np.random.default_rng(seed)
            cluster = cluster[rng.choice(len(cluster), self.max_fit_points, replace=False)]
        return ransac_row(
            cluster,
            degree,
            threshold,
            max_trials=self.ransac_max_trials,
            random_state=seed,
            plain=self.plain_ransac,
            stop_probability=self.ransac_stop_probability,
        )

    # ------------------------------------------------------------------ public
    def detect(self, image: np.ndarray, order: str = "rgb") -> CarolifResult:
        """Detect crop rows in one uint8 colour image (H, W, 3); ``order`` 'rgb' or 'bgr'.

        Returns a :class:`CarolifResult`; an image without plants gives no rows.

        Parameters
        ----------
        image : numpy.ndarray
            (H, W, 3) uint8 colour image.
        order : {'rgb', 'bgr'}, default='rgb'
            Channel order of ``image``.

        Returns
        -------
        CarolifResult
            The rows (input-image pixels) and every intermediate.

        Raises
        ------
        TypeError, ValueError
            If ``image`` is not an (H, W, 3) uint8 colour image or ``order`` is unknown
            (:func:`agbot_lite.vision.checks.to_rgb`).
        """
        return self._detect(image, order, {})

    def _frame_weights(self, rgb: np.ndarray, frame: dict,
                       exg: np.ndarray | None = None) -> np.ndarray:
        """``plant_weights(rgb)`` (from ``exg`` if given), computed once per frame and kept in
        ``frame`` read-only: every run on the frame (the retries' second runs) reads them."""
        weights = frame.get("weights")
        if weights is None:
            weights = plant_weights(rgb, exg=exg)
            weights.flags.writeable = False
            frame["weights"] = weights
        return weights

    def _detect(self, image: np.ndarray, order: str, frame: dict) -> CarolifResult:
        """:meth:`detect` with ``frame``: the work that depends on the input image alone,
        shared by every run on it (speed; the same numbers).  The retries
        (``retry_below``, ``geometry_retry_below``) run a second detector with other
        settings on the same image; its whole-image mask and band sums (keyed by
        ``min_exg``), its plant weights and their running sums, and the rows started from
        the image's geometry (keyed by the settings they depend on) are the first run's,
        so they are computed once per frame.  ``frame`` starts empty; the arrays in it are
        read-only."""
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        rgb = to_rgb(image, order)
        if min(rgb.shape[:2]) < 2:  # a strip one pixel thin: no row to follow along it
            return CarolifResult(
                rows=(), image_shape=rgb.shape[:2], timings=timings,
                reason=(f"the image is {rgb.shape[0]} x {rgb.shape[1]} pixels: rows need at "
                        "least 2 x 2"))
        work, homography = self._warp(rgb)
        t1 = time.perf_counter()
        timings["warp"] = (t1 - t0) * 1e3
        mask = segment_mask(work, self.min_exg)
        t2 = time.perf_counter()
        timings["segment"] = (t2 - t1) * 1e3
        cell = int(self.downscale)  # the points are centres of cell x cell blocks
        points = mask_points(mask, cell)
        n_points = len(points)
        factor = float(self.downscale) ** 2
        if self.max_points is not None and n_points > self.max_points and self.subsample == "grid":
            while len(points) > self.max_points:  # coarser cells until few enough points
                cell += 1
                points = mask_points(mask, cell)
            factor = float(cell) ** 2
        elif self.max_points is not None and n_points > self.max_points:
            rng = np.random.default_rng(self.random_state)
            points = points[np.sort(rng.choice(n_points, self.max_points, replace=False))]
            factor *= n_points / self.max_points
        clusters, noise, iterations = self._cluster(points, factor)
        if self.fit_full_resolution and factor > 1 and clusters:
            spacing = float(np.sqrt(factor))  # pixels between the reduced points
            clusters, noise = full_resolution_clusters(mask, clusters, noise, spacing, cell)
        t3 = time.perf_counter()
        timings["cluster"] = (t3 - t2) * 1e3
        clusters, deleted = self._distance_check(clusters)
        t4 = time.perf_counter()
        timings["filter"] = (t4 - t3) * 1e3
        follow = exg = None
        if self._extends():  # the whole image's mask and band sums for following (shared)
            t_mask = time.perf_counter()
            follow = frame.get(("follow", self.min_exg))
            if follow is None:
                # (with its ExG, which the plant weights below reuse: one ExG of the image less)
                full_mask, exg = segment_mask(rgb, self.min_exg, return_exg=True)
                follow = (full_mask, band_sums(full_mask))
                for array in (full_mask, *follow[1]):
                    array.flags.writeable = False
                frame["follow", self.min_exg] = follow
            timings["extend"] = (time.perf_counter() - t_mask) * 1e3
        weights = sums = None
        if self.refine or self.hypotheses > 1:  # soft plant weights, shared by all seeds
            t_weights = time.perf_counter()
            weights = self._frame_weights(rgb, frame, exg)
            if self.refine:  # and the refinement's running sums of them
                step = self.refine_row_step
                key = "sums" if step == 2 else ("sums", step)  # (every run's step is its own)
                sums = frame.get(key)
                if sums is None:
                    sums = frame[key] = refine_sums(weights, step)
                    for array in sums:
                        array.flags.writeable = False
            timings["weights"] = (time.perf_counter() - t_weights) * 1e3
        structure = float("nan")
        # independent pixel noise? (rows.structure)
        if self.min_structure > 0:
            t_structure = time.perf_counter()
            # (once per frame, like the weights it reads: the retries' runs ask again)
            structure = frame.get("structure")
            if structure is None:
                gate_weights = self._frame_weights(rgb, frame, exg) if weights is None else weights
                structure = frame["structure"] = plant_coherence(gate_weights)
            timings["structure"] = (time.perf_counter() - t_structure) * 1e3
            if structure < self.min_structure:
                return CarolifResult(
                    rows=(), image_shape=rgb.shape[:2], timings=timings, mask=mask,
                    work_image=work, homography=homography, clusters=tuple(clusters),
                    deleted=tuple(deleted), noise=noise, iterations=iterations,
                    n_points=n_points, structure=structure,
                    reason=(f"plant coherence {structure:.3f} below min_structure "
                            f"{self.min_structure}: nothing plant-sized in the image "
                            "(independent pixel noise, or no plants at all)"))
        candidates, no_alias_vote, seeds_skipped = seed_loop.run_hypotheses(
            self, self._fit, clusters, rgb, homography, follow, weights, timings, sums)
        # (after a stop at a seed that is no alias, most seeds cannot be aliases: no vote)
        if self.alias_check and not no_alias_vote:  # (needs refine=True: weights, sums exist)
            t_alias = time.perf_counter()
            from agbot_lite.rows.spacing import undo_aliases

            candidates = undo_aliases(self, candidates, rgb, weights, sums)
            timings["alias"] = timings.get("alias", 0.0) + (time.perf_counter() - t_alias) * 1e3
        scores: list[float] = []
        if self.hypotheses > 1:
            t_select = time.perf_counter()
            # a seed's confidence is already known when its perspective refit scored its rows
            scores = [row_confidence(weights, candidate[2]) if candidate[4] is None
                      else candidate[4] for candidate in candidates]
            timings["select"] = (time.perf_counter() - t_select) * 1e3
        best = int(np.argmax(scores or [0.0]))
        if self.plausible_selection and scores:  # no seed whose spacing grows upwards
            from agbot_lite.rows.plausible import plausible_best

            best = plausible_best(scores, [c[2] for c in candidates], rgb.shape[:2])
        kept, rejected, image_rows, seed_rows, known = candidates[best]
        bottom = float(rgb.shape[0] - 1)
        confidence = scores[best] if scores else known  # of image_rows, unless replaced below
        if isinstance(self.perspective, str) and self.refine and len(image_rows) >= 2:
            t_bend = time.perf_counter()
            image_rows, refit_score = seed_loop.perspective_refit(self, image_rows, rgb, weights,
                                                                  sums)
            confidence = refit_score if refit_score is not None else confidence
            timings["perspective"] = (time.perf_counter() - t_bend) * 1e3
        if self.geometry_rescue and self.refine and (len(image_rows) >= 2
                                                     or self.geometry_fallback):
            weights = self._frame_weights(rgb, frame) if weights is None else weights
            image_rows, confidence = seed_loop.geometry_rescue(self, image_rows, confidence,
                                                               weights, timings, frame)
        elif self.geometry_fallback and len(image_rows) < 2:
            # the clusters missed the rows: start the joint model from the image's own
            # geometry (vanishing point and spacing from the plants' periodicity)
            from agbot_lite.rows.joint import rows_from_geometry

            weights = self._frame_weights(rgb, frame) if weights is None else weights
            key = ("fallback", self.curved)  # once per frame (the retries' runs ask again)
            if key not in frame:
                frame[key] = tuple(rows_from_geometry(weights, curved=self.curved))
            image_rows = list(frame[key])
            confidence = None
        if confidence is None:
            confidence = row_confidence(self._frame_weights(rgb, frame) if weights is None
                                        else weights, image_rows)
        reason = ""
        if len(image_rows) < 2:
            reason = "fewer than two rows found" if image_rows else "no rows found"
        elif confidence < self.min_confidence:
            reason = (f"confidence {confidence:.3f} below min_confidence "
                      f"{self.min_confidence}: the plants show no row pattern")
        if reason:
            image_rows = []
        result = CarolifResult(
            rows=sort_rows(image_rows, bottom),
            image_shape=rgb.shape[:2],
            timings=timings,
            mask=mask,
            work_image=work,
            homography=homography,
            clusters=tuple(clusters),
            deleted=tuple(deleted),
            noise=noise,
            work_rows=sort_rows(kept, float(work.shape[0] - 1)),
            rejected_rows=tuple(rejected),
            iterations=iterations,
            n_points=n_points,
            seed_rows=seed_rows,
            hypothesis_scores=tuple(scores),
            confidence=confidence,
            reason=reason,
            seeds_skipped=seeds_skipped,
            structure=structure,
        )
        if confidence < self.retry_below:  # dense, narrow rows? (rows.spacing.retry_dense)
            from agbot_lite.rows.spacing import retry_dense

            if not isinstance(self.retry_scale, tuple | list):
                result = retry_dense(self, result, rgb, frame)
            else:
                # several scales: each tried on the first run's result, the most confident kept
                best, spent = result, 0.0
                for scale in self.retry_scale:
                    other = type(self)(**{**self.get_params(), "retry_scale": float(scale)})
                    second = retry_dense(other, result, rgb, frame)
                    spent += second.timings["retry"]
                    if second.confidence > best.confidence:  # (retry_dense kept the second run)
                        best = second
                result = replace(best, timings={**best.timings, "retry": spent})
        if result.confidence < self.geometry_retry_below:  # another camera? (rows.camera)
            from agbot_lite.rows.camera import retry_geometry

            result = retry_geometry(self, result, rgb, weights, frame)
        if self.geometry_takeover is not None:  # the clusters on another row family? (rows.camera)
            from agbot_lite.rows.camera import take_over_geometry

            result = take_over_geometry(self, result, rgb, weights, frame)
        return result

    def refine_seed(
        self, rows: list[RowCurve], rgb: np.ndarray, weights: np.ndarray | None,
        sums: tuple[np.ndarray, ...] | None, seed: int, stages: dict[str, float] | None = None,
    ) -> tuple[list[RowCurve], bool, float | None]:
        """One seed's image rows through our refinement with this detector's settings:
        :func:`agbot_lite.rows.hypotheses.refine_seed` (parameters and return value there).
        The step :func:`agbot_lite.rows.spacing.undo_aliases` calls on the detector it is
        given (the seed loop imports ``rows.spacing``, so ``rows.spacing`` cannot import
        the loop).

        Parameters
        ----------
        rows : list of RowCurve
            The seed's rows in image pixels.
        rgb : numpy.ndarray
            The input image, uint8 (H, W, 3).
        weights : numpy.ndarray or None
            (H, W) plant weights of ``rgb``, or None.
        sums : tuple of numpy.ndarray or None
            :func:`~agbot_lite.rows.refine.refine_sums` of ``weights``, or None.
        seed : int
            The seed's random state.
        stages : dict of str to float or None, default=None
            Seconds spent, added to in place; None: not recorded.

        Returns
        -------
        tuple
            ``(rows, refined, confidence)`` as :func:`agbot_lite.rows.hypotheses.refine_seed`.
        """
        return seed_loop.refine_seed(self, rows, rgb, weights, sums, seed, stages)

    def _extends(self) -> bool:
        return bool(self.curved if self.extend is None else self.extend)
