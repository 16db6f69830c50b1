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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from agbot_lite.rows.evaluate import DetectionCounts, count_detections
from agbot_lite.rows.tracking import CentreSequence


def roi_without_warp(settings: dict, truth) -> dict:
    """CAROLIF settings that look at the same image region as ``settings`` but without warp.

    The ROI is the bounding box of the four boundary points (clipped to the image); the row
    distance is the true spacing at the middle of that box (image pixels); every other
    setting is kept.
    """
    pts = np.asarray(settings["boundary_points"], dtype=float)
    x0, y0 = np.floor(pts.min(axis=0)).astype(int)
    x1, y1 = np.ceil(pts.max(axis=0)).astype(int) + 1
    x0, y0 = max(0, x0), max(0, y0)
    x1, y1 = min(truth.width, x1), min(truth.height, y1)
    y_mid = int(np.clip((y0 + y1) // 2, truth.first_row, truth.height - 1))
    out = {k: v for k, v in settings.items() if k not in ("boundary_points", "top_view_size")}
    out["roi"] = (int(x0), int(y0), int(x1), int(y1))
    out["row_distance"] = float(truth.spacing[y_mid - truth.first_row])
    return out


@dataclass(frozen=True)
class DriveCounts:
    """Detection counts summed over a drive; ``used`` frames scored, ``lost`` skipped."""

    counts: DetectionCounts
    used: int
    lost: int


def drive_counts(frames: Sequence, detector, *, rows_each_side: float = 1.5,
                 tol_fraction: float = 0.25) -> DriveCounts:
    """Count TP/FP/FN rows of ``detector`` over drive ``frames`` (table 3.4 protocol).

    Only the central rows count: those (and the detections) within ``rows_each_side``
    spacings of the central true row at the middle of the ground truth, i.e. rows -1, 0, 1.
    Lost frames (no image) are skipped, as the thesis discards frames without detections.
    """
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
    what vibration hides.  ``steady=False`` uses each shaken frame's own truth.
    """
    from agbot_lite.synth.field import row_truth

    frames = drive.frames
    base = drive.params
    truth0 = frames[0].truth
    y_ref = 0.75 * (truth0.height - 1) if y_ref is None else float(y_ref)
    row = int(round(y_ref))
    truth = np.zeros((len(frames), len(ks), 2))
    detections = []
    for i, frame in enumerate(frames):
        t = frame.truth
        if steady:
            t = row_truth(frame.params.replace(pitch_deg=base.pitch_deg,
                                               roll_deg=base.roll_deg,
                                               cam_height=base.cam_height))
        truth[i, :, 0] = t.columns(np.asarray(ks))[row - t.first_row]
        truth[i, :, 1] = y_ref
        if frame.lost:
            detections.append(np.zeros((0, 2)))
            continue
        xs = np.array([float(r.x_at(y_ref)) for r in detector.detect(frame.image).rows])
        xs = xs[(xs >= 0) & (xs < t.width)]
        detections.append(np.column_stack([xs, np.full(len(xs), y_ref)]))
    return CentreSequence(truth, detections)
