"""A tiny top-view scene of round plants on soil, with its exact plant mask.

It exists so the start-here notebook can show a widget on a real (if simple) image
before any chapter is opened; the chapters use the full field renderer.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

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
    """
    if height < 8 or width < 8:
        raise ValueError(f"image must be at least 8x8 pixels, got {height}x{width}")
    if n_plants < 0:
        raise ValueError(f"n_plants must be >= 0, got {n_plants}")
    rng = np.random.default_rng(seed)
    image = SOIL_RGB + rng.normal(0.0, soil_noise, (height, width, 1)).astype(np.float32)
    mask = np.zeros((height, width), np.uint8)
    for _ in range(n_plants):
        centre = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        cv2.circle(mask, centre, int(rng.integers(radius[0], radius[1] + 1)), 1, thickness=-1)
    leaf = LEAF_RGB * rng.uniform(0.85, 1.15, (height, width, 1)).astype(np.float32)
    image = np.where(mask[..., None] > 0, leaf, image)
    return np.clip(np.round(image), 0, 255).astype(np.uint8), mask.astype(bool)


def make_samples(folder: Path) -> list[Path]:
    """Write the toy scene (``toy_plants.png``) and its mask (``toy_plants_mask.png``)."""
    folder.mkdir(parents=True, exist_ok=True)
    image, mask = render_toy_plants(seed=0)
    paths = [folder / "toy_plants.png", folder / "toy_plants_mask.png"]
    cv2.imwrite(str(paths[0]), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(paths[1]), mask.astype(np.uint8) * 255)
    return paths
