"""rows.structure.plant_coherence: the spatial coherence of plant weights (the "no plants"
gate of Carolif), against numpy's Pearson correlation, its null on independent pixels and
its value on plant-like and striped images."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from agbot_lite.rows.plant_score import plant_weights
from agbot_lite.rows.structure import MIN_STRUCTURE, plant_coherence
from agbot_lite.synth.field import PRESETS, render_field


def _pearson_min(w: np.ndarray) -> float:
    return min(np.corrcoef(w[:, :-1].ravel(), w[:, 1:].ravel())[0, 1],
               np.corrcoef(w[:-1].ravel(), w[1:].ravel())[0, 1])


@pytest.mark.parametrize("sigma", [1.0, 2.0, 4.0])
def test_agrees_with_pearson_correlation_of_neighbours(sigma):
    # Moran's I with one global mean is Pearson's r of the neighbour pairs up to edge terms
    rng = np.random.default_rng(int(sigma))
    w = cv2.GaussianBlur(rng.random((120, 160)).astype(np.float32), (0, 0), sigma)
    assert plant_coherence(w) == pytest.approx(_pearson_min(w), abs=0.01)
    assert plant_coherence(w.astype(np.float64)) == pytest.approx(plant_coherence(w), abs=1e-5)
    # more blur, more coherence (a Gaussian field's lag-1 correlation rises with its scale)
    assert plant_coherence(w) > {1.0: 0.6, 2.0: 0.85, 4.0: 0.95}[sigma]


@pytest.mark.parametrize("shape", [(240, 320), (60, 80), (480, 640), (30, 400)])
def test_independent_pixels_give_about_zero(shape):
    # null: expectation -1/(N-1), standard deviation about 1/sqrt(N); 5 sd is a wide margin
    rng = np.random.default_rng(sum(shape))
    n = shape[0] * shape[1]
    for sample in (rng.random(shape), rng.exponential(size=shape), rng.random(shape) < 0.1):
        assert abs(plant_coherence(sample.astype(np.float32))) < 5.0 / np.sqrt(n)


def test_stripes_and_checkerboards_are_not_structure():
    rng = np.random.default_rng(0)
    columns = np.repeat(rng.random((1, 320)), 240, axis=0)  # correlated along y only
    # (320 independent columns: the horizontal correlation's sd is 1/sqrt(320))
    assert abs(plant_coherence(columns)) < 5.0 / np.sqrt(320)
    assert abs(plant_coherence(columns.T)) < 5.0 / np.sqrt(320)
    checker = (np.indices((40, 40)).sum(axis=0) % 2).astype(float)
    assert plant_coherence(checker) == pytest.approx(-1.0, abs=1e-9)
    assert plant_coherence(np.full((10, 10), 0.3)) == 0.0  # constant: no structure at all
    assert plant_coherence(np.zeros((10, 10), np.float32)) == 0.0


def test_synthetic_field_frames_are_far_above_the_threshold():
    values = [plant_coherence(plant_weights(render_field(preset, seed=seed).image))
              for preset in PRESETS for seed in range(3)]
    assert min(values) > 2 * MIN_STRUCTURE


def test_bad_weights_raise_one_clear_error():
    for bad in (np.zeros(10), np.zeros((1, 10)), np.zeros((3, 4, 2)), np.array([["a", "b"]] * 2)):
        with pytest.raises(ValueError, match="weights must be a 2-D numeric array"):
            plant_coherence(bad)
    for value in (np.nan, np.inf):
        w = np.ones((5, 5))
        w[2, 2] = value
        with pytest.raises(ValueError, match="weights must be finite"):
            plant_coherence(w)
