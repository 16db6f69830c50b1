"""Vegetation segmentation: colour indices, Otsu threshold, morphology (thesis §3.2, ch. 5).

Every function takes a uint8 colour image and says its channel order explicitly
(``order="rgb"`` or ``"bgr"``); nothing guesses.
"""

from __future__ import annotations

import cv2
import numpy as np

from agbot_lite.vision._checks import check_gray_image, to_rgb


def normalized_rgb(image: np.ndarray, order: str = "rgb") -> np.ndarray:
    """Chromatic coordinates r, g, b of eq. 3.7-3.8, shape (H, W, 3), float32, each in [0, 1].

    Each channel is first scaled to [0, 1], then divided by the pixel's channel sum; a black
    pixel (sum 0) gets r = g = b = 0 instead of a division by zero.
    """
    rgb = to_rgb(image, order).astype(np.float32) / 255.0
    total = rgb.sum(axis=2, keepdims=True)
    return np.divide(rgb, total, out=np.zeros_like(rgb), where=total > 0)


def excess_green(image: np.ndarray, order: str = "rgb") -> np.ndarray:
    """ExG = 2g - r - b on normalised rgb, float32 (H, W), in [-1, 2]."""
    n = normalized_rgb(image, order)
    return 2.0 * n[..., 1] - n[..., 0] - n[..., 2]


def to_uint8(index: np.ndarray) -> np.ndarray:
    """Map a float index image linearly onto 0-255 (its own min to 0, max to 255).

    A constant image maps to all zeros.
    """
    index = np.asarray(index, dtype=np.float32)
    if index.size == 0:
        raise ValueError("index image is empty")
    lo, hi = float(index.min()), float(index.max())
    if hi - lo < 1e-12:
        return np.zeros(index.shape, np.uint8)
    return np.round((index - lo) * (255.0 / (hi - lo))).astype(np.uint8)


def otsu_threshold(gray: np.ndarray) -> tuple[float, np.ndarray]:
    """Otsu's threshold of a uint8 image (``cv2.threshold``); returns (threshold, 0/255 mask)."""
    check_gray_image(gray, name="index image")
    threshold, mask = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return float(threshold), mask
