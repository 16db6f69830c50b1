"""Video: each frame starts from the previous frame's rows (``rows.video.WarmStartRows``)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.benchmark import make_detector
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.video import WarmStartRows
from agbot_lite.synth.field import render_drive


def test_warm_start_keeps_the_rows_of_a_drive_and_restarts_when_they_are_lost():
    drive = render_drive("challenging", n_frames=12, seed=1, lost_prob=0.0)
    detector = make_detector("carolif-curved")
    warm = WarmStartRows(detector, curved=True)
    full_scores, warm_scores = [], []
    for frame in drive.frames:
        full_scores.append(crda(detector.detect(frame.image).columns(), frame.truth))
        result = warm.detect(frame.image)
        warm_scores.append(crda(result.columns(), frame.truth))
    assert warm.warm_frames >= len(drive.frames) - 3  # most frames need no clustering
    assert warm.full_frames + warm.warm_frames == len(drive.frames)
    assert np.mean(warm_scores) >= np.mean(full_scores) - 0.02
    assert np.median(warm_scores) > 0.85
    # a frame without crop rows: the warm fit is not trusted, the full detector says
    # "no rows", and the next frame starts from scratch again
    blank = np.full_like(drive.frames[0].image, (60, 140, 50))
    full = warm.full_frames
    lost = warm.detect(blank)
    assert lost.rows == () and warm.full_frames == full + 1
    warm.detect(drive.frames[-1].image)
    assert warm.full_frames == full + 2
    with pytest.raises(ValueError, match="min_confidence"):
        WarmStartRows(detector, min_confidence=2.0)


def test_warm_fits_weigh_the_far_rows_as_the_detector_does(monkeypatch):
    # the straight CRBD setting's joint model floors the spacing at 32 px (eq. 3d.6); its
    # warm-started frames use the same floor, the curved option's (no floor) the plain fit
    import agbot_lite.rows.joint as joint_module

    straight, curved = make_detector("carolif"), make_detector("carolif-curved")
    assert WarmStartRows(straight).spacing_floor == straight.joint_options["spacing_floor"] == 32.0
    assert WarmStartRows(curved, curved=True).spacing_floor == 2.0
    assert WarmStartRows(straight, spacing_floor=8).spacing_floor == 8.0
    floors = []
    real = joint_module.fit_rows

    def spy(*args, **kwargs):
        if kwargs.get("fractions") == (0.3, 0.25, 0.2):  # the warm fit's own passes
            floors.append(kwargs.get("spacing_floor"))
        return real(*args, **kwargs)

    monkeypatch.setattr(joint_module, "fit_rows", spy)
    drive = render_drive("easy", n_frames=3, seed=2, lost_prob=0.0)
    warm = WarmStartRows(straight)
    for frame in drive.frames:
        warm.detect(frame.image)
    assert warm.warm_frames >= 1 and floors == [32.0] * warm.warm_frames
    for bad in (0.0, -1.0, float("nan"), True, "32"):
        with pytest.raises(ValueError, match="spacing_floor must be a finite number > 0"):
            WarmStartRows(straight, spacing_floor=bad)
