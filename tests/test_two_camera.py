"""Two-camera checkerboard homography (§7.2, table 7.1) and the command."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from agbot_lite.cli import main
from agbot_lite.synth.checkerboard import synthetic_two_camera_pair
from agbot_lite.vision.two_camera import (
    ESTIMATORS,
    CheckerboardNotFound,
    TwoCameraHomography,
    apply_homography,
    estimate_homography,
    find_checkerboard_corners,
    match_corner_order,
    overlay,
    parse_pattern,
    reprojection_errors,
)


@pytest.fixture(scope="module")
def pair():
    return synthetic_two_camera_pair(seed=1)


def _nearest(points, reference):
    d = np.linalg.norm(points[:, None] - reference[None], axis=2)
    return d.min(axis=1)


def test_corners_found_at_their_true_positions(pair):
    corners = find_checkerboard_corners(pair.left, order="bgr")
    assert corners.shape == (49, 2)
    # every detected corner lies within 0.15 px of a true one (order may differ)
    assert _nearest(corners, pair.left_corners).max() < 0.15


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_every_estimator_recovers_the_known_homography(seed):
    pair = synthetic_two_camera_pair(seed=seed)
    calibration = TwoCameraHomography().fit(pair.left, pair.right, order="bgr")
    assert set(calibration.fits) == set(ESTIMATORS)
    for name, fit in calibration.fits.items():
        # the estimate maps the TRUE left corners onto the TRUE right corners
        mapped = apply_homography(fit.H, pair.left_corners)
        assert np.abs(mapped - pair.right_corners).max() < 0.15, name
        np.testing.assert_allclose(fit.H, pair.H, rtol=0, atol=0.02 * np.abs(pair.H).max())
        assert fit.mean_error < 0.15
        assert fit.n_inliers == 49


def test_exact_points_give_the_exact_matrix(pair):
    fit = estimate_homography(pair.left_corners, pair.right_corners, "least_squares")
    np.testing.assert_allclose(fit.H, pair.H, rtol=1e-5, atol=1e-7)  # OpenCV solves in float32
    assert fit.mean_error < 1e-3


def test_corner_order_is_matched_across_a_half_turn(pair):
    right = pair.right_corners
    renumbered = right[::-1]  # the same board counted from the opposite corner
    np.testing.assert_allclose(match_corner_order(pair.left_corners, renumbered, (7, 7)), right)


def test_robust_estimators_reject_an_outlier(pair):
    src, dst = pair.left_corners.copy(), pair.right_corners.copy()
    dst[5] += (40.0, -25.0)
    ls = estimate_homography(src, dst, "least_squares")
    ransac = estimate_homography(src, dst, "ransac")
    assert not ransac.inliers[5] and ransac.n_inliers == 48
    assert np.median(ransac.errors) < 1e-3 < np.median(ls.errors)


def test_reprojection_error_is_distance_per_point():
    H = np.eye(3)
    src = np.array([[0.0, 0], [10, 0], [0, 10], [10, 10]])
    errors = reprojection_errors(H, src, src + [3.0, 4.0])
    np.testing.assert_allclose(errors, 5.0)


def test_too_few_points_and_bad_inputs_are_errors(pair):
    with pytest.raises(ValueError, match="at least 4"):
        estimate_homography(pair.left_corners[:3], pair.right_corners[:3])
    with pytest.raises(ValueError, match="unknown estimator"):
        estimate_homography(pair.left_corners, pair.right_corners, "magic")
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        estimate_homography(np.zeros((5, 3)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="7x7"):
        parse_pattern("seven")


def test_missing_checkerboard_is_a_clear_error(pair):
    blank = np.full((240, 320, 3), 128, np.uint8)
    with pytest.raises(CheckerboardNotFound, match="no 7x7 checkerboard"):
        find_checkerboard_corners(blank)
    with pytest.raises(CheckerboardNotFound, match="9x6"):
        TwoCameraHomography("9x6").fit(pair.left, pair.right, order="bgr")


def test_overlay_aligns_the_board(pair):
    out = overlay(pair.left, pair.right, pair.H, alpha=1.0)
    gray_warped = cv2.cvtColor(out, cv2.COLOR_BGR2GRAY)
    gray_right = cv2.cvtColor(pair.right, cv2.COLOR_BGR2GRAY)
    # inside the board the fully warped left image looks like the right image
    x0, y0 = pair.right_corners.min(axis=0).astype(int)
    x1, y1 = pair.right_corners.max(axis=0).astype(int)
    diff = np.abs(gray_warped[y0:y1, x0:x1].astype(int) - gray_right[y0:y1, x0:x1])
    assert np.median(diff) < 10
    for alpha in (2, "0.5", True, None):  # "0.5" was a '<=' TypeError, True all left image
        with pytest.raises(ValueError, match=r"alpha must be a number in \[0, 1\]"):
            overlay(pair.left, pair.right, pair.H, alpha=alpha)


def test_command_on_the_synthetic_pair(pair, tmp_path, capsys):
    left, right = tmp_path / "l.png", tmp_path / "r.png"
    cv2.imwrite(str(left), pair.left)
    cv2.imwrite(str(right), pair.right)
    out = tmp_path / "h.json"
    assert main(["two-camera-homography", str(left), str(right), "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Least squares" in printed and "px/point" in printed
    report = json.loads(out.read_text())
    assert set(report["estimators"]) == set(ESTIMATORS)
    for fit in report["estimators"].values():
        assert fit["mean_error_px_per_point"] < 0.15
        np.testing.assert_allclose(np.array(fit["H"]), pair.H, atol=0.02 * np.abs(pair.H).max())


def test_command_never_writes_its_json_over_an_input_image(pair, tmp_path, capsys):
    """--json LEFT --overwrite replaced the left image with the JSON report."""
    left, right = tmp_path / "l.png", tmp_path / "r.png"
    cv2.imwrite(str(left), pair.left)
    cv2.imwrite(str(right), pair.right)
    for victim in (left, right):
        before = victim.read_bytes()
        code = main(["two-camera-homography", str(left), str(right), "--json", str(victim),
                     "--overwrite"])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1
        assert f"--json {victim} is an input of this command" in err
        assert victim.read_bytes() == before
    out = tmp_path / "h.json"
    out.write_text("old report")
    assert main(["two-camera-homography", str(left), str(right), "--json", str(out),
                 "--overwrite"]) == 0
    assert json.loads(out.read_text())["corners"] == 49


def test_command_reports_the_three_error_figures(pair, tmp_path, capsys):
    left, right = tmp_path / "l.png", tmp_path / "r.png"
    cv2.imwrite(str(left), pair.left)
    cv2.imwrite(str(right), pair.right)
    # an outlier-free pair makes every estimator keep every corner: give RANSAC a threshold
    # below the corner noise so that the inlier mean and the all-point mean differ
    out = tmp_path / "h.json"
    assert main(["two-camera-homography", str(left), str(right), "--ransac-threshold", "0.05",
                 "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    report = json.loads(out.read_text())
    # recomputed from the reported matrices and the corners found in the same files
    calibration = TwoCameraHomography(ransac_threshold=0.05).fit(
        cv2.imread(str(left)), cv2.imread(str(right)), order="bgr")
    src, dst = calibration.left_corners, calibration.right_corners
    differ = 0
    for name, fit in report["estimators"].items():
        errors = reprojection_errors(np.array(fit["H"]), src, dst)
        kept = calibration.fits[name].inliers
        assert fit["inliers"] == int(kept.sum()) > 0
        assert fit["mean_error_px_per_point"] == pytest.approx(errors.mean(), rel=1e-9)
        assert fit["inlier_mean_error_px_per_point"] == pytest.approx(errors[kept].mean(),
                                                                      rel=1e-9)
        assert fit["sum_squared_error_px2"] == pytest.approx(np.sum(errors**2), rel=1e-9)
        assert fit["rms_error_px"] == pytest.approx(np.sqrt(np.mean(errors**2)), rel=1e-9)
        differ += not kept.all() and fit["inlier_mean_error_px_per_point"] < fit[
            "mean_error_px_per_point"]
        assert f"sum of squares {fit['sum_squared_error_px2']:.3g} px²" in printed
    assert differ >= 1  # at least one robust estimator dropped corners, and its view improves


def test_command_errors_are_one_line(tmp_path, capsys):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((240, 320, 3), 128, np.uint8))
    assert main(["two-camera-homography", str(blank), str(blank)]) == 2
    assert "no 7x7 checkerboard" in capsys.readouterr().err
    assert main(["two-camera-homography", str(tmp_path / "x.png"), str(blank)]) == 2


def test_shared_pair_beats_the_thesis(shared, thesis_values):
    from agbot_lite.datasets.two_camera import checkerboard_pair

    calibration = TwoCameraHomography("7x7").fit(*checkerboard_pair(), order="bgr")
    printed = thesis_values["homography_table_7_1_reprojection_px_per_point"]
    # issue 16's acceptance: below 0.5 px/point with the default settings (0.467 measured)
    for fit in calibration.fits.values():
        assert fit.mean_error < 0.5, fit.method
        assert fit.sum_squared_error == pytest.approx(np.sum(fit.errors**2))
    for name in ESTIMATORS:
        assert calibration.fits[name].mean_error < printed[name]
    # the same rig as eq. 7.8: corners mapped by our H and by the thesis's H agree to a few px
    thesis_H = np.array(thesis_values["homography_eq_7_8"])
    ours = apply_homography(calibration.H, calibration.left_corners)
    theirs = apply_homography(thesis_H, calibration.left_corners)
    assert np.abs(ours - theirs).max() < 6.0


def test_warp_to_right_refuses_a_nan_homography_and_board_image_an_empty_pattern():
    """cv2.warpPerspective turns a NaN homography into an all-black image, silently;
    board_image((0, 0)) and board_image(square=0) drew boards without a single corner."""
    from agbot_lite.synth.checkerboard import board_image
    from agbot_lite.vision.two_camera import warp_to_right

    left = np.full((20, 30, 3), 200, np.uint8)
    H = np.eye(3)
    H[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN or infinite"):
        warp_to_right(left, H, (30, 20))
    assert (warp_to_right(left, np.eye(3), (30, 20)) == 200).all()
    for kw in ({"pattern": (0, 0)}, {"pattern": (1, 7)}, {"square": 0}, {"margin": -1}):
        with pytest.raises(ValueError, match="inner corners|square"):
            board_image(**kw)
    found = cv2.findChessboardCorners(board_image((4, 3), square=20), (4, 3))[0]
    assert found


def test_synthetic_pair_and_toy_plants_refuse_nan_noise():
    """noise=NaN was cast to grey levels (an arbitrary image) in both generators."""
    from agbot_lite.synth.toy import render_toy_plants

    for bad in (float("nan"), -1.0):
        with pytest.raises(ValueError, match="noise"):
            synthetic_two_camera_pair(seed=0, noise=bad)
        with pytest.raises(ValueError, match="soil_noise"):
            render_toy_plants(soil_noise=bad)


def test_board_and_pair_generators_check_their_integers():
    """inner_corners(square=0) returned corners of a board board_image refuses; a float
    square failed in range(); supersample=0 was an IndexError deep in the renderer."""
    from agbot_lite.synth.checkerboard import board_image, inner_corners

    for kw in ({"square": 0}, {"square": 2.5}, {"margin": -1}, {"pattern": (7.5, 7)}):
        for make in (board_image, inner_corners):
            with pytest.raises(ValueError, match="integer"):
                make(**kw)
    assert inner_corners((3, 2), square=10, margin=5).tolist()[:2] == [[14.5, 14.5], [24.5, 14.5]]
    for supersample in (0, 2.5):
        with pytest.raises(ValueError, match="supersample"):
            synthetic_two_camera_pair(seed=0, supersample=supersample)


@pytest.mark.parametrize("kw, match", [
    # fractional or NaN sizes passed ">= 160" and failed in cv2.warpPerspective ("Can't
    # parse 'dsize'")
    ({"size": (640.5, 360)}, r"size must be \(width, height\), integers"),
    ({"size": (np.nan, 360)}, r"size must be \(width, height\), integers"),
    ({"size": (True, 360)}, r"size must be \(width, height\), integers"),
    ({"size": (4097, 120)}, r"size must be \(width, height\), integers"),
    ({"noise": True}, "noise must be"),            # taken as a grey-level std of 1
    ({"noise": "2"}, "noise must be"),             # was numpy's isfinite TypeError
    ({"pattern": (3, 3, 3)}, "inner corners"),     # was "too many values to unpack"
    ({"pattern": 7}, "inner corners"),
])
def test_synthetic_pair_names_a_bad_size_noise_or_pattern(kw, match):
    with pytest.raises(ValueError, match=match):
        synthetic_two_camera_pair(seed=0, **kw)
    assert synthetic_two_camera_pair(seed=0, size=(np.int64(160), 120)).left.shape == (120, 160, 3)


@pytest.mark.parametrize("window", [0, -3, 2.5])
def test_subpix_window_must_be_a_positive_integer(pair, window):
    """0 and -3 reached cv2.cornerSubPix as OpenCV assertions; 2.5 was truncated to 2."""
    with pytest.raises(ValueError, match="subpix_window must be an integer >= 1"):
        find_checkerboard_corners(pair.left, (7, 7), order="bgr", subpix_window=window)


def test_tiny_images_and_a_2x2_pattern_are_refused_before_opencv():
    """A 1x1 or 3x3 image failed inside cv2.adaptiveThreshold ("blockSize > 1") and a 2x2
    pattern, which parse_pattern accepted, inside cv2.findChessboardCorners."""
    for side in (1, 3, 14):
        with pytest.raises(ValueError, match=rf"left image is too small for checkerboard "
                                             rf"detection: {side}x{side} px"):
            find_checkerboard_corners(np.zeros((side, side, 3), np.uint8), name="left image")
    with pytest.raises(CheckerboardNotFound):  # 15 px is searched (and nothing found)
        find_checkerboard_corners(np.zeros((15, 15), np.uint8))
    for pattern in ("2x2", (2, 7), (7, 2)):
        with pytest.raises(ValueError, match="at least 3x3 inner corners"):
            parse_pattern(pattern)
    assert parse_pattern("3x3") == (3, 3)


def test_a_ransac_threshold_that_degenerates_the_fit_names_estimator_and_threshold():
    """PROSAC with ransac_threshold=1e6 on the sample pair returns det(H) ~ -3e-11; the error
    came from reprojection_errors ("H is singular") naming neither."""
    from agbot_lite.vision.homography import SingularFitError

    left = find_checkerboard_corners(cv2.imread("data/samples/two-camera/left.png"), order="bgr")
    right = match_corner_order(left, find_checkerboard_corners(
        cv2.imread("data/samples/two-camera/right.png"), order="bgr"), (7, 7))
    with pytest.raises(SingularFitError, match=r"PROSAC \(prosac\) returned a singular "
                                               r"homography with ransac_threshold=1e\+06"):
        estimate_homography(left, right, "prosac", ransac_threshold=1e6)
    assert estimate_homography(left, right, "prosac", ransac_threshold=3.0).n_inliers > 40


def test_warp_to_right_refuses_a_singular_homography_and_fractional_sizes():
    """A singular H (all zeros, or one that flattens the image onto a line) warped to an
    all-black image without a word, and size (30.7, 20) was cut to 30 px."""
    from agbot_lite.vision.two_camera import warp_to_right

    left = np.full((20, 30, 3), 200, np.uint8)
    for H in (np.zeros((3, 3)), np.array([[1.0, 0, 0], [0, 0, 0], [0, 0, 1]])):
        with pytest.raises(ValueError, match="H is singular"):
            warp_to_right(left, H, (30, 20))
        with pytest.raises(ValueError, match="H is singular"):
            overlay(left, left, H)
    for size in ((30.7, 20), (30, np.nan), (0, 20), (30,)):
        with pytest.raises(ValueError, match=r"size (must be \(width, height\)|width|height)"):
            warp_to_right(left, np.eye(3), size)
    assert warp_to_right(left, np.eye(3), (30.0, 20)).shape == (20, 30, 3)


def test_overlay_keeps_the_value_range_of_its_dtype():
    """overlay promises right's dtype but rounded and clipped every image to 0-255: a
    float image in [0, 1] came back as 0s and 1s, a uint16 one clipped at 255."""
    H = np.array([[1.0, 0, 2], [0, 1, 0], [0, 0, 1]])
    for dtype, a, b, blend in ((np.float32, 0.2, 0.6, 0.4), (np.float64, 0.2, 0.6, 0.4),
                               (np.uint16, 1000, 3000, 2000), (np.uint8, 10, 30, 20)):
        left, right = np.full((8, 10, 3), a, dtype), np.full((8, 10, 3), b, dtype)
        out = overlay(left, right, H, alpha=0.5)
        assert out.dtype == np.dtype(dtype)
        np.testing.assert_allclose(out[:, 3:], blend, rtol=1e-6)  # warped left covers x >= 2
        np.testing.assert_allclose(out[:, :2], b, rtol=1e-6)  # the right image alone


@pytest.mark.parametrize("estimators, match", [
    ((), r"estimators must name at least one"),  # fit gave no fit; .H a StopIteration
    ("ransac", r"estimators must be a sequence of names .* got 'ransac'"),  # 'r', 'a', ...
    (["ransac", "ransac"], r"estimators name 'ransac' twice"),
])
def test_two_camera_estimators_are_a_non_empty_list_of_names(pair, estimators, match):
    with pytest.raises(ValueError, match=match):
        TwoCameraHomography(estimators=estimators)
    calibration = TwoCameraHomography(estimators=["lmeds"]).fit_corners(pair.left_corners,
                                                                        pair.right_corners)
    assert list(calibration.fits) == ["lmeds"] and calibration.H.shape == (3, 3)


@pytest.mark.parametrize("pattern", [(7.5, 7), (7, np.nan), (7, 7, 7), (True, 7), 7])
def test_parse_pattern_refuses_what_is_not_two_whole_counts(pattern):
    """(7.5, 7) was cut to (7, 7) silently; NaN, three counts or one number failed in int()
    or in unpacking with messages that did not name the pattern."""
    with pytest.raises(ValueError, match=r"pattern must be two whole numbers of inner corners"):
        parse_pattern(pattern)
    assert parse_pattern((7.0, np.int64(6))) == (7, 6)


def test_warp_to_right_size_has_an_upper_bound():
    """(10**6, 10**6) passed the checks and ended in OpenCV's "Insufficient memory"."""
    from agbot_lite.vision.checks import MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE
    from agbot_lite.vision.two_camera import warp_to_right

    left = np.full((20, 30, 3), 200, np.uint8)
    with pytest.raises(ValueError, match="size width must be at most MAX_IMAGE_SIDE"):
        warp_to_right(left, np.eye(3), (10**6, 10**6))
    with pytest.raises(ValueError, match="more than MAX_IMAGE_PIXELS"):
        warp_to_right(left, np.eye(3), (MAX_IMAGE_SIDE, MAX_IMAGE_PIXELS // MAX_IMAGE_SIDE + 1))
    assert warp_to_right(left, np.eye(3), (MAX_IMAGE_SIDE, 2)).shape == (2, MAX_IMAGE_SIDE, 3)
