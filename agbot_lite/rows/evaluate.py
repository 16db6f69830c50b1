"""Scoring crop-row detections: CRDA, a documented IoU, and row detection counts (ch. 3).

Three ways to score, each answering a different question:

**CRDA** (crop row detection accuracy) is the score published with the Crop Row Benchmark
Dataset (Vidović, Cupec & Hocenski 2016).  A detector hands in three adjacent rows as one
column per image row, ``u[v, i]`` with ``i`` in {-1, 0, 1} (the ``.tmg`` form).  The ground
truth of image row ``v`` is ``u*[v, k] = W/2 + c_v + k d_v`` (``.crp`` file).  Each image row
and crop row scores

    s(v, i) = max(0, 1 - ((u*[v, s + i] - u[v, i]) / (sigma d_v))^2),   sigma = 0.1,

the scores are averaged over the three rows and all ground-truth image rows, and the
three-row window is slid over 9 adjacent ground-truth rows (``s = -3 .. 3``) keeping the best.
A detection off by a tenth of the row spacing or more scores 0 in that image row; one off
by 3 % of the spacing still scores 0.91.  :func:`crda` reproduces the per-image TMGEM scores
listed with crbd-dev to 1e-4.

**IoU** (thesis §3.5.2, fig. 3.6-3.7).  The thesis compares axis-aligned bounding boxes of
ground-truth and detected line segments for three rows, but leaves the details open.  Our
definition (:func:`row_iou`), chosen so that it is well defined for every line:

1. *Which rows*: the three detected rows of the ``.tmg`` form, matched to three adjacent
   ground-truth rows ``s-1, s, s+1``; the shift ``s`` in -3..3 with the best mean IoU wins,
   exactly as CRDA slides its window.
2. *Vertical extent*: the ground-truth image rows (first row with visible crops to the
   bottom), for the detected line as well; a detection is judged where there is truth.
3. *Box of a line*: the column range the line covers over those image rows, widened by
   ``pad = pad_fraction * mean(d)`` on each side and clipped to the image.  The padding makes
   a perfectly vertical line a box rather than a zero-width sliver; with the default
   ``pad_fraction = 0.25`` the boxes of two adjacent true rows just touch, so each row owns
   the band half-way to its neighbours.
4. A missing detected row scores IoU 0; the image's IoU is the mean over the three rows.

Since both boxes of a pair span the same image rows, their IoU is the ratio of the
overlap to the union of their column intervals.  For two vertical lines ``delta`` pixels
apart it is ``(2 pad - delta) / (2 pad + delta)``.

**Detection counts** (table 3.4): on video with known ground truth, each detected row is a
true positive if it lies within a tolerance of a true row (one-to-one matching by the
Hungarian algorithm), otherwise a false positive; unmatched true rows are false negatives.
The thesis's accuracy is ``TP / (TP + FP + FN)`` (there are no true negatives in row
detection): its printed precision and recall give back its printed accuracy this way
(0.966 and 0.933 -> 0.903; 0.845 and 0.898 -> 0.771).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.base import rows_to_columns as rows_to_columns  # scored here, lives in base
from agbot_lite.vision.checks import Interval, validate_params

#: CRDA's tolerance as a fraction of the row spacing (the benchmark's sigma).
CRDA_SIGMA = 0.1
#: Shifts of the three-row window over the ground truth (9 adjacent rows).
CRDA_SHIFTS = tuple(range(-3, 4))


# --------------------------------------------------------------------------- CRDA
@dataclass(frozen=True)
class CRDAResult:
    """CRDA of one image with its intermediates.

    Parameters
    ----------
    score : float
        The image's CRDA in [0, 1].
    shift : int
        Best window shift ``s``: detected rows -1, 0, 1 matched to true rows s-1, s, s+1.
    per_row : numpy.ndarray
        Scores (n_gt_rows, 3) at the best shift, per ground-truth image row and crop row.
    by_shift : numpy.ndarray
        Mean score for every shift, shape (len(shifts),).
    """

    score: float
    shift: int
    per_row: np.ndarray
    by_shift: np.ndarray


def _check_truth(truth: CropRowTruth) -> None:
    if not isinstance(truth, CropRowTruth):
        raise TypeError(f"truth must be a CropRowTruth, got {type(truth).__name__}")


def _check_positive(value: float, name: str, what: str) -> None:
    """A finite real number > 0 (not a bool or a string), or a ValueError naming it."""
    if not Interval(float, 0, closed="neither")(value):
        raise ValueError(f"{name} must be a finite number > 0 ({what}), got {value!r}")


def _check_range(value, name: str) -> tuple[float, float]:
    """``(lo, hi)``: two finite real numbers (not bools or strings), or a ValueError."""
    if (isinstance(value, str) or not isinstance(value, Sequence | np.ndarray)
            or len(value) != 2 or not all(Interval(float)(v) for v in value)):
        raise ValueError(f"{name} must be two finite numbers (lo, hi), pixels, got {value!r}")
    return float(value[0]), float(value[1])


def _check_columns(columns: np.ndarray, truth: CropRowTruth) -> np.ndarray:
    _check_truth(truth)
    raw = np.asarray(columns)
    if raw.dtype.kind not in "iuf":  # strings were parsed and bools read as columns 0 / 1
        raise ValueError(f"columns must be numbers (pixels, NaN for a missing row), got dtype "
                         f"{raw.dtype}")
    columns = raw.astype(float)
    if np.isinf(columns).any():  # scored 0 as if missing, silently
        raise ValueError(f"columns must be finite pixels or NaN (a missing row), got "
                         f"{np.count_nonzero(np.isinf(columns))} infinite value(s)")
    if columns.ndim != 2 or columns.shape[1] != 3:
        raise ValueError(
            f"columns must have shape (height, 3) (the .tmg form), got {columns.shape}"
        )
    if columns.shape[0] != truth.height:
        raise ValueError(
            f"columns have {columns.shape[0]} image rows but the ground truth's image has "
            f"{truth.height}"
        )
    return columns


def crda_scores(
    detected: np.ndarray, reference: np.ndarray, spacing: np.ndarray, sigma: float = CRDA_SIGMA
) -> np.ndarray:
    """CRDA's per-row score ``max(0, 1 - ((reference - detected) / (sigma d))^2)``.

    NaN on either side scores 0.  Used by :func:`crda_details` against the ground
    truth and by :func:`agbot_lite.rows.plant_score.plant_crda` against the plants' centres.

    Parameters
    ----------
    detected : numpy.ndarray
        (n, 3) detected columns, pixels (NaN where a row is missing).
    reference : numpy.ndarray
        (n, 3) reference columns (ground truth or plant centres), pixels.
    spacing : numpy.ndarray
        (n,) row spacing ``d`` of each image row, pixels.
    sigma : float, default=CRDA_SIGMA
        Tolerance as a fraction of the spacing (0.1), finite and > 0.

    Returns
    -------
    numpy.ndarray
        (n, 3) scores in [0, 1].

    Raises
    ------
    ValueError
        ``sigma`` not a finite number > 0, arrays that are not numbers, or shapes other
        than ``(n, 3)``, ``(n, 3)``, ``(n,)``.
    """
    _check_sigma(sigma)
    # a row count that differed was numpy's broadcast error, a string spacing a UFuncTypeError
    arrays = {"detected": detected, "reference": reference, "spacing": spacing}
    for name, value in arrays.items():
        if np.asarray(value).dtype.kind not in "iuf":
            raise ValueError(f"crda_scores: {name} must be numbers, got dtype "
                             f"{np.asarray(value).dtype}")
    shapes = {name: np.shape(value) for name, value in arrays.items()}
    n = shapes["spacing"][0] if len(shapes["spacing"]) == 1 else -1
    if shapes["detected"] != (n, 3) or shapes["reference"] != (n, 3):
        raise ValueError(f"crda_scores: detected and reference must be (n, 3) and spacing "
                         f"(n,), got shapes {shapes}")
    with np.errstate(invalid="ignore"):
        per_row = np.maximum(0.0, 1.0 - ((reference - detected) / (sigma * spacing[:, None])) ** 2)
    return np.nan_to_num(per_row, nan=0.0)


def _check_sigma(sigma: float) -> None:
    _check_positive(sigma, "sigma", "a fraction of the row spacing")


def _check_shifts(shifts: Sequence[int]) -> tuple[int, ...]:
    """``shifts`` as a tuple of ints; one clear error for an empty or non-integer one."""
    out = tuple(shifts)
    if not out or not all(isinstance(s, int | np.integer) and not isinstance(s, bool)
                          for s in out):
        raise ValueError(f"shifts must be a non-empty sequence of integer row shifts, got "
                         f"{shifts!r}")
    return out


def crda_details(
    columns: np.ndarray,
    truth: CropRowTruth,
    *,
    sigma: float = CRDA_SIGMA,
    shifts: Sequence[int] = CRDA_SHIFTS,
) -> CRDAResult:
    """CRDA of a (height, 3) ``.tmg``-form detection against ``.crp`` ground truth.

    Only the ground-truth image rows (``truth.rows``) are scored; NaN columns score 0.

    Parameters
    ----------
    columns : numpy.ndarray
        (truth.height, 3) absolute columns in pixels of detected rows -1, 0, 1 per image row
        (:func:`~agbot_lite.rows.base.rows_to_columns`), NaN where a row is missing.
    truth : CropRowTruth
        The image's ``.crp`` ground truth.
    sigma : float, default=CRDA_SIGMA
        Tolerance as a fraction of the row spacing (the benchmark's 0.1).
    shifts : sequence of int, default=CRDA_SHIFTS
        Window shifts ``s`` tried (-3 .. 3); the best wins.  Must not be empty.

    Returns
    -------
    CRDAResult
        Score, best shift, per-row scores and the mean of every shift.

    Raises
    ------
    TypeError
        ``truth`` not a :class:`~agbot_lite.datasets.crbd.CropRowTruth`.
    ValueError
        ``columns`` not of shape (truth.height, 3), ``sigma`` not a finite number > 0, or
        ``shifts`` empty or not integers.
    """
    columns = _check_columns(columns, truth)
    _check_sigma(sigma)
    shifts = _check_shifts(shifts)
    u = columns[truth.rows]  # (n, 3)
    scores = []
    per_rows = []
    for s in shifts:
        per_row = crda_scores(u, truth.columns(np.array([s - 1, s, s + 1])), truth.spacing, sigma)
        per_rows.append(per_row)
        scores.append(per_row.mean())
    by_shift = np.array(scores)
    best = int(np.argmax(by_shift))
    return CRDAResult(float(by_shift[best]), int(shifts[best]), per_rows[best], by_shift)


def crda(columns: np.ndarray, truth: CropRowTruth, *, sigma: float = CRDA_SIGMA) -> float:
    """The benchmark's CRDA score of one image, in [0, 1] (see the module docstring).

    Parameters
    ----------
    columns : numpy.ndarray
        (truth.height, 3) ``.tmg``-form detection, pixels, NaN where a row is missing.
    truth : CropRowTruth
        The image's ``.crp`` ground truth.
    sigma : float, default=CRDA_SIGMA
        Tolerance as a fraction of the row spacing (0.1).

    Returns
    -------
    float
        ``crda_details(columns, truth, sigma=sigma).score``.

    Raises
    ------
    TypeError, ValueError
        As :func:`crda_details`.
    """
    return crda_details(columns, truth, sigma=sigma).score


def crda_ceiling(
    truth: CropRowTruth, degree: int = 1, *, sigma: float = CRDA_SIGMA
) -> tuple[float, np.ndarray]:
    """The highest CRDA that rows of polynomials ``x(y)`` of ``degree`` reach on ``truth``.

    What the best rows of that shape score, the ceiling of a detector whose rows are such
    polynomials: with ``degree=1``, the most any straight-line detector can reach on this
    image, however well it finds the plants (up to the optimiser's accuracy, below).
    On curved rows the best lines are not the least-squares fits to the truth: CRDA scores
    an image row 0 once a row is off by a tenth of the spacing, so the best line follows
    the truth exactly over as many image rows as it can and gives the rest up.

    Every ground-truth row that CRDA's sliding window can reach (``-4 .. 4``) is optimised
    alone (within a window CRDA is the mean of its three rows' own scores): SciPy's
    Nelder-Mead (``scipy.optimize.minimize``) on the polynomial's coefficients, from
    least-squares fits to six stretches of the truth (all of it, the lower two thirds and
    third, the upper two thirds and third, the middle third), keeping the best; then the best
    window of three adjacent rows, as CRDA slides it.  A numerical optimum, so a lower bound
    of the exact ceiling: a detection may beat it by a little where the optimiser stopped
    short (on crbd-dev no straight CAROLIF detection does, for any seed).

    Parameters
    ----------
    truth : CropRowTruth
        The image's ``.crp`` ground truth.
    degree : int, default=1
        Polynomial degree of the rows (1 = straight lines), 0 to 5.
    sigma : float, default=CRDA_SIGMA
        CRDA's tolerance, a fraction of the row spacing (0.1).

    Returns
    -------
    tuple
        ``(score, columns)``: ``crda(columns, truth, sigma=sigma)`` in [0, 1], and the
        (truth.height, 3) ``.tmg``-form columns (pixels) of the best window's three rows.

    Raises
    ------
    TypeError
        ``truth`` not a :class:`~agbot_lite.datasets.crbd.CropRowTruth`.
    ValueError
        ``degree`` not an integer in 0..5, fewer ground-truth image rows than
        ``degree + 1``, or ``sigma`` not a finite number > 0.
    """
    from scipy.optimize import minimize

    from agbot_lite.vision.checks import Interval, validate_params

    if not isinstance(truth, CropRowTruth):
        raise TypeError(f"crda_ceiling: truth must be a CropRowTruth, got {type(truth).__name__}")
    validate_params("crda_ceiling", {"degree": degree}, {"degree": Interval(int, 0, 5)})
    _check_sigma(sigma)
    ys = truth.rows.astype(float)
    if len(ys) < degree + 1:
        raise ValueError(f"crda_ceiling: {len(ys)} ground-truth image rows cannot fix a "
                         f"polynomial of degree {degree}")
    centre, scale = float(ys.mean()), max(float(np.ptp(ys)), 1.0)
    t = (ys - centre) / scale  # conditioning: coefficients of similar size
    tolerance = sigma * truth.spacing
    every = (np.arange(truth.height, dtype=float) - centre) / scale
    n = len(t)
    stretches = [slice(a, b) for a, b in ((0, n), (n // 3, n), (2 * n // 3, n), (0, 2 * n // 3),
                                          (0, n // 3), (n // 3, 2 * n // 3))
                 if b - a >= degree + 1] or [slice(0, n)]
    reach = max(abs(s) for s in CRDA_SHIFTS) + 1  # rows -4 .. 4
    best_score, best_coef = {}, {}
    for k in range(-reach, reach + 1):
        target = truth.columns(k)

        def loss(coef, target=target):  # minus the row's CRDA over the truth's image rows
            return -np.maximum(0.0, 1.0 - ((target - np.polyval(coef, t)) / tolerance) ** 2).mean()

        fits = [minimize(loss, np.polyfit(t[part], target[part], degree), method="Nelder-Mead",
                         options={"xatol": 1e-4, "fatol": 1e-7, "maxiter": 2000 * (degree + 1)})
                for part in stretches]
        fit = min(fits, key=lambda f: f.fun)
        best_score[k], best_coef[k] = -fit.fun, fit.x
    shift = max(CRDA_SHIFTS, key=lambda s: sum(best_score[k] for k in (s - 1, s, s + 1)))
    columns = np.column_stack([np.polyval(best_coef[k], every) for k in (shift - 1, shift,
                                                                          shift + 1)])
    return crda(columns, truth, sigma=sigma), columns


# --------------------------------------------------------------------------- IoU
@dataclass(frozen=True)
class IoUResult:
    """Bounding-box IoU of one image (our definition of thesis §3.5.2, module docstring).

    Parameters
    ----------
    score : float
        Mean IoU over the three rows, in [0, 1].
    shift : int
        Best window shift, as in :class:`CRDAResult`.
    per_row : numpy.ndarray
        IoU of each of the three rows, shape (3,).
    truth_boxes, detected_boxes : numpy.ndarray
        Boxes (x0, y0, x1, y1) in pixels, shape (3, 4); NaN rows for missing detections.
    """

    score: float
    shift: int
    per_row: np.ndarray
    truth_boxes: np.ndarray
    detected_boxes: np.ndarray


def _boxes(columns: np.ndarray, y0: float, y1: float, pad: float, width: int) -> np.ndarray:
    """Column interval of each of the 3 columns (n, 3), padded and clipped -> (3, 4) boxes."""
    with np.errstate(invalid="ignore"):
        lo = np.clip(np.min(columns, axis=0) - pad, 0, width)
        hi = np.clip(np.max(columns, axis=0) + pad, 0, width)
    boxes = np.column_stack([lo, np.full(3, y0), hi, np.full(3, y1)])
    boxes[~np.all(np.isfinite(columns), axis=0)] = np.nan
    return boxes


def row_iou(
    columns: np.ndarray,
    truth: CropRowTruth,
    *,
    pad_fraction: float = 0.25,
    shifts: Sequence[int] = CRDA_SHIFTS,
) -> IoUResult:
    """IoU of the bounding boxes of three detected and three true rows (our protocol).

    ``columns`` is the (height, 3) ``.tmg`` form; see the module docstring for the
    definition (ground-truth vertical extent, boxes padded by ``pad_fraction`` times the
    mean row spacing, best of the shifts, missing rows score 0).

    Parameters
    ----------
    columns : numpy.ndarray
        (truth.height, 3) ``.tmg``-form detection, pixels, NaN where a row is missing.
    truth : CropRowTruth
        The image's ``.crp`` ground truth.
    pad_fraction : float, default=0.25
        Box padding on each side, in mean row spacings.
    shifts : sequence of int, default=CRDA_SHIFTS
        Window shifts tried (-3 .. 3); the first with the best mean IoU wins.  Must not be
        empty.

    Returns
    -------
    IoUResult
        Mean and per-row IoU, best shift, both sets of boxes.

    Raises
    ------
    TypeError
        ``truth`` not a :class:`~agbot_lite.datasets.crbd.CropRowTruth`.
    ValueError
        ``columns`` not of shape (truth.height, 3), ``pad_fraction`` not a finite number
        > 0, or ``shifts`` empty or not integers.
    """
    columns = _check_columns(columns, truth)
    _check_positive(pad_fraction, "pad_fraction", "mean row spacings")
    shifts = _check_shifts(shifts)
    u = columns[truth.rows]
    pad = pad_fraction * float(np.mean(truth.spacing))
    y0, y1 = float(truth.first_row), float(truth.height)
    det = _boxes(u, y0, y1, pad, truth.width)
    best = None
    for s in shifts:
        gt = _boxes(truth.columns(np.array([s - 1, s, s + 1])), y0, y1, pad, truth.width)
        inter = np.clip(np.minimum(det[:, 2], gt[:, 2]) - np.maximum(det[:, 0], gt[:, 0]), 0, None)
        union = (det[:, 2] - det[:, 0]) + (gt[:, 2] - gt[:, 0]) - inter
        with np.errstate(invalid="ignore", divide="ignore"):
            iou = np.where(union > 0, inter / union, 0.0)
        iou = np.nan_to_num(iou, nan=0.0)
        if best is None or iou.mean() > best[0].mean():
            best = (iou, s, gt)
    iou, s, gt = best
    return IoUResult(float(iou.mean()), int(s), iou, gt, det)


# --------------------------------------------------------------------------- counts
@dataclass(frozen=True)
class DetectionCounts:
    """True/false positive and false negative rows, summed over frames (table 3.4).

    Counts add with ``+``.

    Parameters
    ----------
    tp : int, default=0
        Detected rows matched to a true row.
    fp : int, default=0
        Detected rows matched to none.
    fn : int, default=0
        True rows no detection matched.
    """

    tp: int = 0
    fp: int = 0
    fn: int = 0

    def __add__(self, other: DetectionCounts) -> DetectionCounts:
        return DetectionCounts(self.tp + other.tp, self.fp + other.fp, self.fn + other.fn)

    @property
    def precision(self) -> float:
        """TP / (TP + FP); NaN with no detections."""
        n = self.tp + self.fp
        return self.tp / n if n else float("nan")

    @property
    def recall(self) -> float:
        """TP / (TP + FN); NaN with no true rows."""
        n = self.tp + self.fn
        return self.tp / n if n else float("nan")

    @property
    def accuracy(self) -> float:
        """TP / (TP + FP + FN), the thesis's accuracy (no true negatives exist for rows)."""
        n = self.tp + self.fp + self.fn
        return self.tp / n if n else float("nan")


def count_detections(
    rows: Sequence[RowCurve],
    truth: CropRowTruth,
    *,
    x_range: tuple[float, float] | None = None,
    y_range: tuple[float, float] | None = None,
    tol_fraction: float = 0.25,
) -> DetectionCounts:
    """Count true/false positive and missed rows of one frame.

    A detected row and a true row match when their mean horizontal distance over the image
    rows ``y_range`` (default: the ground-truth rows) is below ``tol_fraction`` times the
    mean row spacing there; matching is one-to-one (Hungarian algorithm,
    ``scipy.optimize.linear_sum_assignment``).  The true rows that count are those whose
    column at the middle of ``y_range`` lies in ``x_range`` (default the image width):
    pass the ROI's columns for a detector that only looks at an ROI.  Detected rows whose
    column there lies outside ``x_range`` are ignored (neither true nor false positives).

    Parameters
    ----------
    rows : sequence of RowCurve
        Detected rows of the frame, image pixels.
    truth : CropRowTruth
        The frame's ground truth.
    x_range : tuple of float or None, default=None
        ``(lo, hi)`` columns, pixels, half-open ``[lo, hi)``, in which rows count (judged
        at the middle ground-truth image row of ``y_range``); None = ``(0, truth.width)``.
    y_range : tuple of float or None, default=None
        ``(lo, hi)`` image rows, pixels, inclusive, over which distances are averaged;
        None = every ground-truth image row.
    tol_fraction : float, default=0.25
        Match tolerance, in mean row spacings over ``y_range``.

    Returns
    -------
    DetectionCounts
        This frame's TP, FP and FN.

    Raises
    ------
    TypeError
        ``truth`` not a :class:`~agbot_lite.datasets.crbd.CropRowTruth`.
    ValueError
        ``tol_fraction`` not a finite number > 0, ``x_range`` not two finite columns with
        ``lo < hi``, or ``y_range`` not two finite numbers or holding no ground-truth
        image row.
    """
    from scipy.optimize import linear_sum_assignment

    _check_truth(truth)
    _check_positive(tol_fraction, "tol_fraction", "mean row spacings")
    lo, hi = (0.0, float(truth.width)) if x_range is None else _check_range(x_range, "x_range")
    if not lo < hi:
        raise ValueError(f"x_range must be two finite columns (lo, hi) with lo < hi, got "
                         f"{x_range!r}")
    ys = truth.rows.astype(float)
    if y_range is not None:
        y_lo, y_hi = _check_range(y_range, "y_range")
        ys = ys[(ys >= y_lo) & (ys <= y_hi)]
        if ys.size == 0:
            raise ValueError(f"y_range {y_range} holds no ground-truth image rows")
    sel = np.isin(truth.rows, ys.astype(int))
    spacing = truth.spacing[sel]
    centre_mid = truth.width / 2 + truth.offset[sel][ys.size // 2]
    d_mid = spacing[ys.size // 2]
    k_lo = int(np.floor((lo - centre_mid) / d_mid)) - 1
    k_hi = int(np.ceil((hi - centre_mid) / d_mid)) + 1
    ks = np.array([k for k in range(k_lo, k_hi + 1) if lo <= centre_mid + k * d_mid < hi])
    true_x = truth.columns(ks)[sel] if ks.size else np.zeros((ys.size, 0))  # (n_y, n_true)
    y_mid = ys[ys.size // 2]
    rows = [r for r in rows if lo <= float(r.x_at(y_mid)) < hi]
    det_x = (
        np.column_stack([r.x_at(ys) for r in rows]) if len(rows) else np.zeros((ys.size, 0))
    )
    if ks.size == 0 or det_x.shape[1] == 0:
        return DetectionCounts(0, det_x.shape[1], int(ks.size))
    cost = np.abs(det_x[:, :, None] - true_x[:, None, :]).mean(axis=0)  # (n_det, n_true)
    tol = tol_fraction * float(spacing.mean())
    big = 1e9
    r, c = linear_sum_assignment(np.where(cost < tol, cost, big))
    tp = int(np.sum(cost[r, c] < tol))
    return DetectionCounts(tp, det_x.shape[1] - tp, int(ks.size) - tp)


def truth_rows(truth: CropRowTruth, ks: Sequence[int]) -> list[RowCurve]:
    """Ground-truth rows ``ks`` as straight-line :class:`RowCurve` fits (for drawing, tests).

    Exact when the ``.crp`` offsets and spacings change linearly with the image row (every
    straight-row image); a least-squares line otherwise.  Same as
    ``truth_curves(truth, ks, degree=1)``.

    Parameters
    ----------
    truth : CropRowTruth
        The image's ground truth.
    ks : sequence of int
        Row indices, 0 the central row, -1 the one to its left, ...

    Returns
    -------
    list of RowCurve
        One degree-1 curve per ``k``, supported over the ground-truth image rows.

    Raises
    ------
    ValueError
        A ``k`` that is not an integer.
    """
    return truth_curves(truth, ks, degree=1)


def truth_curves(truth: CropRowTruth, ks: Sequence[int], degree: int = 3) -> list[RowCurve]:
    """Ground-truth rows ``ks`` as least-squares polynomials ``x(y)`` of ``degree``.

    Parameters
    ----------
    truth : CropRowTruth
        The image's ground truth.
    ks : sequence of int
        Row indices, 0 the central row, -1 the one to its left, ...
    degree : int, default=3
        Polynomial degree.

    Returns
    -------
    list of RowCurve
        One curve per ``k``, supported over the ground-truth image rows.

    Raises
    ------
    ValueError
        A ``k`` that is not an integer, ``degree`` not an integer >= 0, or fewer than
        ``degree + 1`` ground-truth image rows.
    """
    # int(0.5) drew row 0, a string was int()'s error or iterated, degree 2.5 was cut to 2
    if isinstance(ks, str) or not hasattr(ks, "__iter__") or not all(
            Interval(int)(k) for k in ks):
        raise ValueError(f"ks must be a sequence of integer row indices, got {ks!r}")
    validate_params("truth_curves", {"degree": degree}, {"degree": Interval(int, 0)})
    ys = truth.rows.astype(float)
    return [RowCurve.from_points(truth.columns(int(k)), ys, degree=degree) for k in ks]
