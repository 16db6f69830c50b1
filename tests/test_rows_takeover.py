"""The geometry takeover (rows.camera.take_over_geometry): the image's own geometry rows
replace rows the plants follow clearly worse."""

from dataclasses import replace

import numpy as np
import pytest

from agbot_lite.rows.benchmark import make_detector
from agbot_lite.rows.camera import TAKEOVER_OPTIONS, take_over_geometry, takeover_rows
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.geometry import estimate_geometries
from agbot_lite.rows.plant_score import plant_weights, row_confidence
from agbot_lite.synth.field import render_field


def _score(result, truth) -> float:
    return crda(rows_to_columns(result.rows, *result.image_shape), truth)


def _dense(method: str = "carolif"):
    # rows 0.10 m apart (23 px at the bottom, as crop_row_271; 0.08 m, 18 px, for the curved
    # option): in CRBD's fixed top view the clusters find no rows the plants follow
    if method == "carolif":
        return render_field("easy", 1, row_spacing=0.10, plant_size=0.035)
    return render_field("easy", 0, row_spacing=0.08, plant_size=0.028)


def test_both_crbd_settings_take_over_at_one_and_a_half():
    for method in ("carolif", "carolif-curved"):
        detector = make_detector(method)
        assert detector.geometry_takeover == 1.5
        assert detector.geometry_takeover_below == 0.15
    assert Carolif().geometry_takeover is None  # off by default


@pytest.mark.parametrize("method", ["carolif", "carolif-curved"])
def test_dense_rows_the_clusters_miss_are_taken_from_the_geometry(method):
    frame = _dense(method)
    without = make_detector(method, geometry_takeover=None).detect(frame.image)
    assert "takeover" not in without.timings
    assert without.confidence < 0.15 and _score(without, frame.truth) < 0.5
    found = make_detector(method).detect(frame.image)
    assert found.timings["takeover"] > 0
    assert found.confidence >= 1.5 * without.confidence
    assert _score(found, frame.truth) > 0.9
    assert found.reason == "" and len(found.rows) == 3
    # the rows are the geometry's, and their confidence is theirs
    rows, confidence = takeover_rows(plant_weights(frame.image))
    assert found.confidence == pytest.approx(confidence)
    for got, want in zip(found.rows, sorted(rows, key=lambda r: r.x_at(239.0)), strict=True):
        np.testing.assert_allclose(got.coef, want.coef)


def test_the_takeover_geometry_is_the_strongest_pattern_at_the_true_spacing():
    frame = _dense()
    weights = plant_weights(frame.image)
    found = estimate_geometries(weights, **TAKEOVER_OPTIONS)
    assert found[0].strength == max(g.strength for g in found)
    bottom = frame.truth.height - 1
    assert found[0].spacing_at(bottom) == pytest.approx(frame.truth.spacing[-1], rel=0.05)
    rows, confidence = takeover_rows(weights)
    assert confidence == pytest.approx(row_confidence(weights, rows))


def test_rows_not_clearly_better_are_not_taken_over():
    frame = _dense()
    detector = make_detector("carolif", geometry_takeover=None)
    first = detector.detect(frame.image)
    _, confidence = takeover_rows(plant_weights(frame.image))
    assert confidence > 0
    # a first look just above geometry_takeover times below the geometry's: kept
    weak = replace(first, confidence=confidence / 1.5 * 1.01)
    strict = make_detector("carolif", geometry_takeover_below=1.0)
    kept = take_over_geometry(strict, weak, frame.image)
    assert kept.rows == weak.rows and kept.confidence == weak.confidence
    assert "takeover" in kept.timings
    # just below: taken over
    taken = take_over_geometry(strict, replace(first, confidence=confidence / 1.5 * 0.99),
                               frame.image)
    assert taken.confidence == pytest.approx(confidence) and taken.rows != first.rows
    # a first look at or above geometry_takeover_below is not looked at
    confident = replace(first, confidence=0.15)
    same = take_over_geometry(make_detector("carolif"), confident, frame.image)
    assert same is confident


def test_a_confident_frame_pays_nothing():
    frame = render_field("easy", 1, row_spacing=0.25)
    result = make_detector("carolif").detect(frame.image)
    assert result.confidence >= 0.15 and "takeover" not in result.timings


def test_noise_and_bare_soil_are_never_taken_over():
    rng = np.random.default_rng(3)
    noise = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    soil = np.zeros((240, 320, 3), np.uint8)
    soil[...] = (128, 100, 76)
    # textured soil: a few pixels (0.15 %) of faint plant weight make a "perfect" pattern
    specks = render_field("easy", seed=3, plant_size=0.0, weed_pressure=0.0).image
    rows, confidence = takeover_rows(plant_weights(specks))
    assert len(rows) == 3 and confidence > 0.5
    for method in ("carolif", "carolif-curved"):
        detector = make_detector(method, geometry_takeover_below=1.0)
        for image in (noise, soil, specks):
            result = detector.detect(image)
            assert result.rows == () and result.reason
        # the guard that refuses the specks: fewer plant points than one cluster needs
        first = make_detector(method, geometry_takeover=None).detect(specks)
        assert first.n_points < detector.min_cluster_size
        assert take_over_geometry(detector, first, specks) is first
        enough = replace(first, n_points=detector.min_cluster_size)
        assert len(take_over_geometry(detector, enough, specks).rows) == 3
    assert takeover_rows(plant_weights(soil)) == ([], 0.0)


def test_the_retries_second_runs_do_not_take_over(monkeypatch):
    import agbot_lite.rows.camera as camera

    calls = []
    real = camera.take_over_geometry

    def counting(detector, result, *args, **kwargs):
        calls.append(detector.boundary_points)
        return real(detector, result, *args, **kwargs)

    monkeypatch.setattr(camera, "take_over_geometry", counting)
    frame = _dense("carolif-curved")
    detector = make_detector("carolif-curved")
    result = detector.detect(frame.image)
    # the first run retried (dense rows, then its own top view), and only it took over
    assert "retry" in result.timings and "geometry_retry" in result.timings
    assert len(calls) == 1


@pytest.mark.parametrize("value", [0.5, 0.0, float("nan"), float("inf"), "1.5", True])
def test_geometry_takeover_is_checked(value):
    with pytest.raises(ValueError, match="geometry_takeover"):
        Carolif(geometry_takeover=value)


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), None])
def test_geometry_takeover_below_is_checked(value):
    with pytest.raises(ValueError, match="geometry_takeover_below"):
        Carolif(geometry_takeover_below=value)

