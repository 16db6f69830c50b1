"""The start-here notebook's one live example: threshold the excess-green index."""

from __future__ import annotations

import numpy as np

from agbot_lite.vision.checks import Interval, validate_params
from agbot_lite.vision.vegetation import excess_green, mask_iou
from agbot_lite.widgets import show_gray

__all__ = ["draw_exg_threshold", "exg_mask", "mask_iou"]


def exg_mask(image: np.ndarray, threshold: float) -> np.ndarray:
    """Plant mask (H, W) bool: pixels whose ExG (eq. 3.7-3.8 based) exceeds ``threshold``.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    threshold : float
        ExG threshold (ExG in [-1, 2]).

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool.

    Raises
    ------
    ValueError
        ``threshold`` not a finite number (NaN gave an empty mask, inf too, silently).
    """
    validate_params("exg_mask", locals(), {"threshold": Interval(float)})
    return excess_green(image, order="rgb") > threshold


def draw_exg_threshold(image: np.ndarray, truth: np.ndarray, threshold: float = 0.1):
    """Image, ExG index, and the thresholded mask with its IoU against ``truth``.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    truth : numpy.ndarray
        ``(H, W)`` bool true plant mask.
    threshold : float, default=0.1
        ExG threshold.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels.

    Raises
    ------
    ValueError
        ``threshold`` not a finite number.
    """
    import matplotlib.pyplot as plt

    validate_params("draw_exg_threshold", locals(), {"threshold": Interval(float)})
    index = excess_green(image, order="rgb")
    mask = index > threshold
    fig, axes = plt.subplots(1, 3, figsize=(7.5, 2.2))
    axes[0].imshow(image)
    axes[0].set_title("synthetic plants (RGB)")
    shown = axes[1].imshow(index, cmap="RdYlGn", vmin=-0.3, vmax=0.5)
    axes[1].set_title("ExG = 2g - r - b")
    fig.colorbar(shown, ax=axes[1], fraction=0.046)
    show_gray(axes[2], mask)
    axes[2].set_title(f"ExG > {threshold:.2f}: IoU {mask_iou(mask, truth):.2f}")
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    return fig
