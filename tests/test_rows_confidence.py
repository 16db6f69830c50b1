"""CAROLIF's confidence gate ("no rows" with a reason), its plant-structure gate on noise
images of many families, the tracker coasting through such frames, and the cross-validated
tuning helper of ``rows.benchmark``."""

from __future__ import annotations

import warnings

import cv2
import numpy as np
import pytest

from agbot_lite.rows.benchmark import cross_validate, make_detector
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.structure import MIN_STRUCTURE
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


def _tuning_noise(kind: str, seed: int) -> np.ndarray:
    # the three families MIN_STRUCTURE was chosen on (docs/rows.md, "norows7"); before the
    # structure gate 3 (straight) and 11 (curved) of these 90 images gave three rows
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        return rng.integers(0, 256, (240, 320, 3)).astype(np.uint8)
    if kind == "green":
        return np.clip(np.array([60.0, 140, 50]) + rng.normal(0, 30, (240, 320, 3)),
                       0, 255).astype(np.uint8)
    return np.clip(128 + rng.normal(0, 60, (240, 320, 3)), 0, 255).astype(np.uint8)


def _held_out_noise(kind: str, seed: int) -> np.ndarray:
    # families the threshold was not chosen on: independent pixels of other kinds, stripes
    # (independent along one axis), other sizes, JPEG-compressed green noise
    rng = np.random.default_rng([seed, 7])
    soil = np.clip(np.array([120.0, 95, 75]) + rng.normal(0, 8, (240, 320, 3)), 0, 255)
    green = np.clip(np.array([60.0, 140, 50]) + rng.normal(0, 30, (240, 320, 3)), 0, 255)
    if kind == "green salt":  # plant-green pixels scattered over soil
        soil[rng.random((240, 320)) < rng.uniform(0.05, 0.5)] = (40, 160, 40)
        return soil.astype(np.uint8)
    if kind == "salt and pepper":  # 0 / 255 channel values on green noise
        hit = rng.random(green.shape) < rng.uniform(0.05, 0.3)
        green[hit] = rng.choice([0.0, 255.0], int(hit.sum()))
        return green.astype(np.uint8)
    if kind in ("columns", "rows"):  # one random colour per column (or image row)
        shape = (1, 320, 3) if kind == "columns" else (240, 1, 3)
        return np.clip(rng.integers(0, 256, shape) + rng.normal(0, 20, (240, 320, 3)),
                       0, 255).astype(np.uint8)
    if kind in ("small", "large"):
        shape = (120, 160, 3) if kind == "small" else (480, 640, 3)
        return rng.integers(0, 256, shape).astype(np.uint8)
    if kind == "hue":
        hsv = np.stack([rng.integers(0, 180, (240, 320)), rng.integers(100, 256, (240, 320)),
                        rng.integers(80, 256, (240, 320))], axis=-1).astype(np.uint8)
        return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    if kind == "green channel":
        image = np.empty((240, 320, 3), np.uint8)
        image[..., 0], image[..., 2] = 90, 70
        image[..., 1] = rng.integers(0, 256, (240, 320))
        return image
    assert kind == "jpeg green"
    ok, buf = cv2.imencode(".jpg", green.astype(np.uint8), [cv2.IMWRITE_JPEG_QUALITY, 75])
    return cv2.imdecode(buf, cv2.IMREAD_COLOR)


HELD_OUT = ("green salt", "salt and pepper", "columns", "rows", "small", "large", "hue",
            "green channel", "jpeg green")


@pytest.mark.parametrize("method", METHODS)
def test_noise_of_every_family_gives_no_rows_with_the_structure_reason(method):
    detector = make_detector(method)
    images = [(kind, seed, _tuning_noise(kind, seed))
              for kind in ("uniform", "green", "gauss") for seed in range(30)]
    images += [(kind, seed, _held_out_noise(kind, seed)) for kind in HELD_OUT
               for seed in range(5)]
    for kind, seed, image in images:
        result = detector.detect(image)
        assert result.rows == (), (kind, seed)
        assert "below min_structure" in result.reason, (kind, seed, result.reason)
        assert result.structure < MIN_STRUCTURE, (kind, seed)


@pytest.mark.parametrize("method", METHODS)
def test_the_structure_gate_is_what_removes_the_noise_rows(method):
    # uniform noise seed 4 is one of the images that gave three rows at a confidence above
    # min_confidence before the gate; with min_structure=0 it still does
    image = _tuning_noise("uniform", 4)
    off = make_detector(method, min_structure=0.0).detect(image)
    assert len(off.rows) >= 2 and off.reason == "" and np.isnan(off.structure)
    assert off.confidence >= make_detector(method).min_confidence
    on = make_detector(method).detect(image)
    assert on.rows == () and abs(on.structure) < 0.05
    with pytest.raises(ValueError, match="min_structure"):
        Carolif(min_structure=-0.1)



