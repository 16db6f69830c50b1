"""CAROLIF and the baselines on simple synthetic fields with exact ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.baselines import ClusterLSQRows, HoughRows, SlidingWindowRows
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.cluster_rows import ransac_row
from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.frontend import compose

H, W = 240, 320
SOIL = np.array([125, 95, 70], np.float32)
LEAF = np.array([60, 135, 45], np.float32)


def field(spacing=60.0, offset=7.0, tilt=0.0, width=10, weeds=0, seed=0, gaps=False):
    """Green rows on soil: (image, truth), rows at 160 + offset + tilt (y - 239) + k d."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:H, 0:W]
    image = SOIL + rng.normal(0, 8, (H, W, 1)).astype(np.float32)
    plant = np.zeros((H, W), bool)
    centre = 160 + offset + tilt * (yy - (H - 1))
    for k in range(-4, 5):
        plant |= np.abs(xx - (centre + k * spacing)) < width / 2
    if gaps:
        plant &= (yy // 15) % 4 != 0
    for _ in range(weeds):
        cx, cy, r = rng.integers(0, W), rng.integers(0, H), rng.integers(3, 7)
        plant |= (xx - cx) ** 2 + (yy - cy) ** 2 < r**2
    image = np.where(plant[..., None], LEAF, image)
    image = np.clip(image, 0, 255).astype(np.uint8)
    rows = np.arange(H)
    truth = CropRowTruth(offset + tilt * (rows - (H - 1.0)), np.full(H, spacing), 0, H, W)
    return image, truth


def score(detector, image, truth):
    result = detector.detect(image)
    return crda(rows_to_columns(result.rows, H, W), truth), result


ROI_SETTINGS = dict(roi=(0, 60, 320, 240), row_distance=60.0, min_cluster_size=100)


@pytest.mark.parametrize("tilt", [0.0, 0.1])
def test_carolif_finds_easy_rows(tilt):
    image, truth = field(tilt=tilt, weeds=15)
    value, result = score(Carolif(**ROI_SETTINGS), image, truth)
    assert value >= 0.9
    assert 4 <= len(result.rows) <= 6
    # Algorithm 1's steps and the plant-structure gate (rows.structure) before the fit
    assert set(result.timings) == {"warp", "segment", "cluster", "filter", "structure", "fit",
                                   "map"}
    assert len(result.noise) > 0  # weeds fall out as noise


def test_carolif_with_top_view_warp_maps_rows_back():
    image, truth = field(spacing=50.0)
    # a rectangle as 'boundary points': the top view is a scaled copy of the lower image
    pts = [[0, 60], [319, 60], [319, 239], [0, 239]]
    det = Carolif(boundary_points=pts, top_view_size=(160, 90), row_distance=25.0,
                  min_cluster_size=100)
    value, result = score(det, image, truth)
    assert value >= 0.9
    assert not np.allclose(result.homography, np.eye(3))


def test_curved_option_fits_curved_rows_better():
    rng = np.random.default_rng(1)
    yy, xx = np.mgrid[0:H, 0:W]
    bend = 60 * ((H - 1 - yy) / (H - 1.0)) ** 2
    image = SOIL + rng.normal(0, 8, (H, W, 1)).astype(np.float32)
    plant = np.zeros((H, W), bool)
    for k in range(-3, 4):
        plant |= np.abs(xx - (160 + bend + 70 * k)) < 5
    image = np.clip(np.where(plant[..., None], LEAF, image), 0, 255).astype(np.uint8)
    rows = np.arange(H)
    truth = CropRowTruth(60 * ((H - 1 - rows) / (H - 1.0)) ** 2, np.full(H, 70.0), 0, H, W)
    settings = dict(row_distance=70.0, min_cluster_size=100, slope_window=(45, 135))
    straight, _ = score(Carolif(**settings), image, truth)
    curved, result = score(Carolif(curved=True, **settings), image, truth)
    assert curved > straight + 0.1 and curved > 0.8
    assert all(r.degree == 2 for r in result.rows)


def test_all_soil_gives_no_rows_and_bad_input_raises():
    image = np.clip(SOIL + np.random.default_rng(0).normal(0, 10, (H, W, 3)), 0, 255)
    image = image.astype(np.uint8)
    for det in (Carolif(), HoughRows(), SlidingWindowRows(), ClusterLSQRows()):
        result = det.detect(image)
        assert result.rows == ()
        assert np.isnan(rows_to_columns(result.rows, H, W)).all()
        with pytest.raises(ValueError, match="3-channel"):
            det.detect(image[..., 0])
        with pytest.raises(TypeError, match="uint8"):
            det.detect(image.astype(np.float32))
    with pytest.raises(ValueError, match="channel order"):
        Carolif().detect(image, order="hsv")


def test_parameter_errors_are_clear():
    with pytest.raises(ValueError, match="min_cluster_size"):
        Carolif(min_cluster_size=1)
    with pytest.raises(ValueError, match="slope_window"):
        Carolif(slope_window=(110, 70))
    with pytest.raises(ValueError, match="boundary_points"):
        Carolif(boundary_points=[[0, 0], [1, 1]])
    with pytest.raises(ValueError, match="row_distance"):
        HoughRows(row_distance=0)


def test_row_distance_check_deletes_the_smaller_neighbour():
    det = Carolif(row_distance=40.0)
    rng = np.random.default_rng(0)
    big = np.column_stack([rng.normal(50, 2, 300), rng.uniform(0, 200, 300)])
    small = np.column_stack([rng.normal(65, 2, 40), rng.uniform(50, 90, 40)])
    far = np.column_stack([rng.normal(110, 2, 300), rng.uniform(0, 200, 300)])
    keep, gone = det._distance_check([small, big, far])
    assert len(keep) == 2 and len(gone) == 1 and gone[0] is small


def test_ransac_ignores_weeds_that_least_squares_follows():
    rng = np.random.default_rng(0)
    y = rng.uniform(0, 100, 300)
    row = np.column_stack([50 + 0.1 * y + rng.normal(0, 1, 300), y])
    weed = np.column_stack([rng.normal(80, 3, 120), rng.uniform(0, 30, 120)])
    pts = np.vstack([row, weed])
    robust = ransac_row(pts, 1, 3.0)
    plain = ransac_row(pts, 1, robust=False)
    assert abs(robust.coef[0] - 0.1) < 0.02 and abs(robust.x_at(50.0) - 55) < 1
    assert abs(plain.coef[0] - 0.1) > 0.1


def test_compose_and_cluster_lsq_is_worse_with_weeds_stuck_to_rows():
    coef = np.array([2.0, -1.0, 3.0])
    y = np.linspace(-3, 3, 7)
    assert np.allclose(np.polyval(compose(coef, 0.5, 1.0), y), np.polyval(coef, 0.5 * y + 1.0))
    image, truth = field(weeds=0)
    # weed blobs glued to the right side of every row at the top of the image
    yy, xx = np.mgrid[0:H, 0:W]
    for k in range(-3, 4):
        blob = ((xx - (167 + 60 * k + 14)) ** 2 / 100 + (yy - 90) ** 2 / 900) < 1
        image[blob] = LEAF.astype(np.uint8)
    lsq, _ = score(ClusterLSQRows(**ROI_SETTINGS), image, truth)
    rob, _ = score(Carolif(**ROI_SETTINGS), image, truth)
    assert rob > lsq


@pytest.mark.parametrize("cls", [HoughRows, SlidingWindowRows, ClusterLSQRows])
def test_baselines_find_easy_rows(cls):
    image, truth = field()
    kwargs = dict(roi=(0, 60, 320, 240), row_distance=40.0)
    if cls is ClusterLSQRows:
        kwargs["min_cluster_size"] = 100
    value, result = score(cls(**kwargs), image, truth)
    assert value >= 0.8, value
    assert all(isinstance(r, RowCurve) for r in result.rows)


def test_reference_configuration_is_the_appendix_one():
    ref = Carolif.reference(min_cluster_size=80)
    assert ref.downscale == 1 and ref.max_points is None and ref.ransac_threshold is None
    image, truth = field()
    value, _ = score(Carolif.reference(roi=(0, 120, 320, 240), row_distance=60.0,
                                       min_cluster_size=100), image, truth)
    assert value >= 0.9


def test_sliding_window_takes_integral_floats_as_its_rules_promise():
    # number(integer=True) lets 20.0 through ("3.0 passes"); window=20.0 then failed in
    # detect with numpy's "expected a sequence of integers", max_rows=6.0 with "slice
    # indices must be integers"
    image, truth = field()
    kwargs = dict(roi=(0, 60, 320, 240), row_distance=40.0)
    plain, _ = score(SlidingWindowRows(**kwargs), image, truth)
    det = SlidingWindowRows(**kwargs, window=20.0, min_pixels=10.0, max_rows=6.0)
    assert (det.window, det.min_pixels, det.max_rows) == (20, 10, 6)
    assert all(type(v) is int for v in (det.window, det.min_pixels, det.max_rows))
    assert score(det, image, truth)[0] == plain


@pytest.mark.parametrize("method, name", [
    ("carolif-curved", "hypotheses"), ("carolif", "leaf_size"), ("carolif", "refine_row_step"),
    ("carolif", "random_state"), ("carolif-curved", "random_state"),
    ("carolif", "max_points"), ("carolif-curved", "min_cluster_size"),
])
def test_carolif_takes_integral_floats_as_its_rules_promise(method, name):
    """The rules accept 3.0 for an integer parameter; hypotheses=3.0, leaf_size=40.0,
    refine_row_step=2.0 and random_state=0.0 then failed inside detect (range, hdbscan, a
    slice, NumPy's SeedSequence).  check_params now stores them as ints: the same rows."""
    from agbot_lite.rows.benchmark import make_detector
    from agbot_lite.rows.synthetic import row_field

    image, _ = row_field(spacing=60.0, weeds=10, seed=2)
    as_int = make_detector(method)
    value = getattr(as_int, name)
    as_float = make_detector(method, **{name: float(value)})
    assert type(getattr(as_float, name)) is int and getattr(as_float, name) == value
    got, want = as_float.detect(image), as_int.detect(image)
    assert len(got.rows) == len(want.rows) > 0
    assert all(np.array_equal(a.coef, b.coef) for a, b in zip(got.rows, want.rows, strict=True))


def _band_mask(columns: dict[int, int], width: int = 160, height: int = 120) -> np.ndarray:
    """A working-view mask whose bottom band holds ``count`` plant pixels in each column."""
    mask = np.zeros((height, width), np.uint8)
    for x, count in columns.items():
        mask[height - count:, x] = 255
    return mask


def test_sliding_window_start_is_the_middle_of_a_flat_top():
    # one row 10 columns wide, uneven counts: the 20-column box sum is flat over 11 columns
    # (every window holding the whole row), so the start is their middle, column 80.  The old
    # smoothing (ones / window) rounded each product and made a "peak" of a last bit at 76
    # and 84 (docs/rows.md, "cpu17")
    counts = [27, 22, 14, 15, 6, 7, 5, 11, 33, 27]
    mask = _band_mask({75 + k: c for k, c in enumerate(counts)})
    assert SlidingWindowRows(row_distance=25, start_band=0.3).start_columns(mask).tolist() == [80]


def test_sliding_window_keeps_the_left_of_two_equal_peaks():
    # two equal rows closer than row_distance: the left one, on every processor
    mask = _band_mask({60: 30, 61: 30, 80: 30, 81: 30})
    det = SlidingWindowRows(row_distance=25, window=3, start_band=0.3)
    assert det.start_columns(mask).tolist() == [60]
    assert det.start_columns(mask[:, ::-1]).tolist() == [159 - 81]


def test_tallest_apart_is_find_peaks_distance_without_ties():
    from scipy.signal import find_peaks

    from agbot_lite.rows.baselines import _tallest_apart

    rng = np.random.default_rng(3)
    for _ in range(200):
        signal = rng.random(120)  # continuous heights: no two equal
        distance = int(rng.integers(1, 30))
        every, _ = find_peaks(signal)
        scipy_kept, _ = find_peaks(signal, distance=distance)
        ours = _tallest_apart(every, signal[every], distance, len(every))
        assert sorted(ours.tolist()) == scipy_kept.tolist()
        # a limit keeps the tallest of those, tallest first
        tallest = scipy_kept[np.argsort(-signal[scipy_kept], kind="stable")][:2]
        assert _tallest_apart(every, signal[every], distance, 2).tolist() == tallest.tolist()
    assert _tallest_apart(np.array([], int), np.array([]), 5, 3).size == 0
