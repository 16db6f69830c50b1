"""Histogram statistics (eq. 5.7-5.9), the good/bad rule (eq. 5.10), CLAHE and the policy."""

from __future__ import annotations

import re

import cv2
import numpy as np
import pytest
from scipy import stats as sps

from agbot_lite.synth.field import render_field
from agbot_lite.vision.quality import (
    ChannelStats,
    QualityThresholds,
    apply_clahe,
    assess_quality,
    channel_histograms,
    histogram_moments,
    image_statistics,
    quality_policy,
)
from agbot_lite.vision.vegetation import mask_iou, segment_vegetation

# fig. 5.4, the thesis's good-quality example (R, G, B)
FIG_5_4 = ChannelStats(
    mean=np.array([157.5, 200.63, 183.5]),
    variance=np.array([7472.2, 9181.6, 7581.7]),
    skewness=np.array([0.124, 0.62, 0.34]),
    kurtosis=np.array([1.59, 2.07, 1.98]),
)


def test_moments_equal_scipy():
    rng = np.random.default_rng(0)
    image = np.clip(rng.gamma(2.0, 30.0, (50, 70, 3)), 0, 255).astype(np.uint8)
    s = image_statistics(image, "rgb")
    pixels = image.reshape(-1, 3).astype(float)
    np.testing.assert_allclose(s.mean, pixels.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(s.variance, pixels.var(axis=0), rtol=1e-10)
    np.testing.assert_allclose(s.skewness, sps.skew(pixels, axis=0), rtol=1e-9)
    np.testing.assert_allclose(s.kurtosis, sps.kurtosis(pixels, axis=0, fisher=False),
                               rtol=1e-9)
    # bgr input gives the same statistics in R, G, B order
    s2 = image_statistics(np.ascontiguousarray(image[..., ::-1]), "bgr")
    np.testing.assert_allclose(s2.kurtosis, s.kurtosis)
    hist = channel_histograms(image)
    assert hist.shape == (3, 256) and (hist.sum(axis=1) == 50 * 70).all()


def test_kurtosis_of_known_distributions():
    # a flat histogram has kurtosis 1.8 (-1.2 in excess), skewness 0
    m, var, skew, kurt = histogram_moments(np.ones(256))
    assert kurt[0] == pytest.approx(1.8, abs=1e-3) and skew[0] == pytest.approx(0, abs=1e-12)
    with pytest.raises(ValueError, match="single grey level"):
        histogram_moments(np.eye(256)[[10]])


@pytest.mark.parametrize("hist", [np.array(["1"] * 256), np.ones(256, bool), [None] * 256])
def test_histogram_moments_refuses_counts_that_are_not_numbers(hist):
    """Strings were parsed and a bool histogram read as counts of 0 and 1, silently."""
    with pytest.raises(ValueError, match="histograms must be counts"):
        histogram_moments(hist)
    assert histogram_moments(np.ones(256, np.int64))[3][0] == pytest.approx(1.8, abs=1e-3)


def test_fig_5_4_is_good_only_with_inclusive_thresholds():
    decision = assess_quality(FIG_5_4)
    assert decision.good and decision.failed == []
    # G and B sit exactly on the thresholds: a strict "<" would call the example bad
    strict = [v < t for v, t, _ in decision.checks.values()]
    assert not all(strict)


def test_high_blue_kurtosis_is_bad():
    # the fig. 5.5 kind of image: blue histogram squeezed into a peak
    bad = ChannelStats(FIG_5_4.mean, FIG_5_4.variance, FIG_5_4.skewness,
                       np.array([1.6, 2.0, 3.72]))
    decision = assess_quality(bad)
    assert not decision.good and decision.failed == ["B kurtosis"]


def test_thresholds_match_the_thesis(thesis_values):
    t = thesis_values["image_quality_eq_5_10_good_if_below"]
    defaults = QualityThresholds()
    assert defaults.kurtosis == tuple(t["kurtosis"][c] for c in "RGB")
    assert defaults.skewness == tuple(t["skew"][c] for c in "RGB")
    assert t["clahe"] == {"clip_limit": 3.0, "grid": [8, 8]}


def test_clahe_is_opencv_per_channel():
    frame = render_field("dark", seed=0)
    out = apply_clahe(frame.image, "rgb")
    clahe = cv2.createCLAHE(clipLimit=3.0, tileGridSize=(8, 8))
    for c in range(3):
        np.testing.assert_array_equal(out[..., c], clahe.apply(frame.image[..., c].copy()))
    assert out.std() > 2 * frame.image.std()  # a dark, flat image gains contrast
    lab = apply_clahe(frame.image, "rgb", mode="lab")
    assert lab.shape == frame.image.shape and lab.dtype == np.uint8
    with pytest.raises(ValueError, match="mode"):
        apply_clahe(frame.image, "rgb", mode="hsv")
    with pytest.raises(ValueError, match="clip_limit"):
        apply_clahe(frame.image, "rgb", clip_limit=0)
    with pytest.raises(ValueError, match="3-channel"):
        apply_clahe(frame.image[..., 0], "rgb")


def test_clahe_refuses_nan_clip_limit_and_fractional_grid():
    """clip_limit=NaN passed the '<= 0' check and OpenCV then equalised without any limit
    (a different image, silently); a grid of (1.5, 8) was truncated to one tile."""
    frame = render_field("dark", seed=0)
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="clip_limit"):
            apply_clahe(frame.image, "rgb", clip_limit=bad)
    for grid in ((1.5, 8), (True, 8), (0, 8), (8,)):
        with pytest.raises(ValueError, match="grid"):
            apply_clahe(frame.image, "rgb", grid=grid)
    np.testing.assert_array_equal(apply_clahe(frame.image, grid=(8.0, 8)),
                                  apply_clahe(frame.image, grid=(8, 8)))


