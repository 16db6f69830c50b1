"""A tiny top-view scene of round plants on soil, with its exact plant mask.

It exists so the start-here notebook can show a widget on a real (if simple) image
before any chapter is opened; the chapters use the full field renderer.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from agbot_lite.vision.checks import Interval, validate_params

SAMPLE_GROUP = "toy"

SOIL_RGB = np.array([120, 92, 66], np.float32)
LEAF_RGB = np.array([58, 128, 44], np.float32)


def render_toy_plants(
    height: int = 120,
    width: int = 160,
    n_plants: int = 12,
    radius: tuple[int, int] = (4, 11),
    soil_noise: float = 12.0,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Render round 'plants' on textured soil.

    Returns ``(image, mask)``: image (height, width, 3) uint8 RGB, mask (height, width)
    bool, True where a plant was drawn.  Same seed, same pixels.

    Parameters
    ----------
    height, width : int, default=120, 160
        Image size, pixels (each >= 8).
    n_plants : int, default=12
        Discs drawn (>= 0; they may overlap).
    radius : tuple of int, default=(4, 11)
        ``(min, max)`` disc radius, pixels, inclusive.
    soil_noise : float, default=12.0
        Standard deviation of the soil grain, grey levels.
    seed : int, default=0
        Random seed.

    Returns
    -------
    image : numpy.ndarray
        ``(height, width, 3)`` uint8 RGB.
    mask : numpy.ndarray
        ``(height, width)`` bool.

    Raises
    ------
    ValueError
        ``height`` or ``width`` not an integer >= 8, ``n_plants`` or ``seed`` not an integer
        >= 0, or ``soil_noise`` not finite and >= 0.
    """
    # a float (NaN, inf, 120.0) passed the range tests and failed in numpy with a TypeError
    validate_params("render_toy_plants", locals(), {
        "height": Interval(int, 8), "width": Interval(int, 8), "n_plants": Interval(int, 0),
        "seed": Interval(int, 0)})
    if not (np.isfinite(soil_noise) and soil_noise >= 0):  # NaN noise was cast to grey levels
        raise ValueError(f"soil_noise must be a finite grey-level std >= 0, got {soil_noise}")
    rng = np.random.default_rng(seed)
    # Soil: brown with independent per-channel grain and a slow brightness change (shade).
    grain = rng.normal(0.0, soil_noise, (height, width, 3)).astype(np.float32)
    shade = np.linspace(0.8, 1.15, width, dtype=np.float32)[None, :, None]
    soil = (SOIL_RGB + grain) * shade
    # Plants: filled discs, each with its own tint (some pale, some dark), soft edges.
    coverage = np.zeros((height, width), np.float32)
    tint = np.zeros((height, width, 3), np.float32)
    for _ in range(n_plants):
        centre = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        disc = np.zeros((height, width), np.uint8)
        cv2.circle(disc, centre, int(rng.integers(radius[0], radius[1] + 1)), 1, thickness=-1)
        colour = LEAF_RGB * rng.uniform(0.7, 1.2) + rng.uniform(0, 40) * np.array([1, 0.6, 0])
        tint[disc > 0] = colour
        coverage = np.maximum(coverage, disc.astype(np.float32))
    alpha = cv2.GaussianBlur(coverage, (5, 5), 1.0)[..., None]
    leaf = tint * shade * rng.uniform(0.85, 1.15, (height, width, 1)).astype(np.float32)
    image = alpha * leaf + (1.0 - alpha) * soil
    mask = alpha[..., 0] > 0.5
    return np.clip(np.round(image), 0, 255).astype(np.uint8), mask


def make_samples(folder: Path) -> list[Path]:
    """Write the toy scene (``toy_plants.png``) and its mask (``toy_plants_mask.png``).

    Parameters
    ----------
    folder : Path
        Output folder (created).

    Returns
    -------
    list of Path
        The two PNG files.
    """
    folder.mkdir(parents=True, exist_ok=True)
    image, mask = render_toy_plants(seed=0)
    paths = [folder / "toy_plants.png", folder / "toy_plants_mask.png"]
    cv2.imwrite(str(paths[0]), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(paths[1]), mask.astype(np.uint8) * 255)
    return paths
