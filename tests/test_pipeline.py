"""The whole-robot pipeline: helpers, stages on a clean pass, and the faulty-camera ablation."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.ablation import ablation, measure
from agbot_lite.classifiers import ThesisConfusionClassifier
from agbot_lite.evidence import MassFunction
from agbot_lite.evidence.discount import discount
from agbot_lite.fuzzy.box_confidence import box_confidence_system
from agbot_lite.pipeline import HERBICIDES, Pipeline, box_iou, ground_homography, map_box
from agbot_lite.synth.field import project_ground
from agbot_lite.synth.scenario import ScenarioConfig, simulate
from agbot_lite.vision.homography import apply_homography


def test_discount_moves_mass_to_theta():
    m = MassFunction("ABC", {"A": 0.7, "B": 0.2, "C": 0.1})
    d = discount(m, 0.6)
    assert d["A"] == pytest.approx(0.42) and d["ABC"] == pytest.approx(0.4)
    assert discount(m, 1.0).allclose(m)
    assert discount(m, 0.0)["ABC"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="discount"):
        discount(m, 1.5)


def test_box_helpers():
    assert box_iou((0, 0, 10, 10), (0, 0, 10, 10)) == pytest.approx(1.0)
    assert box_iou((0, 0, 10, 10), (20, 20, 30, 30)) == 0.0
    assert box_iou((0, 0, 10, 10), (5, 0, 15, 10)) == pytest.approx(1 / 3)
    assert map_box((1, 2, 3, 4), np.eye(3)) == pytest.approx((1, 2, 3, 4))


def test_ground_homography_maps_ground_points_between_cameras():
    sc = ScenarioConfig()
    from agbot_lite.synth.field import FieldParams
    from agbot_lite.synth.scenario import _camera_pose

    base = FieldParams()
    left, centre = (_camera_pose(base, spec, 0.0, 3.0, None, 0.0) for spec in sc.rig[:2])
    H = ground_homography(left, centre, sc.zone)
    X, Y = np.array([0.3, -0.2, 0.1]), 3.0 + np.array([1.0, 1.3, 1.6])
    mapped = apply_homography(H, project_ground(left, X, Y))
    assert np.abs(mapped - project_ground(centre, X, Y)).max() < 0.5
    for zone in ((1.7, 0.9), (0.0, 1.7), (np.nan, 1.7)):  # (far, near) was accepted
        with pytest.raises(ValueError, match="0 < near < far"):
            ground_homography(left, centre, zone)
    # strings passed float() and failed in numpy's 'add'; True was a near edge of 1 m
    for zone in (("0.9", "1.7"), (True, 1.7), (0.9,), 1.7):
        with pytest.raises(ValueError, match="zone must be \\(near, far\\) metres"):
            ground_homography(left, centre, zone)
    np.testing.assert_allclose(ground_homography(left, centre, np.array(sc.zone)), H)


@pytest.mark.parametrize("spacing", ["0.75", True, None])
def test_mounting_calibration_names_a_row_spacing_that_is_not_a_number(spacing):
    """"0.75" and None were numpy's 'ufunc isfinite not supported'; True was 1 m."""
    from agbot_lite.pipeline import boundary_points_from_mounting

    with pytest.raises(ValueError, match="row_spacing must be a finite distance > 0 m"):
        boundary_points_from_mounting(_nominal_centre(), spacing)


def _nominal_centre(y0: float = 0.0):
    from agbot_lite.synth.field import FieldParams
    from agbot_lite.synth.scenario import _camera_pose

    base = FieldParams(width=320, height=240, focal_px=290.0)
    return _camera_pose(base, ScenarioConfig().rig[1], 0.0, y0, None, 0.0)


