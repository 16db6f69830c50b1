"""Bounding boxes, IoU, boxes through a homography, the plant detector (§7.3)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.synth.toy import render_toy_plants
from agbot_lite.vision.boxes import (
    NoPlantFound,
    PlantBoxDetector,
    as_boxes,
    box_center,
    clip_box,
    fixed_size_box,
    grow_box,
    iou,
    overlap_before_after,
    shift_box,
    warp_box,
)


def test_iou_edge_cases():
    a = (0, 0, 10, 10)
    assert iou(a, a) == 1.0
    assert iou(a, (20, 20, 30, 30)) == 0.0
    assert iou(a, (10, 0, 20, 10)) == 0.0  # touching edges
    assert iou(a, (2, 2, 7, 7)) == pytest.approx(25 / 100)  # contained
    assert iou(a, (5, 0, 15, 10)) == pytest.approx(50 / 150)  # half overlap
    assert iou((5, 0, 15, 10), a) == iou(a, (5, 0, 15, 10))


@pytest.mark.parametrize("bad", [(0, 0, 0, 10), (0, 5, 10, 5), (3, 0, 1, 4)])
def test_zero_area_box_is_an_error(bad):
    with pytest.raises(ValueError, match="zero or negative area"):
        iou((0, 0, 10, 10), bad)


def test_bad_box_shapes_and_values():
    with pytest.raises(ValueError, match="x0, y0, x1, y1"):
        iou((0, 0, 10), (0, 0, 1, 1))
    with pytest.raises(ValueError, match="non-finite"):
        iou((0, 0, np.nan, 1), (0, 0, 1, 1))


def test_nan_and_inf_arguments_are_refused_not_spread():
    """grow_box, shift_box and fixed_size_box used to return NaN boxes for a NaN margin,
    shift, centre or size; warp_box blamed a NaN homography on the horizon line."""
    box = (0, 0, 10, 10)
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="margin"):
            grow_box(box, bad)
        with pytest.raises(ValueError, match="shift"):
            shift_box(box, bad, 0.0)
        with pytest.raises(ValueError, match="center"):
            fixed_size_box((bad, 5.0), (4, 4), (20, 20))
        with pytest.raises(ValueError, match="size"):
            fixed_size_box((5.0, 5.0), (bad, 4), (20, 20))
        H = np.eye(3)
        H[0, 2] = bad
        with pytest.raises(ValueError, match="NaN or infinite"):
            warp_box(box, H)
    np.testing.assert_array_equal(grow_box(box, 0.5), [-5, -5, 15, 15])
    np.testing.assert_array_equal(shift_box(box, 2, -1), [2, -1, 12, 9])


@pytest.mark.parametrize("bad", [True, "1", None, [1.0]])
def test_a_margin_or_shift_that_is_not_a_number_is_refused(bad):
    """grow_box read True as a margin of 1 (the box tripled); a string was numpy's 'ufunc
    isfinite not supported' TypeError, for grow_box and shift_box alike."""
    box = (0, 0, 10, 10)
    with pytest.raises(ValueError, match="margin must be a finite number >= 0"):
        grow_box(box, bad)
    with pytest.raises(ValueError, match=r"shift \(dx, dy\) must be finite numbers"):
        shift_box(box, bad, 0.0)
    with pytest.raises(ValueError, match=r"shift \(dx, dy\) must be finite numbers"):
        shift_box(box, 0.0, bad)
    np.testing.assert_array_equal(grow_box(box, np.float32(0.5)), [-5, -5, 15, 15])
    np.testing.assert_array_equal(shift_box(box, np.int64(2), 0), [2, 0, 12, 10])


def test_warp_box_is_the_bounding_box_of_the_warped_corners():
    shift = np.array([[1, 0, 5], [0, 1, -3], [0, 0, 1.0]])
    np.testing.assert_allclose(warp_box((0, 0, 10, 20), shift), (5, -3, 15, 17))
    rot = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])  # 90 degrees
    np.testing.assert_allclose(warp_box((1, 2, 3, 6), rot), (-6, 1, -2, 3))
    persp = np.array([[1, 0, 0], [0, 1, 0], [0.001, 0, 1.0]])
    b = warp_box((100, 100, 200, 200), persp)
    assert b[0] == pytest.approx(100 / 1.1) and b[3] == pytest.approx(200 / 1.1)
    horizon = np.array([[1, 0, 0], [0, 1, 0], [-0.01, 0, 1.0]])  # w = 0 at x = 100
    with pytest.raises(ValueError, match="horizon"):
        warp_box((50, 0, 150, 10), horizon)


def test_overlap_after_mapping_undoes_a_shift():
    shift = np.array([[1, 0, -300], [0, 1, 0], [0, 0, 1.0]])
    left, right = (400, 100, 600, 300), (100, 100, 300, 300)
    before, after = overlap_before_after(left, right, shift)
    assert before == 0.0 and after == pytest.approx(1.0)


def test_fixed_size_box_slides_inside_the_image():
    b = fixed_size_box((640, 700), (500, 350), (1280, 720))
    np.testing.assert_allclose(b, (390, 370, 890, 720))
    assert box_center(b) == (640, 545)
    with pytest.raises(ValueError, match="does not fit"):
        fixed_size_box((10, 10), (2000, 10), (1280, 720))
    np.testing.assert_allclose(clip_box((-5, 10, 50, 900), 100, 720), (0, 10, 50, 720))


