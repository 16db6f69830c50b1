"""Detectors, table 3.4 counts and tracking on the synthetic field renderer."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.benchmark import settings_for_camera
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.tracking import RowCenterTracker, tracking_errors
from agbot_lite.rows.video import centres_from_drive, drive_counts, roi_without_warp

field = pytest.importorskip("agbot_lite.synth.field")


@pytest.fixture(scope="module")
def easy_frames():
    return [field.render_field("easy", seed=s) for s in range(4)]


@pytest.mark.parametrize("curved", [False, True])
def test_carolif_on_easy_synthetic_frames(easy_frames, curved):
    settings = settings_for_camera(easy_frames[0].truth)
    detector = Carolif(**settings, min_cluster_size=150, curved=curved)
    scores = [crda(detector.detect(f.image).columns(), f.truth) for f in easy_frames]
    assert np.mean(scores) >= 0.9 and min(scores) >= 0.8


def test_top_view_warp_finds_more_rows_on_video():
    drive = field.render_drive("easy", n_frames=8, seed=1, lost_prob=0.2)
    settings = settings_for_camera(drive.frames[0].truth)
    settings["min_cluster_size"] = 150
    warped = drive_counts(drive.frames, Carolif(**settings))
    plain = drive_counts(drive.frames, Carolif(**roi_without_warp(settings, drive.frames[0].truth)))
    assert warped.used + warped.lost == 8 and warped.used == plain.used
    assert warped.counts.recall > plain.counts.recall
    assert warped.counts.accuracy >= 0.9


def test_tracking_beats_raw_detections_on_challenging_drives():
    # over four drives together: on a single drive the gain varies (see notebook 03f), and
    # so do a drive's detections from one CPU to another (HDBSCAN orders equal distances as
    # the CPU's sort does, rows.benchmark.CPU_SPREAD): two drives passed on one machine and
    # gave 1.06x the raw error on another; four give 0.85x and 0.86x under two tie orders
    raw, tracked, coverage = [], [], []
    for seed in (0, 1, 2, 3):
        drive = field.render_drive("challenging", n_frames=20, seed=seed, vibration_deg=1.0,
                                   lost_prob=0.1)
        settings = settings_for_camera(drive.frames[0].truth)
        seq = centres_from_drive(drive, Carolif(**settings, min_cluster_size=150))
        errors = tracking_errors(seq, RowCenterTracker(q=0.3, r=5.0, gate=10))
        raw.append(errors.raw_rmse**2)
        tracked.append(errors.tracked_rmse**2)
        coverage.append(errors.coverage[1])
    assert np.sqrt(np.mean(tracked)) < 0.95 * np.sqrt(np.mean(raw))
    assert min(coverage) > 0.8  # the first frame of a track is unconfirmed


def test_video_helpers_refuse_bad_arguments_with_their_names():
    drive = field.render_drive("easy", n_frames=2, seed=1)
    truth = drive.frames[0].truth
    detector = Carolif(**settings_for_camera(truth))
    above = truth.first_row - 3.0  # (-3 when the truth starts at the top row)
    with pytest.raises(ValueError, match=f"y_ref={above:g} is outside frame 0"):
        centres_from_drive(drive, detector, y_ref=above)
    with pytest.raises(ValueError, match="y_ref=400"):
        centres_from_drive(drive, detector, y_ref=400.0)
    with pytest.raises(ValueError, match="rows_each_side"):
        drive_counts(drive.frames, detector, rows_each_side=0.0)
    with pytest.raises(ValueError, match="no boundary_points"):
        roi_without_warp({"row_distance": 30.0}, truth)
    with pytest.raises(ValueError, match="four finite"):
        roi_without_warp({"boundary_points": [[0, 0], [1, 1]]}, truth)


@pytest.mark.parametrize("y_ref", [float("nan"), float("inf"), "180", True])
def test_centres_from_drive_names_a_y_ref_that_is_not_a_finite_number(y_ref):
    # NaN was "cannot convert float NaN to integer" from round(), inf an OverflowError,
    # "180" was parsed by float() and True read as image row 1
    drive = field.render_drive("easy", n_frames=2, seed=1)
    detector = Carolif(**settings_for_camera(drive.frames[0].truth))
    with pytest.raises(ValueError, match="y_ref must be a finite number"):
        centres_from_drive(drive, detector, y_ref=y_ref)


@pytest.mark.parametrize("value", [True, "1.5"])
def test_drive_counts_refuses_a_bool_or_string_band(value):
    # True was read as a band of one row spacing each side; "1.5" was numpy's isfinite error
    drive = field.render_drive("easy", n_frames=2, seed=1)
    detector = Carolif(**settings_for_camera(drive.frames[0].truth))
    with pytest.raises(ValueError, match="rows_each_side must be a finite number > 0"):
        drive_counts(drive.frames, detector, rows_each_side=value)


def test_roi_without_warp_and_drive_counts_check_their_inputs():
    """A list of settings or a str truth were AttributeErrors, string points numpy's
    "could not convert string to float", points beside the image an empty (inverted) ROI
    and drive_counts(tol_fraction=True) was a tolerance of 1, silently."""
    from agbot_lite.rows.synthetic import row_field

    truth = row_field()[1]
    good = {"boundary_points": [[80, 80], [240, 80], [320, 239], [0, 239]]}
    assert roi_without_warp(good, truth)["roi"] == (0, 80, 320, 240)
    with pytest.raises(TypeError, match="settings must be a dict"):
        roi_without_warp([good], truth)
    with pytest.raises(TypeError, match="truth must be a CropRowTruth, got str"):
        roi_without_warp(good, "abc")
    with pytest.raises(ValueError, match="boundary_points must be numbers"):
        roi_without_warp({"boundary_points": "abcd"}, truth)
    with pytest.raises(ValueError, match="boundary_points must be numbers"):
        roi_without_warp({"boundary_points": np.ones((4, 2), bool)}, truth)
    beside = {"boundary_points": [[-900, -900], [-800, -900], [-800, -800], [-900, -800]]}
    with pytest.raises(ValueError, match="lie outside the 320x240 image"):
        roi_without_warp(beside, truth)
    with pytest.raises(ValueError, match="tol_fraction must be positive"):
        drive_counts([], None, tol_fraction=True)
