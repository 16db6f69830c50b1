"""The geometry retry (rows.camera): a second look through the image's own top view."""

import numpy as np
import pytest

from agbot_lite.rows.benchmark import METHOD_SETTINGS, make_detector
from agbot_lite.rows.camera import geometry_quad, retry_geometry
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.geometry import estimate_geometry
from agbot_lite.rows.plant_score import plant_weights
from agbot_lite.synth.field import render_field


def _score(result, truth) -> float:
    return crda(rows_to_columns(result.rows, *result.image_shape), truth)


def test_geometry_quad_follows_the_rows_the_generator_drew():
    # a camera whose rows are CRBD-like (about 58 px apart at the bottom), straight, no yaw:
    # the quad's sides must lie on the true rows -1.6 and +1.6 at its bottom and top edges
    frame = render_field("easy", 0, row_spacing=0.25)
    truth = frame.truth
    geometry = estimate_geometry(plant_weights(frame.image))
    quad = geometry_quad(geometry, sides=1.6)
    bottom = truth.height - 1
    np.testing.assert_allclose(quad[2:, 1], bottom)
    top = quad[0, 1]
    assert quad[1, 1] == top and truth.first_row <= top < bottom
    # top edge half-way between the horizon (or the image top) and the bottom row
    start = max(0.0, geometry.horizon)
    assert top == pytest.approx(start + 0.5 * (bottom - start))
    for y, (left, right) in ((bottom, (quad[3, 0], quad[2, 0])), (top, (quad[0, 0], quad[1, 0]))):
        row = int(round(y)) - truth.first_row
        want = truth.columns(np.array([-1.6, 1.6]))[row]
        spacing = truth.spacing[row]
        assert abs(left - want[0]) < 0.15 * spacing and abs(right - want[1]) < 0.15 * spacing
    with pytest.raises(ValueError, match="sides"):
        geometry_quad(geometry, sides=0.0)
    with pytest.raises(ValueError, match="top_fraction"):
        geometry_quad(geometry, top_fraction=1.0)


#: The retry threshold of the heading case: its first look's confidence is 0.105 on one
#: CPU and 0.159 on another (HDBSCAN orders equal distances as the CPU's sort does,
#: rows.benchmark.CPU_SPREAD), around the crbd-eval setting of 0.15; 0.2 retries it on both.
HEADING_RETRY_BELOW = 0.2


def test_geometry_retry_recovers_rows_the_fixed_top_view_misses():
    # heading 22 degrees to rows 0.25 m apart: in CRBD's fixed top view the rows tilt out
    # of the slope window and the rows found hardly follow the plants (a low confidence)
    frame = render_field("easy", 0, row_spacing=0.25, yaw_deg=22)
    assert METHOD_SETTINGS["carolif-curved"]["geometry_retry_below"] > 0
    without = make_detector("carolif-curved", geometry_retry_below=0.0,
                            geometry_takeover=None).detect(frame.image)
    assert without.confidence < HEADING_RETRY_BELOW
    assert "geometry_retry" not in without.timings
    assert _score(without, frame.truth) < 0.5
    detector = make_detector("carolif-curved", geometry_retry_below=HEADING_RETRY_BELOW)
    with_retry = detector.detect(frame.image)
    assert with_retry.confidence > without.confidence
    assert _score(with_retry, frame.truth) > 0.9
    assert with_retry.timings["geometry_retry"] > 0
    # the step itself: it keeps the better of the two, and a confident frame is not retried
    again = retry_geometry(detector, without, frame.image)
    assert _score(again, frame.truth) == pytest.approx(_score(with_retry, frame.truth))
    easy = render_field("easy", 1, row_spacing=0.25)
    confident = detector.detect(easy.image)
    assert confident.confidence >= detector.geometry_retry_below
    assert "geometry_retry" not in confident.timings


def test_geometry_retry_keeps_the_first_rows_without_plants_or_better_rows():
    detector = make_detector("carolif-curved")
    soil = np.zeros((240, 320, 3), np.uint8)
    soil[...] = (128, 100, 76)
    first = detector.detect(soil)
    assert first.rows == () and first.reason
    assert retry_geometry(detector, first, soil).rows == ()  # no plants: no geometry
    frame = render_field("easy", 1, row_spacing=0.25)
    good = make_detector("carolif-curved", geometry_retry_below=0.0).detect(frame.image)
    kept = retry_geometry(detector, good, frame.image)
    # a second look is kept only if the plants follow it better
    assert kept.confidence >= good.confidence
    assert "geometry_retry" in kept.timings


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_geometry_retry_below_is_checked(value):
    with pytest.raises(ValueError, match="geometry_retry_below"):
        Carolif(geometry_retry_below=value)


@pytest.mark.parametrize("value", [0.0, -1.0, float("inf")])
def test_geometry_retry_sides_is_checked(value):
    with pytest.raises(ValueError, match="geometry_retry_sides"):
        Carolif(geometry_retry_sides=value)


