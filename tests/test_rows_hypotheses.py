"""Grid subsampling of the clustered points and the best-of-several-seeds option
(``Carolif(hypotheses=...)``, the seed loop of ``rows.hypotheses``)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.frontend import mask_points, segment_mask
from agbot_lite.rows.plant_score import plant_crda, plant_sums, plant_weights, row_confidence
from agbot_lite.vision.vegetation import excess_green
from tests.test_rows_refine import H, W, perspective_field, seed_rows

CRBD_LIKE = dict(boundary_points=[[80, 80], [240, 80], [320, 239], [0, 239]],
                 top_view_size=(160, 120), row_distance=30.0, min_cluster_size=50)


def test_plant_crda_scores_rows_against_the_plants_own_centres():
    image, truth = perspective_field(weeds=10)
    sums = plant_sums(image)
    on_rows = plant_crda(*sums, seed_rows([-1, 0, 1], y_min=0.0))
    # shifted sideways by 4 px: well inside the plant band's window, but off its centre
    beside = plant_crda(*sums, seed_rows([-1, 0, 1], error=4.0, y_min=0.0))
    # a P/2 shift of the slope puts the rows half-way between the crop rows: empty windows
    between = plant_crda(*sums, seed_rows([-0.5, 0.5, 1.5], y_min=0.0))
    assert on_rows > 0.8
    assert between < 0.1 < beside < on_rows - 0.2
    assert plant_crda(*sums, seed_rows([0])) == float("-inf")
    # it is CRDA: the truth's own columns, scored against the plant centres, score the same
    from agbot_lite.rows.evaluate import truth_rows
    assert plant_crda(*sums, truth_rows(truth, [-1, 0, 1])) == pytest.approx(on_rows, abs=0.02)


def test_plant_sums_are_running_sums_of_the_soft_weights():
    image, _ = perspective_field()
    s0, s1 = plant_sums(image)
    weights = np.clip(excess_green(image) - 0.02, 0, None)
    assert s0.shape == (H, W + 1) and np.all(s0[:, 0] == 0)
    np.testing.assert_allclose(s0[:, -1], weights.sum(axis=1), rtol=1e-5)
    np.testing.assert_allclose(s1[:, -1], (weights * np.arange(W)).sum(axis=1), rtol=1e-5)


def test_grid_subsample_is_deterministic_and_bounded():
    image, _ = perspective_field(weeds=30)
    params = dict(CRBD_LIKE, max_points=150, subsample="grid")
    a = Carolif(**params, random_state=0).detect(image)
    b = Carolif(**params, random_state=5).detect(image)
    # the clustering does not depend on the seed (only RANSAC does)
    assert len(a.clusters) == len(b.clusters)
    for ca, cb in zip(a.clusters, b.clusters, strict=True):
        np.testing.assert_array_equal(ca, cb)
    # grid cells coarser than downscale until at most max_points remain
    work = a.work_image
    mask = segment_mask(work, 0.05)
    assert len(mask_points(mask, 2)) > 150
    cell = next(c for c in range(2, 40) if len(mask_points(mask, c)) <= 150)
    assert cell > 2
    # random subsampling depends on the seed
    r0 = Carolif(**dict(params, subsample="random"), random_state=0).detect(image)
    r5 = Carolif(**dict(params, subsample="random"), random_state=5).detect(image)
    assert any(len(x) != len(y) or not np.array_equal(x, y)
               for x, y in zip(r0.clusters, r5.clusters, strict=False)) or \
        len(r0.clusters) != len(r5.clusters)


def test_hypotheses_keep_the_single_seed_result_with_the_best_contrast():
    image, _ = perspective_field(weeds=600, seed=1)  # weedy enough for seeds to differ
    # grid: the clusters do not depend on the seed, so hypothesis k is the run with seed k
    params = dict(CRBD_LIKE, refine=True, curved=True, subsample="grid")
    several = Carolif(**params, hypotheses=3, random_state=0).detect(image)
    singles = [Carolif(**params, random_state=k).detect(image) for k in range(3)]
    weights = plant_weights(image)
    scores = [row_confidence(weights, list(r.rows)) for r in singles]  # the selection score
    assert len(set(np.round(scores, 6))) > 1, "the seeds should give different rows here"
    np.testing.assert_allclose(several.hypothesis_scores, scores)
    best = singles[int(np.argmax(scores))]
    assert len(several.rows) == len(best.rows)
    for got, want in zip(several.rows, best.rows, strict=True):
        np.testing.assert_allclose(got.coef, want.coef)
    assert singles[0].hypothesis_scores == ()
    assert {"fit", "extend", "refine", "select"} <= set(several.timings)


@pytest.mark.parametrize("bad", [dict(hypotheses=0), dict(hypotheses=1.5),
                                 dict(subsample="stride"), dict(ransac_stop_probability=0)])
def test_bad_parameters_are_named(bad):
    name = next(iter(bad))
    with pytest.raises(ValueError, match=name):
        Carolif(**bad)


def test_all_soil_image_still_gives_no_rows_with_hypotheses():
    soil = np.full((H, W, 3), (125, 95, 70), np.uint8)
    result = Carolif(**CRBD_LIKE, hypotheses=3, curved=True, refine=True).detect(soil)
    assert result.rows == ()


def test_the_seed_loop_names_weights_of_another_image():
    from agbot_lite.rows.hypotheses import run_hypotheses

    image, _ = perspective_field()
    detector = Carolif(**CRBD_LIKE, hypotheses=2)
    with pytest.raises(ValueError, match="run_hypotheses: weights must have rgb's shape"):
        run_hypotheses(detector, detector._fit, [], image, np.eye(3), None,
                       np.zeros((H // 2, W)), {}, None)
