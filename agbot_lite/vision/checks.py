"""Input validation shared by the package: clear errors instead of garbage (public API)."""

from __future__ import annotations

import numpy as np

CHANNEL_ORDERS = ("rgb", "bgr")


def check_color_image(image: np.ndarray, order: str, *, name: str = "image") -> np.ndarray:
    """Check that ``image`` is a non-empty HxWx3 uint8 array and ``order`` is 'rgb' or 'bgr'.

    Returns the image unchanged.  Raises ``TypeError`` for a non-array or a wrong dtype and
    ``ValueError`` for a wrong shape or an unknown channel order, naming what was found.
    """
    if order not in CHANNEL_ORDERS:
        raise ValueError(f"channel order must be 'rgb' or 'bgr' (say which), got {order!r}")
    if not isinstance(image, np.ndarray):
        raise TypeError(f"{name} must be a numpy array, got {type(image).__name__}")
    if image.size == 0:
        raise ValueError(f"{name} is empty (shape {image.shape})")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(
            f"{name} must be a 3-channel colour image of shape (H, W, 3), got shape {image.shape}"
        )
    if image.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8 (0-255), got {image.dtype}")
    return image


def check_gray_image(image: np.ndarray, *, name: str = "image") -> np.ndarray:
    """Check that ``image`` is a non-empty HxW uint8 array; return it."""
    if not isinstance(image, np.ndarray):
        raise TypeError(f"{name} must be a numpy array, got {type(image).__name__}")
    if image.size == 0:
        raise ValueError(f"{name} is empty (shape {image.shape})")
    if image.ndim != 2:
        raise ValueError(
            f"{name} must be a single-channel image of shape (H, W), got {image.shape}"
        )
    if image.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8 (0-255), got {image.dtype}")
    return image


def to_rgb(image: np.ndarray, order: str) -> np.ndarray:
    """Validate and return an RGB view of ``image`` given its channel ``order``."""
    check_color_image(image, order)
    return image if order == "rgb" else image[..., ::-1]