@pytest.mark.parametrize("method", METHODS)
def test_strips_of_an_image_give_no_rows_or_rows_without_warnings(method):
    # a one-pixel-thin strip has no row to follow: no rows and a reason naming its size
    # (the curved option used to fail inside its plausibility test); a two-pixel strip of
    # a field goes through every step without a division by zero
    detector = make_detector(method)
    field = render_field("easy", seed=1).image
    for strip in (field[:1], field[:, :1]):
        result = detector.detect(np.ascontiguousarray(strip))
        assert result.rows == () and "pixels: rows need at least 2 x 2" in result.reason
        assert f"{strip.shape[0]} x {strip.shape[1]}" in result.reason
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        two = detector.detect(np.ascontiguousarray(field[:2]))
    assert all(np.isfinite(row.x_at(np.arange(2.0))).all() for row in two.rows)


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
        assert result.structure > 2 * MIN_STRUCTURE, seed  # far from the structure gate
        assert crda(result.columns(), frame.truth) > 0.8, seed


def test_geometry_fallback_finds_rows_the_clusters_missed():
    from agbot_lite.rows.joint import rows_from_geometry
    from agbot_lite.rows.plant_score import plant_weights

    frame = render_field("easy", seed=5)
    # (no retry at smaller row distances either: it finds these rows too)
    without = make_detector("carolif", geometry_fallback=False, retry_below=0.0,
                            geometry_takeover=None).detect(frame.image)
    # (no rows at all, or one: which of the two depends on the CPU's tie order in HDBSCAN)
    assert without.rows == () and without.reason in ("no rows found", "fewer than two rows found")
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


def test_grouped_cross_validation_keeps_an_images_variants_in_one_fold():
    # 12 images x 4 camera variants, two settings with random scores per column: a fold's
    # held-out columns all get that fold's one chosen setting, so with groups= every image's
    # four variants come from the same setting (they share a fold); column folds split them
    n_images, n_variants = 12, 4
    image = np.repeat(np.arange(n_images), n_variants)
    variant = np.tile(np.arange(n_variants), n_images)
    rng = np.random.default_rng(3)
    scores = {"a": rng.uniform(0.4, 1.0, image.size), "b": rng.uniform(0.4, 1.0, image.size)}

    def source(result):  # which setting each held-out column came from
        return np.where(result.per_image == scores["a"], 0, 1)

    split_somewhere = mixed_somewhere = False
    for seed in range(5):
        grouped = cross_validate(scores, n_folds=4, random_state=seed, groups=image)
        assert len(grouped.chosen) == 4
        src = source(grouped).reshape(n_images, n_variants)
        assert (src == src[:, :1]).all()
        mixed_somewhere |= len(set(grouped.chosen)) > 1  # else the check above is trivial
        plain = source(cross_validate(scores, n_folds=4, random_state=seed))
        split_somewhere |= bool((plain.reshape(n_images, n_variants).std(axis=1) > 0).any())
    assert split_somewhere  # (the check above could fail: plain folds mix the settings)
    assert mixed_somewhere  # some grouped run chose both settings, so "same source" means something
    # leave one variant out: n_folds = number of variants, each fold one variant; "b" is
    # better on variant 2 only, so it is chosen only where variant 2 is in the training
    # folds, and the held-out variant 2 itself gets "a"
    a = 0.7 + 0.01 * rng.standard_normal(image.size)
    b = np.where(variant == 2, a + 0.3, a - 0.05)
    lovo = cross_validate({"a": a, "b": b}, n_folds=n_variants, groups=variant)
    assert lovo.chosen.count("b") == n_variants - 1 and lovo.in_sample_setting == "b"
    np.testing.assert_allclose(lovo.per_image[variant == 2], a[variant == 2])
    np.testing.assert_allclose(lovo.per_image[variant != 2], b[variant != 2])
    assert lovo.cv_mean < lovo.in_sample_mean
    with pytest.raises(ValueError, match=r"n_folds must be in \[2, 4\].*groups"):
        cross_validate(scores, n_folds=5, groups=variant)
    with pytest.raises(ValueError, match="groups must hold one label per image"):
        cross_validate(scores, n_folds=2, groups=variant[:-1])


def test_plant_weights_refuses_an_exg_that_is_not_this_image_s():
    from agbot_lite.rows.plant_score import plant_weights
    from agbot_lite.vision.vegetation import excess_green

    rgb = np.zeros((24, 32, 3), np.uint8)
    rgb[:, 10:14] = (40, 160, 40)
    np.testing.assert_array_equal(plant_weights(rgb, exg=excess_green(rgb)), plant_weights(rgb))
    for bad in (np.ones((10, 10), np.float32), excess_green(rgb).astype(np.float64),
                np.zeros((24, 32), np.int16)):
        with pytest.raises(ValueError, match="exg must be the float32"):
            plant_weights(rgb, exg=bad)
