"""CRDA, IoU and detection counts (agbot_lite.rows.evaluate)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from agbot_lite.datasets.crbd import CropRowTruth, iter_crbd, read_tmg
from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.evaluate import (
    DetectionCounts,
    count_detections,
    crda,
    crda_ceiling,
    crda_details,
    row_iou,
    rows_to_columns,
    truth_curves,
)

H, W = 240, 320


def make_truth(first_row=40, c0=5.0, c_slope=0.02, d_top=30.0, d_bottom=60.0, curve=0.0):
    """A ground truth in .crp form: offset and spacing varying along the image rows."""
    n = H - first_row
    t = np.linspace(0.0, 1.0, n)
    offset = c0 + c_slope * np.arange(n) + curve * (1 - t) ** 2
    spacing = d_top + (d_bottom - d_top) * t
    return CropRowTruth(offset, spacing, first_row, H, W)


def perfect_columns(truth, ks=(-1, 0, 1)):
    """The (H, 3) .tmg form of a perfect detection (truth rows; above the truth: anything)."""
    cols = np.zeros((H, 3))
    cols[truth.rows] = truth.columns(np.array(ks))
    return cols


# ------------------------------------------------------------------ CRDA
def test_crda_reproduces_tmgem_scores_of_crbd_dev(crbd):
    index = crbd / "index.csv"
    if not index.is_file():
        pytest.skip(f"{index} not present (it lists the published TMGEM scores)")
    expected = {r["image"]: float(r["tmgem_crda"]) for r in csv.DictReader(index.open())}
    ours = {}
    for item in iter_crbd(crbd):
        if item.tmg_path is None or item.gt_path is None:
            continue
        truth = item.load_truth()
        ours[item.name] = crda(read_tmg(item.tmg_path, truth.height), truth)
    assert set(ours) == set(expected)
    diffs = np.array([ours[k] - expected[k] for k in expected])
    assert np.max(np.abs(diffs)) < 1e-3
    assert abs(np.mean(list(ours.values())) - 0.7298) < 1e-3


@pytest.mark.parametrize("curve", [0.0, 25.0])
def test_perfect_detection_scores_one(curve):
    truth = make_truth(curve=curve)
    assert crda(perfect_columns(truth), truth) == pytest.approx(1.0)


def test_crda_window_slides_over_nine_rows():
    truth = make_truth()
    # detected rows 2, 3, 4 are still a perfect set of three adjacent rows (shift 3) ...
    result = crda_details(perfect_columns(truth, (2, 3, 4)), truth)
    assert result.score == pytest.approx(1.0) and result.shift == 3
    # ... but rows 4, 5, 6 lie outside the 9 rows the benchmark searches
    assert crda(perfect_columns(truth, (4, 5, 6)), truth) < 0.5


def test_shifted_detection_scores_lower_and_by_the_formula():
    truth = make_truth()
    perfect = perfect_columns(truth)
    scores = []
    for frac in (0.0, 0.02, 0.05, 0.08, 0.12):
        shifted = perfect + frac * np.broadcast_to(truth_spacing_full(truth), (3, H)).T
        scores.append(crda(shifted, truth))
    assert np.all(np.diff(scores) < 0)
    # a shift of a fraction f of the spacing scores 1 - (f / 0.1)^2 in every image row
    assert scores[2] == pytest.approx(1 - 0.5**2)
    assert scores[4] == pytest.approx(0.0)


def truth_spacing_full(truth):
    full = np.zeros(H)
    full[truth.rows] = truth.spacing
    return full


def test_missing_rows_score_zero_and_bad_shapes_raise():
    truth = make_truth()
    cols = perfect_columns(truth)
    cols[:, 2] = np.nan
    assert crda(cols, truth) == pytest.approx(2 / 3)
    with pytest.raises(ValueError, match=r"shape \(height, 3\)"):
        crda(np.zeros((H, 2)), truth)
    with pytest.raises(ValueError, match="image rows"):
        crda(np.zeros((100, 3)), truth)


# ------------------------------------------------------------------ conversion
def vertical(x):
    return RowCurve(np.array([0.0, x]), 0.0, H - 1.0)


def test_rows_to_columns_picks_the_triple_nearest_the_centre():
    rows = [vertical(x) for x in (10, 90, 170, 250, 330)]  # 170 is nearest 160
    cols = rows_to_columns(rows[::-1], H, W)
    assert np.allclose(cols[0], [90, 170, 250]) and np.allclose(cols[-1], [90, 170, 250])


def test_rows_to_columns_extrapolates_a_missing_third_row():
    cols = rows_to_columns([vertical(150), vertical(210)], H, W)
    assert np.allclose(cols[5], [90, 150, 210])
    cols = rows_to_columns([vertical(100), vertical(170)], H, W)
    assert np.allclose(cols[5], [100, 170, 240])
    cols = rows_to_columns([vertical(150), vertical(210)], H, W, extrapolate=False)
    assert np.isnan(cols[:, 0]).all() and np.allclose(cols[5, 1:], [150, 210])
    assert np.isnan(rows_to_columns([], H, W)).all()


def test_detected_truth_curves_convert_back_to_a_perfect_score():
    truth = make_truth(curve=20.0)
    rows = truth_curves(truth, [-2, -1, 0, 1, 2], degree=3)
    cols = rows_to_columns(rows, H, W)
    assert crda(cols, truth) > 0.99


def test_curve_continues_along_its_tangent_outside_its_support():
    row = RowCurve(np.array([0.01, 0.0, 100.0]), 100.0, 200.0)
    assert row.x_at(100.0) == pytest.approx(200.0)
    assert row.x_at(50.0) == pytest.approx(200.0 - 2.0 * 50.0)  # slope 2 at y = 100
    assert row.angle_deg() > 90  # x grows downwards: the row leans to the left at the top
    assert vertical(5).angle_deg() == pytest.approx(90.0)



@pytest.mark.parametrize("coef", [[0.0, 100.0], [0.001, 0.2, 100.0]])
def test_row_curve_keeps_its_own_coefficients_not_the_callers_array(coef):
    # the curve caches its columns and Python-float coefficients: a caller's array shared
    # with it and changed later gave one answer for a scalar y and another for an array
    given = np.array(coef)
    row = RowCurve(given, 0.0, 239.0)
    before = (row.x_at(5.0), row.x_at(np.array([5.0]))[0], row._columns(240)[5])
    given[-1] = 200.0
    assert row.coef[-1] == 100.0
    assert (row.x_at(5.0), row.x_at(np.array([5.0]))[0], row._columns(240)[5]) == before
    with pytest.raises(ValueError, match="read-only"):  # nor changed through row.coef
        row.coef[-1] = 200.0

# ------------------------------------------------------------------ CRDA ceiling
def test_crda_ceiling_is_one_for_straight_rows_and_below_for_curved_ones():
    straight = make_truth()
    score, columns = crda_ceiling(straight)
    assert score == pytest.approx(1.0, abs=1e-6) and columns.shape == (H, 3)
    curved = make_truth(curve=40.0)
    line_score, line_columns = crda_ceiling(curved)
    assert line_score == crda(line_columns, curved)  # the columns it returns score it
    lsq = rows_to_columns(truth_curves(curved, (-1, 0, 1), degree=1), H, W)
    assert crda(lsq, curved) < line_score < 0.99  # better than the fits, short of one
    assert crda_ceiling(curved, 2)[0] == pytest.approx(1.0, abs=1e-6)  # a parabola fits


def test_crda_ceiling_no_line_of_a_grid_beats_it():
    truth = make_truth(curve=40.0)
    score, _ = crda_ceiling(truth, sigma=0.1)
    ys = truth.rows.astype(float)
    tolerance = 0.1 * truth.spacing
    grid_best = {}
    for k in range(-4, 5):  # each row alone: within a window CRDA is the rows' mean
        target = truth.columns(k)
        slope, intercept = np.polyfit(ys, target, 1)
        grid_best[k] = max(
            np.maximum(0, 1 - ((target - ((slope + ds) * ys + intercept + di - ds * ys.mean()))
                               / tolerance) ** 2).mean()
            for ds in np.linspace(-0.3, 0.3, 61) for di in np.linspace(-15, 15, 61))
    windows = [np.mean([grid_best[k] for k in (s - 1, s, s + 1)]) for s in range(-3, 4)]
    assert score >= max(windows) - 1e-3

def test_crda_ceiling_slides_the_window_as_crda_does():
    # offset and spacing bend alike: row k curves like (1 + k), so true row -1 is straight
    # and the straightest window is rows -2, -1, 0 (shift -1), not the annotated -1, 0, 1
    n = H - 40
    bend = 40.0 * (1 - np.linspace(0.0, 1.0, n)) ** 2
    truth = CropRowTruth(5.0 + bend, np.linspace(30.0, 60.0, n) + bend, 40, H, W)
    score, columns = crda_ceiling(truth)
    assert crda_details(columns, truth).shift == -1
    ys = truth.rows.astype(float)
    tolerance = 0.1 * truth.spacing

    def best_line(k):  # a grid of lines around the least-squares one, for true row k
        target = truth.columns(k)
        slope, intercept = np.polyfit(ys, target, 1)
        return max(np.maximum(0, 1 - ((target - ((slope + ds) * ys + intercept + di
                                                  - ds * ys.mean())) / tolerance) ** 2).mean()
                   for ds in np.linspace(-0.3, 0.3, 31) for di in np.linspace(-15, 15, 31))

    annotated_window = np.mean([best_line(k) for k in (-1, 0, 1)])
    assert score > annotated_window + 0.05  # the slid window is clearly better


def test_crda_ceiling_refuses_bad_input():
    truth = make_truth()
    with pytest.raises(TypeError, match="truth must be a CropRowTruth"):
        crda_ceiling(perfect_columns(truth))
    for degree in (-1, 6, 1.5, float("nan")):
        with pytest.raises(ValueError, match="degree"):
            crda_ceiling(truth, degree)
    with pytest.raises(ValueError, match="sigma"):
        crda_ceiling(truth, sigma=0.0)
    short = CropRowTruth(np.zeros(2), np.full(2, 40.0), H - 2, H, W)
    with pytest.raises(ValueError, match="2 ground-truth image rows cannot fix a polynomial "
                                         "of degree 3"):
        crda_ceiling(short, 3)


# ------------------------------------------------------------------ IoU
def test_iou_perfect_offset_and_missing():
    truth = CropRowTruth(np.zeros(200), np.full(200, 60.0), 40, H, W)  # vertical rows
    assert row_iou(perfect_columns(truth), truth).score == pytest.approx(1.0)
    pad = 0.25 * 60.0
    for delta in (3.0, 10.0):
        result = row_iou(perfect_columns(truth) + delta, truth)
        assert result.score == pytest.approx((2 * pad - delta) / (2 * pad + delta))
    cols = perfect_columns(truth)
    cols[:, 0] = np.nan
    result = row_iou(cols, truth)
    assert result.per_row[0] == 0 and result.score == pytest.approx(2 / 3)
    assert row_iou(perfect_columns(truth) + 2 * pad, truth).score == pytest.approx(0.0)


def test_iou_of_a_tilted_line_uses_its_column_range():
    truth = make_truth()
    tilted = perfect_columns(truth)
    tilted[truth.rows, 1] += np.linspace(-10, 10, len(truth.rows))
    result = row_iou(tilted, truth)
    assert result.per_row[0] == pytest.approx(1.0) and result.per_row[1] < 1.0


# ------------------------------------------------------------------ counts
def test_thesis_table_3_4_accuracy_is_tp_over_tp_fp_fn():
    for precision, recall, accuracy in ((0.966, 0.933, 0.905), (0.845, 0.898, 0.771)):
        # choose counts with the printed precision and recall
        tp = 1000
        fp = tp / precision - tp
        fn = tp / recall - tp
        counts = DetectionCounts(tp, round(fp), round(fn))
        assert counts.accuracy == pytest.approx(accuracy, abs=0.003)


def test_count_detections():
    truth = CropRowTruth(np.zeros(200), np.full(200, 60.0), 40, H, W)  # rows at 40..280
    true_x = [40, 100, 160, 220, 280]
    perfect = [vertical(x) for x in true_x]
    assert count_detections(perfect, truth) == DetectionCounts(5, 0, 0)
    noisy = [vertical(x + 4) for x in true_x[1:]] + [vertical(130)]
    counts = count_detections(noisy, truth)
    assert counts == DetectionCounts(4, 1, 1)
    assert counts.precision == pytest.approx(0.8) and counts.recall == pytest.approx(0.8)
    assert count_detections(perfect, truth, x_range=(70, 250)) == DetectionCounts(3, 0, 0)
    assert count_detections([], truth) == DetectionCounts(0, 0, 5)
    total = DetectionCounts(1, 2, 3) + DetectionCounts(1, 1, 1)
    assert total == DetectionCounts(2, 3, 4) and total.accuracy == pytest.approx(2 / 9)


def test_methods_panel_labels_the_row_with_its_title_not_the_last_method():
    import matplotlib

    matplotlib.use("Agg")
    from types import SimpleNamespace

    from agbot_lite.widgets.rows import methods_panel

    image = np.zeros((40, 60, 3), np.uint8)
    results = {"hough": SimpleNamespace(rows=(vertical(20),)),
               "tmgem": np.full((40, 3), 30.0)}
    fig = methods_panel(image, results, scores={"hough": 0.5, "tmgem": 0.25}, title="case A")
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["hough 0.50", "tmgem 0.25"]
    assert [t.get_text() for t in axes[0].texts] == ["case A"]
    untitled = methods_panel(image, results)
    assert list(untitled.axes[0].texts) == []


@pytest.mark.parametrize("bad, match", [
    (dict(shifts=()), "shifts must be a non-empty"),
    (dict(shifts=(0.5,)), "shifts must be a non-empty"),
    (dict(sigma=float("nan")), "sigma must be a finite number > 0"),
    (dict(sigma=0.0), "sigma must be a finite number > 0"),
])
def test_crda_details_refuses_empty_shifts_and_bad_sigma(bad, match):
    truth = make_truth()
    with pytest.raises(ValueError, match=match):
        crda_details(perfect_columns(truth), truth, **bad)


def test_crda_scores_and_row_iou_name_their_bad_arguments():
    from agbot_lite.rows.evaluate import crda_scores

    truth = make_truth()
    cols = perfect_columns(truth)
    with pytest.raises(ValueError, match="shifts must be a non-empty"):
        row_iou(cols, truth, shifts=[])
    with pytest.raises(ValueError, match="pad_fraction"):
        row_iou(cols, truth, pad_fraction=float("nan"))
    u = cols[truth.rows]
    assert crda_scores(u, u, truth.spacing).min() == 1.0  # the checked path still scores
    with pytest.raises(ValueError, match="sigma"):
        crda_scores(u, u, truth.spacing, sigma=-0.1)


@pytest.mark.parametrize("x_range", [(200.0, 100.0), (50.0, 50.0), (0.0, float("nan"))])
def test_count_detections_refuses_an_empty_or_reversed_x_range(x_range):
    truth = make_truth()
    rows = truth_curves(truth, (-1, 0, 1))
    assert count_detections(rows, truth).tp == 3
    with pytest.raises(ValueError, match="x_range"):
        count_detections(rows, truth, x_range=x_range)


@pytest.mark.parametrize("bad, match", [
    (dict(tol_fraction=float("nan")), "tol_fraction must be a finite number > 0"),
    (dict(tol_fraction=float("inf")), "tol_fraction must be a finite number > 0"),
    (dict(tol_fraction=True), "tol_fraction must be a finite number > 0"),
    (dict(tol_fraction="0.25"), "tol_fraction must be a finite number > 0"),
    (dict(x_range=(0.0,)), "x_range must be two"),
    (dict(x_range="ab"), "x_range must be two"),
    (dict(x_range=(0, 100, 200)), "x_range must be two"),
    (dict(x_range=(False, 320)), "x_range must be two"),
    (dict(y_range=(100.0,)), "y_range must be two"),
    (dict(y_range=(100, "200")), "y_range must be two"),
    (dict(y_range=(100.0, float("nan"))), "y_range must be two"),
])
def test_count_detections_names_a_bad_tolerance_or_range(bad, match):
    # a NaN tolerance counted every row a miss and a false positive silently; a range of one
    # number was an IndexError, a string numpy's or float()'s own error
    truth = make_truth()
    rows = truth_curves(truth, (-1, 0, 1))
    with pytest.raises(ValueError, match=match):
        count_detections(rows, truth, **bad)


@pytest.mark.parametrize("call", [
    lambda cols, truth: crda(cols, truth, sigma=True),
    lambda cols, truth: crda(cols, truth, sigma="0.1"),
    lambda cols, truth: row_iou(cols, truth, pad_fraction=True),
    lambda cols, truth: row_iou(cols, truth, pad_fraction="0.25"),
])
def test_crda_and_row_iou_refuse_a_bool_or_string_tolerance(call):
    # True was read as a tolerance of a whole spacing (sigma) or a box padding of one
    # spacing (pad_fraction); a string was numpy's "ufunc 'isfinite' not supported"
    truth = make_truth()
    with pytest.raises(ValueError, match=r"(sigma|pad_fraction) must be a finite number > 0"):
        call(perfect_columns(truth), truth)


@pytest.mark.parametrize("call", [
    lambda cols, truth: crda(cols, truth),
    lambda cols, truth: row_iou(cols, truth),
    lambda cols, truth: count_detections([vertical(100)], truth),
])
def test_scores_name_a_truth_that_is_not_a_crop_row_truth(call):
    truth = make_truth()  # an AttributeError ('str' object has no attribute 'height')
    with pytest.raises(TypeError, match="truth must be a CropRowTruth, got str"):
        call(perfect_columns(truth), "crop_row_001.crp")


def _straight_truth():
    from agbot_lite.rows.synthetic import row_field

    return row_field()[1]


@pytest.mark.parametrize("columns, match", [
    (lambda c: c.astype(str), "columns must be numbers"),   # was parsed
    (lambda c: c > 0, "columns must be numbers"),           # was read as columns 0 and 1
    (lambda c: np.where(c > 100, np.inf, c), r"columns must be finite pixels or NaN \(a "
                                             r"missing row\), got \d+ infinite"),
])
def test_crda_and_row_iou_refuse_columns_that_are_not_finite_numbers(columns, match):
    """String columns were parsed, bool ones read as columns 0 and 1, and inf scored 0 as
    a missing row, silently."""
    truth = _straight_truth()
    good = np.stack([truth.columns(k) for k in (-1, 0, 1)], axis=1)
    with pytest.raises(ValueError, match=match):
        crda(columns(good), truth)
    with pytest.raises(ValueError, match=match):
        row_iou(columns(good), truth)
    assert crda(good, truth) == pytest.approx(1.0)


def test_crda_scores_checks_its_shapes_and_dtypes():
    """Five reference rows against 240 detected ones were numpy's broadcast error, a string
    spacing a UFuncTypeError."""
    from agbot_lite.rows.evaluate import crda_scores

    cols = np.full((240, 3), 100.0)
    with pytest.raises(ValueError, match=r"crda_scores: detected and reference must be "
                                         r"\(n, 3\) and spacing \(n,\)"):
        crda_scores(cols, cols[:5], np.ones(240))
    with pytest.raises(ValueError, match="crda_scores: spacing must be numbers"):
        crda_scores(cols, cols, np.full(240, "1"))
    assert (crda_scores(cols, cols, np.ones(240)) == 1.0).all()


@pytest.mark.parametrize("ks, degree, match", [
    ([0.5], 1, "ks must be a sequence of integer row indices"),  # int(0.5) drew row 0
    (["a"], 1, "ks must be a sequence of integer"),              # int()'s ValueError
    ("0", 1, "ks must be a sequence of integer"),                # iterated as '0'
    (0, 1, "ks must be a sequence of integer"),
    ([0], 2.5, "truth_curves: degree must be an integer"),       # cut to 2
    ([0], True, "truth_curves: degree must be an integer"),
])
def test_truth_curves_take_integer_rows_and_degrees(ks, degree, match):
    with pytest.raises(ValueError, match=match):
        truth_curves(_straight_truth(), ks, degree)
