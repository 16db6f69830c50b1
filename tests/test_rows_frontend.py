"""The front end every row detector shares: top view, one segmentation, parameter checks."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.baselines import ClusterLSQRows, HoughRows, SlidingWindowRows
from agbot_lite.rows.benchmark import CRBD_SETTINGS, METHOD_SETTINGS
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.cluster_rows import band_sums, extend_rows
from agbot_lite.rows.frontend import segment_mask, working_view
from agbot_lite.vision.vegetation import excess_green, segment_vegetation

DETECTORS = (Carolif, ClusterLSQRows, HoughRows, SlidingWindowRows)
QUAD = [[80, 80], [240, 80], [320, 239], [0, 239]]
SOIL = np.array([125, 95, 70], np.float32)


def bare_soil(seed: int = 0, noise: float = 8.0) -> np.ndarray:
    """A 320x240 soil-coloured image: brightness varying by 10 %, sensor noise per channel."""
    rng = np.random.default_rng(seed)
    shade = 1.0 + rng.normal(0, 0.1, (240, 320, 1))
    image = SOIL * shade + rng.normal(0, noise, (240, 320, 3))
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


# --------------------------------------------------------------------------- segmentation
@pytest.mark.parametrize("index", ["green", "exg", "exgr", "cive"])
def test_bare_soil_is_almost_no_vegetation(index):
    image = bare_soil()
    floored = segment_vegetation(image, "rgb", index=index)
    assert floored.fraction < 0.01
    # without the floor Otsu still splits the soil in two: the floor is what empties it
    assert segment_vegetation(image, "rgb", index=index, min_exg=None).fraction > 0.05
    assert segment_mask(image).mean() / 255 < 0.01


def test_floor_only_matters_when_otsu_falls_below_it():
    """With ExG the floor is a floor on Otsu's threshold: leaves well above it are untouched,
    and a floor above the leaves empties the mask."""
    rng = np.random.default_rng(1)
    image = np.clip(SOIL + rng.normal(0, 4, (60, 80, 3)), 0, 255)
    image[20:40, 30:55] = (60, 135, 45)
    image = image.astype(np.uint8)
    exg = excess_green(image)
    assert exg[20:40, 30:55].min() > 0.3
    low = segment_vegetation(image, "rgb", index="exg", min_exg=0.05, morphology=None)
    none = segment_vegetation(image, "rgb", index="exg", min_exg=None, morphology=None)
    np.testing.assert_array_equal(low.mask, none.mask)
    assert low.mask[20:40, 30:55].all() and low.min_exg == 0.05
    high = segment_vegetation(image, "rgb", index="exg", min_exg=float(exg.max()) + 0.01)
    assert not high.mask.any()


def test_detector_mask_is_segment_vegetation_with_a_square_kernel():
    image = bare_soil(seed=2, noise=4)
    image[100:200, 150:170] = (60, 135, 45)
    seg = segment_vegetation(image, "rgb", index="exg", min_exg=0.03, kernel_shape="rect")
    np.testing.assert_array_equal(segment_mask(image, 0.03) > 0, seg.mask)
    cross = segment_vegetation(image, "rgb", index="exg", min_exg=0.03)
    assert seg.mask.sum() != cross.mask.sum()  # the kernel shape is a real choice
    with pytest.raises(ValueError, match="kernel_shape"):
        segment_vegetation(image, "rgb", kernel_shape="disk")
    with pytest.raises(ValueError, match="min_exg"):
        segment_vegetation(image, "rgb", min_exg=float("nan"))


# --------------------------------------------------------------------------- top view
def test_working_view_is_the_top_view_warp():
    """The detectors' top view is TopViewWarp's, the same as OpenCV's own four-point warp."""
    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    work, homography = working_view(image, None, QUAD, (160, 120))
    dst = np.float32([[0, 0], [159, 0], [159, 119], [0, 119]])
    expected = cv2.getPerspectiveTransform(np.float32(QUAD), dst)
    np.testing.assert_allclose(homography, expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(work, cv2.warpPerspective(image, expected, (160, 120)))
    crop, shift = working_view(image, (10, 20, 110, 220))
    np.testing.assert_array_equal(crop, image[20:220, 10:110])
    np.testing.assert_allclose(shift @ [10, 20, 1], [0, 0, 1])


# --------------------------------------------------------------------------- parameters
BAD = {
    "boundary points all equal": ("boundary_points", [[5, 5]] * 4, "same point"),
    "collinear boundary points": ("boundary_points", [[0, 0], [10, 10], [20, 20], [0, 30]],
                                  "collinear"),
    "NaN boundary point": ("boundary_points", [[80, 80], [240, np.nan], [320, 239], [0, 239]],
                           "NaN"),
    "boundary points out of order": ("boundary_points", [[80, 80], [320, 239], [240, 80],
                                                         [0, 239]], "convex"),
    "three boundary points": ("boundary_points", [[0, 0], [10, 0], [10, 10]], "four"),
    "top_view_size=(0, 0)": ("top_view_size", (0, 0), ">= 4"),
    "top_view_size of floats": ("top_view_size", (160.5, 120), "integers"),
    "row_distance=nan": ("row_distance", float("nan"), "finite"),
    "row_distance=0": ("row_distance", 0.0, "> 0"),
    "row_distance=-30": ("row_distance", -30, "> 0"),
    "roi reversed": ("roi", (100, 0, 50, 80), "x1 > x0"),
    "roi with NaN": ("roi", (0, 0, np.nan, 80), "integers"),
    "roi of three numbers": ("roi", (0, 0, 50), "four integers"),
    "slope_window reversed": ("slope_window", (110, 70), "lo < hi"),
    "min_exg=inf": ("min_exg", float("inf"), "finite"),
}


@pytest.mark.parametrize("detector", DETECTORS, ids=lambda d: d.__name__)
@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_constructor_argument_is_named(detector, case):
    name, value, why = BAD[case]
    with pytest.raises(ValueError, match=name) as info:
        detector(**{name: value})
    message = str(info.value)
    assert message.startswith(f"{detector.__name__}: {name} ")
    assert why in message


@pytest.mark.parametrize("bad", [dict(min_cluster_size=1), dict(hypotheses=1.5),
                                 dict(downscale=0), dict(keep_quantile=1.0),
                                 dict(max_points=0), dict(curved="yes"),
                                 dict(hdbscan_algorithm="fast"), dict(random_state=-1)])
def test_carolif_own_parameters_are_named(bad):
    name = next(iter(bad))
    with pytest.raises(ValueError, match=f"Carolif: {name} must be"):
        Carolif(**bad)


@pytest.mark.parametrize("bad", [dict(window=2), dict(start_band=0), dict(max_rows=0)])
def test_sliding_window_parameters_are_named(bad):
    name = next(iter(bad))
    with pytest.raises(ValueError, match=f"SlidingWindowRows: {name} must be"):
        SlidingWindowRows(**bad)


@pytest.mark.parametrize("bad", [dict(threshold=0), dict(canny=(50,)), dict(max_rows=0)])
def test_hough_parameters_are_named(bad):
    name = next(iter(bad))
    with pytest.raises(ValueError, match=f"HoughRows: {name} must be"):
        HoughRows(**bad)


@pytest.mark.parametrize("detector", DETECTORS, ids=lambda d: d.__name__)
def test_good_settings_pass(detector):
    """The CRBD settings, numpy numbers and a quad reaching the image corners are accepted."""
    settings = dict(CRBD_SETTINGS, row_distance=np.float64(30), top_view_size=(np.int64(160), 120))
    det = detector(**settings, roi=(0, 0, 320, 240))
    assert det.row_distance == 30
    if detector is Carolif:
        for method in ("carolif", "carolif-curved"):
            Carolif(**CRBD_SETTINGS, **METHOD_SETTINGS[method])


# --------------------------------------------------------------------------- row following
@pytest.mark.parametrize("height", [240, 100])
def test_band_sums_give_the_window_pixels_exactly(height):
    """extend_rows reads each window's plant count and centre from running sums; they equal
    what a search of the window's pixels gives, bands that do not divide the height included."""
    rng = np.random.default_rng(4)
    mask = np.where(rng.random((height, 90)) < 0.3, 255, 0).astype(np.uint8)
    counts, x_sums, y_sums = band_sums(mask, 8)
    tops = np.arange(height, 0, -8)
    for b, y_hi in enumerate(tops):
        y_lo = max(0, y_hi - 8)
        x0, x1 = sorted(rng.integers(0, 91, 2))
        ys, xs = np.nonzero(mask[y_lo:y_hi, x0:x1])
        n = counts[b, x1] - counts[b, x0]
        assert n == len(xs)
        if n:
            assert (x_sums[b, x1] - x_sums[b, x0] - x0 * n) / n == xs.mean()
            assert (y_sums[b, x1] - y_sums[b, x0]) / n == ys.mean()


@pytest.mark.parametrize(("mask", "band", "name"), [
    (np.zeros((20, 30, 3), np.uint8), 8, "mask"),  # a colour image, not a mask
    (np.zeros((20, 30), np.uint8), 0, "band"),
    (np.zeros((20, 30), np.uint8), 2.5, "band"),
])
def test_band_sums_names_a_bad_argument(mask, band, name):
    with pytest.raises(ValueError, match=f"band_sums: {name} must be"):
        band_sums(mask, band)


def test_following_a_curved_row_reaches_the_top():
    """Two straight seeds in the lower image; the rows curve above: extend_rows follows both."""
    h, w = 240, 320
    mask = np.zeros((h, w), np.uint8)
    y = np.arange(h)
    def curve(y, x0):
        return x0 + 2e-3 * (h - 1 - y) ** 2 / 2
    for x0 in (100, 220):
        for yy in y:
            c = int(round(curve(yy, x0)))
            mask[yy, max(0, c - 3) : c + 4] = 255
    seeds = [RowCurve.from_points(curve(y[180:], x0), y[180:].astype(float)) for x0 in (100, 220)]
    rows = extend_rows(seeds, mask, degree=2)
    assert len(rows) == 2
    for row, x0 in zip(rows, (100, 220), strict=True):
        assert row.degree == 2 and row.y_min < 8
        np.testing.assert_allclose(row.x_at(y[10:]), curve(y[10:], x0), atol=1.5)


def test_working_view_and_mask_points_refuse_what_they_would_silently_mangle():
    from agbot_lite.rows.frontend import mask_points, working_view

    rgb = np.zeros((40, 60, 3), np.uint8)
    view, _ = working_view(rgb, roi=(10, 0, 30, 30))
    assert view.shape == (30, 20, 3)
    with pytest.raises(ValueError, match="x0 and y0 must be >= 0"):
        working_view(rgb, roi=(-10, 0, 30, 30))  # would slice columns 50..29: an empty crop
    quad = [[10, 5], [50, 5], [59, 39], [0, 39]]
    with pytest.raises(ValueError, match="out_size width must be a whole number"):
        working_view(rgb, None, quad, (16.7, 12))  # was cut to 16 x 12 silently
    assert working_view(rgb, None, quad, (16.0, 12))[0].shape == (12, 16, 3)
    mask = np.zeros((40, 60), np.uint8)
    mask[10:20, 10:20] = 255
    assert len(mask_points(mask, 2)) == 25
    for bad in (1.5, 0, True):
        with pytest.raises(ValueError, match="downscale must be an integer >= 1"):
            mask_points(mask, bad)


@pytest.mark.parametrize("top_fraction", [-0.2, 1.0, 1.5])
def test_settings_for_camera_refuses_a_top_fraction_outside_the_truth(top_fraction):
    from agbot_lite.rows.benchmark import settings_for_camera
    from agbot_lite.synth.field import render_field

    truth = render_field("easy", 0).truth
    assert settings_for_camera(truth, top_fraction=0.5)["row_distance"] > 0
    with pytest.raises(ValueError, match="top_fraction must be in"):
        settings_for_camera(truth, top_fraction=top_fraction)
