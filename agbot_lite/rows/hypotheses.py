"""The seed loop: our addition on top of Algorithm 1 (not in the thesis).

RANSAC's sampling is random, and on hard images one seed's rows land on the plants and
another's between them.  :class:`agbot_lite.rows.carolif.Carolif` therefore runs the random
steps after the clusters (fit, slope window, map, follow, refine) once per seed
(``hypotheses``) on the same clusters and keeps the rows the plants follow best
(:func:`agbot_lite.rows.plant_score.row_confidence`).  This module holds that loop and the
refinement each seed's rows go through:

- :func:`run_hypotheses` runs the seeds, with the shortcuts ``same_rows``,
  ``stop_on_same``, ``stop_confidence`` and ``stop_moved`` (speed);
- :func:`rows_from_clusters` is one seed: :func:`follow_seed` (fit, slope window, map,
  the curved extension) and :func:`refine_followed` (:func:`refine_seed`: the joint model,
  then :func:`perspective_refit` with ``perspective=True``);
- :func:`aliased` is the loop's half-spacing alias test;
- :func:`geometry_rescue` restarts the joint model from the image's own geometry when the
  winning rows fail the confidence gate or their spacing grows towards the top.

Every function takes the detector and reads only its public parameters (``hypotheses``,
``random_state``, ``curved``, ``refine``, ``joint_options``, ...: :class:`SeedSettings`); the
one detector step they need, the fit of a cluster (``fit(cluster, seed) -> RowCurve |
None``, :data:`FitStep`), is passed in by the detector.  Each candidate is a tuple
``(kept, rejected, image_rows, seed_rows, confidence)``: the kept and rejected
working-image lines, the final image rows, the rows before the refinement and the final
rows' confidence when already computed (else None);
:func:`agbot_lite.rows.spacing.undo_aliases` takes and returns the same tuples (and refits
through the detector's public :meth:`~agbot_lite.rows.carolif.Carolif.refine_seed`, which
is :func:`refine_seed`: this module imports :mod:`agbot_lite.rows.spacing`, not the other
way round).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol

import numpy as np

from agbot_lite.rows.base import RowCurve, rows_distance, rows_to_columns, sort_rows
from agbot_lite.rows.cluster_rows import extend_rows, merge_duplicate_rows
from agbot_lite.rows.frontend import rows_to_image
from agbot_lite.rows.perspective import BEND_GRID
from agbot_lite.rows.plant_score import plant_weights, row_confidence
from agbot_lite.rows.plausible import ground_spacing_grows, plausible
from agbot_lite.rows.refine import refine_rows


class SeedSettings(Protocol):
    """The public parameters of :class:`agbot_lite.rows.carolif.Carolif` this module reads
    (their meaning: the detector's docstring).  A protocol rather than the class itself, so
    that this module does not import the detector that imports it."""

    hypotheses: int
    random_state: int
    same_rows: float | None
    stop_confidence: float | None
    stop_moved: float | None
    stop_on_same: bool
    alias_check: bool
    plausible_selection: bool
    slope_window: tuple[float, float]
    curved: bool
    extend_window: float
    refine: bool
    row_relax: float | None
    relax_fractions: tuple[float, ...]
    refine_row_step: int
    joint_options: dict | None
    perspective: bool | str
    bend_stride: tuple[int, int]
    bend_grid: tuple[int, int]
    min_confidence: float


#: The detector's fit of one cluster's points (n, 2) with a RANSAC seed: a row in working
#: coordinates, or None when the cluster cannot be fitted.
FitStep = Callable[[np.ndarray, int], "RowCurve | None"]


def run_hypotheses(
    detector: SeedSettings,
    fit: FitStep,
    clusters: list[np.ndarray],
    rgb: np.ndarray,
    homography: np.ndarray,
    follow: tuple[np.ndarray, tuple[np.ndarray, ...]] | None,
    weights: np.ndarray | None,
    timings: dict[str, float],
    sums: tuple[np.ndarray, ...] | None,
) -> tuple[list[tuple], bool, int]:
    """The candidates of seeds ``random_state``, ``+ 1``, ... (:func:`rows_from_clusters`
    each), with the shortcuts ``same_rows`` (a seed whose followed rows lie within
    ``same_rows`` spacings of an earlier seed's takes that seed's refined rows and
    score; with ``stop_on_same`` the loop stops there) and ``stop_confidence`` /
    ``stop_moved`` (the loop stops after a seed whose rows reach ``stop_confidence``
    or moved at most ``stop_moved`` spacings in the refinement, without being a
    half-spacing alias and, with ``plausible_selection``, plausible:
    :func:`agbot_lite.rows.plausible.plausible`).  Adds each step's milliseconds to
    ``timings``.

    Returns the candidates, whether the loop stopped at a seed that is no alias with at
    most one seed before it (then the alias check's majority of aliases is impossible and
    it need not run; a seed-0 alias is thereby never outvoted, which the full loop could
    do: 0 of 31 such stops on crbd-dev and four stress variants), and how many seeds were
    not refined or not run.  ``weights`` (None or the (H, W) plant weights of the
    (H, W, 3) ``rgb``) and ``sums`` are shared by the seeds.

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`); its ``hypotheses``,
        ``random_state`` and seed-loop settings.
    fit : FitStep
        The detector's fit of one cluster, ``fit(cluster, seed) -> RowCurve or None``.
    clusters : list of numpy.ndarray
        (n_i, 2) (x, y) working-pixel points of each cluster.
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3).
    homography : numpy.ndarray
        (3, 3) map from input-image pixels to working pixels.
    follow : tuple or None
        ``(mask, band_sums)``: the (H, W) uint8 0/255 full-image mask and its
        :func:`~agbot_lite.rows.cluster_rows.band_sums`, when the rows are followed; else None.
    weights : numpy.ndarray or None
        (H, W) plant weights of ``rgb``, or None (then no refinement needs them).
    timings : dict of str to float
        Milliseconds per step, added to in place.
    sums : tuple of numpy.ndarray or None
        :func:`~agbot_lite.rows.refine.refine_sums` of ``weights``, or None.

    Returns
    -------
    candidates : list of tuple
        One ``(kept, rejected, image_rows, seed_rows, confidence)`` per seed run (module
        docstring).
    early_stop : bool
        Whether the loop stopped at a non-alias seed with at most one seed before it.
    skipped : int
        Seeds not refined or not run.
    """
    h, w = rgb.shape[:2]
    if weights is not None and np.shape(weights) != (h, w):  # the scores would index past it
        raise ValueError(f"run_hypotheses: weights must have rgb's shape (H, W) = {(h, w)}, "
                         f"got {np.shape(weights)}")
    stops = detector.stop_confidence is not None or detector.stop_moved is not None
    candidates: list[tuple] = []
    followed: list[np.ndarray | None] = []  # each refined seed's followed columns
    refined_from: list[int] = []  # candidate index of each entry of followed
    skipped = 0
    for k in range(detector.hypotheses):
        seed = detector.random_state + k
        if detector.same_rows is None and not stops:
            candidates.append(rows_from_clusters(detector, fit, clusters, rgb, homography,
                                                 follow, weights, seed, timings, sums))
            continue
        stages: dict[str, float] = {}
        kept, rejected, rows = follow_seed(detector, fit, clusters, homography, follow, seed,
                                           stages)
        cols = rows_to_columns(rows, h, w) if len(rows) >= 2 else None
        near = [j for j, other in zip(refined_from, followed, strict=True)
                if rows_distance(cols, other) <= detector.same_rows] \
            if detector.same_rows is not None else []
        twin = near[0] if near else None
        if twin is not None:  # its refinement would start where the twin's did
            candidate = (kept, rejected, *candidates[twin][2:])
            skipped += 1
        else:
            candidate = (kept, rejected,
                         *refine_followed(detector, rows, rgb, weights, sums, seed, stages))
            followed.append(cols)
            refined_from.append(k)
        for name, seconds in stages.items():
            timings[name] = timings.get(name, 0.0) + seconds * 1e3
        if twin is not None and detector.stop_on_same:  # two seeds agree: the rest not run
            candidates.append(candidate)
            skipped += detector.hypotheses - 1 - k
            break
        if twin is None and stops and len(candidate[2]) >= 2:
            reached = False
            if detector.stop_confidence is not None:
                score = candidate[4]
                if score is None:  # scored once here, reused by the selection
                    score = row_confidence(weights if weights is not None
                                           else plant_weights(rgb), candidate[2])
                    candidate = (*candidate[:4], score)
                reached = score >= detector.stop_confidence
            if not reached and detector.stop_moved is not None:
                # the refinement hardly moved the followed rows: they were already
                # where the plants hold the model, which other starts reach too
                reached = rows_distance(cols, rows_to_columns(candidate[2], h, w)) \
                    <= detector.stop_moved
            candidates.append(candidate)
            if reached and detector.plausible_selection:
                # a stop leaves the selection nothing to choose: only at a plausible seed
                reached = plausible(candidate[2], (h, w))
            if reached and detector.alias_check:  # the alias test of the stop, timed as such
                t_alias = time.perf_counter()
                reached = not aliased(detector, candidate[2], weights, sums)
                timings["alias"] = (timings.get("alias", 0.0)
                                    + (time.perf_counter() - t_alias) * 1e3)
            if reached:
                skipped += detector.hypotheses - 1 - k
                # most of k + 1 <= 2 seeds cannot be aliases when seed k is none
                return candidates, k <= 1, skipped
            continue
        candidates.append(candidate)
    return candidates, False, skipped


def rows_from_clusters(
    detector: SeedSettings,
    fit: FitStep,
    clusters: list[np.ndarray],
    rgb: np.ndarray,
    homography: np.ndarray,
    follow: tuple[np.ndarray, tuple[np.ndarray, ...]] | None,
    weights: np.ndarray | None,
    seed: int,
    timings: dict[str, float],
    sums: tuple[np.ndarray, ...] | None = None,
) -> tuple[list[RowCurve], list[RowCurve], list[RowCurve], tuple[RowCurve, ...],
           float | None]:
    """Steps fit, slope window, map, (extend), (refine) for one RANSAC seed.

    Returns the kept and rejected working-image lines, the final image rows, the
    seed rows (before the refinement) and the final rows' :func:`row_confidence` when
    the perspective step computed it (else None); adds each step's milliseconds to
    ``timings``.
    ``weights`` and the refinement's ``sums`` (:func:`agbot_lite.rows.refine.refine_sums`)
    are shared by all seeds.

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`).
    fit : FitStep
        The detector's fit of one cluster, ``fit(cluster, seed) -> RowCurve or None``.
    clusters : list of numpy.ndarray
        (n_i, 2) (x, y) working-pixel points of each cluster.
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3).
    homography : numpy.ndarray
        (3, 3) map from input-image pixels to working pixels.
    follow : tuple or None
        ``(mask, band_sums)`` of the full image when the rows are followed, else None
        (:func:`follow_seed`).
    weights : numpy.ndarray or None
        (H, W) plant weights of ``rgb``, or None.
    seed : int
        RANSAC's random state for this seed.
    timings : dict of str to float
        Milliseconds per step, added to in place.
    sums : tuple of numpy.ndarray or None, default=None
        :func:`~agbot_lite.rows.refine.refine_sums` of ``weights``, or None (computed when
        needed).

    Returns
    -------
    tuple
        ``(kept, rejected, image_rows, seed_rows, confidence)`` as above.
    """
    stages: dict[str, float] = {}
    kept, rejected, image_rows = follow_seed(detector, fit, clusters, homography, follow, seed,
                                             stages)
    candidate = (kept, rejected,
                 *refine_followed(detector, image_rows, rgb, weights, sums, seed, stages))
    for name, seconds in stages.items():
        timings[name] = timings.get(name, 0.0) + seconds * 1e3
    return candidate


def follow_seed(
    detector: SeedSettings,
    fit: FitStep,
    clusters: list[np.ndarray],
    homography: np.ndarray,
    follow: tuple[np.ndarray, tuple[np.ndarray, ...]] | None,
    seed: int,
    stages: dict[str, float],
) -> tuple[list[RowCurve], list[RowCurve], list[RowCurve]]:
    """Steps fit, slope window, map, (extend) for one RANSAC seed: the kept and rejected
    working-image lines and the image rows; adds seconds per step to ``stages``.
    ``homography`` maps input-image pixels to working pixels; ``follow``: the whole image's
    mask and its :func:`agbot_lite.rows.cluster_rows.band_sums` when the rows are followed
    (``Carolif(extend=...)``), else None.

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`); its ``slope_window``,
        ``curved``, ``extend`` and ``extend_window`` settings.
    fit : FitStep
        The detector's fit of one cluster, ``fit(cluster, seed) -> RowCurve or None``.
    clusters : list of numpy.ndarray
        (n_i, 2) (x, y) working-pixel points of each cluster.
    homography : numpy.ndarray
        (3, 3) map from input-image pixels to working pixels.
    follow : tuple or None
        ``(mask, band_sums)`` or None, as above.
    seed : int
        RANSAC's random state.
    stages : dict of str to float
        Seconds per step ("fit", "map", "extend"), added to in place.

    Returns
    -------
    kept, rejected : list of RowCurve
        Working-image lines inside / outside the slope window.
    image_rows : list of RowCurve
        The kept lines in input-image pixels (followed when ``follow`` is given).
    """
    t4 = time.perf_counter()
    lo, hi = detector.slope_window
    kept, rejected = [], []
    for cluster in clusters:
        row = fit(cluster, seed)
        if row is None:
            continue
        (kept if lo <= row.angle_deg() <= hi else rejected).append(row)
    t5 = time.perf_counter()
    image_rows = rows_to_image(kept, homography)
    t6 = time.perf_counter()
    stages["fit"] = stages.get("fit", 0.0) + t5 - t4
    stages["map"] = stages.get("map", 0.0) + t6 - t5
    if follow is not None:
        degree = 2 if detector.curved else 1
        image_rows = extend_rows(image_rows, follow[0], degree=degree, sums=follow[1],
                                 window_fraction=detector.extend_window, random_state=seed)
        if detector.curved:
            image_rows = merge_duplicate_rows(image_rows)
        stages["extend"] = stages.get("extend", 0.0) + time.perf_counter() - t6
    return kept, rejected, image_rows


def refine_followed(
    detector: SeedSettings, image_rows: list[RowCurve], rgb: np.ndarray, weights: np.ndarray | None,
    sums: tuple[np.ndarray, ...] | None, seed: int, stages: dict[str, float],
) -> tuple[list[RowCurve], tuple[RowCurve, ...], float | None]:
    """One seed's image rows through the refinement if on (:func:`refine_seed`): the
    final rows, the seed rows before it (sorted; empty without a refinement) and the
    final rows' confidence when the perspective step computed it (else None).

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`); its ``refine`` setting and
        those of :func:`refine_seed`.
    image_rows : list of RowCurve
        The seed's rows in input-image pixels.
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3).
    weights : numpy.ndarray or None
        (H, W) plant weights of ``rgb``, or None (computed when needed).
    sums : tuple of numpy.ndarray or None
        :func:`~agbot_lite.rows.refine.refine_sums` of ``weights``, or None.
    seed : int
        The seed's random state.
    stages : dict of str to float
        Seconds per step, added to in place.

    Returns
    -------
    tuple
        ``(rows, seed_rows, confidence)`` as above.
    """
    seed_rows: tuple[RowCurve, ...] = ()
    confidence = None
    if detector.refine:
        refined_rows, ok, confidence = refine_seed(detector, image_rows, rgb, weights, sums,
                                                   seed, stages)
        if ok:
            seed_rows = sort_rows(image_rows, float(rgb.shape[0] - 1))
        image_rows = refined_rows
    return image_rows, seed_rows, confidence


def refine_seed(
    detector: SeedSettings, rows: list[RowCurve], rgb: np.ndarray, weights: np.ndarray | None,
    sums: tuple[np.ndarray, ...] | None, seed: int, stages: dict[str, float] | None = None,
) -> tuple[list[RowCurve], bool, float | None]:
    """One seed's image rows through our refinement (``refine=True``): the joint model
    (:func:`agbot_lite.rows.refine.refine_rows` with ``joint_options``) and, with
    ``perspective=True``, the perspective refit (with ``"selected"`` only the winning
    seed is refitted, in :meth:`~agbot_lite.rows.carolif.Carolif.detect`).  Every seed's
    rows and the alias check's doubled starts (:func:`agbot_lite.rows.spacing.undo_aliases`)
    go through here.

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`); its ``curved``,
        ``row_relax``, ``joint_options``, ``perspective`` and ``bend_stride`` settings.
    rows : list of RowCurve
        The seed's rows in image pixels.
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3).
    weights, sums : numpy.ndarray, tuple of numpy.ndarray or None
        :func:`~agbot_lite.rows.plant_score.plant_weights` of ``rgb`` and their
        :func:`~agbot_lite.rows.refine.refine_sums` (None: computed here).
    seed : int
        The seed's random state.
    stages : dict of str to float or None, default=None
        Seconds spent, added under "refine" and "perspective"; None: not recorded.

    Returns
    -------
    tuple
        ``(rows, refined, confidence)``: the refined rows (``rows`` when the joint fit
        failed), whether the joint fit succeeded, and the rows' ``row_confidence`` when
        the perspective step already computed it (else None).
    """
    stages = {} if stages is None else stages
    t0 = time.perf_counter()
    # the joint model (rows.joint): straight lines through one vanishing point, or a
    # cubic shape with a quadratic spacing for curved rows (docs/rows.md)
    extra = (dict(degree=2, joint_degrees=(3, 2)) if detector.curved
             else dict(joint_degrees=(1, 1)))
    if detector.row_relax is not None and not detector.curved:  # free per-row straight lines
        extra["relax"] = detector.row_relax
        extra["relax_fractions"] = tuple(detector.relax_fractions)
    refined = refine_rows(rgb, rows, random_state=seed, weights=weights, sums=sums,
                          joint_options=detector.joint_options,
                          row_step=detector.refine_row_step, **extra)
    out = list(rows) if refined is None else refined
    stages["refine"] = stages.get("refine", 0.0) + time.perf_counter() - t0
    confidence = None
    if detector.perspective is True:
        t1 = time.perf_counter()
        out, confidence = perspective_refit(detector, out, rgb, weights, sums)
        stages["perspective"] = stages.get("perspective", 0.0) + time.perf_counter() - t1
    return out, refined is not None, confidence


def perspective_refit(
    detector: SeedSettings, rows: list[RowCurve], rgb: np.ndarray, weights: np.ndarray | None,
    sums: tuple[np.ndarray, ...] | None,
) -> tuple[list[RowCurve], float | None]:
    """``rows`` refitted by the perspective row model, kept only when the plants follow
    them at least as well (:func:`row_confidence`; on straight rows the bend terms only
    add noise, docs/rows.md).  Returns the rows and their confidence (both were scored
    to compare them; the selection of seeds reuses it), or None when the refit failed
    and nothing was scored.

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`); its ``bend_stride`` and
        ``bend_grid``.
    rows : list of RowCurve
        Rows in input-image pixels (the joint model's).
    rgb : numpy.ndarray
        The input image, uint8 (H, W, 3).
    weights : numpy.ndarray or None
        (H, W) plant weights of ``rgb``, or None (computed here).
    sums : tuple of numpy.ndarray or None
        :func:`~agbot_lite.rows.refine.refine_sums` of ``weights``, or None.

    Returns
    -------
    rows : list of RowCurve
        The refit or ``rows``, whichever the plants follow better (ties: the refit).
    confidence : float or None
        Their :func:`row_confidence`; None when the refit failed.
    """
    from agbot_lite.rows.perspective import perspective_rows

    w = weights if weights is not None else plant_weights(rgb)
    stride = tuple(int(v) for v in detector.bend_stride)
    grid = tuple(int(v) for v in detector.bend_grid)
    options: dict = {"stride": stride} if stride != (1, 1) else {}
    if grid != BEND_GRID:  # (search_bend's default: its calls as before)
        options["n_grid"] = grid
    bent = perspective_rows(w, list(rows), sums=sums[1:] if sums is not None else None,
                            shift_options=options or None)
    if bent is None:
        return list(rows), None
    score = row_confidence(w, bent)
    before = row_confidence(w, list(rows))
    if score >= before:
        return bent, score
    return list(rows), before


def aliased(detector: SeedSettings, rows: list[RowCurve], weights: np.ndarray | None,
            sums: tuple[np.ndarray, ...] | None) -> bool:
    """Whether ``alias_check`` is on and ``rows`` look like a half-spacing alias
    (:func:`agbot_lite.rows.spacing.alias_parity`): then the other seeds are needed for
    the alias check's vote.

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`); its ``alias_check``.
    rows : list of RowCurve
        Rows in input-image pixels.
    weights : numpy.ndarray or None
        (H, W) plant weights, or None.
    sums : tuple of numpy.ndarray or None
        :func:`~agbot_lite.rows.refine.refine_sums` of ``weights``, or None.

    Returns
    -------
    bool
        True for a half-spacing alias (always False with ``alias_check`` off or without
        ``weights`` and ``sums``).
    """
    if not detector.alias_check or weights is None or sums is None:
        return False
    from agbot_lite.rows.spacing import alias_parity

    cols = rows_to_columns(rows, *weights.shape)
    return bool(np.isfinite(cols).all()) and alias_parity(weights, cols,
                                                          sums=sums[1:]) is not None


def geometry_rescue(
    detector: SeedSettings, rows: list[RowCurve], confidence: float | None, weights: np.ndarray,
    timings: dict[str, float], frame: dict | None = None,
) -> tuple[list[RowCurve], float]:
    """The rows, or the rows started from the image's own geometry
    (:func:`agbot_lite.rows.joint.rows_from_geometry`) when the clusters gave fewer than
    two rows, or rows that would fail the ``min_confidence`` gate or whose spacing grows
    towards the top (:func:`agbot_lite.rows.plausible.ground_spacing_grows`): the
    clusters locked onto a wrong pattern.  The geometry's rows replace rows only with a
    higher :func:`row_confidence`.  ``confidence``: the rows' confidence if known (None:
    computed here); ``weights``: the (H, W) plant weights; ``timings`` gets "rescue" (ms)
    when the geometry was searched.  Returns the rows and their confidence
    (``Carolif(geometry_rescue=True)``'s step).

    Parameters
    ----------
    detector : SeedSettings
        The detector (:class:`agbot_lite.rows.carolif.Carolif`); its ``min_confidence``,
        ``curved``, ``joint_options`` and ``row_relax``.
    rows : list of RowCurve
        The winning rows in input-image pixels.
    confidence : float or None
        Their :func:`row_confidence`, or None.
    weights : numpy.ndarray
        (H, W) plant weights of the input image.
    timings : dict of str to float
        Milliseconds per step; "rescue" is set when the geometry was searched.
    frame : dict or None, default=None
        Per-frame work shared by the runs on one image (``Carolif._detect``): the rescued
        rows and their score are kept there under the settings they depend on, so a
        retry's second run on the same ``weights`` does not search the geometry again;
        None: not kept.

    Returns
    -------
    rows : list of RowCurve
        ``rows`` or the geometry's rows.
    confidence : float
        Their :func:`row_confidence`.
    """
    if len(rows) >= 2 and confidence is None:
        confidence = row_confidence(weights, rows)
    if (len(rows) >= 2 and confidence >= detector.min_confidence
            and not ground_spacing_grows(rows, weights.shape)):
        return rows, confidence
    from agbot_lite.rows.joint import rows_from_geometry

    t0 = time.perf_counter()
    # (what the rescue depends on besides the weights, which are the frame's)
    key = ("rescue", detector.curved, repr(detector.joint_options), detector.row_relax,
           tuple(detector.relax_fractions))
    if frame is None or key not in frame:
        # no strength gate of the geometry's own: its rows pass min_confidence like any rows
        rescued = rows_from_geometry(weights, curved=detector.curved, min_strength=0.0,
                                     fit_options=detector.joint_options,
                                     relax=detector.row_relax,
                                     relax_fractions=tuple(detector.relax_fractions))
        found = (tuple(rescued), row_confidence(weights, rescued))
        if frame is not None:
            frame[key] = found
    else:
        found = frame[key]
    rescued, score = list(found[0]), found[1]
    timings["rescue"] = (time.perf_counter() - t0) * 1e3
    if len(rows) < 2 or score > confidence:
        return rescued, score
    return rows, confidence