def test_clahe_argument_types_and_a_grid_larger_than_the_image():
    """grid=8 failed in len() and clip_limit=None or '3' in np.isfinite, naming neither
    argument; a grid larger than the image was accepted, and (10**6, 10**6) made OpenCV
    try to allocate a terabyte."""
    image = np.random.default_rng(0).integers(0, 256, (40, 60, 3), dtype=np.uint8)
    with pytest.raises(TypeError, match=r"grid must be a pair .*\(8, 8\), got 8"):
        apply_clahe(image, grid=8)
    for bad in (None, "3"):
        with pytest.raises(TypeError, match="clip_limit must be a finite number"):
            apply_clahe(image, clip_limit=bad)
    for grid in ((61, 4), (4, 41), (10**6, 10**6)):
        with pytest.raises(ValueError, match=r"grid .* larger than the 60x40 image"):
            apply_clahe(image, grid=grid)
    assert apply_clahe(image, grid=(60, 40)).shape == image.shape  # one tile per pixel
    assert apply_clahe(image, grid=[4, 4]).shape == image.shape


def test_moments_refuse_nan_histograms():
    """A NaN count gave NaN moments, which then compare False to every threshold."""
    hist = np.ones(256)
    hist[3] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        histogram_moments(hist)


@pytest.mark.parametrize("shape", [(3, 100), (0, 256), (0,), (257,), (2, 3, 256)])
def test_moments_refuse_histograms_of_other_shapes(shape):
    """(3, 100) was read as grey levels 0-99 and (0, 256) gave empty arrays."""
    with pytest.raises(ValueError, match=r"histograms must be \(256,\) or \(C, 256\) counts "
                                         r".*got shape " + re.escape(str(shape))):
        histogram_moments(np.ones(shape))


def test_policy_leaves_good_images_alone():
    # two equal clusters of grey levels: kurtosis about 1.1, skewness about 0 -> good
    # (a flat histogram, kurtosis 1.8, would already fail R's 1.73: eq. 5.10 wants bimodal)
    rng = np.random.default_rng(1)
    levels = np.where(rng.uniform(size=(64, 64, 3)) < 0.5, 60, 190)
    image = np.clip(levels + rng.normal(0, 10, levels.shape), 0, 255).astype(np.uint8)
    result = quality_policy(image, "rgb")
    assert result.decision.good and not result.clahe_applied
    assert result.image is image
    np.testing.assert_array_equal(result.mask, segment_vegetation(image, "rgb").mask)


def test_policy_equalises_bad_images():
    frame = render_field("dark", seed=0)
    result = quality_policy(frame.image, "rgb")
    assert not result.decision.good and result.clahe_applied
    np.testing.assert_array_equal(result.image, apply_clahe(frame.image, "rgb"))
    never = quality_policy(frame.image, "rgb", force=False)
    assert not never.clahe_applied and never.image is frame.image


