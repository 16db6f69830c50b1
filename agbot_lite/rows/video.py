"""Crop rows on video: detection counts with and without the top view (table 3.4, fig. 3.12)
and row-centre tracking on a synthetic drive (§3.6).

A drive from :func:`agbot_lite.synth.field.render_drive` has exact truth in every frame.
The thesis scores its tractor video by counting, frame by frame, rows found correctly (true
positives), rows found where there is none (false positives) and rows missed (false
negatives); here the same counts come from :func:`~agbot_lite.rows.evaluate.count_detections`
over the three central rows, for CAROLIF with the top-view warp and for the same CAROLIF
on the equivalent rectangular ROI without it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.rows.evaluate import DetectionCounts, count_detections
from agbot_lite.rows.tracking import CentreSequence
from agbot_lite.vision.checks import Interval


def roi_without_warp(settings: dict, truth) -> dict:
    """CAROLIF settings that look at the same image region as ``settings`` but without warp.

    The ROI is the bounding box of the four boundary points (clipped to the image); the row
    distance is the true spacing at the middle of that box (image pixels); every other
    setting is kept.

    Parameters
    ----------
    settings : dict
        Keyword arguments of :class:`~agbot_lite.rows.carolif.Carolif` with
        ``boundary_points`` (four (x, y) input-image points, pixels).
    truth : CropRowTruth
        Ground truth of the image (its size and row spacing).

    Returns
    -------
    dict
        ``settings`` without ``boundary_points`` and ``top_view_size``, with ``roi``
        ``(x0, y0, x1, y1)`` pixels (``x1``, ``y1`` one past the last column / row) and
        ``row_distance`` in image pixels.

    Raises
    ------
    TypeError
        ``settings`` not a mapping or ``truth`` not a ``CropRowTruth``.
    ValueError
        ``settings`` without ``boundary_points``, not four finite (x, y) points (numbers),
        or points whose bounding box misses the image.
    """
    # a list of settings or a str truth were AttributeErrors, string points numpy's
    # conversion error, bools read as 0 / 1 and points beside the image gave an empty ROI
    if not isinstance(settings, Mapping):
        raise TypeError(f"roi_without_warp: settings must be a dict of Carolif settings, got "
                        f"{type(settings).__name__}")
    if not isinstance(truth, CropRowTruth):
        raise TypeError(f"roi_without_warp: truth must be a CropRowTruth, got "
                        f"{type(truth).__name__}")
    if settings.get("boundary_points") is None:
        raise ValueError("roi_without_warp: settings has no boundary_points (the top view "
                         "whose region the ROI copies)")
    raw = np.asarray(settings["boundary_points"])
    if raw.dtype.kind not in "iuf":
        raise ValueError(f"roi_without_warp: boundary_points must be numbers (pixels), got "
                         f"dtype {raw.dtype}")
    pts = raw.astype(float)
    if pts.shape != (4, 2) or not np.isfinite(pts).all():
        raise ValueError(f"roi_without_warp: boundary_points must be four finite (x, y) "
                         f"points, got shape {pts.shape}")
    x0, y0 = np.floor(pts.min(axis=0)).astype(int)
    x1, y1 = np.ceil(pts.max(axis=0)).astype(int) + 1
    x0, y0 = max(0, x0), max(0, y0)
    x1, y1 = min(truth.width, x1), min(truth.height, y1)
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"roi_without_warp: boundary_points {pts.tolist()} lie outside the "
                         f"{truth.width}x{truth.height} image (the ROI would be empty)")
    y_mid = int(np.clip((y0 + y1) // 2, truth.first_row, truth.height - 1))
    out = {k: v for k, v in settings.items() if k not in ("boundary_points", "top_view_size")}
    out["roi"] = (int(x0), int(y0), int(x1), int(y1))
    out["row_distance"] = float(truth.spacing[y_mid - truth.first_row])
    return out


@dataclass(frozen=True)
class DriveCounts:
    """Detection counts summed over a drive; ``used`` frames scored, ``lost`` skipped.

    Parameters
    ----------
    counts : DetectionCounts
        TP, FP and FN summed over the used frames.
    used : int
        Frames scored.
    lost : int
        Lost frames skipped.
    """

    counts: DetectionCounts
    used: int
    lost: int


def drive_counts(frames: Sequence, detector, *, rows_each_side: float = 1.5,
                 tol_fraction: float = 0.25) -> DriveCounts:
    """Count TP/FP/FN rows of ``detector`` over drive ``frames`` (table 3.4 protocol).

    Only the central rows count: those (and the detections) within ``rows_each_side``
    spacings of the central true row at the middle of the ground truth, i.e. rows -1, 0, 1.
    Lost frames (``frame.lost``, an all-black image) are skipped, as the thesis discards
    frames without detections.

    Parameters
    ----------
    frames : sequence
        Drive frames (:class:`~agbot_lite.synth.field.FieldFrame`: ``image``, ``truth``,
        ``lost``), e.g. ``render_drive(...).frames``.
    detector : object
        A row detector with ``detect(image)`` returning rows in image pixels.
    rows_each_side : float, default=1.5
        Half-width of the counted column band, in row spacings (at the middle ground-truth
        image row), finite and > 0.
    tol_fraction : float, default=0.25
        Match tolerance of :func:`~agbot_lite.rows.evaluate.count_detections`, row
        spacings.

    Returns
    -------
    DriveCounts
        Summed counts, frames used and frames lost.

    Raises
    ------
    ValueError
        ``rows_each_side`` not a finite number > 0, or ``tol_fraction <= 0``.
    """
    if not Interval(float, 0, closed="neither")(rows_each_side):
        raise ValueError(f"rows_each_side must be a finite number > 0 (row spacings), got "
                         f"{rows_each_side!r}")
    if not Interval(float, 0, closed="neither")(tol_fraction):  # True was taken as 1
        raise ValueError(f"tol_fraction must be positive, got {tol_fraction!r}")
    total = DetectionCounts()
    used = lost = 0
    for frame in frames:
        if frame.lost:
            lost += 1
            continue
        truth = frame.truth
        mid = len(truth.rows) // 2
        centre = truth.width / 2 + truth.offset[mid]
        half = rows_each_side * truth.spacing[mid]
        result = detector.detect(frame.image)
        total = total + count_detections(result.rows, truth, x_range=(centre - half, centre + half),
                                         tol_fraction=tol_fraction)
        used += 1
    return DriveCounts(total, used, lost)


def centres_from_drive(drive, detector, *, y_ref: float | None = None,
                       ks: Sequence[int] = (-1, 0, 1), steady: bool = True) -> CentreSequence:
    """Row centres of a drive for the tracker: truth and detections at image row ``y_ref``.

    A row's centre is its column at ``y_ref`` (default three quarters down the image),
    paired with ``y_ref``; the truth holds rows ``ks``; detections are every detected row's
    point within the image (none for a lost frame).

    ``steady=True`` takes the truth from the camera *without* its vibration (the pose's
    pitch, roll and height reset to the drive's base values, heading and sideways drift
    kept): where the rows are relative to the vehicle, which is what steering needs and
    what vibration hides (the drive's frames carry it as ``steady_truth``).
    ``steady=False`` uses each shaken frame's own truth.

    Parameters
    ----------
    drive : DriveSequence
        A drive from :func:`agbot_lite.synth.field.render_drive` (its ``frames``).
    detector : object
        A row detector with ``detect(image)`` returning rows in image pixels.
    y_ref : float or None, default=None
        Image row of the centres, pixels; None = ``0.75 (height - 1)``.  It must round to
        a ground-truth image row of every frame (``first_row .. height - 1``).
    ks : sequence of int, default=(-1, 0, 1)
        True rows recorded (0 the central row).
    steady : bool, default=True
        Truth without the camera's vibration (``frame.steady_truth``); False: each
        frame's own truth.

    Returns
    -------
    CentreSequence
        ``truth`` (n_frames, len(ks), 2) and one (n_t, 2) detection array per frame,
        pixels.

    Raises
    ------
    ValueError
        ``steady=True`` and a frame without ``steady_truth``, or ``y_ref`` not a finite
        number or outside a frame's ground-truth rows.
    """
    if y_ref is not None and not Interval(float)(y_ref):
        raise ValueError(f"y_ref must be a finite number (an image row, pixels) or None, got "
                         f"{y_ref!r}")
    frames = drive.frames
    truth0 = frames[0].truth
    y_ref = 0.75 * (truth0.height - 1) if y_ref is None else float(y_ref)
    row = int(round(y_ref))
    truth = np.zeros((len(frames), len(ks), 2))
    detections = []
    for i, frame in enumerate(frames):
        t = frame.steady_truth if steady else frame.truth
        if t is None:
            raise ValueError(f"frame {i} has no steady_truth (not a drive frame); "
                             "pass steady=False")
        if not t.first_row <= row <= t.height - 1:  # a negative index would read another row
            raise ValueError(f"y_ref={y_ref:g} is outside frame {i}'s ground-truth rows "
                             f"({t.first_row}..{t.height - 1})")
        truth[i, :, 0] = t.columns(np.asarray(ks))[row - t.first_row]
        truth[i, :, 1] = y_ref
        if frame.lost:
            detections.append(np.zeros((0, 2)))
            continue
        xs = np.array([float(r.x_at(y_ref)) for r in detector.detect(frame.image).rows])
        xs = xs[(xs >= 0) & (xs < t.width)]
        detections.append(np.column_stack([xs, np.full(len(xs), y_ref)]))
    return CentreSequence(truth, detections)


class WarmStartRows:
    """Video detector: each frame starts from the previous frame's rows (our addition).

    Between two frames of a drive the rows move by a fraction of their spacing, so the
    previous frame's joint model ``x = c(y) + k d(y)`` (:mod:`agbot_lite.rows.joint`) is
    already close: the new frame only needs the model's window passes
    (:func:`~agbot_lite.rows.joint.fit_rows`, about a millisecond) instead of clustering,
    RANSAC and following.  The full ``detector`` runs on the first frame, after a frame
    without rows, and whenever the warm fit breaks the constraints
    (:func:`~agbot_lite.rows.joint.check_rows`) or its
    :func:`~agbot_lite.rows.plant_score.row_confidence` falls below ``min_confidence``
    (the rows were lost).

    Parameters
    ----------
    detector : object
        A row detector with ``detect(image)`` (e.g. ``make_detector("carolif-curved")``).
    curved : bool, default=False
        Warm fits with a cubic shape and quadratic spacing (as the curved refinement);
        otherwise straight lines through one vanishing point.
    min_confidence : float, default=0.3
        Confidence below which a warm fit is not trusted and the full detector runs; above
        the detector's own "no rows" gate, since a warm fit can only drift, not search.
    spacing_floor : float or None, default=None
        Least spacing, pixels, that the warm fit's residuals are divided by
        (:func:`~agbot_lite.rows.joint.fit_rows`' ``spacing_floor``, eq. 3d.6).  None: the
        detector's own (``detector.joint_options["spacing_floor"]`` when it has one, read
        here once, so a warm frame weighs its observations as the detector's joint model
        does; else 2, the plain fit).
    """

    def __init__(self, detector, *, curved: bool = False, min_confidence: float = 0.3,
                 spacing_floor: float | None = None):
        if not 0 <= min_confidence <= 1:
            raise ValueError(f"min_confidence must be in [0, 1], got {min_confidence}")
        source = "spacing_floor"
        if spacing_floor is None:  # read once: the detector's settings of now
            source = "detector.joint_options['spacing_floor']"
            spacing_floor = (getattr(detector, "joint_options", None) or {}).get(
                "spacing_floor", 2.0)
        if (isinstance(spacing_floor, bool)
                or not isinstance(spacing_floor, int | float | np.integer | np.floating)
                or not np.isfinite(spacing_floor) or spacing_floor <= 0):
            raise ValueError(f"{source} must be a finite number > 0 (pixels) or None, got "
                             f"{spacing_floor!r}")
        self.detector = detector
        self.curved = curved
        self.min_confidence = min_confidence
        self.spacing_floor = float(spacing_floor)
        self.reset()

    def reset(self) -> None:
        """Forget the previous frame (the next frame runs the full detector)."""
        self._model = None
        self.warm_frames = 0
        self.full_frames = 0

    def detect(self, image: np.ndarray):
        """Rows of one frame; ``result.timings`` has ``"warm"`` for a warm-started frame.

        Parameters
        ----------
        image : numpy.ndarray
            (H, W, 3) uint8 RGB frame.

        Returns
        -------
        Detection
            A plain :class:`~agbot_lite.rows.base.Detection` for a warm frame, else the
            full detector's result.
        """
        import time

        from agbot_lite.rows.base import Detection, sort_rows
        from agbot_lite.rows.joint import check_rows, fit_rows
        from agbot_lite.rows.plant_score import plant_weights, row_confidence, running_sums

        if self._model is not None:
            t0 = time.perf_counter()
            weights = plant_weights(image)
            s0, s1 = running_sums(weights)
            centre, spacing = self._model
            degrees = (3, 2) if self.curved else (1, 1)
            joint = fit_rows(s0, s1, centre, spacing, degrees=degrees,
                             fractions=(0.3, 0.25, 0.2), image_shape=image.shape[:2],
                             spacing_floor=self.spacing_floor)
            if joint is not None and check_rows(joint) is None:
                rows = joint.rows()
                if row_confidence(weights, rows) >= self.min_confidence:
                    self._model = (joint.centre, joint.spacing)
                    self.warm_frames += 1
                    ms = (time.perf_counter() - t0) * 1e3
                    return Detection(sort_rows(rows, image.shape[0] - 1.0), image.shape[:2],
                                     {"warm": ms})
        result = self.detector.detect(image)
        self.full_frames += 1
        self._model = self._model_of(result.rows, image.shape[:2])
        return result

    @staticmethod
    def _model_of(rows, shape: tuple[int, int]):
        """(c, d) coefficients of three rows -1, 0, 1 (least squares over the image), or None."""
        from agbot_lite.rows.base import rows_to_columns

        if len(rows) < 2:
            return None
        h, w = shape
        cols = rows_to_columns(list(rows), h, w)
        y = np.arange(h, dtype=float)
        ok = np.isfinite(cols).all(axis=1)
        if ok.sum() < 4:
            return None
        degree = 3 if max(r.degree for r in rows) > 1 else 1
        centre = np.polyfit(y[ok], cols[ok, 1], degree)
        spacing = np.polyfit(y[ok], (cols[ok, 2] - cols[ok, 0]) / 2.0, min(degree, 2))
        return centre, spacing
