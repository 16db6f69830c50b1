"""The geometry takeover (rows.camera.take_over_geometry): the image's own geometry rows
replace rows the plants follow clearly worse."""

from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from agbot_lite.rows.benchmark import make_detector
from agbot_lite.rows.camera import TAKEOVER_OPTIONS, take_over_geometry, takeover_rows
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.geometry import estimate_geometries
from agbot_lite.rows.plant_score import plant_weights
from agbot_lite.synth.field import render_field


def _score(result, truth) -> float:
    return crda(rows_to_columns(result.rows, *result.image_shape), truth)


def _dense(seed: int = 3, spacing: float = 0.08):
    # rows 8 cm apart (18 px at the bottom; crop_row_271's are 23 px): in CRBD's fixed top
    # view the clusters find rows on another family, which the plants hardly follow
    return render_field("easy", seed, row_spacing=spacing, plant_size=round(0.35 * spacing, 6))


@cache
def _rescued_case(method: str = "carolif-curved") -> tuple:
    """The first dense frame (rows 8, then 9, then 10 cm apart; seeds 0-29 each) whose first
    look, without the takeover, finds weak wrong rows (confidence in [0.05, 0.15), CRDA below
    0.1) and which the takeover turns into rows at CRDA > 0.9: ``(frame, first look, result)``.

    Which frames do depends on the CPU (HDBSCAN orders equal distances as the CPU's sort
    does, rows.benchmark.CPU_SPREAD): for the curved option seed 0 or 3 of the 8 cm rows; the
    straight method has seed 3 of them on one machine and none with another tie order, but
    9 cm seeds 20 and 25 and 10 cm seed 16 under all three orders of tests/tie_order.
    """
    weak = 0
    for spacing, seed in ((s, k) for s in (0.08, 0.09, 0.1) for k in range(30)):
        frame = _dense(seed, spacing)
        without = make_detector(method, geometry_takeover=None).detect(frame.image)
        if not (0.05 <= without.confidence < 0.15 and _score(without, frame.truth) < 0.1):
            continue
        weak += 1
        found = make_detector(method).detect(frame.image)
        if found.taken_over and _score(found, frame.truth) > 0.9:
            return frame, without, found
    if weak == 0 and method == "carolif":
        pytest.skip("on this CPU the straight method finds no weak rows on any dense frame "
                    "(8-10 cm, seeds 0-29): nothing to take over (rows.benchmark.CPU_SPREAD)")
    raise AssertionError(f"{method}: the takeover rescues none of the {weak} dense frames "
                         "(8-10 cm, seeds 0-29) with weak, wrong first rows")


def test_both_crbd_settings_take_over_at_one_and_a_half():
    for method in ("carolif", "carolif-curved"):
        detector = make_detector(method)
        assert detector.geometry_takeover == 1.5
        assert detector.geometry_takeover_below == 0.15
    assert Carolif().geometry_takeover is None  # off by default


@pytest.mark.parametrize("method", ["carolif", "carolif-curved"])
def test_dense_rows_the_clusters_miss_are_taken_from_the_geometry(method):
    # rows were found (a frame without rows is never taken over), but weak and wrong
    frame, without, found = _rescued_case(method)
    assert "takeover" not in without.timings and not without.taken_over
    assert found.taken_over and found.timings["takeover"] > 0
    assert found.confidence >= 1.5 * without.confidence
    assert _score(found, frame.truth) > 0.9
    assert found.reason == "" and len(found.rows) == 3
    # the rows are the geometry's, left to right, and their confidence is theirs
    rows, confidence = takeover_rows(plant_weights(frame.image))
    assert found.confidence == pytest.approx(confidence)
    for got, want in zip(found.rows, sorted(rows, key=lambda r: r.x_at(239.0)), strict=True):
        np.testing.assert_allclose(got.coef, want.coef)


