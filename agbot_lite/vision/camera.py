"""The pinhole camera over a flat ground: the one camera model the simulator and the robot share.

A camera pose is any object with the attributes of :class:`CameraPose` (the simulator's
``synth.field.FieldParams`` is one; the robot's calibrated, *nominal* pose is another): image
``width``, ``height`` (px), ``focal_px`` (px), ``cam_height`` (m above the ground),
``pitch_deg`` (down from horizontal), ``yaw_deg`` (+ turns right), ``roll_deg``, and the
camera's ground position ``x0`` (across the rows, m) and ``y0`` (along them, m).

Frames: the camera looks along +z with x right and y down (pixels: u right, v down, the
principal point at the image centre); the world has X right, Y forward, Z up, the ground at
Z = 0 (the thesis's projective model of eq. 3.1-3.6 with a known pose).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from agbot_lite.vision.checks import Interval, validate_params


class Pose(Protocol):
    """What the camera functions read from a pose (see the module docstring)."""

    width: int
    height: int
    focal_px: float
    cam_height: float
    pitch_deg: float
    yaw_deg: float
    roll_deg: float
    x0: float
    y0: float


@dataclass(frozen=True)
class CameraPose:
    """A calibrated pinhole camera above flat ground (all the model needs, nothing else).

    Parameters
    ----------
    width, height : int, default=320, 240
        Image size in pixels (width first, as everywhere in the package).
    focal_px : float, default=290.0
        Focal length in pixels.
    cam_height : float, default=1.2
        Height of the optical centre above the ground, m.
    pitch_deg : float, default=40.0
        Tilt down from the horizontal, degrees, in (0, 90).
    yaw_deg, roll_deg : float, default=0.0
        Heading (+ right) and roll, degrees.
    x0, y0 : float, default=0.0
        The camera's position on the ground (across, along the rows), m.

    Raises
    ------
    ValueError
        A non-finite field, an image size that is not a positive integer, ``focal_px`` or
        ``cam_height`` not > 0, or ``pitch_deg`` outside (0, 90).
    """

    width: int = 320
    height: int = 240
    focal_px: float = 290.0
    cam_height: float = 1.2
    pitch_deg: float = 40.0
    yaw_deg: float = 0.0
    roll_deg: float = 0.0
    x0: float = 0.0
    y0: float = 0.0

    def __post_init__(self) -> None:
        # a NaN or negative focal length, height or pitch projected every pixel to garbage
        validate_params("CameraPose", vars(self), dict.fromkeys(("width", "height"),
                                                                Interval(int, 1)))
        for name in ("focal_px", "cam_height", "pitch_deg", "yaw_deg", "roll_deg", "x0", "y0"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"CameraPose: {name} must be finite, got {getattr(self, name)}")
        if self.focal_px <= 0 or self.cam_height <= 0:
            raise ValueError(f"CameraPose: focal_px and cam_height must be > 0, got "
                             f"{self.focal_px}, {self.cam_height}")
        if not 0 < self.pitch_deg < 90:
            raise ValueError(f"CameraPose: pitch_deg must be in (0, 90), got {self.pitch_deg}")

    @classmethod
    def of(cls, pose: Pose) -> CameraPose:
        """The camera part of any pose-like object (e.g. a ``FieldParams``)."""
        return cls(**{name: getattr(pose, name) for name in cls.__dataclass_fields__})


def camera_rotation(pitch_deg: float, yaw_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """3x3 rotation taking camera-frame directions (x right, y down, z forward) to the world
    (X right, Y forward, Z up).

    Parameters
    ----------
    pitch_deg : float
        Tilt down from the horizontal, degrees.
    yaw_deg : float, default=0.0
        Heading (+ right), degrees.
    roll_deg : float, default=0.0
        Roll, degrees.

    Returns
    -------
    numpy.ndarray
        ``(3, 3)`` rotation matrix.

    Raises
    ------
    ValueError
        A non-finite angle (it gave an all-NaN matrix), or one that is a string or a bool.
    """
    for name, value in (("pitch_deg", pitch_deg), ("yaw_deg", yaw_deg), ("roll_deg", roll_deg)):
        if isinstance(value, str | bytes | bool | np.bool_):  # ("30" was parsed, True was 1°)
            raise ValueError(f"camera_rotation: {name} must be a number of degrees, got "
                             f"{value!r}")
    angles = np.asarray([pitch_deg, yaw_deg, roll_deg], dtype=np.float64)
    if not np.all(np.isfinite(angles)):
        raise ValueError(f"pitch, yaw and roll must be finite degrees, got {angles.tolist()}")
    p, y, r = np.radians(angles)
    base = np.array(
        [[1.0, 0.0, 0.0], [0.0, -np.sin(p), np.cos(p)], [0.0, -np.cos(p), -np.sin(p)]]
    )
    roll = np.array([[np.cos(r), -np.sin(r), 0.0], [np.sin(r), np.cos(r), 0.0], [0, 0, 1.0]])
    yaw = np.array([[np.cos(y), np.sin(y), 0.0], [-np.sin(y), np.cos(y), 0.0], [0, 0, 1.0]])
    return yaw @ base @ roll


def ground_coordinates(pose: Pose, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Ground point (X, Y) hit by the ray through pixel (u, v); NaN above the horizon.

    ``u``, ``v`` broadcastable arrays of pixel coordinates (pixel centres are integers);
    returns shape ``broadcast(u, v).shape + (2,)``, metres.

    Parameters
    ----------
    pose : Pose
        The camera (any object with the :class:`Pose` attributes).
    u, v : numpy.ndarray
        Pixel coordinates, broadcastable.

    Returns
    -------
    numpy.ndarray
        ``broadcast(u, v).shape + (2,)`` ground ``(X, Y)`` in metres.
    """
    rot = camera_rotation(pose.pitch_deg, pose.yaw_deg, pose.roll_deg)
    u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
    dx = (u - pose.width / 2) / pose.focal_px
    dy = (v - pose.height / 2) / pose.focal_px
    dw = rot[:, 0, None] * dx.ravel() + rot[:, 1, None] * dy.ravel() + rot[:, 2, None]
    dz = dw[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dz < -1e-9, pose.cam_height / -dz, np.nan)
    out = np.stack([pose.x0 + t * dw[0], pose.y0 + t * dw[1]], axis=-1)
    return out.reshape(u.shape + (2,))


def project_ground(pose: Pose, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Pixel (u, v) of ground points (X, Y) (metres); NaN for points behind the camera.

    Parameters
    ----------
    pose : Pose
        The camera (any object with the :class:`Pose` attributes).
    X, Y : numpy.ndarray
        Ground coordinates in metres (across, along the rows), broadcastable.

    Returns
    -------
    numpy.ndarray
        ``broadcast(X, Y).shape + (2,)`` pixel ``(u, v)``.
    """
    rot = camera_rotation(pose.pitch_deg, pose.yaw_deg, pose.roll_deg)
    X, Y = np.broadcast_arrays(np.asarray(X, float), np.asarray(Y, float))
    rel = np.stack([X.ravel() - pose.x0, Y.ravel() - pose.y0, np.full(X.size, -pose.cam_height)])
    cam = rot.T @ rel
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(cam[2] > 1e-9, cam[2], np.nan)
        u = pose.focal_px * cam[0] / z + pose.width / 2
        v = pose.focal_px * cam[1] / z + pose.height / 2
    return np.stack([u, v], axis=-1).reshape(X.shape + (2,))
