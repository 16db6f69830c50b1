"""The joint row refinement (``refine_rows``) and the periodic spacing (``periodic_rows``)."""

from __future__ import annotations

import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.rows.base import RowCurve
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.refine import periodic_rows, refine_rows
from agbot_lite.vision.vegetation import excess_green

H, W = 240, 320
SOIL = np.array([125, 95, 70], np.float32)
LEAF = np.array([60, 135, 45], np.float32)
# rows through the vanishing point (XV, YV): x = XV + (y - YV) (T0 + k P)
XV, YV, T0, P = 170.0, -60.0, -0.05, 0.3


def perspective_field(weeds: int = 0, seed: int = 0) -> tuple[np.ndarray, CropRowTruth]:
    """Straight rows converging to a vanishing point above the image, widths in perspective."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    t = (xx - XV) / (yy - YV)
    phase = (t - T0) / P
    plant = np.abs(phase - np.round(phase)) < 0.08
    for _ in range(weeds):
        cx, cy, r = rng.integers(0, W), rng.integers(0, H), rng.integers(2, 5)
        plant |= (xx - cx) ** 2 + (yy - cy) ** 2 < r**2
    image = SOIL + rng.normal(0, 8, (H, W, 1)).astype(np.float32)
    image = np.clip(np.where(plant[..., None], LEAF, image), 0, 255).astype(np.uint8)
    y = np.arange(H, dtype=float)
    truth = CropRowTruth(XV + (y - YV) * T0 - W / 2, (y - YV) * P, 0, H, W)
    return image, truth


def seed_rows(ks, error: float = 0.0, y_min: float = 140.0) -> list[RowCurve]:
    """Straight rows k of the field over the lower image, shifted by ``error`` pixels."""
    return [RowCurve(np.array([T0 + k * P, XV - YV * (T0 + k * P) + error]), y_min, H - 1.0)
            for k in ks]


def test_refine_follows_converging_rows_to_the_top():
    image, truth = perspective_field(weeds=20)
    rows = refine_rows(image, seed_rows([-1, 0, 1], error=4.0))
    assert rows is not None and len(rows) == 3
    assert all(r.y_min == 0 and r.y_max == H - 1 for r in rows)
    # seeds 4 px off (a tenth of the spacing at the top): CRDA near 0 at the top rows
    seeds = rows_to_columns(seed_rows([-1, 0, 1], error=4.0), H, W)
    assert crda(seeds, truth) < 0.6
    assert crda(rows_to_columns(rows, H, W), truth) > 0.9


def test_periodic_spacing_fills_the_rows_between_seeds():
    image, truth = perspective_field()
    every_second = seed_rows([-2, 0, 2])
    with_period = refine_rows(image, every_second)
    without = refine_rows(image, every_second, periodic=False)
    assert crda(rows_to_columns(with_period, H, W), truth) > 0.9
    assert crda(rows_to_columns(without, H, W), truth) < 0.5
    # the periodic step alone: period P in t = (x - x_v) / (y - y_v)
    coef = np.array([T0, XV - YV * T0, 2 * P, -YV * 2 * P])
    found = periodic_rows(np.clip(excess_green(image), 0, None), np.arange(H), coef, 100)
    assert abs(found[2] - P) < 0.05 * P


def test_periodic_rows_needs_a_vanishing_point():
    image, _ = perspective_field()
    parallel = np.array([0.0, 160.0, 0.0, 60.0])  # d1 = 0: parallel image rows
    weights = np.clip(excess_green(image), 0, None)
    assert periodic_rows(weights, np.arange(H), parallel, 100) is None


def test_refine_needs_two_rows():
    image, _ = perspective_field()
    assert refine_rows(image, seed_rows([0])) is None


def test_carolif_refine_keeps_seeds_and_empty_field_gives_nothing():
    image, truth = perspective_field(weeds=10)
    settings = dict(roi=(0, 120, 320, 240), row_distance=40.0, min_cluster_size=80)
    plain = Carolif(**settings).detect(image)
    refined = Carolif(**settings, refine=True).detect(image)
    assert plain.seed_rows == () and "refine" not in plain.timings
    assert len(refined.rows) == 3 and len(refined.seed_rows) == len(plain.rows)
    assert "refine" in refined.timings
    assert crda(refined.columns(), truth) > max(0.9, crda(plain.columns(), truth))
    soil = np.full((H, W, 3), SOIL.astype(np.uint8))
    empty = Carolif(**settings, refine=True).detect(soil)
    assert empty.rows == () and empty.seed_rows == ()


def striped_field(weak: float, seed: int = 0) -> tuple[np.ndarray, CropRowTruth]:
    """The perspective field plus weed strips half-way between the rows.

    A strip has a fraction ``weak`` of a row's plants (random pixels), so the plants' period
    is still P, but the autocorrelation peak at P / 2 is almost as high as the one at P.
    """
    image, truth = perspective_field(seed=seed)
    rng = np.random.default_rng(seed + 1)
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    phase = ((xx - XV) / (yy - YV) - T0) / P + 0.5
    strip = (np.abs(phase - np.round(phase)) < 0.08) & (rng.random((H, W)) < weak)
    image[strip] = LEAF.astype(np.uint8)
    return image, truth


def test_periodic_estimate_is_checked_against_the_seeds():
    image, truth = striped_field(weak=0.6)
    seeds = seed_rows([-1, 0, 1])
    # unchecked, the periodic step takes the half period (rows on the weed strips)
    unchecked = refine_rows(image, seeds, check_periodic=0.0)
    assert crda(rows_to_columns(unchecked, H, W), truth) < 0.5
    # checked: the half-period rows carry less plant weight per pixel, the seeds are kept
    checked = refine_rows(image, seeds)
    assert crda(rows_to_columns(checked, H, W), truth) > 0.9


def test_merge_duplicate_rows_drops_the_weaker_twin():
    from agbot_lite.rows.cluster_rows import merge_duplicate_rows

    rows = seed_rows([-1, 0, 1], y_min=100.0)
    twin = RowCurve(rows[1].coef + np.array([0.0, 3.0]), 100.0, H - 1.0, support=5)
    strong = [RowCurve(r.coef, r.y_min, r.y_max, support=50) for r in rows]
    merged = merge_duplicate_rows([strong[2], twin, strong[0], strong[1]])
    assert len(merged) == 3 and all(r.support == 50 for r in merged)
    assert [float(r.x_at(239.0)) for r in merged] == sorted(float(r.x_at(239.0)) for r in strong)
    # evenly spaced rows, or only two rows (no spacing to compare with): nothing dropped
    assert len(merge_duplicate_rows(strong)) == 3
    assert len(merge_duplicate_rows([strong[1], twin])) == 2


def test_crbd_settings_keep_faint_plants():
    """CRBD's ExG floor (0.03) keeps young, pale plants that the default floor (0.05) drops."""
    from agbot_lite.rows.benchmark import make_detector

    image, truth = perspective_field(weeds=10)
    plant = (image == LEAF.astype(np.uint8)).all(axis=2)
    image[plant] = (100, 106, 100)  # ExG = 12 / 306 = 0.039
    crbd = make_detector("carolif-curved")
    assert crbd.min_exg < 0.039
    # (the clusters see nothing; the geometry fallback works on the soft weights instead)
    strict = {**crbd.get_params(), "min_exg": 0.05, "geometry_fallback": False,
              "geometry_takeover": None}
    assert Carolif(**strict).detect(image).rows == ()
    assert crda(crbd.detect(image).columns(), truth) > 0.9