def test_the_takeover_geometry_is_at_the_true_spacing():
    frame = _dense()
    found = estimate_geometries(plant_weights(frame.image), **TAKEOVER_OPTIONS)
    bottom = frame.truth.height - 1
    assert found[0].spacing_at(bottom) == pytest.approx(frame.truth.spacing[-1], rel=0.05)


def test_rows_not_clearly_better_are_not_taken_over():
    frame = _dense()
    detector = make_detector("carolif", geometry_takeover=None)
    first = detector.detect(frame.image)
    _, confidence = takeover_rows(plant_weights(frame.image))
    assert confidence > 0.15
    strict = make_detector("carolif", geometry_takeover_below=1.0)
    # a first look just above 1 / geometry_takeover of the geometry's confidence: kept
    weak = replace(first, confidence=confidence / 1.5 * 1.01)
    kept = take_over_geometry(strict, weak, frame.image)
    assert kept.rows == weak.rows and kept.confidence == weak.confidence
    assert "takeover" in kept.timings and not kept.taken_over
    # just below: taken over
    taken = take_over_geometry(strict, replace(first, confidence=confidence / 1.5 * 0.99),
                               frame.image)
    assert taken.taken_over and taken.confidence == pytest.approx(confidence)
    assert not np.allclose(taken.columns(), first.columns(), equal_nan=True)
    # a first look at or above geometry_takeover_below is not looked at
    confident = replace(first, confidence=0.15)
    assert take_over_geometry(make_detector("carolif"), confident, frame.image) is confident


def test_each_guard_refuses_on_its_own():
    frame, first, _ = _rescued_case("carolif-curved")
    detector = make_detector("carolif-curved")
    assert take_over_geometry(detector, first, frame.image).taken_over  # control
    # frames without rows (below min_confidence): a field edge or green blobs give the
    # geometry a pattern of nothing, and there is no wrong row family to replace
    rowless = replace(first, confidence=0.049)
    assert take_over_geometry(detector, rowless, frame.image) is rowless
    # a frame the plant-structure gate refused
    noisy = replace(first, structure=0.1)
    assert take_over_geometry(detector, noisy, frame.image) is noisy


def test_implausible_geometry_rows_are_not_taken(monkeypatch):
    import agbot_lite.rows.camera as camera

    frame = _dense()
    first = make_detector("carolif", geometry_takeover=None).detect(frame.image)
    monkeypatch.setattr(camera, "plausible", lambda rows, shape: False)
    assert takeover_rows(plant_weights(frame.image)) == ([], 0.0)
    kept = take_over_geometry(make_detector("carolif"), first, frame.image)
    assert not kept.taken_over and kept.rows == first.rows


def test_a_confident_frame_pays_nothing():
    frame = render_field("easy", 1, row_spacing=0.25)
    result = make_detector("carolif").detect(frame.image)
    assert result.confidence >= 0.15 and "takeover" not in result.timings


def test_noise_and_bare_soil_are_never_taken_over():
    rng = np.random.default_rng(3)
    noise = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    soil = np.zeros((240, 320, 3), np.uint8)
    soil[...] = (128, 100, 76)
    # textured soil: a few pixels (0.15 %) of faint plant weight make a "perfect" pattern
    specks = render_field("easy", seed=3, plant_size=0.0, weed_pressure=0.0).image
    rows, confidence = takeover_rows(plant_weights(specks))
    assert len(rows) == 3 and confidence > 0.5
    for method in ("carolif", "carolif-curved"):
        detector = make_detector(method, geometry_takeover_below=1.0)
        for image in (noise, soil, specks):
            result = detector.detect(image)
            assert result.rows == () and result.reason and not result.taken_over
        # the guard that refuses the specks even with a (made-up) weak first answer: fewer
        # plant points than one cluster needs
        first = replace(make_detector(method, geometry_takeover=None).detect(specks),
                        confidence=0.06)
        assert first.n_points < detector.min_cluster_size
        assert take_over_geometry(detector, first, specks) is first
        enough = replace(first, n_points=detector.min_cluster_size)
        assert take_over_geometry(detector, enough, specks).taken_over
    assert takeover_rows(plant_weights(soil)) == ([], 0.0)


