"""The straight method's joint fit and its geometry rescue (``rows.joint``, ``Carolif``)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.benchmark import make_detector
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.hypotheses import geometry_rescue
from agbot_lite.rows.joint import fit_rows
from agbot_lite.rows.plant_score import plant_weights, row_confidence, running_sums
from agbot_lite.rows.plausible import ground_spacing_grows
from agbot_lite.rows.synthetic import perspective_weights, row_field

H, W = 240, 320


def perspective_rows(d_bottom: float, horizon: float = -60.0, row_width: float = 0.5):
    """Plant weights (H, W) of straight rows through one vanishing point ``(160, horizon)``
    and the true ``c``, ``d`` coefficients (:func:`perspective_weights`)."""
    return perspective_weights(H, W, d_bottom=d_bottom, horizon=horizon, row_width=row_width)


@pytest.mark.parametrize("d_bottom", [150.0, 160.0])
def test_whole_windows_keep_the_spacing_where_rows_leave_the_image(d_bottom):
    # rows +-1 reach the image border at the bottom: their plants and windows are cut
    # there, so a clipped window's centroid lies inwards and the fitted spacing shrinks
    weights, c_true, d_true = perspective_rows(d_bottom)
    y = np.arange(H - 1, -1, -2)[::-1]
    s0, s1 = running_sums(weights[y])
    start = dict(centre=c_true + [0.0, 3.0], spacing=d_true * [1.0, 0.97])
    errors = {}
    for whole in (False, True):
        fit = fit_rows(s0, s1, rows_y=y, image_shape=(H, W), whole_windows=whole, **start)
        errors[whole] = (np.polyval(fit.spacing, H - 1) / np.polyval(d_true, H - 1)) - 1
        # the centre row, far from the border, is right either way
        assert abs(np.polyval(fit.centre, H - 1) - 160.0) < 1.0
    assert errors[False] < -0.02  # the clipped windows' bias, 3-6 % of the spacing
    assert abs(errors[True]) < 0.005


def test_whole_windows_change_nothing_away_from_the_border():
    image, truth = row_field(spacing=50.0, row_width=10.0, seed=3)
    s0, s1 = running_sums(plant_weights(image))
    y = np.arange(H)
    start = dict(centre=np.array([0.0, 160.0 + truth.offset[0] + 2.0]),
                 spacing=np.array([0.0, 49.0]))
    a = fit_rows(s0, s1, rows_y=y, image_shape=(H, W), ks=(-1, 0, 1), **start)
    b = fit_rows(s0, s1, rows_y=y, image_shape=(H, W), ks=(-1, 0, 1), whole_windows=True,
                 **start)
    np.testing.assert_allclose(a.centre, b.centre, atol=1e-9)
    np.testing.assert_allclose(a.spacing, b.spacing, atol=1e-9)


def line_rows(x_bottom: tuple[float, float, float], x_top: tuple[float, float, float]):
    return [RowCurve(np.array([(b - t) / (H - 1), t]), 0.0, H - 1.0, 100)
            for b, t in zip(x_bottom, x_top, strict=True)]


def test_spacing_growing_upwards_is_flagged():
    # rows converging towards the top (a vanishing point above) are possible, rows
    # diverging towards it are not
    assert not ground_spacing_grows(line_rows((60, 160, 260), (130, 160, 190)), (H, W))
    assert ground_spacing_grows(line_rows((130, 160, 190), (60, 160, 260)), (H, W))
    assert not ground_spacing_grows(line_rows((60, 160, 260), (60, 160, 260)), (H, W))
    # parallel up to a fraction of a pixel (a top view, a distant horizon) is not flagged
    assert not ground_spacing_grows(line_rows((60, 160, 260), (59.8, 160, 260.2)), (H, W))


@pytest.fixture(scope="module")
def field():
    weights, c_true, d_true = perspective_rows(110.0, row_width=0.2)
    rgb = np.where(weights[..., None] > 0, [60, 135, 45], [125, 95, 70]).astype(np.uint8)
    return rgb, plant_weights(rgb)


def true_columns(rows: list[RowCurve]) -> np.ndarray:
    return rows_to_columns(rows, H, W)


def test_rescue_replaces_rows_between_the_plants(field):
    rgb, weights = field
    det = make_detector("carolif")
    # the true rows at the bottom are 50, 160, 270; these lie half a spacing beside them
    wrong = line_rows((105, 215, 325), (144, 174, 204))
    score = row_confidence(weights, wrong)
    assert score < det.min_confidence
    rows, confidence = geometry_rescue(det, wrong, score, weights, {})
    cols = true_columns(rows)
    assert confidence > 0.5 and confidence == pytest.approx(row_confidence(weights, rows))
    np.testing.assert_allclose(cols[-1], [50.0, 160.0, 270.0], atol=3.0)
    # rows the plants follow are kept as they are (no geometry search)
    good = line_rows((50, 160, 270), (143, 160, 177))
    timings: dict = {}
    kept, _ = geometry_rescue(det, good, None, weights, timings)
    assert kept == good and "rescue" not in timings


def test_rescue_replaces_rows_whose_spacing_grows_upwards(field):
    rgb, weights = field
    det = make_detector("carolif")
    # on the plants at the bottom, but diverging towards the top
    wrong = line_rows((50, 160, 270), (20, 160, 300))
    score = row_confidence(weights, wrong)
    assert score >= det.min_confidence  # the gate alone would keep them
    rows, _ = geometry_rescue(det, wrong, score, weights, {})
    cols = true_columns(rows)
    assert abs((cols[0, 2] - cols[0, 0]) / 2 - 110.0 * 60 / 299) < 3.0  # converging again


def test_noise_still_gives_no_rows_with_the_rescue():
    # no row pattern at all: the rescue's geometry finds nothing that passes the gate
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    # (without the plant-structure gate, which stops pixel noise before any fit or rescue)
    det = make_detector("carolif", min_structure=0.0)
    result = det.detect(rgb)
    assert "rescue" in result.timings  # the rescue ran, and found nothing either
    assert result.rows == () and result.reason


def test_the_straight_crbd_setting_finds_the_rows_of_a_synthetic_frame(field):
    rgb, _ = field
    image, truth = row_field(spacing=60.0, row_width=10.0, seed=1)
    result = make_detector("carolif").detect(image)
    assert crda(rows_to_columns(result.rows, *result.image_shape), truth) > 0.9
    # and of the perspective frame: three rows on the plants, straight lines
    result = make_detector("carolif").detect(rgb)
    cols = rows_to_columns(result.rows, H, W)
    np.testing.assert_allclose(cols[-1], [50.0, 160.0, 270.0], atol=3.0)
    assert all(len(r.coef) == 2 for r in result.rows)



def _horizon_of(joint) -> float:
    return float(-joint.spacing[1] / joint.spacing[0])  # d(y) = 0 at the vanishing point


@pytest.mark.parametrize("blurred", [False, True])
def test_a_spacing_floor_keeps_the_far_rows_from_setting_the_vanishing_point(blurred):
    # eq. 3d.6: residuals in row spacings, but of at least spacing_floor pixels.  Near the
    # horizon the rows blur into one band (here: the top 60 image rows are one blob centred
    # on the middle row), whose windows pull the outer rows inwards; weighted by 1 / d, a
    # few pixels there outweigh the whole near field and pull the vanishing point down
    weights, c_true, d_true = perspective_weights(H, W, d_bottom=110.0, horizon=-20.0,
                                                  row_width=0.3, band_rows=60 if blurred else 0)
    ys = np.arange(H - 1, -1, -6)[::-1]
    s0, s1 = running_sums(weights[ys])
    start = dict(centre=c_true + [0.0, 2.0], spacing=d_true * [1.0, 0.97])
    error = {}
    for floor in (2.0, 32.0):
        joint = fit_rows(s0, s1, rows_y=ys, image_shape=(H, W), whole_windows=True,
                         spacing_floor=floor, **start)
        error[floor] = abs(_horizon_of(joint) + 20.0)
    if blurred:
        assert error[2.0] > 4.0  # 5 px: the far blob sets the horizon
        assert error[32.0] < 0.5 * error[2.0]
    else:  # plants on the rows everywhere: the floor costs nothing
        assert error[2.0] < 0.5 and error[32.0] < 0.5


def test_a_floor_below_every_spacing_is_the_plain_fit():
    # the rows of this frame are at least 8.5 px apart (the top image row): a floor below
    # that changes no weight, one above it does
    weights, c_true, d_true = perspective_rows(110.0, horizon=-20.0)
    assert 8.0 < np.polyval(d_true, 0.0) < 9.0
    s0, s1 = running_sums(weights)
    start = dict(centre=c_true + [0.0, 2.0], spacing=d_true * [1.0, 0.97])
    plain = fit_rows(s0, s1, **start)
    for floor in (0.5, 8.0):
        same = fit_rows(s0, s1, spacing_floor=floor, **start)
        np.testing.assert_array_equal(same.spacing, plain.spacing)
        np.testing.assert_array_equal(same.centre, plain.centre)
    assert not np.array_equal(fit_rows(s0, s1, spacing_floor=12.0, **start).spacing,
                              plain.spacing)


@pytest.mark.parametrize("floor", [0, -3.0, float("nan"), float("inf"), "32", None])
def test_fit_rows_refuses_a_bad_spacing_floor(floor):
    weights, c_true, d_true = perspective_rows(110.0)
    s0, s1 = running_sums(weights)
    with pytest.raises(ValueError, match=r"fit_rows: spacing_floor must be a finite number > 0"):
        fit_rows(s0, s1, c_true, d_true, spacing_floor=floor)


def test_the_straight_crbd_setting_has_the_spacing_floor():
    assert make_detector("carolif").joint_options["spacing_floor"] == 32.0
    assert "spacing_floor" not in (make_detector("carolif-curved").joint_options or {})

@pytest.mark.parametrize("options, message", [
    ({"whole_window": True},
     "keys from fractions, row_step, spacing_floor, tukey, whole_windows.*'whole_window'"),
    ({"ks": (0,)}, "not 'ks'"),  # the detector relies on rows -2..2
    ([("whole_windows", True)], "None or a dict"),
    ({"fractions": "abc"}, "'fractions' is a non-empty tuple"),
    ({"fractions": ()}, "'fractions' is a non-empty tuple"),
    ({"fractions": (0.3, 1.5)}, "'fractions' is a non-empty tuple"),
    ({"tukey": -5}, "'tukey' is a finite number > 0"),
    ({"row_step": 0}, "'row_step' is an integer >= 1"),
    ({"whole_windows": "no"}, "'whole_windows' is True or False"),
    ({"spacing_floor": 0}, "'spacing_floor' is a finite number > 0"),
    ({"spacing_floor": float("nan")}, "'spacing_floor' is a finite number > 0"),
])
def test_joint_options_are_checked(options, message):
    with pytest.raises(ValueError, match=f"Carolif: joint_options must be .*{message}"):
        Carolif(refine=True, joint_options=options)


def test_rescue_belongs_to_the_refinement():
    with pytest.raises(ValueError, match="geometry_rescue"):
        Carolif(refine=True, geometry_rescue="yes")
    # the thesis's steps alone (refine=False) have no joint model to restart
    with pytest.raises(ValueError, match="geometry_rescue=True needs refine=True"):
        make_detector("carolif", refine=False)
    assert not make_detector("carolif", refine=False, geometry_rescue=False,
                             row_relax=None).refine


@pytest.mark.parametrize("value", [0, -6, 2.5, True, "6", None])
def test_refine_row_step_is_checked(value):
    with pytest.raises(ValueError, match=r"Carolif: refine_row_step must be an integer >= 1 "
                                         r"\(image rows\), got"):
        Carolif(refine=True, refine_row_step=value)


@pytest.mark.parametrize("step", [2, 6])
def test_refine_row_step_is_the_refinements_row_step(field, step):
    # the detector's rows are the joint refinement of its seed rows on every step-th image
    # row (bottom included); the sums it keeps for the retries hold exactly those rows
    from agbot_lite.rows.refine import refine_rows, refine_sums

    rgb, _ = field
    det = make_detector("carolif", refine_row_step=step, geometry_rescue=False)
    frame: dict = {}
    result = det._detect(rgb, "rgb", frame)
    weights = plant_weights(rgb)
    sums = frame["sums" if step == 2 else ("sums", step)]
    np.testing.assert_array_equal(sums[0], weights[(H - 1) % step::step])
    assert sums[0].shape[0] == len(range(H - 1, -1, -step))
    expected = refine_rows(rgb, list(result.seed_rows), weights=weights,
                           sums=refine_sums(weights, step), row_step=step,
                           joint_degrees=(1, 1), relax=det.row_relax,
                           relax_fractions=det.relax_fractions,
                           joint_options=det.joint_options)
    got = rows_to_columns(result.rows, H, W)
    np.testing.assert_array_equal(got, rows_to_columns(expected, H, W))
    other = refine_rows(rgb, list(result.seed_rows), weights=weights,
                        sums=refine_sums(weights, 8 - step), row_step=8 - step,
                        joint_degrees=(1, 1), relax=det.row_relax,
                        relax_fractions=det.relax_fractions,
                        joint_options=det.joint_options)
    assert not np.array_equal(got, rows_to_columns(other, H, W))  # the step matters


def test_only_the_straight_crbd_setting_observes_fewer_rows(field):
    # the curved option keeps every second row (its outputs stay as they were)
    assert make_detector("carolif").refine_row_step == 6
    assert make_detector("carolif-curved").refine_row_step == 2
    rgb, _ = field
    result = make_detector("carolif").detect(rgb)
    np.testing.assert_allclose(rows_to_columns(result.rows, H, W)[-1], [50.0, 160.0, 270.0],
                               atol=3.0)


@pytest.mark.parametrize("bad, name", [
    (dict(height=8), "height"), (dict(width=10.5), "width"), (dict(d_bottom=0.0), "d_bottom"),
    (dict(horizon=10.0), "horizon"), (dict(row_width=1.0), "row_width"),
    (dict(band_rows=240), "band_rows"), (dict(band_rows=2.5), "band_rows"),
])
def test_perspective_weights_refuses_bad_arguments(bad, name):
    with pytest.raises(ValueError, match=rf"perspective_weights: {name} must be"):
        perspective_weights(**bad)


def test_perspective_weights_rows_meet_at_the_horizon_and_the_band_is_blurred():
    weights, centre, spacing = perspective_weights(band_rows=50)
    assert np.polyval(spacing, -20.0) == pytest.approx(0.0, abs=1e-9)
    assert np.polyval(spacing, H - 1.0) == pytest.approx(110.0)
    bottom = weights[H - 1]
    for k in (-1, 0, 1):  # plants on the rows, soil half-way between them
        assert bottom[int(round(160 + k * 110))] == 1.0
        assert bottom[int(round(160 + (k + 0.5) * 110)) % W] == 0.0
    band = weights[:50]
    assert ((band > 0) & (band < 1)).mean() > 0.9  # a soft band, no rows in it
    assert np.argmax(band[10]) == 160


@pytest.mark.parametrize("bad, name", [
    (dict(tilt=float("nan")), "tilt"), (dict(offset=float("inf")), "offset"),
    (dict(bend=float("nan")), "bend"), (dict(spacing=float("nan")), "spacing"),
    (dict(spacing="60"), "spacing"), (dict(row_width=0.0), "row_width"),
    (dict(row_width=-5.0), "row_width"), (dict(weeds=1.5), "weeds"), (dict(weeds=-1), "weeds"),
    (dict(height=100.0), "height"), (dict(height=True), "height"), (dict(width=8), "width"),
    (dict(gaps="no"), "gaps"), (dict(seed=-1), "seed"),
])
def test_row_field_names_a_bad_argument(bad, name):
    # a NaN tilt, offset or bend painted no row and failed in CropRowTruth; row_width <= 0
    # gave a field of bare soil silently; NaN spacing was "cannot convert float NaN to
    # integer", weeds=1.5 and height=100.0 a range() TypeError, gaps='no' removed the gaps
    with pytest.raises(ValueError, match=rf"row_field: {name} must be"):
        row_field(**bad)


@pytest.mark.parametrize("kwargs, match", [
    ({"height": 10**6}, r"row_field: \(width, height\) height must be at most MAX_IMAGE_SIDE"),
    ({"width": 16384, "height": 16384}, r"row_field: \(width, height\) 16384x16384 .* more "
                                         "than MAX_IMAGE_PIXELS"),
    ({"weeds": 10**9}, r"row_field: weeds must be an integer in \[0, 10000\]"),
])
def test_row_field_sizes_and_weeds_have_an_upper_bound(kwargs, match):
    """height=10**6 or 16384x16384 were taken (terabytes, gigabytes), weeds=10**9 drew for
    hours."""
    with pytest.raises(ValueError, match=match):
        row_field(**kwargs)


def test_perspective_weights_size_has_an_upper_bound():
    with pytest.raises(ValueError, match=r"perspective_weights: \(width, height\) width must "
                                         r"be at most MAX_IMAGE_SIDE"):
        perspective_weights(width=10**6)
