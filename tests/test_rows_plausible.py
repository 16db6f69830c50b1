"""rows.plausible: rows whose spacing grows towards the top are not chosen."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.plausible import (
    ground_spacing_grows,
    plausible,
    plausible_best,
    rows_cross,
)


def fan(bottom_spacing: float, top_spacing: float, centre: float = 160.0) -> list[RowCurve]:
    """Three straight rows over image rows 0..239, ``bottom_spacing`` apart at row 239 and
    ``top_spacing`` apart at row 0."""
    rows = []
    for k in (-1, 0, 1):
        x0, x1 = centre + k * top_spacing, centre + k * bottom_spacing
        rows.append(RowCurve(np.array([(x1 - x0) / 239.0, x0]), 0.0, 239.0, 100))
    return rows


def test_converging_and_parallel_rows_pass_diverging_rows_do_not():
    shape = (240, 320)
    assert not ground_spacing_grows(fan(80, 20), shape)  # towards a horizon above
    assert not ground_spacing_grows(fan(60, 62), shape)  # parallel, within 5 %
    assert ground_spacing_grows(fan(60, 70), shape)  # diverging towards the top
    assert not ground_spacing_grows(fan(60, 70)[:1], shape)  # one row: nothing to judge
    assert not ground_spacing_grows(fan(60, 70), shape, tolerance=0.3)


def test_the_best_plausible_seed_is_chosen_unless_none_is():
    shape = (240, 320)
    good, bad = fan(80, 20), fan(60, 75)
    assert plausible_best([0.3, 0.2, 0.25], [bad, good, good], shape) == 2
    assert plausible_best([0.3, 0.2], [bad, bad], shape) == 0  # none passes: plain argmax
    assert plausible_best([0.2, 0.2], [good, good], shape) == 0  # ties: the first


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="scores and candidates"):
        plausible_best([0.1], [], (240, 320))
    with pytest.raises(ValueError, match="scores and candidates"):
        plausible_best([], [], (240, 320))
    with pytest.raises(ValueError, match="tolerance"):
        ground_spacing_grows(fan(80, 20), (240, 320), tolerance=float("nan"))


def test_carolif_plausible_selection_flag_is_checked():
    from agbot_lite.rows.carolif import Carolif

    with pytest.raises(ValueError, match="plausible_selection"):
        Carolif(plausible_selection="yes")
    assert Carolif(plausible_selection=True).plausible_selection is True


def test_crossing_rows_are_implausible():
    shape = (240, 320)
    crossing = fan(60, 20)  # rows -1 and 0 cross at mid-height, row 1 does not
    crossing[0] = RowCurve(np.array([-80 / 239, 180.0]), 0.0, 239.0)  # x 180 top, 100 bottom
    assert rows_cross(crossing, shape) and not plausible(crossing, shape)
    assert not rows_cross(fan(80, 20), shape) and plausible(fan(80, 20), shape)
    assert not rows_cross(fan(80, 20)[:1], shape)
    assert plausible_best([0.5, 0.1], [crossing, fan(80, 20)], shape) == 1


def test_detect_skips_an_implausible_winner(monkeypatch):
    """With three seeds whose rows are given (the diverging ones score highest), the flag
    makes ``detect`` return the plausible seed's rows; without it the diverging ones."""
    from agbot_lite.rows import hypotheses
    from agbot_lite.rows.carolif import Carolif
    from agbot_lite.rows.synthetic import row_field

    image, _ = row_field(spacing=60)
    good, bad = fan(80, 20), fan(60, 75)
    by_seed = {0: (bad, 0.4), 1: (good, 0.3), 2: (bad, 0.35)}

    def fake(detector, fit, clusters, rgb, homography, follow, weights, seed, timings,
             sums=None):
        rows, score = by_seed[seed - detector.random_state]
        return [], [], list(rows), (), score

    monkeypatch.setattr(hypotheses, "rows_from_clusters", fake)
    chosen = Carolif(hypotheses=3, plausible_selection=True).detect(image)
    plain = Carolif(hypotheses=3).detect(image)
    assert chosen.confidence == pytest.approx(0.3) and plain.confidence == pytest.approx(0.4)
    assert not ground_spacing_grows(list(chosen.rows), (240, 320))
    assert ground_spacing_grows(list(plain.rows), (240, 320))


def test_rows_meeting_at_a_vanishing_point_inside_the_frame_are_plausible():
    """A horizon inside the image (e.g. a zoomed-out camera): the rows meet at image row 130
    and swap sides above it; that is not a crossing, and the spacing above is not ground."""
    shape = (240, 320)
    rows = []
    for k in (-1, 0, 1):  # x = 160 + k * 60 * (y - 130) / 109
        rows.append(RowCurve(np.array([k * 60 / 109, 160 - k * 60 * 130 / 109]), 0.0, 239.0))
    assert plausible(rows, shape) and not rows_cross(rows, shape)
    assert not ground_spacing_grows(rows, shape)
    # (comparing only the top and bottom image rows would call these rows diverging)
    with pytest.raises(ValueError, match="tolerance"):
        ground_spacing_grows(rows, shape, tolerance=-1)


def test_the_curved_crbd_setting_selects_plausible_rows():
    from agbot_lite.rows.benchmark import make_detector

    assert make_detector("carolif-curved").plausible_selection is True
    assert make_detector("carolif").plausible_selection is False  # one seed: no selection


def test_a_bad_shape_is_refused_naming_it():
    for shape in ((), (240,), "240x320", (0, 320), None):
        with pytest.raises(ValueError, match="shape must be the image's"):
            plausible(fan(80, 20), shape)
    with pytest.raises(ValueError, match="shape must be the image's"):
        ground_spacing_grows(fan(80, 20), (240, -1))