def test_the_retries_second_runs_do_not_take_over(monkeypatch):
    import agbot_lite.rows.camera as camera

    calls = []
    real = camera.take_over_geometry

    def counting(detector, result, *args, **kwargs):
        calls.append(detector.boundary_points)
        return real(detector, result, *args, **kwargs)

    frame, _, _ = _rescued_case("carolif-curved")  # (found before the calls are counted)
    monkeypatch.setattr(camera, "take_over_geometry", counting)
    detector = make_detector("carolif-curved")
    result = detector.detect(frame.image)
    # the first run retried (dense rows, then its own top view), and only it took over
    assert "retry" in result.timings and "geometry_retry" in result.timings
    assert len(calls) == 1 and result.taken_over


@pytest.mark.parametrize("value", [0.5, 0.0, float("nan"), float("inf"), "1.5", True])
def test_geometry_takeover_is_checked(value):
    with pytest.raises(ValueError, match="geometry_takeover"):
        Carolif(geometry_takeover=value)


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), None])
def test_geometry_takeover_below_is_checked(value):
    with pytest.raises(ValueError, match="geometry_takeover_below"):
        Carolif(geometry_takeover_below=value)


def test_crop_row_271_needs_the_wider_search_and_the_strongest_pattern(crbd):
    """crop_row_271 (rows 23 px apart at the bottom): the takeover's options find its rows;
    the retry's (search from 6 % of the width) or the first refined pattern do not."""
    from agbot_lite.datasets.crbd import read_crp, read_image_file

    found = sorted((crbd / "images").glob("crop_row_271*"))
    if not found:
        pytest.skip(f"crop_row_271 is not in {crbd}")
    image = read_image_file(found[0])
    truth = read_crp(next((crbd / "gt").glob("crop_row_271*.crp")))
    weights = plant_weights(image)
    bottom = truth.height - 1

    def bottom_spacing(**options):
        return float(estimate_geometries(weights, **options)[0].spacing_at(bottom))

    assert bottom_spacing(**TAKEOVER_OPTIONS) == pytest.approx(truth.spacing[-1], rel=0.05)
    first_refined = {**TAKEOVER_OPTIONS, "n_results": 1}
    from_six = {**TAKEOVER_OPTIONS, "bottom_spacing": (0.06, 0.5)}
    for options in (first_refined, from_six):
        assert bottom_spacing(**options) > 1.3 * truth.spacing[-1]
    rows, _ = takeover_rows(weights)
    assert crda(rows_to_columns(rows, *image.shape[:2]), truth) > 0.5


def test_frames_without_rows_keep_none():
    # a field edge (soil with one green side) and blobs of green: the detector finds no
    # rows on several, and the geometry would put rows of nothing through them (before the
    # first-run gate, 2-3 of these 12 edges got rows); a frame without rows stays without
    import cv2

    without_rows = 0
    for seed in range(12):
        rng = np.random.default_rng([seed, 11])
        soil = np.clip(np.array([120.0, 95, 75]) + rng.normal(0, 8, (240, 320, 3)), 0, 255)
        x = int(rng.integers(60, 260))
        edge = soil.copy()
        edge[:, :x] = (50, 140, 45)
        blur = cv2.GaussianBlur(rng.normal(size=(240, 320)), (0, 0), 3.0)
        blobs = soil.copy()
        blobs[blur > np.quantile(blur, 0.75)] = (40, 150, 40)
        for image in (edge.astype(np.uint8), blobs.astype(np.uint8)):
            for method in ("carolif", "carolif-curved"):
                first = make_detector(method, geometry_takeover=None).detect(image)
                if first.rows:
                    continue
                without_rows += 1
                full = make_detector(method, geometry_takeover_below=1.0).detect(image)
                assert full.rows == () and not full.taken_over, (seed, method)
    assert without_rows >= 4  # the test needs frames the detector gives no rows
