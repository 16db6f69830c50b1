"""Vegetation indices (eq. 3.7-3.9, 5.3-5.6), Otsu, morphology and the segmentation API."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.synth.field import render_field
from agbot_lite.synth.toy import LEAF_RGB, SOIL_RGB
from agbot_lite.vision.vegetation import (
    GREEN_WEIGHTS,
    INDEX_NAMES,
    cive,
    clean_mask,
    excess_green,
    excess_green_minus_red,
    green_index,
    mask_iou,
    normalized_rgb,
    segment_vegetation,
    to_uint8,
    vegetation_index,
)


def soil_and_leaf(seed=0):
    """Soil-coloured image (with sensor noise) holding a leaf-green square; and its mask."""
    rng = np.random.default_rng(seed)
    image = SOIL_RGB + rng.normal(0, 6, (60, 80, 3))
    mask = np.zeros((60, 80), bool)
    mask[20:40, 30:55] = True
    image[mask] = LEAF_RGB + rng.normal(0, 6, (mask.sum(), 3))
    return np.clip(np.rint(image), 0, 255).astype(np.uint8), mask


def test_green_puts_soil_below_otsu_and_leaf_above():
    image, mask = soil_and_leaf()
    seg = segment_vegetation(image, "rgb", index="green", morphology=None)
    assert np.all(seg.index_u8[~mask] <= seg.threshold)
    assert np.all(seg.index_u8[mask] > seg.threshold)
    # the raw index: any soil pixel is below any leaf pixel
    assert seg.index[~mask].max() < seg.index[mask].min()
    # pure colours, no mapping involved
    soil = np.full((4, 4, 3), SOIL_RGB, np.uint8)
    leaf = np.full((4, 4, 3), LEAF_RGB, np.uint8)
    assert green_index(soil).max() < green_index(leaf).min()


def test_fast_excess_green_equals_chromatic_formula():
    """The OpenCV fast path (raw channels) equals 2g - r - b on chromatic coordinates (eq. 3.9),
    black pixels included (0, not NaN), for both channel orders."""
    rng = np.random.default_rng(3)
    image = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    image[:3, :3] = 0
    n = normalized_rgb(image)
    expected = 2 * n[..., 1] - n[..., 0] - n[..., 2]
    got = excess_green(image)
    assert got.dtype == np.float32 and got.shape == (37, 53)
    np.testing.assert_allclose(got, expected, atol=1e-6)
    assert np.all(got[:3, :3] == 0)
    np.testing.assert_allclose(excess_green(image[..., ::-1].copy(), order="bgr"), got, atol=1e-6)
    with pytest.raises(ValueError):
        excess_green(image[..., 0])


def test_index_formulas_on_one_pixel():
    pixel = np.array([[[60, 120, 30]]], np.uint8)
    s = 60 + 120 + 30
    r, g, b = 60 / s, 120 / s, 30 / s
    np.testing.assert_allclose(normalized_rgb(pixel)[0, 0], [r, g, b], rtol=1e-6)
    exg = 2 * g - r - b
    np.testing.assert_allclose(excess_green(pixel)[0, 0], exg, rtol=1e-6)
    np.testing.assert_allclose(excess_green_minus_red(pixel)[0, 0], exg - (1.4 * r - g),
                               rtol=1e-6)
    civ = 0.441 * r - 0.811 * g + 0.385 * b + 18.78745
    np.testing.assert_allclose(cive(pixel)[0, 0], civ, rtol=1e-7)
    green = 0.28 * exg + 0.34 * (exg - 1.4 * r + g) + 0.38 * civ
    np.testing.assert_allclose(green_index(pixel)[0, 0], green, rtol=1e-6)
    # CIVE is low on plants, so the oriented index negates it
    np.testing.assert_allclose(vegetation_index(pixel, "cive")[0, 0], -civ, rtol=1e-7)


@pytest.mark.parametrize("shape", [(1, 1), (1, 3), (3, 1), (2, 2)])
def test_tiny_images_keep_their_shape(shape):
    """OpenCV reads a 1x1 array as a scalar: ExG of one pixel came back as shape (4, 1),
    and segmenting a 1x1 image failed with a broadcasting error.  Every index is (H, W)."""
    image = np.random.default_rng(5).integers(0, 256, shape + (3,), dtype=np.uint8)
    n = normalized_rgb(image)
    exg = excess_green(image)
    assert exg.shape == shape and exg.dtype == np.float32
    np.testing.assert_allclose(exg, 2 * n[..., 1] - n[..., 0] - n[..., 2], atol=1e-6)
    assert excess_green(np.zeros(shape + (3,), np.uint8)).shape == shape  # black: 0, no NaN
    for name in INDEX_NAMES:
        assert vegetation_index(image, name).shape == shape
    assert segment_vegetation(image, "rgb", morphology=None).mask.shape == shape


def test_to_uint8_refuses_nan_and_inf():
    """A NaN in a float index used to be cast to an arbitrary grey level (0) silently."""
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="NaN or infinite"):
            to_uint8(np.array([[0.0, bad, 1.0]]))


def test_black_pixels_do_not_divide_by_zero():
    image = np.zeros((3, 3, 3), np.uint8)
    for name in INDEX_NAMES:
        assert np.isfinite(vegetation_index(image, name)).all()


def test_green_weights_match_the_thesis(thesis_values):
    assert thesis_values["green_index_eq_5_6_weights"] == GREEN_WEIGHTS


def test_channel_order_is_explicit():
    frame = render_field("easy", seed=0)
    rgb = segment_vegetation(frame.image, "rgb")
    bgr = segment_vegetation(np.ascontiguousarray(frame.image[..., ::-1]), "bgr")
    np.testing.assert_array_equal(rgb.mask, bgr.mask)
    # reading RGB as BGR swaps red and blue: a different (wrong) answer, so order matters
    wrong = segment_vegetation(frame.image, "bgr", index="exgr")
    assert not np.array_equal(wrong.mask, segment_vegetation(frame.image, "rgb",
                                                             index="exgr").mask)


@pytest.mark.parametrize(
    "bad, error, match",
    [
        (np.zeros((0, 5, 3), np.uint8), ValueError, "empty"),
        (np.zeros((5, 5), np.uint8), ValueError, "3-channel"),
        (np.zeros((5, 5, 4), np.uint8), ValueError, "3-channel"),
        (np.zeros((5, 5, 3), np.float32), TypeError, "uint8"),
        ([[1, 2, 3]], TypeError, "numpy array"),
    ],
)
def test_bad_images_raise(bad, error, match):
    with pytest.raises(error, match=match):
        segment_vegetation(bad, "rgb")


def test_bad_arguments_raise():
    image, _ = soil_and_leaf()
    with pytest.raises(ValueError, match="channel order"):
        segment_vegetation(image, "RGBA")
    with pytest.raises(ValueError, match="unknown vegetation index"):
        segment_vegetation(image, "rgb", index="ndvi")
    with pytest.raises(ValueError, match="unknown morphology"):
        segment_vegetation(image, "rgb", morphology="erode")
    with pytest.raises(ValueError, match="odd"):
        segment_vegetation(image, "rgb", kernel_size=4)
    with pytest.raises(ValueError, match="threshold"):
        segment_vegetation(image, "rgb", threshold=300)
    # "100" was parsed and True read as a threshold of 1 / an ExG floor of 1, silently;
    # min_exg="0.1" was numpy's 'ufunc isfinite not supported'
    for bad in ("100", True, float("nan")):
        with pytest.raises(ValueError, match=r"threshold must be a number in \[0, 255\] or "
                                             r"None, got"):
            segment_vegetation(image, "rgb", threshold=bad)
    for bad in ("0.1", True, float("inf")):
        with pytest.raises(ValueError, match="min_exg must be a finite ExG value or None"):
            segment_vegetation(image, "rgb", min_exg=bad)
    assert segment_vegetation(image, "rgb", threshold=np.uint8(100)).threshold == 100.0
    with pytest.raises(ValueError, match="keys"):
        green_index(image, weights={"ExG": 1.0})
    # a NaN weight gave an all-NaN index
    for bad in (float("nan"), float("inf"), "0.3", None):
        with pytest.raises(ValueError, match=r"green_index: weights\['ExGR'\] must be a "
                                             r"finite number, got"):
            green_index(image, weights={"ExG": 0.3, "ExGR": bad, "CIVE": 0.4})
    np.testing.assert_array_equal(green_index(image, weights=dict(GREEN_WEIGHTS)),
                                  green_index(image))


def test_morphology_removes_specks_and_fills_holes():
    mask = np.zeros((30, 30), bool)
    mask[5, 5] = True                      # a speck
    mask[10:25, 10:25] = True
    mask[17, 17] = False                   # a hole
    opened = clean_mask(mask, "open", 3)
    assert not opened[5, 5] and opened[12, 12]
    closed = clean_mask(mask, "close", 3)
    assert closed[17, 17] and closed[5, 5]
    both = clean_mask(mask, "open-close", 3)
    assert not both[5, 5] and both[17, 17]
    np.testing.assert_array_equal(clean_mask(mask, None), mask)


def test_fixed_threshold_and_linear_mapping():
    image, mask = soil_and_leaf()
    seg = segment_vegetation(image, "rgb", index="exg", morphology=None, threshold=128)
    assert seg.threshold == 128
    u8 = seg.index_u8
    lo, hi = seg.index.min(), seg.index.max()
    # the threshold applies to the unrounded mapping: rounding does not move the boundary
    np.testing.assert_array_equal(seg.raw_mask, (seg.index - lo) / (hi - lo) * 255 > 128)
    assert u8.min() == 0 and u8.max() == 255
    # linear: the index's min goes to 0, its max to 255, and the rest in proportion
    lo, hi = seg.index.min(), seg.index.max()
    np.testing.assert_allclose(u8, (seg.index - lo) / (hi - lo) * 255, atol=0.5 + 1e-3)
    assert (to_uint8(np.full((3, 3), 0.7)) == 0).all()  # a constant index maps to zeros


@pytest.mark.parametrize("index", INDEX_NAMES)
def test_segmentation_matches_synthetic_ground_truth(index):
    frame = render_field("easy", seed=2)
    seg = segment_vegetation(frame.image, "rgb", index=index)
    assert mask_iou(seg.mask, frame.plant_mask) > 0.9
    # the unsegmented guesses are far worse: nothing, or everything
    assert mask_iou(np.zeros_like(seg.mask), frame.plant_mask) == 0
    assert mask_iou(np.ones_like(seg.mask), frame.plant_mask) < 0.4


def test_mask_iou():
    a = np.zeros((4, 4), bool)
    b = np.zeros((4, 4), bool)
    assert mask_iou(a, b) == 1.0
    a[0, :2] = True
    b[0, 1:3] = True
    assert mask_iou(a, b) == pytest.approx(1 / 3)
    with pytest.raises(ValueError, match="shapes"):
        mask_iou(a, b[:2])


@pytest.mark.parametrize("bad, message", [
    (np.full((4, 4), np.nan), "predicted mask has NaN or infinite values"),
    (np.full((4, 4), 0.3), "values other than 0 and 1"),  # a probability map: all True
    (np.zeros((0, 0)), r"non-empty \(H, W\) array, got shape \(0, 0\)"),
    (np.zeros((4, 4, 3), bool), r"non-empty \(H, W\) array, got shape \(4, 4, 3\)"),
])
def test_mask_iou_refuses_what_is_not_a_mask(bad, message):
    """A NaN mask cast to all True and a probability map in (0, 1) scored as if every pixel
    were foreground (IoU 1.0 against a full mask, silently); an empty mask gave 1.0."""
    with pytest.raises(ValueError, match=message):
        mask_iou(bad, np.ones((4, 4), bool))
    with pytest.raises(ValueError, match=message.replace("predicted", "truth")):
        mask_iou(np.ones((4, 4), bool), bad)
    with pytest.raises(TypeError, match="bool or numbers"):
        mask_iou(np.full((2, 2), "1"), np.ones((2, 2), bool))
    # 0/255 masks and 0.0/1.0 float masks are masks
    assert mask_iou(np.full((4, 4), 255, np.uint8), np.ones((4, 4))) == 1.0


def test_kernel_size_at_most_twice_the_mask_diagonal_plus_one():
    """kernel_size=10001 on a 50x50 mask ran for over a minute (OpenCV pads the mask by the
    kernel); a kernel of radius at least the mask's diagonal covers the whole mask from
    every pixel, whatever its shape, so any larger one changes nothing."""
    mask = np.zeros((50, 40), bool)  # diagonal 64.03 px: at most 2 * 65 + 1 = 131
    mask[10:20, 10:20] = True
    for size in (133, 10001):
        with pytest.raises(ValueError, match=rf"kernel_size must be at most 131 px .*got "
                                             rf"{size}"):
            clean_mask(mask, "close", size)
    for shape in ("ellipse", "rect", "cross"):
        np.testing.assert_array_equal(clean_mask(mask, "close", 131, shape),
                                      clean_mask(mask, "close", 129, shape))
    np.testing.assert_array_equal(clean_mask(np.ones((1, 1), bool), "open-close", 5), [[True]])