def test_detector_finds_the_largest_plant():
    image, mask = render_toy_plants(height=240, width=320, n_plants=0, seed=0)
    image = image.copy()
    image[60:120, 40:90] = (60, 140, 50)  # a big plant
    image[180:190, 250:262] = (60, 140, 50)  # a small one
    found = PlantBoxDetector(work_width=320).detect(image, order="rgb")
    np.testing.assert_allclose(found.box, (40, 60, 90, 120), atol=1.5)
    assert found.mask[65, 45] and found.plant_mask[65, 45] and not found.plant_mask[185, 255]


def test_detector_respects_its_roi_and_says_when_nothing_is_there():
    image, _ = render_toy_plants(height=240, width=320, n_plants=0, seed=0)
    image = image.copy()
    image[60:120, 40:90] = (60, 140, 50)
    image[150:200, 200:260] = (60, 140, 50)
    roi = [(150, 100), (320, 100), (320, 240), (150, 240)]
    found = PlantBoxDetector(region=roi).detect(image, order="rgb")
    np.testing.assert_allclose(found.box, (200, 150, 260, 200), atol=1.5)
    with pytest.raises(NoPlantFound, match="no plant"):
        PlantBoxDetector().detect(np.full((240, 320, 3), (120, 92, 66), np.uint8), order="rgb")
    with pytest.raises(ValueError, match="channel order"):
        PlantBoxDetector().detect(image, order="hsv")


def test_shared_rig_iou_grows_with_distance(shared):
    """Fig. 7.7a on the rig's images: after mapping, nearer weeds overlap less."""
    from agbot_lite.datasets.two_camera import (
        DISTANCES,
        IMAGE_SIZE,
        LEFT_MAT_REGION,
        checkerboard_pair,
        weed_pair,
    )
    from agbot_lite.vision.two_camera import TwoCameraHomography

    H = TwoCameraHomography().fit(*checkerboard_pair(), order="bgr").H
    left_det, right_det = PlantBoxDetector(region=LEFT_MAT_REGION), PlantBoxDetector()
    after = []
    for distance in DISTANCES:
        left, right = weed_pair("center", distance)
        boxes = [
            fixed_size_box(box_center(d.detect(im, order="bgr").box), (500, 350), IMAGE_SIZE)
            for d, im in ((left_det, left), (right_det, right))
        ]
        after.append(overlap_before_after(boxes[0], boxes[1], H)[1])
    assert after == sorted(after)  # tooclose < close < med < far
    assert after[0] < 0.15 and after[-1] > 0.2


def test_warp_box_refuses_a_singular_homography():
    """A singular H (rank 2: every point onto one line) returned the zero-area box
    [1, 0, 10, 0], which no other function of the module accepts as a box; the error came
    later, from iou, naming neither the homography nor warp_box."""
    flatten = np.array([[1, 0, 0], [0, 0, 0], [0, 0, 1.0]])
    for H in (flatten, np.zeros((3, 3))):
        with pytest.raises(ValueError, match="H is singular"):
            warp_box((1, 1, 10, 10), H)
        with pytest.raises(ValueError, match="H is singular"):
            overlap_before_after((1, 1, 10, 10), (1, 1, 10, 10), H)


@pytest.mark.parametrize("width, height", [(np.nan, 720), (100, np.inf), (-3, 720),
                                           (0, 720), ("100", 720), (100.5, 720)])
def test_clip_box_checks_the_image_size(width, height):
    """A NaN width left x1 unclipped (min(150, nan) is 150), a negative one blamed the box,
    a string was numpy's UFuncTypeError; 100.5 px is no image size."""
    with pytest.raises(ValueError, match=r"clip_box: (width|height) must be"):
        clip_box((-5, 10, 150, 900), width, height)
    np.testing.assert_allclose(clip_box((-5, 10, 150, 900), 100.0, np.int64(720)),
                               (0, 10, 100, 720))


def test_detector_group_px_at_most_twice_the_working_diagonal_plus_one():
    """group_px=3001 took 14 s on a 320x240 image (10001: minutes) to give the box that
    any group_px of at least 2 * the working image's diagonal + 1 gives: one group."""
    image, _ = render_toy_plants(height=240, width=320, n_plants=0, seed=0)
    image = image.copy()
    image[60:120, 40:90] = (60, 140, 50)
    image[150:200, 200:260] = (60, 140, 50)
    # working image 320x240: diagonal 400 px, at most 2 * 400 + 1 = 801
    with pytest.raises(ValueError, match=r"PlantBoxDetector: group_px must be at most 801 px "
                                         r".*320x240 .*got 3001"):
        PlantBoxDetector(group_px=3001).detect(image)
    np.testing.assert_allclose(PlantBoxDetector(group_px=801).detect(image).box,
                               (40, 60, 260, 200), atol=1.5)


@pytest.mark.parametrize("bad", [["0", "0", "10", "10"], "abcd", [True, False, True, True],
                                 None])
def test_a_box_that_is_not_numbers_is_refused_naming_it(bad):
    """Strings were parsed ('10' as 10) and bools read as 0/1 pixels, silently; 'abcd' was
    numpy's 'could not convert string to float', naming no box."""
    with pytest.raises(ValueError, match=r"first box must be numbers \(pixel coordinates\)"):
        iou(bad, (0, 0, 10, 10))
    with pytest.raises(ValueError, match=r"boxes must be numbers"):
        as_boxes([bad, bad] if not isinstance(bad, str) else bad)
    assert iou(np.array([0, 0, 10, 10], np.int32), (0, 0, 10, 10)) == 1.0