def test_policy_helps_segmentation_under_glare():
    gains = []
    for seed in (0, 1):
        frame = render_field("glare", seed=seed)
        with_policy = quality_policy(frame.image, "rgb").mask
        without = segment_vegetation(frame.image, "rgb").mask
        gains.append(mask_iou(with_policy, frame.plant_mask)
                     - mask_iou(without, frame.plant_mask))
    assert np.mean(gains) > 0.03


def test_skew_and_kurtosis_ignore_exposure_but_the_mean_range_does_not():
    frame = render_field("easy", seed=0, noise_sigma=0.0, jpeg_quality=0)
    darker = (frame.image // 4).astype(np.uint8)
    a, b = image_statistics(frame.image), image_statistics(darker)
    np.testing.assert_allclose(a.kurtosis, b.kurtosis, rtol=0.05)  # same shape ...
    assert np.all(b.mean < a.mean / 3)                              # ... lower mean
    with_mean = QualityThresholds(kurtosis=(99, 99, 99), skewness=(99, 99, 99),
                                  mean_range=(50, 200))
    assert assess_quality(frame.image, with_mean).good
    decision = assess_quality(darker, with_mean)
    assert not decision.good and set(decision.failed) == {"R mean", "G mean", "B mean"}


@pytest.mark.parametrize("kw", [{"kurtosis": (np.nan, 2.07, 1.98)}, {"skewness": (0.37, 0.62)},
                                {"mean_range": (200, 50)}, {"mean_range": (np.nan, 200)}])
def test_thresholds_are_checked(kw):
    """A NaN limit failed every "value <= limit" test, so every image was judged bad."""
    with pytest.raises(ValueError, match=next(iter(kw))):
        QualityThresholds(**kw)


def test_a_frame_of_one_grey_level_is_judged_bad_not_an_error():
    # a covered lens: every channel one grey level; skewness and kurtosis are undefined
    covered = np.full((40, 60, 3), 17, np.uint8)
    decision = assess_quality(covered)
    assert not decision.good
    assert decision.failed == ["R variance", "G variance", "B variance"]
    assert np.isnan(decision.stats.kurtosis).all() and decision.stats.mean.tolist() == [17, 17, 17]
    # one flat channel: that channel fails on its variance, the others keep eq. 5.10's checks
    rng = np.random.default_rng(3)
    image = rng.integers(0, 256, (40, 60, 3)).astype(np.uint8)
    image[..., 2] = 200
    decision = assess_quality(image)
    assert "B variance" in decision.failed and "B kurtosis" not in decision.checks
    reference = image_statistics(image[..., [0, 1, 0]])  # R and G as image_statistics has them
    np.testing.assert_allclose(decision.stats.kurtosis[:2], reference.kurtosis[:2])
    np.testing.assert_allclose(decision.stats.skewness[:2], reference.skewness[:2])
    # the chapter-5 policy then equalises it and segments, instead of failing
    result = quality_policy(covered)
    assert result.clahe_applied and result.mask.shape == (40, 60) and not result.mask.any()
    # image_statistics itself still refuses (its moments are undefined), naming the channels
    with pytest.raises(ValueError, match="single grey level"):
        image_statistics(covered)


@pytest.mark.parametrize("kw, error, match", [
    ({"clip_limit": -1.0}, ValueError, "clip_limit must be a finite number > 0"),
    ({"grid": (0, 0)}, ValueError, "grid must be two positive integer tile counts"),
    ({"clahe_mode": "xyz"}, ValueError, "clahe_mode must be 'channels' or 'lab'"),
    ({"force": "no"}, TypeError, "force must be True, False or None"),
    ({"force": 0.5}, TypeError, "force must be True, False or None"),
    ({"thresholds": {"kurtosis": (1, 1, 1)}}, TypeError, "thresholds must be a "
                                                         "QualityThresholds or None"),
])
def test_policy_checks_its_clahe_settings_also_for_good_images(kw, error, match):
    """The CLAHE settings were only looked at when an image was bad: a batch of good images
    ran with clip_limit=-1 or clahe_mode='xyz' and the first bad one failed; force='no'
    forced CLAHE (any truthy value did); a dict of thresholds was an AttributeError."""
    rng = np.random.default_rng(1)
    levels = np.where(rng.uniform(size=(64, 64, 3)) < 0.5, 60, 190)
    image = np.clip(levels + rng.normal(0, 10, levels.shape), 0, 255).astype(np.uint8)
    assert not quality_policy(image, "rgb").clahe_applied  # a good image
    with pytest.raises(error, match=match):
        quality_policy(image, "rgb", **kw)
