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
