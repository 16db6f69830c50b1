"""The shared pinhole camera (vision.camera): the simulator's pose and the robot's agree."""

import numpy as np

from agbot_lite.synth.field import FieldParams
from agbot_lite.vision.camera import CameraPose, ground_coordinates, project_ground


def test_round_trip_and_pose_of_field_params():
    params = FieldParams(pitch_deg=35.0, yaw_deg=4.0, roll_deg=-2.0, x0=0.3, y0=1.5)
    pose = CameraPose.of(params)
    u, v = np.meshgrid(np.linspace(0, 319, 9), np.linspace(120, 239, 7))
    g = ground_coordinates(pose, u, v)
    assert np.allclose(g, ground_coordinates(params, u, v))  # only the camera fields matter
    back = project_ground(pose, g[..., 0], g[..., 1])
    assert np.abs(back - np.stack([u, v], -1)).max() < 1e-9
    # the principal ray of a camera pitched at p meets the ground h / tan(p) ahead
    centre = ground_coordinates(CameraPose(pitch_deg=45.0, cam_height=1.0), 160, 120)
    assert np.allclose(centre, [0.0, 1.0])


def test_above_the_horizon_is_nan():
    pose = CameraPose(pitch_deg=10.0)
    assert np.isnan(ground_coordinates(pose, 160, 0)).all()
    assert np.isnan(project_ground(pose, 0.0, -5.0)).all()  # behind the camera


def test_camera_rotation_refuses_nan_angles():
    """A NaN angle gave an all-NaN rotation, and every projection through it was NaN."""
    import pytest

    from agbot_lite.vision.camera import camera_rotation

    for angles in ((np.nan,), (30.0, np.inf), (30.0, 0.0, np.nan)):
        with pytest.raises(ValueError, match="finite degrees"):
            camera_rotation(*angles)
    R = camera_rotation(30.0, 10.0, -5.0)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_camera_rotation_refuses_angles_that_are_strings_or_bools():
    """"30" was parsed as 30 degrees and True read as 1 degree, silently."""
    import pytest

    from agbot_lite.vision.camera import camera_rotation

    for angles, name in ((("30",), "pitch_deg"), ((30.0, True), "yaw_deg"),
                         ((30.0, 0.0, b"1"), "roll_deg")):
        with pytest.raises(ValueError, match=rf"camera_rotation: {name} must be a number"):
            camera_rotation(*angles)
    np.testing.assert_allclose(camera_rotation(np.float32(30), np.int64(0)),
                               camera_rotation(30.0))


def test_camera_pose_checks_its_fields():
    """CameraPose(focal_px=NaN) or cam_height=-1 was accepted and every projection through
    it was garbage."""
    import pytest

    for kw in ({"focal_px": np.nan}, {"focal_px": -1.0}, {"cam_height": 0.0},
               {"pitch_deg": 95.0}, {"pitch_deg": np.nan}, {"x0": np.inf}, {"width": 2.5},
               {"height": 0}):
        with pytest.raises(ValueError, match=next(iter(kw))):
            CameraPose(**kw)
    assert CameraPose.of(FieldParams()).focal_px == FieldParams().focal_px
