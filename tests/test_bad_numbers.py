"""Public constructors and generators outside the widgets: a NaN, an infinity or a float
where a count belongs is one ValueError naming the argument (each of these was accepted
silently, or failed later inside numpy, torch or OpenCV with a message naming nothing)."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from agbot_lite.plotting import set_style
from agbot_lite.synth.field import FieldParams
from agbot_lite.synth.toy import render_toy_plants
from agbot_lite.synth.two_camera_boxes import synthetic_rig
from agbot_lite.synth.weeds import split_sizes, write_weed_dataset
from agbot_lite.vision.learned_vegetation import PixelVegetationModel

NAN, INF = float("nan"), float("inf")


def _models():
    from agbot_lite.weeds import models

    return models


def _detect():
    from agbot_lite.weeds import detect

    return detect


def _robustness():
    from agbot_lite.weeds import robustness

    return robustness


def _pipeline():
    from agbot_lite import pipeline

    return pipeline


def _synth_weeds():
    from agbot_lite.synth import weeds

    return weeds


def _checkerboard():
    from agbot_lite.synth import checkerboard

    return checkerboard


def _streams():
    from agbot_lite.synth import streams

    return streams


def _plants():
    from agbot_lite.weeds import plants

    return plants


# (argument named in the error, call); every call gets NaN and infinity
CASES = {
    # FieldParams's own checks skipped CameraPose's (x0, y0 NaN) and tested ranges only
    **{f"FieldParams {name}": (name, lambda v, name=name: FieldParams(**{name: v}))
       for name in ("width", "focal_px", "cam_height", "x0", "y0", "n_rows", "row_spacing",
                    "lateral_offset", "curvature", "plant_spacing", "weed_cell",
                    "soil_texture", "glare_radius", "exposure", "gamma", "noise_sigma")},
    "FieldParams soil_rgb": ("soil_rgb", lambda v: FieldParams(soil_rgb=(120.0, v, 80.0))),
    "synthetic_rig box_size": ("box_size", lambda v: synthetic_rig(box_size=(v, 350.0))),
    "synthetic_rig shift": ("shift", lambda v: synthetic_rig(shift=v)),
    "synthetic_rig design": ("y centres", lambda v: synthetic_rig(design={"near": (40, v, 5)})),
    "split_sizes": ("n_train_per_class", lambda v: split_sizes(v)),
    "write_weed_dataset": ("n_train_per_class", lambda v: write_weed_dataset(
        n_train_per_class=v)),
    "render_toy_plants height": ("height", lambda v: render_toy_plants(height=v)),
    "render_toy_plants n_plants": ("n_plants", lambda v: render_toy_plants(n_plants=v)),
    "PixelVegetationModel n_pixels": ("n_pixels", lambda v: PixelVegetationModel(n_pixels=v)),
    "PixelVegetationModel C": ("C", lambda v: PixelVegetationModel(C=v)),
    "PixelVegetationModel threshold": ("threshold", lambda v: PixelVegetationModel(
        threshold=v)),
    "PixelVegetationModel kernel_size": ("kernel_size", lambda v: PixelVegetationModel(
        kernel_size=v)),
    "PixelVegetationModel scales": ("scales", lambda v: PixelVegetationModel(scales=(1, v))),
    "PixelVegetationModel random_state": ("random_state", lambda v: PixelVegetationModel(
        random_state=v)),
    "EndToEndCNN dropout": ("dropout", lambda v: _models().EndToEndCNN(dropout=v)),
    "EndToEndCNN n_classes": ("n_classes", lambda v: _models().EndToEndCNN(n_classes=v)),
    "EfficientNetLite0 dropout": ("dropout", lambda v: _models().EfficientNetLite0(dropout=v)),
    "VGG16 input_size": ("input_size", lambda v: _models().VGG16(input_size=v)),
    "TransferModel dropout": ("dropout", lambda v: _models().TransferModel(
        3, dropout=v, backbone=_models().EfficientNetLite0())),
    "set_style dpi": ("dpi", lambda v: set_style(dpi=v)),
    "window_grid window": ("window", lambda v: _detect().window_grid(100, 120, v, 10)),
    "window_grid step": ("step", lambda v: _detect().window_grid(100, 120, 32, v)),
    # seeds: NaN and inf reached numpy's SeedSequence as a TypeError naming nothing
    "render_toy_plants seed": ("seed", lambda v: render_toy_plants(seed=v)),
    "render_scene seed": ("seed", lambda v: _synth_weeds().render_scene(seed=v)),
    "render_sequence seed": ("seed", lambda v: _synth_weeds().render_sequence(seed=v)),
    "write_weed_dataset seed": ("seed", lambda v: write_weed_dataset(seed=v)),
    "synthetic_two_camera_pair seed": ("seed", lambda v: _checkerboard()
                                       .synthetic_two_camera_pair(seed=v)),
    "three_camera_stream seed": ("seed", lambda v: _streams().three_camera_stream(seed=v)),
    # inf was taken: no regularisation at all for scikit-learn's logistic regression
    "PlantClassifier C": ("C", lambda v: _plants().PlantClassifier(C=v)),
    "PlantClassifier context_C": ("context_C", lambda v: _plants().PlantClassifier(
        context_C=v)),
    # NaN gave an all-NaN kernel and a white image
    "motion_kernel angle_deg": ("angle_deg", lambda v: _robustness().motion_kernel(9, v)),
    "motion_blur angle_deg": ("angle_deg", lambda v: _robustness().motion_blur(
        np.zeros((32, 32, 3), np.uint8), 0.25, v)),
    # NaN failed as "cannot convert float NaN to integer"
    "render_weed stage": ("stage", lambda v: _synth_weeds().render_weed("ragweed", 32, stage=v)),
    # NaN read "rows 0.75 m apart do not fit in the 320-pixel-wide image"; inf was taken
    "boundary_points max_spacing": ("max_spacing", lambda v: _pipeline()
                                    .boundary_points_from_mounting(FieldParams(), 0.75, v)),
}


@pytest.mark.parametrize("bad", [NAN, INF], ids=["nan", "inf"])
@pytest.mark.parametrize("case", list(CASES))
def test_a_non_finite_number_is_one_error_naming_the_argument(case, bad):
    name, call = CASES[case]
    with matplotlib.rc_context():  # (set_style writes the global style when it accepts)
        with pytest.raises(ValueError, match=rf"(^|[\s:]){name} must"):
            call(bad)


def test_counts_must_be_integers_and_valid_values_still_work():
    with pytest.raises(ValueError,
                       match=r"n_train_per_class must be an integer in \[1, inf\), got 2.5"):
        split_sizes(2.5)
    assert split_sizes(np.int64(16)) == {"train": 16, "val": 2, "test": 2}
    with pytest.raises(ValueError, match=r"width must be an integer in \[8, inf\), got 160.0"):
        render_toy_plants(width=160.0)
    assert render_toy_plants(height=np.int64(16), width=16, n_plants=0)[0].shape == (16, 16, 3)
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, inf\), got 1.5"):
        _streams().three_camera_stream(seed=1.5)
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, inf\), got -1"):
        _synth_weeds().render_scene(seed=-1)
    assert _plants().PlantClassifier(C=np.float64(0.5), context_C=2).C == 0.5
    with pytest.raises(ValueError, match=r"C must be a number in \(0, inf\), got 0"):
        _plants().PlantClassifier(C=0)
    # (numpy integer seeds, as the notebooks pass, still work)
    assert len(_streams().three_camera_stream(seed=np.int64(3)).truth) > 0
    with pytest.raises(ValueError, match="dropout must be a number in \\[0, 1\\], got 1.5"):
        _models().EndToEndCNN(dropout=1.5)
    # the defaults, and the notebook's own values, construct as before
    assert FieldParams(x0=0.3, y0=5.0).x0 == 0.3
    assert PixelVegetationModel(n_pixels=2000.0, random_state=None).n_pixels == 2000
    assert len(synthetic_rig(box_size=(400, 300)).boxes) > 0
    assert _detect().window_grid(64, 64, 32.0, 16).shape == (9, 2)  # 32.0 is an integer value
    points, bottom = _pipeline().boundary_points_from_mounting(FieldParams(), 0.75)
    assert points.shape == (4, 2) and bottom > 0
