"""Confidence from two cameras' boxes: inputs, IoU-term calibration, the §7.5 scenarios."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.fuzzy.bb_fusion import bb_fusion_system, calibrate_iou_terms, confidence_inputs
from agbot_lite.fuzzy.detection_cases import case_boxes, case_table, evaluate_cases
from agbot_lite.synth.two_camera_boxes import synthetic_rig

pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional:DeprecationWarning")


def test_synthetic_rig_gives_its_target_ious():
    rig = synthetic_rig()
    for name, (left, right) in rig.boxes.items():
        inputs = confidence_inputs(left, right, rig.H)
        assert inputs["IoU_overlap"] == pytest.approx(rig.targets[name], abs=1e-6)


def test_inputs_from_boxes():
    H = np.array([[1, 0, -300], [0, 1, 0], [0, 0, 1.0]])
    inputs = confidence_inputs((400, 100, 600, 300), (100, 150, 300, 350), H)
    assert inputs["RightCam_y"] == 250 and inputs["LeftCam_y"] == 200
    assert inputs["IoU_overlap"] == pytest.approx(100 * 150 / 250)


def _check_order(results):
    high, ok, low = (results[k].confidence for k in ("High", "OK", "Low"))
    assert high > ok > low
    assert 70 <= high <= 100
    assert [f.index for f in results["High"].explanation.fired][0] == 4  # R4 leads (too close)
    assert results["OK"].explanation.fired[0].index == 20
    assert results["Low"].explanation.fired[0].index in (14, 15, 16)


def test_scenarios_on_the_synthetic_rig():
    rig = synthetic_rig()
    boxes = case_boxes(*rig.boxes["tooclose"], wrong=rig.boxes["med"])
    results = evaluate_cases(boxes, rig.H, bb_fusion_system())
    _check_order(results)
    # the limitation: both boxes wrong but consistent -> still confident
    assert results["Both wrong"].confidence > 70
    assert "Both wrong" in case_table(results)


def test_calibrating_iou_terms_moves_only_the_centres():
    system = calibrate_iou_terms(bb_fusion_system(), {"too_close": 7.0})
    mf = system.variable("IoU_overlap").term("too_close")
    assert mf.params == (1.5, 7.0)
    assert system.variable("IoU_overlap").term("close").params == (3.0, 15.0)
    with pytest.raises(ValueError, match="outside"):
        calibrate_iou_terms(bb_fusion_system(), {"far": 70.0})
    with pytest.raises(KeyError):
        calibrate_iou_terms(bb_fusion_system(), {"nearby": 3.0})


def test_scenarios_on_the_rig_images(shared):
    """§7.5 on the thesis rig: boxes from the plant detector, H from the checkerboard."""
    from agbot_lite.datasets.two_camera import DISTANCES, THESIS_NAMES
    from agbot_lite.fuzzy.rig import rig_boxes, rig_homography

    H = rig_homography()
    boxes = rig_boxes("center")
    assert list(boxes) == list(DISTANCES)
    measured = {THESIS_NAMES[d]: confidence_inputs(*boxes[d], H)["IoU_overlap"] for d in DISTANCES}
    system = calibrate_iou_terms(bb_fusion_system(), measured)
    results = evaluate_cases(case_boxes(*boxes["tooclose"], wrong=boxes["med"]), H, system)
    _check_order(results)


def test_rig_boxes_refuses_an_unknown_placement():
    """rig_boxes("middle") returned {} (no distance found), as if the rig had no images."""
    from agbot_lite.datasets.two_camera import available_distances
    from agbot_lite.fuzzy.rig import rig_boxes

    for call in (lambda: rig_boxes("middle"), lambda: available_distances("Center")):
        with pytest.raises(ValueError, match="placement must be 'center' or 'corner'"):
            call()
