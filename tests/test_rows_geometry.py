"""Per-image row geometry (``rows.geometry``) and the joint row model (``rows.joint``)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.geometry import estimate_geometries, estimate_geometry
from agbot_lite.rows.joint import JointRows, check_rows, fit_rows
from agbot_lite.rows.plant_score import plant_weights, row_confidence, running_sums
from agbot_lite.rows.synthetic import row_field
from agbot_lite.synth.field import render_field


@pytest.mark.parametrize("pitch", [30.0, 40.0, 50.0])
def test_horizon_and_spacing_follow_the_camera_pitch(pitch):
    # the generator knows both: the horizon of a camera without roll is the image row
    # cy - f tan(pitch), the spacing at the bottom row is in its .crp truth
    frame = render_field("easy", seed=1, pitch_deg=pitch, row_spacing=0.5)
    p = frame.params
    horizon = p.height / 2 - p.focal_px * np.tan(np.radians(pitch))
    geometry = estimate_geometry(plant_weights(frame.image))
    bottom = p.height - 1.0
    assert abs(geometry.horizon - horizon) < 0.1 * (bottom - horizon)
    true_spacing = frame.truth.spacing[-1]
    assert geometry.spacing_at(bottom) == pytest.approx(true_spacing, rel=0.04)
    # rows -1, 0, 1 of the estimate already lie on the rows
    assert crda(rows_to_columns(geometry.rows(), p.height, p.width), frame.truth) > 0.6
    assert geometry.strength > 0.5


def test_the_top_view_quad_makes_the_rows_vertical_and_evenly_spaced():
    import cv2

    frame = render_field("easy", seed=4, pitch_deg=40.0, row_spacing=0.5)
    geometry = estimate_geometry(plant_weights(frame.image))
    quad = geometry.boundary_points(rows_each_side=1.5).astype(np.float32)
    size = (150, 100)
    dst = np.array([[0, 0], [size[0] - 1, 0], [size[0] - 1, size[1] - 1], [0, size[1] - 1]],
                   np.float32)
    homography = cv2.getPerspectiveTransform(quad, dst)
    ys = np.linspace(quad[0, 1], quad[2, 1], 5)
    truth = frame.truth
    for k in (-1, 0, 1):
        cols = truth.columns(np.array([k]))[ys.astype(int) - truth.first_row, 0]
        pts = cv2.perspectiveTransform(np.column_stack([cols, ys]).reshape(-1, 1, 2)
                                       .astype(np.float64), homography).reshape(-1, 2)
        expected = (size[0] - 1) / 2 + k * geometry.top_view_row_distance(size[0], 1.5)
        # vertical: the same column from top to bottom, at the predicted distance
        assert np.ptp(pts[:, 0]) < 4.0
        assert abs(pts[:, 0].mean() - expected) < 4.0


def test_no_plants_give_no_geometry_and_a_pattern_beats_its_aliases():
    assert estimate_geometries(np.zeros((120, 160))) == []
    image, truth = row_field(spacing=50.0, row_width=10.0, seed=2)
    found = estimate_geometries(plant_weights(image))
    assert found[0].strength == max(g.strength for g in found)
    # parallel rows are the limit of the searched perspectives (horizon 8 heights up)
    assert found[0].spacing_at(239) == pytest.approx(50.0, rel=0.1)
    assert found[0].spacing_at(0) == pytest.approx(50.0, rel=0.1)


def test_joint_fit_bends_with_curved_rows_and_checks_crossing():
    image, truth = row_field(spacing=60.0, bend=40.0, row_width=8.0, seed=3)
    s0, s1 = running_sums(plant_weights(image))
    # start: straight, 6 px off, from the geometry's degree-1 model
    start_c, start_d = np.array([0.0, 160.0 + 7.0 + 6.0]), np.array([0.0, 60.0])
    straight = fit_rows(s0, s1, start_c, start_d, degrees=(1, 1))
    curved = fit_rows(s0, s1, start_c, start_d, degrees=(3, 2))
    score = {name: crda(rows_to_columns(j.rows(), 240, 320), truth)
             for name, j in (("straight", straight), ("curved", curved))}
    assert score["curved"] > 0.99
    assert score["straight"] < 0.8
    assert check_rows(curved) is None
    crossing = JointRows(np.array([0.0, 160.0]), np.array([0.5, -60.0]), (240, 320))
    assert "cross" in check_rows(crossing)


def test_confidence_separates_rows_from_patternless_green():
    image, _ = row_field(spacing=60.0, seed=1)
    weights = plant_weights(image)
    geometry = estimate_geometry(weights)
    on_rows = row_confidence(weights, geometry.rows())
    # the same rows half a spacing off lie between the plants
    between = [type(r)(r.coef + np.r_[np.zeros(r.coef.size - 1), 30.0], r.y_min, r.y_max)
               for r in geometry.rows()]
    rng = np.random.default_rng(0)
    noise = plant_weights(rng.integers(0, 256, (240, 320, 3)).astype(np.uint8))
    uniform = np.full((240, 320), 0.3)
    assert on_rows > 0.8
    assert row_confidence(weights, between) < 0.1
    assert row_confidence(noise, geometry.rows()) < 0.05
    assert row_confidence(uniform, geometry.rows()) < 0.01
    assert row_confidence(weights, geometry.rows()[:1]) == 0.0


def test_a_pattern_with_one_row_in_view_has_no_confidence():
    """Rows 300 px apart with only the right one in a 320 px frame: all plant weight lay on
    that row, so the phases said 'on the rows' (0.6 and more) for a pattern nobody sees
    repeat.  Fewer than two rows inside the image over most of its lower half give 0."""
    from agbot_lite.rows.base import RowCurve

    weights = np.zeros((240, 320))
    weights[:, 268:277] = 0.5  # one plant row, 9 px wide
    lines = lambda xs: [RowCurve(np.array([0.0, float(x)]), 0.0, 239.0) for x in xs]  # noqa: E731
    assert row_confidence(weights, lines([-334, -30, 272])) == 0.0
    # two of the three in view (the third just outside): the pattern is scored as before
    assert row_confidence(weights, lines([152, 212, 272])) > 0.9
    assert row_confidence(weights, lines([212, 272, 332])) > 0.9


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_interior_patterns_in_bands_find_rows_with_bare_soil_beside_them(seed):
    # plants over the middle 60 % of the width only (a field edge each side, or the soil
    # the zoom-out variant pads with): the box of plants has a strong low-frequency
    # component at the largest searched spacing and nearly parallel edges, a maximum of R on
    # the search ranges' edges; rows 0.25 m apart are 58 px at the bottom
    frame = render_field("easy", seed=seed, pitch_deg=40.0, row_spacing=0.25)
    weights = plant_weights(frame.image)
    weights[:, :64] = 0.0
    weights[:, 256:] = 0.0
    p = frame.params
    bottom = p.height - 1.0
    horizon = p.height / 2 - p.focal_px * np.tan(np.radians(40.0))
    true_spacing = frame.truth.spacing[-1]
    found = estimate_geometry(weights, spacing_bands=3, interior=True)
    assert found.spacing_at(bottom) == pytest.approx(true_spacing, rel=0.1)
    assert abs(found.horizon - horizon) < 0.1 * (bottom - horizon)
    # and it is not the default search's pattern, which the box's edges win
    default = estimate_geometry(weights)
    assert abs(default.spacing_at(bottom) / true_spacing - 1) > 0.1
    # (nearly parallel edges: the vanishing point at the search's limit, 8 heights up)
    assert bottom - default.horizon == pytest.approx(8.0 * p.height, rel=0.01)


def test_geometry_options_are_checked():
    weights = plant_weights(render_field("easy", seed=0).image)
    with pytest.raises(ValueError, match="spacing_bands"):
        estimate_geometries(weights, spacing_bands=0)
    with pytest.raises(ValueError, match="interior"):
        estimate_geometries(weights, interior="yes")
    # one band is the plain search: the same patterns
    a = estimate_geometries(weights)
    b = estimate_geometries(weights, spacing_bands=1)
    assert [g.strength for g in a] == [g.strength for g in b]


def test_non_finite_or_malformed_weights_are_refused_not_read_as_no_plants():
    weights = np.zeros((24, 32), np.float32)
    assert estimate_geometries(weights) == []  # no plants: no pattern, no error
    weights[3, 4] = np.nan
    with pytest.raises(ValueError, match="weights must be finite"):
        estimate_geometries(weights)
    with pytest.raises(ValueError, match="2-D"):
        estimate_geometry(np.zeros((24, 32, 3), np.float32))


def test_negative_weights_and_a_bool_band_count_are_refused():
    weights = np.zeros((24, 32), np.float32)
    weights[5:9, 10:12] = -0.5
    with pytest.raises(ValueError, match="finite and >= 0"):
        estimate_geometries(weights)
    with pytest.raises(ValueError, match="spacing_bands"):
        estimate_geometries(np.zeros((24, 32)), spacing_bands=True)


@pytest.mark.parametrize("weights, pad, match", [
    (np.ones((20, 30)), -1, r"row_spectra: pad must be an integer in \[1, 64\]"),  # FFT error
    (np.ones((20, 30)), 2.5, "row_spectra: pad must be an integer"),  # cut to 75 silently
    (np.ones((20, 30)), "8", "row_spectra: pad must be an integer"),
    (np.ones((20, 30)), 10**9, "row_spectra: pad must be an integer"),  # gigabytes
    (np.ones(30), 8, r"weights must be a non-empty \(H, W\) array"),  # unpacking error
    (np.ones((0, 30)), 8, r"weights must be a non-empty \(H, W\) array"),
    (np.full((2, 3), "1"), 8, r"weights must be a non-empty \(H, W\) array of numbers"),
])
def test_row_spectra_checks_its_weights_and_padding(weights, pad, match):
    from agbot_lite.rows.geometry import row_spectra

    with pytest.raises(ValueError, match=match):
        row_spectra(weights, pad)
    freqs, spectra = row_spectra(np.ones((20, 30)))
    assert freqs.shape == (121,) and spectra.shape == (20, 121)