def test_mounting_calibration_equals_the_old_row_truth_quad():
    """The quad from the camera model and the planted spacing is the one the pipeline used to
    read from the simulator's row truth of the nominal pose (same rows, same image rows), so
    the decisions did not change when the truth read went (see the issue-16 note)."""
    from agbot_lite.pipeline import boundary_points_from_mounting
    from agbot_lite.synth.field import row_truth
    from agbot_lite.vision.homography import boundary_points_from_truth

    nominal = _nominal_centre()
    truth = row_truth(nominal)
    ok = np.flatnonzero(truth.spacing < 0.44 * truth.width)
    bottom = int(truth.first_row + ok[-1])
    top = int(truth.first_row + max(10, (bottom - truth.first_row) // 6))
    expected = boundary_points_from_truth(truth, top_row=top, bottom_row=bottom)
    points, y_ref = boundary_points_from_mounting(nominal, nominal.row_spacing)
    assert y_ref == bottom
    np.testing.assert_allclose(points, expected, atol=1e-6)


def test_calibration_reads_the_mounting_not_the_field():
    """Field truth the robot cannot know (row pattern offset, curvature) must not move the
    quad; the robot's own settings (row spacing, camera pose) must."""
    from agbot_lite.pipeline import boundary_points_from_mounting

    nominal = _nominal_centre()
    points, y_ref = boundary_points_from_mounting(nominal, 0.75)
    moved = nominal.replace(lateral_offset=0.3, curvature=0.05, row_spacing=0.5)
    again, y_again = boundary_points_from_mounting(moved, 0.75)
    np.testing.assert_array_equal(points, again)
    assert y_again == y_ref
    wider, _ = boundary_points_from_mounting(nominal, 0.9)
    assert wider[1, 0] - wider[0, 0] > points[1, 0] - points[0, 0]
    tilted, _ = boundary_points_from_mounting(nominal.replace(pitch_deg=40.0), 0.75)
    assert not np.allclose(tilted, points)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="row_spacing"):
            boundary_points_from_mounting(nominal, bad)
    with pytest.raises(ValueError, match="do not fit"):
        boundary_points_from_mounting(nominal, 50.0)


def test_pipeline_setup_ignores_the_simulated_field():
    """A scenario whose nominal poses carry a different (unknowable) field gives the same
    top-view calibration: ``_setup`` reads only the cameras' mounting."""
    import dataclasses

    sc = simulate(n_frames=1, fault="none", seed=0)
    views = tuple(dataclasses.replace(v, nominal=v.nominal.replace(lateral_offset=0.25,
                                                                   curvature=0.04))
                  for v in sc.frames[0].views)
    odd = dataclasses.replace(sc, frames=(dataclasses.replace(sc.frames[0], views=views),))
    a, b = Pipeline(), Pipeline()
    a._setup(sc)
    b._setup(odd)
    np.testing.assert_array_equal(a.carolif.boundary_points, b.carolif.boundary_points)
    assert a.y_ref == b.y_ref
    with pytest.raises(ValueError, match="row_spacing"):
        Pipeline(row_spacing=0)


def test_fuzzy_confidence_orders_agreement():
    system = box_confidence_system()
    c = system.compute_many({"IoU_overlap": np.array([80.0, 40.0, 5.0]),
                             "Size_ratio": np.array([100.0, 100.0, 100.0])})
    assert c[0] > 70 and c[0] > c[1] > c[2] and c[2] < 30


@pytest.fixture(scope="module")
def clean_run():
    sc = simulate(n_frames=16, fault="none", seed=2)
    return Pipeline(ts=4).run(sc)


def test_clean_pass_rows_detection_and_spray(clean_run):
    m = measure(clean_run)
    assert m.weed_pairs > 5
    assert m.rows.detected_share > 0.9
    assert m.rows.steering_m < 0.05  # lateral offset within 5 cm
    for cam in ("left", "centre", "right"):
        assert m.detection[cam]["recall"] > 0.8 and m.detection[cam]["precision"] > 0.8
    best = m.configs["space+time"]
    assert best.species_accuracy > 0.85
    assert best.herbicide_use < 1.0  # far less than blanket spraying
    # every stage's output is kept
    fr = clean_run.frames[-1]
    assert len(fr.detections) == 3 and len(fr.evidence) == 3 and len(fr.timed) == 3
    assert set(fr.spray) <= {None, *HERBICIDES.values()}
    assert HERBICIDES["pigweed"].startswith("pigweed herbicide")  # named, not just a tank


def test_bad_pipeline_arguments():
    with pytest.raises(ValueError, match="ts"):
        Pipeline(ts=0)
    with pytest.raises(ValueError, match="main configuration"):
        Pipeline(main="magic")
    for seed in (-1, 2.5):  # failed later inside NumPy's generator
        with pytest.raises(ValueError, match="Pipeline: seed must be an integer"):
            Pipeline(seed=seed)


@pytest.mark.parametrize("classifier", ["cnn", 3, ThesisConfusionClassifier.predict_proba])
def test_a_classifier_without_predict_proba_is_refused_at_construction(classifier):
    # "cnn" failed with an AttributeError only after the whole simulation had run
    with pytest.raises(TypeError, match=r"Pipeline: classifier must be None or an object with "
                                        r"predict_proba\(view, boxes, rng\)"):
        Pipeline(classifier=classifier)


@pytest.mark.parametrize("faults", [
    (),                    # was a StopIteration from the empty run dict
    "none",                # ran the faults 'n', 'o', ...: "unknown fault 'n'"
    ("none", "fualty"),    # the typo failed only after the first scenario had run
    ("none", "none"),      # ran twice, one column in the table
    None,
])
def test_ablation_checks_its_faults_before_running(faults, monkeypatch):
    import agbot_lite.ablation as module

    def no_run(*args, **kwargs):
        raise AssertionError("a scenario ran before the faults were checked")

    monkeypatch.setattr(module, "run_scenario", no_run)
    with pytest.raises(ValueError, match=r"ablation: faults must be a non-empty sequence of "
                                         r"distinct names from \['none', 'faulty'"):
        ablation(faults, n_frames=3)


@pytest.mark.parametrize("settings, match", [
    ({"classifier": "cnn"}, "Pipeline: classifier must be None or an object"),
    ({"ts": 0}, "Pipeline: ts must be an integer"),
    ({"seed": 2.5}, "ScenarioConfig: seed must be an integer"),
])
def test_ablation_checks_the_pipeline_before_simulating(settings, match, monkeypatch):
    # the Pipeline was built after simulate: classifier="cnn" or ts=0 failed only once the
    # whole first scenario had been rendered (minutes with the default 60 frames)
    import agbot_lite.ablation as module

    def no_simulation(*args, **kwargs):
        raise AssertionError("the scenario was simulated before the pipeline was checked")

    monkeypatch.setattr(module, "simulate", no_simulation)
    with pytest.raises((TypeError, ValueError), match=match):
        ablation(("none",), n_frames=3, **settings)


def test_measure_names_a_scenario_passed_for_its_run():
    """A Scenario (not yet run) was an AttributeError: 'Scenario' object has no 'truth'."""
    with pytest.raises(TypeError, match=r"measure: run must be a PipelineRun .*got Scenario"):
        measure(simulate(n_frames=1, fault="none", seed=0))


@pytest.fixture(scope="module")
def faulty_runs():
    """The faulty-camera pass on seeds 0 and 1 (60 frames each), with the default shake."""
    return [Pipeline(ts=4, seed=seed).run(simulate(n_frames=60, fault="faulty", seed=seed))
            for seed in (0, 1)]


def test_row_tracker_smooths_the_shake(faulty_runs):
    """The boom shakes (pitch/roll/yaw jitter, sway, bumps) and frames drop: the raw
    CAROLIF row column jumps with every shake, the Kalman-tracked one stays closer to the
    steady truth, in pixels and as a steering offset (pooled over seeds 0 and 1)."""
    rows = [f.rows for run in faulty_runs for f in run.frames]
    raw_px = np.nanmean(np.abs([r.measured_px - r.truth_px for r in rows]))
    trk_px = np.nanmean(np.abs([r.tracked_px - r.truth_px for r in rows]))
    raw_m = np.nanmean(np.abs([r.raw_offset_m - r.truth_m for r in rows]))
    trk_m = np.nanmean(np.abs([r.offset_m - r.truth_m for r in rows]))
    assert trk_px < 0.85 * raw_px
    assert trk_m < 0.85 * raw_m
    assert trk_m < 0.03  # and still within 3 cm of the vehicle's true offset
    # without the shake, the tracker has nothing to remove: the two are close
    calm = Pipeline(ts=4).run(simulate(n_frames=30, fault="none", seed=0, shake_deg=(0, 0, 0),
                                       sway_m=0.0, bump_prob=0.0))
    m = measure(calm).rows
    assert abs(m.steering_m - m.steering_raw_m) < 0.3 * (raw_m - trk_m)


def test_space_time_fusion_beats_raw_camera_and_dempster_with_a_faulty_camera(faulty_runs):
    """Acceptance of issue 8: on the faulty-camera scenario (fixed seeds 0 and 1, pooled so
    that about 100 weed frames decide), time + space fusion is right on a clearly larger
    share of frames than the raw single camera and than plain Dempster."""
    decided, truth = {}, []
    for run in faulty_runs:
        truth.append(run.truth())
        for k in ("raw left", "raw centre", "raw right", "dempster", "space+time"):
            decided.setdefault(k, []).append(run.decisions(k))
    truth = np.concatenate(truth)
    has = truth >= 0
    assert has.sum() > 80
    acc = {k: float(np.mean(np.concatenate(v)[has] == truth[has])) for k, v in decided.items()}
    assert acc["raw right"] < 0.5  # the faulty camera alone is mostly wrong
    single = np.mean([acc["raw left"], acc["raw centre"], acc["raw right"]])
    assert acc["space+time"] >= single + 0.15
    assert acc["space+time"] >= acc["raw centre"] + 0.08  # the best single camera
    assert acc["space+time"] >= acc["dempster"] + 0.04


@pytest.mark.parametrize("kwargs, name", [
    # a herbicide missing for a species was a bare KeyError at the first pigweed mid-run
    ({"herbicides": {"cocklebur": "tank A"}}, "herbicides"),
    ({"herbicides": {**HERBICIDES, "pigweed": 3}}, "herbicides"),
    # precision 5.0 was accepted and failed (as EvidenceError) only once a weed was seen
    ({"precision": {"cocklebur": 5.0, "pigweed": 1.0, "ragweed": 1.0}}, "precision"),
    ({"recall": {"cocklebur": 0.9, "pigweed": float("nan"), "ragweed": 0.9}}, "recall"),
    ({"recall": {"cocklebur": 0.9, "pigweed": 0.9}}, "recall"),
    ({"precision": {"cocklebur": 0.9, "pigweed": 0.9, "ragweed": 0.9, "oats": 0.9}},
     "precision"),
    # min_area > max_area dropped every blob: the sprayer never opened, without a word
    ({"min_area": 5000, "max_area": 10}, "max_area"),
])
def test_pipeline_per_species_and_area_arguments_are_checked_at_construction(kwargs, name):
    with pytest.raises(ValueError, match=f"Pipeline: {name} must be"):
        Pipeline(**kwargs)


def test_pipeline_accepts_complete_per_species_arguments():
    p = Pipeline(herbicides={**HERBICIDES, "thistle": "tank D"},
                 precision={"cocklebur": 1.0, "pigweed": 0.0, "ragweed": 0.5},
                 min_area=30, max_area=30)
    assert p.herbicides["thistle"] == "tank D" and p.precision["pigweed"] == 0.0


class _FixedOutput:
    """A user classifier returning ``make(n_boxes)``."""

    def __init__(self, make):
        self.make = make

    def predict_proba(self, view, boxes, rng):
        return self.make(len(boxes))


@pytest.mark.parametrize("make, what", [
    (lambda n: np.array([[0.9, 0.05, 0.05]]), r"shape \(n_boxes, n_species\).*got shape \(1, 3\)"),
    (lambda n: np.full((n, 2), 0.5), r"shape \(n_boxes, n_species\).*got shape \(\d+, 2\)"),
    (lambda n: np.full((n, 3), np.nan), "finite probabilities in \\[0, 1\\]"),
    (lambda n: np.full((n, 3), 2.0), "finite probabilities in \\[0, 1\\]"),
])
def test_classifier_output_shape_and_range_are_checked(make, what):
    """(1, 3) was broadcast to every box silently; (n, 2) a NumPy broadcast error."""
    sc = simulate(n_frames=1, fault="none", seed=1, lost_prob=0.0)
    p = Pipeline(classifier=_FixedOutput(make))
    p._setup(sc)
    view = max(sc.frames[0].views, key=lambda v: len(v.truth_boxes))
    assert len(view.truth_boxes) >= 2
    with pytest.raises(ValueError, match="_FixedOutput.predict_proba must return " + what):
        p.detect_weeds(view, 0.0, sc.config.zone, sc.config.sections)
