"""Which detected rows a camera looking down at flat ground can see (rows.plausible).

Rows that are parallel on the ground converge towards the horizon, which lies above them,
so in every image their spacing shrinks (or, seen straight from above, stays) from the
bottom of the image to the top.  Rows whose spacing *grows* towards the top are a wrong
pattern: on zoomed-in CRBD frames (the camera-variant stress test, docs/rows.md,
"generalise") seeds lock onto rows that diverge towards the horizon, 1.1-1.2 times as far
apart at the top as at the bottom, while the annotated rows there are a quarter as far apart.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.rows.base import RowCurve, rows_to_columns

#: Spacing growth towards the top that still counts as parallel (fraction of the mean
#: spacing; the wobble :func:`agbot_lite.rows.joint.check_rows` allows).
GROWTH_TOLERANCE = 0.05


#: At the first image row (from the bottom) where one of the two gaps between the three
#: central rows closes, the other must be below this fraction of its bottom width: rows
#: through one vanishing point close both gaps there together.
VANISHING_FRACTION = 0.25


def _image_shape(shape) -> tuple[int, int]:
    """``shape`` as the image's (height, width) in pixels; one clear error otherwise."""
    try:
        height, width = (int(v) for v in tuple(shape)[:2])
    except (TypeError, ValueError):
        height = width = 0
    if isinstance(shape, str):  # tuple("240x320") would read as (2, 4)
        height = width = 0
    if height < 2 or width < 2:
        raise ValueError(f"shape must be the image's (height, width) in pixels (>= 2 each), "
                         f"got {shape!r}")
    return height, width


def _gaps(rows: list[RowCurve], shape: tuple[int, int]) -> np.ndarray | None:
    """(n, 2) left and right gaps between the three central rows, bottom row first, signed so
    that both are positive at the bottom; None when there is nothing to judge."""
    height, width = _image_shape(shape)
    if len(rows) < 2:
        return None
    cols = rows_to_columns(rows, height, width)
    cols = cols[np.isfinite(cols).all(axis=1)][::-1]
    if len(cols) < 2:
        return None
    gaps = np.diff(cols, axis=1)
    return gaps * np.where(gaps[0] < 0, -1.0, 1.0)


def _closes(gaps: np.ndarray) -> int | None:
    """Index (from the bottom) of the first image row where a gap closes, or None."""
    closed = np.flatnonzero((gaps <= 0).any(axis=1))
    return int(closed[0]) if closed.size else None


def _crossing(gaps: np.ndarray) -> bool:
    i = _closes(gaps)
    return i is not None and bool(np.any(gaps[i] > VANISHING_FRACTION * gaps[0]))


def _growing(gaps: np.ndarray, tolerance: float) -> bool:
    i = _closes(gaps)
    ground = gaps if i is None else gaps[:i]
    if len(ground) < 2:
        return False
    mean = ground.mean(axis=1)
    return bool(mean.max() > (1.0 + tolerance) * mean[0])


def rows_cross(rows: list[RowCurve], shape: tuple[int, int]) -> bool:
    """Whether two of the three central rows (:func:`~agbot_lite.rows.base.rows_to_columns`)
    cross where the third does not: going up from the bottom, at the first image row where
    one gap between them closes the other is still wider than :data:`VANISHING_FRACTION` of
    its width at the bottom.  Rows meeting at one vanishing point (inside the frame when
    the horizon is) close both gaps together and pass.

    Parameters
    ----------
    rows : list of RowCurve
        Detected rows in image pixels.
    shape : tuple of int
        The image's (height, width) in pixels.

    Returns
    -------
    bool
        False also when there is nothing to judge (fewer than two rows, or fewer than two
        image rows where the three central rows are all defined).
    """
    gaps = _gaps(rows, shape)
    return gaps is not None and _crossing(gaps)


def ground_spacing_grows(rows: list[RowCurve], shape: tuple[int, int],
                         tolerance: float = GROWTH_TOLERANCE) -> bool:
    """Whether the three central rows' mean gap rises above its bottom value by more than
    ``tolerance`` times the bottom value anywhere below the image row where a gap first
    closes (the vanishing point; above it there is no ground).  Unlike comparing the top
    and bottom image rows only, it holds for frames whose horizon lies inside the image,
    where rows through the vanishing point swap sides above it and their top image row is
    wider than the bottom one.

    Parameters
    ----------
    rows : list of RowCurve
        Detected rows in image pixels.
    shape : tuple of int
        The image's (height, width) in pixels.
    tolerance : float, default=GROWTH_TOLERANCE
        Allowed rise of the mean gap, as a fraction of its bottom value (finite, >= 0).

    Returns
    -------
    bool
        False also when there is nothing to judge (as :func:`rows_cross`).
    """
    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
    gaps = _gaps(rows, shape)
    return gaps is not None and _growing(gaps, tolerance)


def plausible(rows: list[RowCurve], shape: tuple[int, int]) -> bool:
    """Neither :func:`ground_spacing_grows` nor :func:`rows_cross`: rows a camera above flat
    ground can see (the rows' columns are computed once).

    Parameters
    ----------
    rows : list of RowCurve
        Detected rows in image pixels.
    shape : tuple of int
        The image's (height, width) in pixels.

    Returns
    -------
    bool
        True also when there is nothing to judge (fewer than two rows, or fewer than two
        image rows where the three central rows are all defined).
    """
    gaps = _gaps(rows, shape)
    return gaps is None or not (_growing(gaps, GROWTH_TOLERANCE) or _crossing(gaps))


def plausible_best(scores: list[float], candidates: list[list[RowCurve]],
                   shape: tuple[int, int]) -> int:
    """Index of the highest of ``scores`` among the ``candidates`` (one list of rows each)
    that are :func:`plausible` (rows that neither cross nor grow apart towards the top); the
    highest of all when none passes.  Ties go to the first, as ``numpy.argmax``.

    Parameters
    ----------
    scores : list of float
        One score per candidate (higher is better).
    candidates : list of list of RowCurve
        Each candidate's rows, image pixels.
    shape : tuple of int
        The image's (height, width) in pixels.

    Returns
    -------
    int
        Index into ``candidates``.

    Raises
    ------
    ValueError
        If ``scores`` and ``candidates`` are empty or differ in length, or ``shape`` is bad.
    """
    if len(scores) != len(candidates) or not scores:
        raise ValueError(f"scores and candidates must be non-empty and of one length, got "
                         f"{len(scores)} and {len(candidates)}")
    values = np.asarray(scores, dtype=float)
    order = np.argsort(-values, kind="stable")  # best first, ties in their order
    for i in order:  # usually the best passes: one look at its rows
        if plausible(candidates[i], shape):
            return int(i)
    return int(order[0])
