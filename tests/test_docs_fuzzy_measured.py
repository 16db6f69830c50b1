"""docs/fuzzy.md's numbers measured on the thesis rig are what the code gives now."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
TEXT = " ".join((REPO / "docs" / "fuzzy.md").read_text(encoding="utf-8").split())

pytestmark = pytest.mark.usefixtures("shared")


def _rig_fits():
    from agbot_lite.datasets.two_camera import checkerboard_pair
    from agbot_lite.vision.two_camera import TwoCameraHomography

    return TwoCameraHomography("7x7").fit(*checkerboard_pair(), order="bgr").fits


def test_rig_reprojection_error_quoted():
    """The page quotes the rig's px/point per estimator and one rounded figure for all four."""
    fits = _rig_fits()
    quoted = re.search(
        r"all four estimators about ([\d.]+) px/point \(least squares, RANSAC, LMedS ([\d.]+), "
        r"PROSAC ([\d.]+);",
        TEXT,
    )
    assert quoted, "docs/fuzzy.md: the rig's measured px/point sentence is missing"
    about, three, prosac = (float(x) for x in quoted.groups())
    for name in ("least_squares", "ransac", "lmeds"):
        assert round(fits[name].mean_error, 3) == three, (name, fits[name].mean_error)
    assert round(fits["prosac"].mean_error, 3) == prosac, fits["prosac"].mean_error
    assert all(abs(f.mean_error - about) < 0.01 for f in fits.values())
    bullet = re.search(r"measured on the rig's pair: ([\d.]+) px/point", TEXT)
    assert bullet and float(bullet.group(1)) == round(fits["least_squares"].mean_error, 3)


def test_rig_iou_by_distance_quoted():
    """IoU after and before mapping, per distance, as the page prints them (one decimal)."""
    from agbot_lite.fuzzy.rig import rig_boxes, rig_homography
    from agbot_lite.vision.boxes import overlap_before_after

    H = rig_homography()
    measured = {d: overlap_before_after(l, r, H) for d, (l, r) in rig_boxes("center").items()}
    after = re.search(r"too close ([\d.]+) %, close ([\d.]+) %, med ([\d.]+) %, far ([\d.]+) %",
                      TEXT)
    before = re.search(r"Before mapping: ([\d.]+), ([\d.]+), ([\d.]+), ([\d.]+) %", TEXT)
    assert after and before
    order = ("tooclose", "close", "med", "far")
    got_before = [round(100 * measured[d][0], 1) for d in order]
    got_after = [round(100 * measured[d][1], 1) for d in order]
    assert np.allclose([float(x) for x in after.groups()], got_after), got_after
    assert np.allclose([float(x) for x in before.groups()], got_before), got_before
