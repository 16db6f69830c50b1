"""Speed paths of the row detectors give exactly what the plain paths give.

Each optimisation in ``rows/`` that replaces a loop or shares work between RANSAC seeds is
checked here against the plain computation it replaces (exact equality: the speed-ups are
meant to be output-preserving; speed itself is measured in ``benchmarks/ch3_rows.py``).
"""

from __future__ import annotations

import numpy as np

from agbot_lite.rows.benchmark import CRBD_SETTINGS
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.plant_score import plant_weights, row_confidence
from agbot_lite.rows.refine import refine_rows, refine_sums
from tests.test_rows_refine import perspective_field, seed_rows

CURVED = dict(CRBD_SETTINGS, min_cluster_size=50, curved=True, refine=True, min_exg=0.03,
              subsample="grid")


def same_rows(a, b) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x.coef, y.coef) and (x.y_min, x.y_max, x.support)
        == (y.y_min, y.y_max, y.support) for x, y in zip(a, b, strict=True))


def test_refine_with_shared_sums_equals_refine_computing_them():
    image, _ = perspective_field(weeds=30, seed=2)
    weights = plant_weights(image)
    start = seed_rows([-1, 0, 1], error=3.0)
    for extra in (dict(), dict(degree=2, joint_degrees=(3, 2))):
        plain = refine_rows(image, start, **extra)
        given_weights = refine_rows(image, start, weights=weights, **extra)
        shared = refine_rows(image, start, weights=weights, sums=refine_sums(weights), **extra)
        assert plain is not None
        assert same_rows(plain, given_weights) and same_rows(plain, shared)


def test_selected_seed_keeps_its_own_score_as_the_confidence():
    image, _ = perspective_field(weeds=600, seed=1)
    result = Carolif(**CURVED, hypotheses=3).detect(image)
    assert len(result.rows) >= 2 and len(result.hypothesis_scores) == 3
    assert result.confidence == max(result.hypothesis_scores)
    assert result.confidence == row_confidence(plant_weights(image), list(result.rows))
