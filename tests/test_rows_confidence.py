"""CAROLIF's confidence gate ("no rows" with a reason), the tracker coasting through such
frames, and the cross-validated tuning helper of ``rows.benchmark``."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.benchmark import cross_validate, make_detector
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.tracking import RowCenterTracker
from agbot_lite.synth.field import render_field

METHODS = ("carolif", "carolif-curved")


def _patternless() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {
        "bare soil": render_field("easy", seed=3, plant_size=0.0, weed_pressure=0.0).image,
        "uniform green": np.full((240, 320, 3), (60, 140, 50), np.uint8),
        "noise": rng.integers(0, 256, (240, 320, 3)).astype(np.uint8),
        "green noise": np.clip(np.array([60.0, 140, 50]) + rng.normal(0, 30, (240, 320, 3)),
                               0, 255).astype(np.uint8),
    }


@pytest.mark.parametrize("method", METHODS)
def test_patternless_images_give_no_rows_with_a_reason(method):
    detector = make_detector(method)
    for name, image in _patternless().items():
        result = detector.detect(image)
        assert result.rows == (), name
        assert result.reason, name
        assert result.confidence < detector.min_confidence, name


@pytest.mark.parametrize("method", METHODS)
def test_every_synthetic_easy_frame_gives_rows(method):
    # the CRBD settings of crbd-eval, not a calibrated camera: where the clusters miss the
    # rows (seed 5), the joint model starts from the image's own geometry
    detector = make_detector(method)
    for seed in range(8):
        frame = render_field("easy", seed=seed, curvature=0.03 * (seed % 2))
        result = detector.detect(frame.image)
        assert len(result.rows) == 3 and result.reason == "", seed
        assert result.confidence > 0.5, seed
        assert crda(result.columns(), frame.truth) > 0.8, seed


def test_geometry_fallback_finds_rows_the_clusters_missed():
    from agbot_lite.rows.joint import rows_from_geometry
    from agbot_lite.rows.plant_score import plant_weights

    frame = render_field("easy", seed=5)
    # (no retry at smaller row distances either: it finds these rows too)
    without = make_detector("carolif", geometry_fallback=False, retry_below=0.0).detect(frame.image)
    assert without.rows == () and without.reason == "no rows found"
    with_fallback = make_detector("carolif", geometry_fallback=True).detect(frame.image)
    assert crda(with_fallback.columns(), frame.truth) > 0.9
    assert rows_from_geometry(plant_weights(_patternless()["uniform green"])) == []


def test_the_gate_is_a_threshold_on_the_confidence_and_is_validated():
    frame = render_field("easy", seed=0)
    strict = make_detector("carolif", min_confidence=0.99).detect(frame.image)
    assert strict.rows == () and "below min_confidence" in strict.reason
    assert 0.5 < strict.confidence < 0.99
    off = make_detector("carolif", min_confidence=0.0).detect(frame.image)
    assert len(off.rows) == 3 and off.confidence == pytest.approx(strict.confidence)
    with pytest.raises(ValueError, match="min_confidence"):
        Carolif(min_confidence=1.5)


def test_tracker_coasts_through_frames_without_rows():
    # frames 0-9 of a straight drive, then three frames of uniform green (a detector
    # without a gate would report rows there), then the field again
    detector = make_detector("carolif")
    frames = [render_field("easy", seed=5, y0=0.05 * i).image for i in range(10)]
    blank = _patternless()["uniform green"]
    tracker = RowCenterTracker(gate=30.0)
    y_ref = 180.0
    before = None
    for image in frames + [blank] * 3 + frames[-1:]:
        result = detector.detect(image)
        xs = [float(r.x_at(y_ref)) for r in result.rows]
        estimates = tracker.step(np.column_stack([xs, np.full(len(xs), y_ref)]))
        if image is blank:
            assert result.rows == ()
            ids = {e.id for e in estimates}
            assert ids == {e.id for e in before}  # no births: nothing to jump to
            assert not any(e.measured for e in estimates)
            for e in estimates:  # coasting: near where the track was
                prev = next(p for p in before if p.id == e.id)
                assert abs(e.position[0] - prev.position[0]) < 5.0
        before = [e for e in estimates]
    assert any(e.measured for e in estimates)  # picked up again


def test_cross_validation_picks_on_other_folds_and_reports_the_optimism():
    rng = np.random.default_rng(1)
    n = 40
    good = 0.7 + 0.05 * rng.standard_normal((3, n))  # three seeds
    # an "overfitted" setting: far better on four images, worse on the rest
    lucky = np.full(n, 0.6)
    lucky[:4] = 1.0
    result = cross_validate({"good": good, "lucky": lucky}, n_folds=5, random_state=0)
    assert result.in_sample_mean == pytest.approx(max(good.mean(), lucky.mean()))
    assert len(result.chosen) == 5
    # a setting better on every image is chosen in every fold: CV = in-sample
    better = cross_validate({"good": good, "better": good + 0.1}, n_folds=5)
    assert better.chosen == ("better",) * 5
    assert better.cv_mean == pytest.approx(better.in_sample_mean)
    assert better.in_sample_setting == "better"
    # held-out scores are the chosen setting's own scores of those images
    table = {"good": good.mean(axis=0), "lucky": lucky}
    assert all(np.isin(result.per_image[i], [table["good"][i], table["lucky"][i]])
               for i in range(n))
    assert result.below == int((result.per_image < 0.5).sum())
    with pytest.raises(ValueError, match="n_folds"):
        cross_validate({"good": good}, n_folds=1)