def test_geometry_retry_finds_rows_with_bare_soil_beside_them(monkeypatch):
    # the frame of the test above (heading 22 degrees, rows 0.25 m apart) with bare soil
    # over the outer 64 columns each side, as a field edge or the zoom-out variant's padding:
    # the plain geometry search locks onto the box of plants (nearly parallel edges, the
    # vanishing point at its search limit) and its top view finds no better rows; the
    # retry's options (candidates in spacing bands, interior maxima only) find the rows
    import agbot_lite.rows.camera as camera

    frame = render_field("easy", 0, row_spacing=0.25, yaw_deg=22)
    image = frame.image.copy()
    image[:, :64] = (128, 100, 76)
    image[:, 256:] = (128, 100, 76)
    assert camera.GEOMETRY_OPTIONS == {"spacing_bands": 3, "interior": True}
    # (the takeover, which would also find these rows, is off: this is the retry's test)
    detector = make_detector("carolif-curved", geometry_takeover=None)
    found = detector.detect(image)
    assert "geometry_retry" in found.timings
    assert _score(found, frame.truth) > 0.5
    monkeypatch.setattr(camera, "GEOMETRY_OPTIONS", {})
    plain = detector.detect(image)
    assert _score(plain, frame.truth) < 0.2
    assert plain.confidence < found.confidence


class _FixedSecondLook(Carolif):
    """A detector whose second look (the retry builds ``type(detector)(**params)``) returns
    a fixed result, so each of the retry's keep conditions can be tested on its own."""

    second = None

    def detect(self, image, order="rgb"):
        return type(self).second

    def _detect(self, image, order, frame):  # (the retry's entry, sharing the first run's frame)
        return type(self).second


def _heading_case():
    frame = render_field("easy", 0, row_spacing=0.25, yaw_deg=22)
    first = make_detector("carolif-curved", geometry_retry_below=0.0,
                          geometry_takeover=None).detect(frame.image)
    # the retry's better look
    good = make_detector("carolif-curved",
                         geometry_retry_below=HEADING_RETRY_BELOW).detect(frame.image)
    assert good.confidence > first.confidence and len(good.rows) >= 2
    fixed = _FixedSecondLook(**make_detector(
        "carolif-curved", geometry_retry_below=HEADING_RETRY_BELOW).get_params())
    return frame, fixed, first, good


def test_a_more_confident_second_look_is_refused_when_implausible_or_a_single_row():
    from dataclasses import replace

    from agbot_lite.rows.plausible import plausible

    frame, detector, first, good = _heading_case()
    # control: the stand-in returning the good rows is kept
    _FixedSecondLook.second = good
    assert retry_geometry(detector, first, frame.image).rows == good.rows
    # the same confidence, but the left row crosses the central one half-way up while the
    # right gap stays open (no vanishing point explains it): refused
    assert len(good.rows) == 3
    left, centre, right = good.rows
    top = 2 * centre.x_at(0.0) - left.x_at(0.0)  # mirrored across the central row at the top
    crossed = replace(left, coef=np.polyfit([0.0, 239.0], [top, left.x_at(239.0)], 1))
    crossing = (crossed, centre, right)
    assert not plausible(list(crossing), frame.image.shape[:2])
    _FixedSecondLook.second = replace(good, rows=crossing)
    assert retry_geometry(detector, first, frame.image).rows == first.rows
    # one row only, however confident: refused
    _FixedSecondLook.second = replace(good, rows=good.rows[:1])
    assert retry_geometry(detector, first, frame.image).rows == first.rows
    # as confident as the first look, not more: refused
    _FixedSecondLook.second = replace(good, confidence=first.confidence)
    assert retry_geometry(detector, first, frame.image).rows == first.rows


def test_a_quad_the_front_end_refuses_keeps_the_first_look(monkeypatch):
    import agbot_lite.rows.camera as camera

    frame, detector, first, _ = _heading_case()
    degenerate = np.array([[100.0, 100.0], [100.0, 100.0], [200.0, 239.0], [50.0, 239.0]])
    monkeypatch.setattr(camera, "geometry_quad", lambda geometry, sides: degenerate)
    with pytest.raises(ValueError):
        Carolif(boundary_points=degenerate)
    kept = retry_geometry(detector, first, frame.image)
    assert kept.rows == first.rows and "geometry_retry" in kept.timings


def test_retry_view_is_the_quad_and_row_distance_the_retry_uses():
    from agbot_lite.rows.camera import GEOMETRY_OPTIONS, retry_view

    frame = render_field("easy", 0, row_spacing=0.25, yaw_deg=22)
    detector = make_detector("carolif-curved")
    weights = plant_weights(frame.image)
    geometry, quad, row_distance = retry_view(detector, weights)
    same = estimate_geometry(weights, **GEOMETRY_OPTIONS)
    np.testing.assert_array_equal(quad, geometry_quad(same, detector.geometry_retry_sides))
    assert row_distance == pytest.approx((detector.top_view_size[0] - 1)
                                         / (2 * detector.geometry_retry_sides))
    assert retry_view(detector, np.zeros_like(weights)) == (None, None, None)
