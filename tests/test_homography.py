"""Projective transform: eq. 3.6 equals OpenCV, degenerate input raises, top-view warp."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from agbot_lite.synth.field import CROP, render_field
from agbot_lite.vision.homography import (
    DegeneratePointsError,
    TopViewWarp,
    apply_homography,
    boundary_points_from_truth,
    crop_roi,
    estimate_homography,
    homography_from_4_points,
    line_through,
    transform_lines,
)

QUAD = np.array([[120.0, 60.0], [205.0, 62.0], [300.0, 235.0], [15.0, 230.0]])
RECT = np.array([[0.0, 0.0], [119.0, 0.0], [119.0, 79.0], [0.0, 79.0]])


def random_quads(n, seed=0):
    """Boundary-point-like quadrilaterals: corners of a box moved by up to 60 px."""
    rng = np.random.default_rng(seed)
    box = np.array([[60, 60], [260, 60], [260, 200], [60, 200]], float)
    return [
        (
            (box + rng.uniform(-60, 60, (4, 2))).astype(np.float32),
            (box * rng.uniform(0.3, 1.5) + rng.uniform(-40, 40, (4, 2))).astype(np.float32),
        )
        for _ in range(n)
    ]


@pytest.mark.parametrize("pair", random_quads(20) + [(QUAD.astype(np.float32),
                                                        RECT.astype(np.float32))])
def test_eq_3_6_equals_opencv(pair):
    src, dst = pair
    ours = homography_from_4_points(src.astype(float), dst.astype(float))
    theirs = cv2.getPerspectiveTransform(src, dst)
    np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-6)
    # and it maps the four points exactly
    np.testing.assert_allclose(apply_homography(ours, src), dst, atol=1e-6)


def test_degenerate_points_raise():
    with pytest.raises(DegeneratePointsError, match="collinear"):
        homography_from_4_points([[0, 0], [1, 1], [2, 2], [0, 5]], RECT)
    with pytest.raises(DegeneratePointsError, match="same point"):
        homography_from_4_points([[0, 0], [0, 0], [2, 7], [9, 5]], RECT)
    with pytest.raises(ValueError, match="exactly 4"):
        homography_from_4_points(QUAD[:3], RECT[:3])
    with pytest.raises(ValueError, match="NaN"):
        homography_from_4_points([[0, 0], [np.nan, 1], [2, 7], [9, 5]], RECT)
    with pytest.raises(DegeneratePointsError, match="outside"):
        TopViewWarp([[-5, 60], [205, 62], [300, 235], [15, 230]], image_size=(320, 240))
    with pytest.raises(DegeneratePointsError, match="convex"):
        TopViewWarp(QUAD[[0, 2, 1, 3]])
    with pytest.raises(DegeneratePointsError, match="one line"):
        estimate_homography([[0, 0], [1, 1], [2, 2], [3, 3], [4, 4]], RECT.tolist() + [[5, 5]])


def test_many_points_recover_a_known_homography():
    H_true = homography_from_4_points(QUAD, RECT)
    rng = np.random.default_rng(1)
    src = rng.uniform([20, 70], [300, 230], (60, 2))
    dst = apply_homography(H_true, src)
    fit = estimate_homography(src, dst, "least_squares")
    np.testing.assert_allclose(fit.H, H_true, rtol=1e-6, atol=1e-8)
    assert fit.mean_error < 1e-6
    # RANSAC ignores gross outliers that spoil plain least squares
    bad = dst.copy()
    bad[:8] += rng.uniform(30, 60, (8, 2))
    lsq = estimate_homography(src, bad, "least_squares")
    assert lsq.inliers.all()
    ransac = estimate_homography(src, bad, "ransac", ransac_threshold=1.0)
    assert not ransac.inliers[:8].any() and ransac.inliers[8:].all()
    assert np.abs(ransac.H - H_true).max() < 1e-3 * np.abs(H_true).max()
    assert np.abs(lsq.H - H_true).max() > np.abs(ransac.H - H_true).max()
    with pytest.raises(ValueError, match="unknown estimator"):
        estimate_homography(src, dst, "magic")


def test_lines_map_like_their_points():
    H = homography_from_4_points(QUAD, RECT)
    p, q = np.array([130.0, 100.0]), np.array([260.0, 200.0])
    line = line_through(p, q)
    mapped = transform_lines(H, line[None, :])[0]
    for point in apply_homography(H, np.array([p, q, 0.3 * p + 0.7 * q])):
        assert abs(mapped @ [point[0], point[1], 1.0]) < 1e-9


def test_top_view_makes_converging_rows_parallel():
    frame = render_field("easy", seed=0, weed_pressure=0.0)
    with pytest.raises(ValueError, match="outside"):
        boundary_points_from_truth(frame.truth, top_row=120)  # rows +-1 leave the bottom
    for k_left, k_right in ((0, 0), (1, -1), (-1.5, 1)):  # (0, 0): four points on one line
        with pytest.raises(ValueError, match="k_left < k_right"):
            boundary_points_from_truth(frame.truth, 100, 200, k_left, k_right)
    src = boundary_points_from_truth(frame.truth, top_row=100, bottom_row=200)
    warp = TopViewWarp(src, out_size=(120, 80), image_size=(320, 240))
    np.testing.assert_allclose(warp.to_top(src), warp.dst_points, atol=1e-6)
    np.testing.assert_allclose(warp.to_image(warp.dst_points), src, atol=1e-6)
    # in the camera image the neighbour rows converge; in the top view they are vertical
    rows = np.arange(100, 201)
    t = rows - frame.truth.first_row
    left = np.c_[frame.truth.columns(-1)[t], rows]
    right = np.c_[frame.truth.columns(1)[t], rows]
    gap_image = right[:, 0] - left[:, 0]
    assert gap_image[-1] > 1.3 * gap_image[0]
    lt, rt = warp.to_top(left), warp.to_top(right)
    np.testing.assert_allclose(lt[:, 0], 0.0, atol=1e-6)
    np.testing.assert_allclose(rt[:, 0], 119.0, atol=1e-6)
    # the warped crop mask has its crop pixels near the two edge rows and the middle one
    top = warp.warp((frame.labels == CROP).astype(np.uint8), interpolation=cv2.INTER_NEAREST)
    cols = np.nonzero(top)[1]
    near = np.minimum.reduce([np.abs(cols - 0), np.abs(cols - 59.5), np.abs(cols - 119)])
    assert np.mean(near < 15) > 0.9
    assert warp.warp(frame.image).shape == (80, 120, 3)
    inset = TopViewWarp(src, out_size=(120, 80), margin=20)
    np.testing.assert_allclose(inset.to_top(left)[:, 0], 20.0, atol=1e-6)
    np.testing.assert_allclose(inset.to_top(right)[:, 0], 99.0, atol=1e-6)
    with pytest.raises(ValueError, match="margin"):
        TopViewWarp(src, out_size=(120, 80), margin=60)
    with pytest.raises(ValueError, match="built for"):
        warp.warp(frame.image[:100])


@pytest.mark.parametrize("size, match", [
    ((120.7, 80), "out_size width must be a whole number of pixels >= 2 .*got 120.7"),
    ((120, 1), "out_size height must be a whole number"),
    ((120, float("nan")), "out_size height"),
    ((True, 80), "out_size width"),
    (120, r"out_size must be \(width, height\) in pixels, got 120"),
    ((120, 80, 3), r"out_size must be \(width, height\)"),
    # accepted: the warp would then have needed terabytes
    ((10**6, 10**6), "TopViewWarp: out_size width must be at most MAX_IMAGE_SIDE"),
    ((16384, 16384), "TopViewWarp: out_size 16384x16384 is .* more than MAX_IMAGE_PIXELS"),
])
def test_top_view_size_is_a_whole_number_of_pixels(size, match):
    # int(120.7) cut the size silently; out_size=120 failed unpacking with a TypeError
    src = np.array([[110, 95], [210, 95], [300, 235], [20, 235]], float)
    with pytest.raises(ValueError, match=match):
        TopViewWarp(src, out_size=size)
    assert TopViewWarp(src, out_size=(120.0, np.int64(80))).out_size == (120, 80)


def test_crop_roi():
    image = np.arange(240 * 320 * 3, dtype=np.uint32).reshape(240, 320, 3)
    roi = crop_roi(image, (100, 120, 220, 200))  # (x0, y0, x1, y1)
    assert roi.shape == (80, 120, 3)
    assert roi[0, 0, 0] == image[120, 100, 0]
    with pytest.raises(ValueError, match="does not fit"):
        crop_roi(image, (250, 120, 370, 200))
    with pytest.raises(ValueError, match=r"not \(x, y, width, height\)"):
        crop_roi(image, (100, 120, 60, 80))  # width/height passed as corners
    # (100.5, ...) was truncated to 100 silently, NaN failed in int() without naming roi
    for bad in ((100.5, 120, 220, 200), (np.nan, 120, 220, 200), (100, 120, 220)):
        with pytest.raises(ValueError, match="roi must be four whole pixel numbers"):
            crop_roi(image, bad)
    assert crop_roi(image, (100.0, 120, 220, 200)).shape == (80, 120, 3)


def test_top_view_figure_reports_degenerate_points_instead_of_crashing():
    import matplotlib

    matplotlib.use("Agg")
    from agbot_lite.widgets.vision import draw_top_view, label_image

    frame = render_field("easy", seed=0)
    fig = draw_top_view(frame.image, [[10, 10], [20, 20], [30, 30], [5, 200]])
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any("collinear" in t for t in texts)
    good = draw_top_view(frame.image, boundary_points_from_truth(frame.truth, 100, 200),
                         truth=frame.truth)
    assert len(good.axes[1].images) == 1 and len(good.axes[1].lines) == 3
    colours = label_image(np.array([[0, 1, 2]]))
    assert colours.shape == (1, 3, 3) and colours[0, 1, 1] > colours[0, 1, 0]  # crop is green


def test_lines_to_top_and_back_agree_with_mapped_points():
    """A camera-image line through two points maps into the top view onto the line through
    the two mapped points, and lines_to_image takes it back."""
    warp = TopViewWarp(QUAD)
    p, q = np.array([120.0, 150.0]), np.array([170.0, 220.0])
    line = np.cross([*p, 1.0], [*q, 1.0])[None, :]  # (a, b, c) with a x + b y + c = 0
    top = warp.lines_to_top(line)[0]
    for point in apply_homography(warp.H, np.array([p, q])):
        assert abs(top @ [*point, 1.0]) / np.hypot(*top[:2]) < 1e-6
    back = warp.lines_to_image(warp.lines_to_top(line))[0]
    np.testing.assert_allclose(back / np.linalg.norm(back), line[0] / np.linalg.norm(line[0]),
                               atol=1e-9)


@pytest.mark.parametrize("threshold", [np.nan, np.inf, 0.0, -1.0, True, "3", None])
def test_ransac_threshold_must_be_a_positive_distance(threshold):
    """A NaN threshold reached cv2.findHomography, and the error then blamed the points
    ("degenerate points?"); True was a threshold of 1 px, "3" numpy's 'ufunc isfinite'
    TypeError."""
    rng = np.random.default_rng(0)
    src = rng.random((12, 2)) * 100
    with pytest.raises(ValueError, match="ransac_threshold"):
        estimate_homography(src, src * 2 + 5, "ransac", ransac_threshold=threshold)
    np.testing.assert_allclose(estimate_homography(src, src * 2 + 5, "ransac").H,
                               [[2, 0, 5], [0, 2, 5], [0, 0, 1]], atol=1e-6)


def test_warp_takes_bool_masks_and_integer_label_images():
    """A bool mask (what segment_vegetation returns) failed inside cv2.remap ("nnfunc != 0"),
    and so did an int64 label image; docs/vision.md says label masks can be warped."""
    from agbot_lite.vision.vegetation import segment_vegetation

    frame = render_field("easy", seed=0, weed_pressure=0.0)
    warp = TopViewWarp(QUAD)
    mask = segment_vegetation(frame.image).mask
    assert mask.dtype == bool
    top = warp.warp(mask)  # nearest neighbour whatever the interpolation asked for
    expected = warp.warp(mask.astype(np.uint8), cv2.INTER_NEAREST)
    assert top.dtype == bool and top.shape == (80, 120) and top.any()
    np.testing.assert_array_equal(top, expected.astype(bool))
    labels = frame.labels.astype(np.int64) * 1000  # label values uint8 could not hold
    top_labels = warp.warp(labels, cv2.INTER_NEAREST)
    assert top_labels.dtype == np.int64
    np.testing.assert_array_equal(
        top_labels, warp.warp(frame.labels, cv2.INTER_NEAREST).astype(np.int64) * 1000)
    with pytest.raises(TypeError, match=r"dtype int64 .*INTER_NEAREST"):
        warp.warp(labels)  # blending labels 0 and 2000 would invent a label 1000
    with pytest.raises(TypeError, match=r"int32 range"):
        warp.warp(labels * 2**32, cv2.INTER_NEAREST)
    for dtype in (np.float16, np.complex64):
        with pytest.raises(TypeError, match=rf"dtype {np.dtype(dtype)} .*supported: uint8"):
            warp.warp(np.zeros((240, 320), dtype))


def test_apply_homography_refuses_points_that_map_to_infinity():
    """A point on the horizon line (w = h31 x + h32 y + h33 = 0) came back as (0, 0), which
    cv2.perspectiveTransform returns there; warp_box already refused such a box."""
    from agbot_lite.vision.boxes import warp_box

    H = np.array([[1, 0, 0], [0, 1, 0], [-0.01, 0, 1.0]])  # w = 0 at x = 100
    with pytest.raises(ValueError, match=r"points \[\[100.0, 5.0\]\] lie on .*horizon"):
        apply_homography(H, [[100, 5], [99, 5]])
    with pytest.raises(ValueError, match=r"box corner\(s\) \[\[100.0, 0.0\], .*horizon"):
        warp_box((100, 0, 150, 10), H)  # the same check (one helper) in both
    np.testing.assert_allclose(apply_homography(H, [[99, 5]]), [[9900, 500]])


def test_all_points_but_one_on_a_line_are_degenerate():
    """Four points on a line and one off it hold no four points with no three collinear:
    cv2.findHomography fitted them with zero error and an H that sent (1, 1) to (-9.7, 23.7)
    instead of (7, 7) (dst = 2 src + 5), and check_points let it through."""
    src = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [0, 2.0]])
    for method in ("least_squares", "ransac", "lmeds"):
        with pytest.raises(DegeneratePointsError, match=r"src: 4 of the 5 points .*one line"):
            estimate_homography(src, src * 2 + 5, method)
    with pytest.raises(DegeneratePointsError, match=r"dst: 5 of the 6 points"):
        estimate_homography([[0, 0], [9, 1], [8, 7], [1, 9], [5, 5], [3, 6]],
                            [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [2, 3]])
    # two points off the line leave a quadruple in general position: a unique homography
    src = np.vstack([src, [[3, 3]]])
    fit = estimate_homography(src, src * 2 + 5)
    np.testing.assert_allclose(apply_homography(fit.H, [[1, 1]]), [[7, 7]], atol=1e-6)


def test_lines_refuse_nan_points_and_coefficients():
    """line_through((nan, 0), (1, 1)) and transform_lines on a NaN line returned NaN lines,
    which every later test against them (l . x = 0) silently fails."""
    for p, q in (((np.nan, 0), (1, 1)), ((0, 0), (1, np.inf)), ((0, 0, 1), (1, 1)),
                 ((0,), (1, 1))):
        with pytest.raises(ValueError, match=r"line_through: p and q must be two finite points"):
            line_through(p, q)
    with pytest.raises(ValueError, match=r"lines must be finite"):
        transform_lines(np.eye(3), [[np.nan, 1, 0]])
    np.testing.assert_allclose(line_through((0, 0), (0, 2)), (-1, 0, 0))


@pytest.mark.parametrize("bad", [
    [["0", "0"], ["10", "0"], ["10", "10"], ["0", "10"]],  # parsed as numbers
    np.array([[0, 0], [1, 0], [1, 1], [0, 1]], bool),  # read as the pixels 0 and 1
    np.array([[0, 0], [10, 0], [10, 10], [0, 10]], complex),
])
def test_points_that_are_not_numbers_are_refused(bad):
    """Point arrays of strings were parsed and bool arrays read as 0/1 pixels, silently:
    homography_from_4_points fitted a homography to them."""
    good = np.array([[0, 0], [10, 0], [10, 10], [0, 10.0]])
    with pytest.raises(ValueError, match=r"src must be numbers \(x, y pixel coordinates\)"):
        homography_from_4_points(bad, good)
    with pytest.raises(ValueError, match=r"dst must be numbers"):
        estimate_homography(good, bad)
    with pytest.raises(ValueError, match=r"points must be numbers"):
        apply_homography(np.eye(3), bad)
    np.testing.assert_allclose(homography_from_4_points(good.astype(int), good * 2),
                               np.diag([2.0, 2.0, 1.0]), atol=1e-12)


@pytest.mark.parametrize("margin", ["2", True, np.nan, -1.0, 59.5])
def test_top_view_margin_is_a_number_in_its_range(margin):
    """margin='2' was a '<=' TypeError naming nothing, and True a margin of 1 px."""
    src = np.array([[110, 95], [210, 95], [300, 235], [20, 235]], float)
    with pytest.raises(ValueError, match=r"TopViewWarp: margin must be a number in \[0, 59.5\)"):
        TopViewWarp(src, out_size=(120, 80), margin=margin)
    assert TopViewWarp(src, out_size=(120, 80), margin=np.float32(2)).margin == 2.0
