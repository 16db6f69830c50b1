"""Free per-row straight lines after the joint fit (``rows.joint.relax_rows``, ``Carolif``'s
``row_relax``) and retries at several row distances (``retry_scale`` as a tuple)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.benchmark import make_detector
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.hypotheses import geometry_rescue
from agbot_lite.rows.joint import JointRows, fit_rows, relax_rows
from agbot_lite.rows.plant_score import running_sums
from agbot_lite.rows.synthetic import row_field

H, W = 240, 320
HORIZON = -60.0
D_BOTTOM = 100.0


def spacing_at(y: np.ndarray) -> np.ndarray:
    return D_BOTTOM * (y - HORIZON) / (H - 1 - HORIZON)


def offset_field(shift: float = 0.0, row_width: float = 0.2) -> np.ndarray:
    """Plant weights (H, W) of straight rows through one vanishing point ``(160, HORIZON)``,
    row ``k`` at ``x = 160 + k d(y)``, except row +1, which lies ``shift`` spacings
    beside that pattern (``x = 160 + (1 + shift) d(y)``, still a line through the point)."""
    y = np.arange(H, dtype=float)[:, None]
    x = np.arange(W, dtype=float)[None, :]
    d = spacing_at(y)
    weights = np.zeros((H, W))
    for k in range(-4, 5):
        centre = 160.0 + (k + (shift if k == 1 else 0.0)) * d
        weights[np.abs(x - centre) < row_width * d / 2] = 1.0
    return weights


def joint_fit(weights: np.ndarray) -> tuple[JointRows, np.ndarray, np.ndarray, np.ndarray]:
    y = np.arange(H - 1, -1, -2)[::-1]
    s0, s1 = running_sums(weights[y])
    d_coef = np.array([D_BOTTOM / (H - 1 - HORIZON), -D_BOTTOM * HORIZON / (H - 1 - HORIZON)])
    fit = fit_rows(s0, s1, np.array([0.0, 161.0]), d_coef * 0.98, rows_y=y, image_shape=(H, W),
                   whole_windows=True, fractions=(0.35, 0.3, 0.25, 0.2, 0.15, 0.1))
    assert fit is not None
    return fit, s0, s1, y


def row_error(row, k: float, y: np.ndarray) -> float:
    """Largest distance of ``row`` from the line ``160 + k d(y)``, in row spacings."""
    return float(np.max(np.abs(row.x_at(y) - (160.0 + k * spacing_at(y))) / spacing_at(y)))


def test_free_line_follows_a_row_beside_the_equal_spacing():
    # row +1 lies 0.08 spacing beside the equally spaced pattern: the joint model (one
    # spacing for all rows) cannot follow it, and it drags the other rows a little; free
    # lines follow every row
    weights = offset_field(shift=0.08)
    joint, s0, s1, y = joint_fit(weights)
    yy = np.linspace(60.0, H - 1.0, 50)
    fixed = joint.rows()
    free = relax_rows(s0, s1, joint, shrink=0.0, rows_y=y)
    assert row_error(fixed[2], 1.08, yy) > 0.04
    assert row_error(fixed[1], 0.0, yy) > 0.01
    for row, k in zip(free, (-1.0, 0.0, 1.08), strict=True):
        assert row_error(row, k, yy) < 0.005
    # with the prior the row moves part of the way; a strong prior keeps the joint line
    moved = [float(np.mean(relax_rows(s0, s1, joint, shrink=s, rows_y=y)[2].x_at(yy)
                           - fixed[2].x_at(yy))) for s in (0.0, 3.0, 1e6)]
    assert moved[0] > moved[1] > moved[2]
    assert 0.1 * moved[0] < moved[1] < 0.6 * moved[0]
    assert abs(moved[2]) < 0.01


def test_free_lines_change_nothing_on_equally_spaced_rows():
    weights = offset_field(shift=0.0)
    joint, s0, s1, y = joint_fit(weights)
    yy = np.linspace(0.0, H - 1.0, 50)
    for row, k, free in zip(joint.rows(), (-1, 0, 1), relax_rows(s0, s1, joint, shrink=0.0,
                                                                 rows_y=y), strict=True):
        assert row_error(row, k, yy[30:]) < 0.01
        assert np.max(np.abs(free.x_at(yy) - row.x_at(yy))) < 0.5
        assert free.degree == 1  # straight lines


def test_relax_rows_checks_its_input():
    weights = offset_field()
    joint, s0, s1, y = joint_fit(weights)
    with pytest.raises(ValueError, match="shrink must be a finite number >= 0"):
        relax_rows(s0, s1, joint, shrink=-1.0, rows_y=y)
    curved = JointRows(np.array([0.0, 0.0, 160.0]), joint.spacing, (H, W))
    with pytest.raises(ValueError, match="joint must be a straight model"):
        relax_rows(s0, s1, curved, rows_y=y)
    bad = [
        (dict(row_step=0), "row_step must be an integer >= 1"),
        (dict(tukey=0.0, rows_y=y), "tukey must be a finite number > 0"),
        (dict(tukey=float("nan"), rows_y=y), "tukey"),
        (dict(fractions=(-1.0,), rows_y=y), "fractions must be"),
        (dict(fractions=(), rows_y=y), "fractions must be"),
        (dict(ks=(), rows_y=y), "ks must be"),
        (dict(ks=(1, 0, -1), rows_y=y), "ks must be"),
        (dict(rows_y=y[:-3]), "rows_y must give one image row per row of s0"),
        (dict(shrink=float("nan"), rows_y=y), "shrink"),
    ]
    for kwargs, message in bad:
        with pytest.raises(ValueError, match=message):
            relax_rows(s0, s1, joint, **kwargs)
    with pytest.raises(ValueError, match="s0 and s1 must be"):
        relax_rows(s0, s1[:-1], joint, rows_y=y)


def test_detector_relaxes_only_straight_rows():
    with pytest.raises(ValueError, match="row_relax"):
        Carolif(refine=True, row_relax=-1.0)
    with pytest.raises(ValueError, match="row_relax needs curved=False and refine=True"):
        Carolif(refine=True, curved=True, row_relax=3.0)
    with pytest.raises(ValueError, match="row_relax needs curved=False and refine=True"):
        Carolif(row_relax=3.0)
    rgb = np.where(offset_field(shift=0.08)[..., None] > 0, [60, 135, 45],
                   [125, 95, 70]).astype(np.uint8)
    free = make_detector("carolif", row_relax=0.0).detect(rgb)
    joint = make_detector("carolif", row_relax=None).detect(rgb)
    yy = np.linspace(60.0, H - 1.0, 50)
    assert row_error(free.rows[2], 1.08, yy) < 0.02 < row_error(joint.rows[2], 1.08, yy)
    assert all(r.degree == 1 for r in free.rows)


@pytest.mark.parametrize("value", [(), (0.0,), (0.2, 1.5), 0.1, "0.1", (float("nan"),)])
def test_relax_fractions_are_checked(value):
    with pytest.raises(ValueError, match=r"Carolif: relax_fractions must be a non-empty tuple "
                                         r"of numbers in \(0, 1\]"):
        Carolif(refine=True, row_relax=3.0, relax_fractions=value)


def test_relax_fractions_are_the_free_lines_passes():
    # the detector's rows are the refinement of its seed rows with these passes of the
    # free lines; other passes give other rows on a field whose row +1 lies beside the
    # pattern (where the free lines matter)
    from agbot_lite.rows.plant_score import plant_weights
    from agbot_lite.rows.refine import refine_rows, refine_sums

    rgb = np.where(offset_field(shift=0.08)[..., None] > 0, [60, 135, 45],
                   [125, 95, 70]).astype(np.uint8)
    weights = plant_weights(rgb)

    def refined(det, seed_rows, fractions):
        return refine_rows(rgb, list(seed_rows), weights=weights,
                           sums=refine_sums(weights, det.refine_row_step),
                           row_step=det.refine_row_step, joint_degrees=(1, 1),
                           relax=det.row_relax, relax_fractions=fractions,
                           joint_options=det.joint_options)

    for fractions in ((0.1,), (0.3, 0.2)):
        det = make_detector("carolif", relax_fractions=fractions, geometry_rescue=False)
        result = det.detect(rgb)
        got = [r.coef for r in result.rows]
        want = [r.coef for r in refined(det, result.seed_rows, fractions)]
        np.testing.assert_array_equal(got, want)
        other = [r.coef for r in refined(det, result.seed_rows, (0.25, 0.05))]
        assert not np.allclose(got, other, atol=1e-6)


def test_the_geometry_rescue_relaxes_with_the_detectors_passes(monkeypatch):
    import agbot_lite.rows.joint as joint_module

    seen = []
    real = joint_module.relax_rows

    def spy(*args, **kwargs):
        seen.append(kwargs["fractions"])
        return real(*args, **kwargs)

    monkeypatch.setattr(joint_module, "relax_rows", spy)
    weights = offset_field()
    det = make_detector("carolif", relax_fractions=(0.15, 0.05))
    rows, _ = geometry_rescue(det, [], None, weights, {})
    assert len(rows) == 3 and seen == [(0.15, 0.05)]
    # the straight CRBD setting: one pass (docs/rows.md, "speed13")
    assert make_detector("carolif").relax_fractions == (0.1,)


def test_retry_at_several_row_distances_keeps_the_most_confident():
    # rows 9 px apart: half the row distance still merges them, a third finds them
    image, truth = row_field(spacing=9.0, row_width=9.0 / 4, offset=3.0, weeds=20, seed=2)
    half = make_detector("carolif", retry_below=0.15, retry_scale=0.5).detect(image)
    both = make_detector("carolif", retry_below=0.15, retry_scale=(0.5, 1 / 3)).detect(image)
    assert "retry" in half.timings and "retry" in both.timings
    assert half.confidence < 0.15 <= both.confidence
    assert crda(both.columns(), truth) > 0.95 > crda(half.columns(), truth) + 0.5
    # the order of the scales does not matter: the most confident run is kept
    other = make_detector("carolif", retry_below=0.15, retry_scale=(1 / 3, 0.5)).detect(image)
    np.testing.assert_allclose(other.columns(), both.columns())


@pytest.mark.parametrize("scale", [(), (0.5, 1.0), (0.5, "a"), 1.0, [0.0]])
def test_retry_scales_are_checked(scale):
    with pytest.raises(ValueError, match="retry_scale must be a finite number in .0, 1. or a "
                                         "non-empty tuple"):
        Carolif(retry_scale=scale)



def test_the_geometry_rescue_relaxes_its_rows_too():
    # rows between the plants fail the gate; the rows the rescue starts from the image's
    # geometry get the same free per-row lines as the refinement's
    from agbot_lite.rows.base import RowCurve
    from agbot_lite.rows.plant_score import plant_weights, row_confidence

    rgb = np.where(offset_field(shift=0.08)[..., None] > 0, [60, 135, 45],
                   [125, 95, 70]).astype(np.uint8)
    weights = plant_weights(rgb)
    between = [RowCurve(np.array([(b - t) / (H - 1), t]), 0.0, H - 1.0, 100)
               for b, t in zip((110, 210, 310), (143, 163, 183), strict=True)]
    yy = np.linspace(60.0, H - 1.0, 50)
    errors = {}
    for relax in (None, 0.0):
        det = make_detector("carolif", row_relax=relax)
        score = row_confidence(weights, between)
        assert score < det.min_confidence
        rows, _ = geometry_rescue(det, between, score, weights, {})
        errors[relax] = row_error(sorted(rows, key=lambda r: float(r.x_at(H - 1)))[2], 1.08, yy)
    assert errors[0.0] < 0.02 < errors[None]



def test_relaxed_lines_that_would_cross_give_the_joint_lines():
    # parallel rows 12 px apart; the plants of row -1 lean towards row 0 (a band from
    # x = 148 at the bottom, 0.1 px per image row): its refitted line crosses row 0 above
    # image row 120, so the joint lines are returned, unless only the bottom is checked
    y = np.arange(H, dtype=float)[:, None]
    x = np.arange(W, dtype=float)[None, :]
    weights = np.zeros((H, W))
    for centre in (160.0 + 0 * y, 172.0 + 0 * y, 148.0 + (H - 1 - y) * 0.1):
        weights[np.abs(x - centre) < 1.5] = 1.0
    joint = JointRows(np.array([0.0, 160.0]), np.array([0.0, 12.0]), (H, W))
    rows_y = np.arange(H - 1, -1, -2)[::-1]
    s0, s1 = running_sums(weights[rows_y])
    options = dict(shrink=0.0, rows_y=rows_y, fractions=(0.45, 0.45))
    bottom_only = relax_rows(s0, s1, joint, y_top=H - 1.0, **options)
    assert bottom_only[0].x_at(0.0) > bottom_only[1].x_at(0.0)  # row -1 crosses row 0
    for a, b in zip(relax_rows(s0, s1, joint, **options), joint.rows(), strict=True):
        np.testing.assert_array_equal(a.coef, b.coef)


def test_the_rescue_cache_keeps_the_rows_of_each_setting_of_the_free_lines():
    # two detectors that differ only in relax_fractions share one frame store (as a retry's
    # second run does): each must get its own rescued rows, not the other's
    weights = offset_field(shift=0.08)
    frame: dict = {}
    one = make_detector("carolif", relax_fractions=(0.1,))
    three = make_detector("carolif", relax_fractions=(0.2, 0.15, 0.1))
    first, _ = geometry_rescue(one, [], None, weights, {}, frame)
    second, _ = geometry_rescue(three, [], None, weights, {}, frame)
    assert len(frame) == 2
    fresh, _ = geometry_rescue(three, [], None, weights, {})
    assert [r.coef.tolist() for r in second] == [r.coef.tolist() for r in fresh]
    assert not np.allclose([r.coef for r in first], [r.coef for r in second], atol=1e-9)
