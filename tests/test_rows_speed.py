"""Speed paths of the row detectors give exactly what the plain paths give.

Each optimisation in ``rows/`` that replaces a loop or shares work between RANSAC seeds is
checked here against the plain computation it replaces (exact equality: the speed-ups are
meant to be output-preserving; speed itself is measured in ``benchmarks/ch3_rows.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.benchmark import CRBD_SETTINGS
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.hypotheses import rows_from_clusters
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


def test_polyfit_predict_is_numpy_polyval_exactly():
    from agbot_lite.rows._estimators import PolyFit

    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 1))
    for degree in range(4):
        fit = PolyFit(degree)
        fit.coef_ = rng.normal(size=degree + 1)
        assert np.array_equal(fit.predict(X), np.polyval(fit.coef_, X[:, 0]))


def test_joint_weighted_least_squares_matches_lstsq():
    from agbot_lite.rows.joint import _weighted_lstsq

    rng = np.random.default_rng(3)
    y = rng.uniform(0, 1, 400)
    k = rng.integers(-2, 3, 400).astype(float)
    v = np.vander(y, 4)
    a = np.hstack([v, v[:, 1:] * k[:, None]])
    b = a @ rng.normal(size=a.shape[1]) + rng.normal(0, 0.01, 400)
    wt = rng.uniform(0, 1, 400)
    want = np.linalg.lstsq(a * wt[:, None], b * wt, rcond=None)[0]
    np.testing.assert_allclose(_weighted_lstsq(a, b, wt), want, rtol=1e-9, atol=1e-10)
    single = a.copy()
    single[:, 4:] = 0.0  # one row only: the spacing is not determined (singular)
    want = np.linalg.lstsq(single * wt[:, None], b * wt, rcond=None)[0]
    np.testing.assert_allclose(_weighted_lstsq(single, b, wt), want, atol=1e-9)


def test_window_centroids_equal_the_take_along_axis_lookup():
    from agbot_lite.rows.plant_score import running_sums, window_centroids

    image, _ = perspective_field(weeds=40, seed=5)
    full0, full1 = running_sums(plant_weights(image))
    rng = np.random.default_rng(5)
    # contiguous sums, and strided views of them (the flat look-up must follow the view)
    for s0, s1 in ((full0, full1), (full0[1::2], full1[1::2]), (full0[:, :-1], full1[:, :-1])):
        width = s0.shape[1] - 1
        x = rng.uniform(-20, width + 20, (s0.shape[0], 5))
        half = rng.uniform(1, 15, x.shape)
        got, mass = window_centroids(s0, s1, x, half, width, return_mass=True)
        lo = np.clip(np.floor(x - half), 0, width).astype(int)
        hi = np.clip(np.ceil(x + half) + 1, 0, width).astype(int)
        weight = np.take_along_axis(s0, hi, 1) - np.take_along_axis(s0, lo, 1)
        moment = np.take_along_axis(s1, hi, 1) - np.take_along_axis(s1, lo, 1)
        assert np.array_equal(mass, weight)
        with np.errstate(invalid="ignore", divide="ignore"):
            np.testing.assert_array_equal(got, np.where(weight > 1e-6, moment / weight, np.nan))


def test_seeded_random_state_draws_what_a_new_random_state_draws():
    from agbot_lite.rows._estimators import seeded_random_state

    for seed in (0, 1, 22, 2**32 - 1):
        shared = seeded_random_state(seed)
        assert shared is seeded_random_state(seed)  # one object, re-seeded in place
        shared.randint(0, 100, 7)  # a used state is re-seeded all the same
        shared = seeded_random_state(seed)
        fresh = np.random.RandomState(seed)
        assert np.array_equal(shared.randint(0, 10**6, 50), fresh.randint(0, 10**6, 50))
        assert np.array_equal(shared.normal(size=5), fresh.normal(size=5))


def test_ransac_with_the_shared_state_equals_ransac_with_an_integer_seed():
    import sklearn
    from sklearn.linear_model import RANSACRegressor

    from agbot_lite.rows._estimators import PolyFit
    from agbot_lite.rows.cluster_rows import ransac_row

    rng = np.random.default_rng(4)
    y = rng.uniform(0, 120, 150)
    x = 0.2 * y + 40 + rng.normal(0, 1.0, 150)
    x[:40] = rng.uniform(0, 160, 40)  # outliers: RANSAC needs several trials
    points = np.column_stack([x, y])
    for seed in (0, 10, 21):
        row = ransac_row(points, 1, 3.0, random_state=seed)
        t = ((y - y.mean()) / np.ptp(y))[:, None]
        plain = RANSACRegressor(PolyFit(1), min_samples=2, residual_threshold=3.0,
                                max_trials=50, random_state=seed)
        with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
            plain.fit(t, x)
        assert row.support == int(plain.inlier_mask_.sum()) and plain.n_trials_ > 1
        assert row.y_min == y[plain.inlier_mask_].min()
        assert row.y_max == y[plain.inlier_mask_].max()


def test_curved_selection_reuses_the_perspective_step_scores():
    image, _ = perspective_field(weeds=600, seed=1)
    weights = plant_weights(image)
    detector = Carolif(**CURVED, hypotheses=3, perspective=True)
    result = detector.detect(image)
    assert len(result.hypothesis_scores) == 3
    # every seed's score is the confidence of that seed's final rows, computed afresh
    for k, score in enumerate(result.hypothesis_scores):
        rows = rows_from_clusters(detector, detector._fit, list(result.clusters), image,
                                  result.homography, *_follow_and_sums(detector, image, weights),
                                  k, {}, refine_sums(weights))
        assert rows[4] == score == row_confidence(weights, rows[2])
    assert result.confidence == max(result.hypothesis_scores)


def _follow_and_sums(detector, image, weights):
    from agbot_lite.rows.cluster_rows import band_sums
    from agbot_lite.rows.frontend import segment_mask

    mask = segment_mask(image, detector.min_exg)
    return (mask, band_sums(mask)), weights


def _plain_full_resolution(mask, clusters, noise, spacing):
    """The label spreading by a tree search for every pixel (before the block shortcut)."""
    from scipy.spatial import cKDTree

    from agbot_lite.rows.frontend import mask_points

    pixels = mask_points(mask, 1)
    sample = np.vstack([*clusters, noise]) if len(noise) else np.vstack(clusters)
    labels = np.concatenate(
        [np.full(len(c), k) for k, c in enumerate(clusters)] + [np.full(len(noise), -1)])
    dist, idx = cKDTree(sample).query(pixels, distance_upper_bound=1.5 * spacing + 1.0)
    found = np.isfinite(dist)
    pixel_labels = np.full(len(pixels), -1)
    pixel_labels[found] = labels[idx[found]]
    return [pixels[pixel_labels == k] for k in range(len(clusters))], pixels[pixel_labels < 0]


def test_label_spreading_by_blocks_equals_the_tree_search_for_every_pixel():
    from agbot_lite.rows.cluster_rows import full_resolution_clusters
    from agbot_lite.rows.frontend import mask_points

    rng = np.random.default_rng(0)
    for trial in range(24):
        h, w = rng.integers(20, 90, 2)
        mask = np.where(rng.random((h, w)) < rng.uniform(0.2, 0.8), 255, 0).astype(np.uint8)
        cell = int(rng.integers(2, 7))
        points = mask_points(mask, cell)
        if trial % 2:  # a random subset of the blocks, as subsample="random" keeps
            points = points[rng.random(len(points)) < 0.6]
        if len(points) < 4:
            continue
        # labels in vertical stripes (rows), some points noise: ties between blocks of
        # different labels are where a shortcut could differ
        label = (points[:, 0] // rng.integers(5, 25)).astype(int) % 3
        label[rng.random(len(points)) < 0.2] = -1
        clusters = [points[label == k] for k in range(3) if (label == k).any()]
        noise = points[label < 0]
        spacing = float(cell) * rng.uniform(1.0, 1.4)
        fast = full_resolution_clusters(mask, clusters, noise, spacing, cell)
        plain = _plain_full_resolution(mask, clusters, noise, spacing)
        assert len(fast[0]) == len(plain[0])
        assert all(np.array_equal(a, b) for a, b in zip(fast[0], plain[0], strict=True))
        assert np.array_equal(fast[1], plain[1])
        # and without the block size the function is the plain search itself
        slow = full_resolution_clusters(mask, clusters, noise, spacing)
        assert all(np.array_equal(a, b) for a, b in zip(slow[0], plain[0], strict=True))


def _assert_same_mapped_row(out, fitted, mapped):
    """A mapped row equals numpy.polyfit's fit of its mapped points: bit for bit for a curve;
    a straight row is the line through its two mapped points, solved directly, which is
    polyfit's least squares to rounding (docs/rows.md, "speed13")."""
    if len(mapped) != 2:
        assert np.array_equal(out.coef, fitted.coef)
        return
    np.testing.assert_allclose(out.coef, fitted.coef, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out.x_at(mapped[:, 1]), mapped[:, 0], rtol=0, atol=1e-9)


def test_rows_to_image_with_the_cached_inverse_equals_the_plain_mapping():
    import cv2

    from agbot_lite.rows.base import RowCurve
    from agbot_lite.rows.frontend import compose, rows_to_image, working_view

    rows = [RowCurve(np.array([0.1, 40.0]), 5.0, 110.0, 30),
            RowCurve(np.array([0.002, -0.3, 80.0]), 0.0, 119.0, 50)]
    image = np.zeros((240, 320, 3), np.uint8)
    _, warp_h = working_view(image, None, CRBD_SETTINGS["boundary_points"], (160, 120))
    shift = np.array([[1.0, 0, -100], [0, 1.0, -140], [0, 0, 1.0]])
    for homography in (warp_h, shift, warp_h):  # the third call hits the cache
        got = rows_to_image(rows, homography)
        inverse = np.linalg.inv(homography)
        for row, out in zip(rows, got, strict=True):
            if homography is shift:
                coef = compose(row.coef, 1.0, -inverse[1, 2])
                coef[-1] += inverse[0, 2]
                assert np.array_equal(out.coef, coef)
                continue
            n = 2 if row.degree <= 1 else 16
            pts = row.segment(n).reshape(-1, 1, 2).astype(np.float64)
            mapped = cv2.perspectiveTransform(pts, inverse).reshape(-1, 2)
            fitted = RowCurve.from_points(mapped[:, 0], mapped[:, 1], 1 if row.degree <= 1 else 3)
            _assert_same_mapped_row(out, fitted, mapped)
            assert (out.y_min, out.y_max, out.support) == (fitted.y_min, fitted.y_max,
                                                            row.support)


def test_row_curve_with_its_cached_derivative_equals_polyder_each_time():
    from agbot_lite.rows.base import RowCurve

    rng = np.random.default_rng(5)
    y = np.linspace(-50.0, 300.0, 97)
    for degree in range(0, 9):
        coef = rng.normal(size=degree + 1) * 10.0 ** -np.arange(degree + 1)[::-1]
        row = RowCurve(coef, 20.0, 200.0)
        for _ in range(2):  # the first call computes the derivative, the second reuses it
            if degree >= 2:
                inside = np.clip(y, 20.0, 200.0)
                plain = np.polyval(coef, inside) + np.polyval(np.polyder(coef), inside) * (
                    y - inside)
            else:
                plain = np.polyval(coef, y)
            assert np.array_equal(row.x_at(y), plain)
            dxdy = float(np.polyval(np.polyder(coef), 110.0)) if degree >= 1 else 0.0
            assert row.angle_deg() == float(np.degrees(np.arctan2(1.0, -dxdy)))
        assert "_polyder" not in repr(row)  # a cache, not a field


def _plain_search_bend(weights, columns, max_shift=3.5, n_grid=(57, 29), min_u=0.04):
    """search_bend's grid search as a plain loop (before the in-place arithmetic)."""
    from agbot_lite.rows.perspective import _horizon, comb_response

    h = weights.shape[0]
    y_obs, d, frac, response = comb_response(weights, columns)
    horizon = _horizon(np.asarray(columns, dtype=float))
    if horizon is None:
        return np.zeros(h)
    u = np.maximum(y_obs - horizon, min_u * h)
    g1 = 1 / u - 1 / u[-1]
    g2 = 1 / u**2 - 1 / u[-1] ** 2
    g1, g2 = g1 / g1[0], g2 / g2[0]
    n_bins = len(frac)
    a = np.linspace(-max_shift, max_shift, n_grid[0])
    rows = np.arange(len(y_obs))[None, :]
    best, best_ab = -np.inf, (0.0, 0.0)
    for b in np.linspace(-max_shift, max_shift, n_grid[1]):
        shift = a[:, None] * g1[None, :] + b * g2[None, :]
        index = (np.round(shift * n_bins).astype(int) + n_bins // 2) % n_bins
        score = response[rows, index].sum(axis=1)
        i = int(np.argmax(score))
        if score[i] > best:
            best, best_ab = float(score[i]), (float(a[i]), float(b))
    shift = (best_ab[0] * g1 + best_ab[1] * g2) * d
    return np.interp(np.arange(h), y_obs, shift)


def test_bend_search_in_place_equals_the_plain_grid_loop():
    from agbot_lite.rows.base import rows_to_columns
    from agbot_lite.rows.perspective import search_bend

    rng = np.random.default_rng(7)
    for seed in range(4):
        image, _ = perspective_field(weeds=100 * seed, seed=seed)
        weights = plant_weights(image)
        h, w = weights.shape
        for error in (0.0, 4.0, 9.0):
            start = seed_rows([-1, 0, 1], error=error)
            columns = rows_to_columns(start, h, w) + rng.normal(0, 1.0, (h, 1))
            assert np.array_equal(search_bend(weights, columns),
                                  _plain_search_bend(weights, columns))


def test_stored_fit_signatures_are_the_functions_own():
    import inspect

    from sklearn.utils.validation import has_fit_parameter

    from agbot_lite.rows._estimators import LinearFit, PolyFit

    for estimator in (PolyFit, LinearFit):
        stored = inspect.signature(estimator.fit)
        del estimator.fit.__signature__
        try:
            assert inspect.signature(estimator.fit) == stored
            assert str(inspect.signature(estimator(1).fit)) == "(X, y)"
        finally:
            estimator.fit.__signature__ = stored
        assert not has_fit_parameter(estimator(1), "sample_weight")


def test_perspective_bases_of_some_rows_are_those_rows_of_the_full_bases():
    """fit_perspective builds its two bases once and takes the observed rows from them."""
    from agbot_lite.rows.perspective import fit_perspective, perspective_basis

    rng = np.random.default_rng(8)
    u = rng.uniform(0.04, 1.5, 120)
    yn = np.sort(rng.uniform(0, 1, 120))
    iy = np.sort(rng.choice(120, 300))  # repeated rows, as (row, k) observations are
    for n_terms in range(2, 7):
        assert np.array_equal(perspective_basis(u[iy], n_terms), perspective_basis(u, n_terms)[iy])
    for n in (1, 2, 3, 4):
        assert np.array_equal(np.vander(yn[iy], n), np.vander(yn, n)[iy])
    # and the fit still finds the rows of a perspective field
    image, _ = perspective_field(weeds=50, seed=3)
    from agbot_lite.rows.base import rows_to_columns

    weights = plant_weights(image)
    columns = rows_to_columns(seed_rows([-1, 0, 1], error=2.0), *weights.shape)
    fitted = fit_perspective(weights, columns)
    assert fitted is not None and np.abs(fitted - rows_to_columns(
        seed_rows([-1, 0, 1]), *weights.shape)).mean() < 2.0


def _plain_row_confidence(weights, rows, reach=3.5, row_step=2):
    """row_confidence without the in-place arithmetic (the plain formula)."""
    from agbot_lite.rows.base import rows_to_columns

    if len(rows) < 2:
        return 0.0
    h, w = weights.shape
    cols = rows_to_columns(rows, h, w)[::row_step]
    wts = weights[::row_step]
    ok = np.isfinite(cols).all(axis=1)
    if not ok.any():
        return 0.0
    c = cols[ok, 1]
    d = np.maximum(np.abs(cols[ok, 2] - cols[ok, 0]) / 2.0, 1.0)
    x = np.arange(w, dtype=float)[None, :]
    near = np.abs(x - c[:, None]) <= reach * d[:, None]
    wn = np.where(near, wts[ok], 0.0)
    total = float(wn.sum())
    if total <= 1e-9:
        return 0.0
    theta = 2 * np.pi * (x - c[:, None]) / d[:, None]
    return float(max(0.0, float((wn * np.cos(theta)).sum())) / total)


def test_row_confidence_in_place_equals_the_plain_formula():
    """Equal to the plain float64 formula up to the float32 cosine (about 1e-7; the
    thresholds it meets are 0.05-0.4 apart)."""
    from agbot_lite.rows.base import RowCurve

    def same(a, b):
        return a == pytest.approx(b, abs=2e-6) and (a == 0.0) == (b == 0.0)

    for seed in range(3):
        image, _ = perspective_field(weeds=200 * seed, seed=seed)
        weights = plant_weights(image)
        for error in (0.0, 5.0, 20.0):
            rows = seed_rows([-1, 0, 1], error=error)
            assert same(row_confidence(weights, rows), _plain_row_confidence(weights, rows))
            two = rows[:2]  # two rows: the third one extrapolated
            assert same(row_confidence(weights, two), _plain_row_confidence(weights, two))
        # bent rows supported on the lower part of the image only (extrapolated above it)
        bent = [RowCurve(np.array([0.05, -3.0, 140.0 + 40 * k]), 100.0, 239.0) for k in (-1, 0, 1)]
        assert same(row_confidence(weights, bent), _plain_row_confidence(weights, bent))


def _plain_fit_rows(s0, s1, centre, spacing, *, degrees=(1, 1), ks=(-2, -1, 0, 1, 2),
                    fractions=(0.35, 0.3, 0.25, 0.2, 0.2, 0.2), row_step=2, tukey=0.15,
                    rows_y=None, image_shape=None, whole_windows=False):
    """rows.joint.fit_rows as it was before the shared-speed round: each pass builds its
    Vandermonde matrices from its own observations and indexes them by (row, k) pairs."""
    from agbot_lite.rows.joint import JointRows
    from agbot_lite.rows.plant_score import window_centroids

    def _weighted_lstsq(a, b, wt):  # as it was, too (numpy.all, (wt > 0).sum())
        aw = a * wt[:, None]
        try:
            coef = np.linalg.solve(aw.T @ aw, aw.T @ (b * wt))
        except np.linalg.LinAlgError:
            coef = None
        if coef is None or not np.all(np.isfinite(coef)):
            coef = np.linalg.lstsq(aw, b * wt, rcond=None)[0]
        return coef

    if rows_y is None:
        h, w = s0.shape[0], s0.shape[1] - 1
        y_all = np.arange(h - 1, -1, -row_step)[::-1]
        a0, a1 = s0[y_all], s1[y_all]
    else:
        h, w = image_shape
        y_all, a0, a1 = np.asarray(rows_y), s0, s1
    y = y_all.astype(float)
    k = np.asarray(ks, dtype=float)
    dc, dd = degrees
    n_pass = len(fractions)
    c_coef, d_coef = np.asarray(centre, float), np.asarray(spacing, float)
    n_obs = 0
    for step, fraction in enumerate(fractions):
        left = n_pass - 1 - step
        pc = min(dc, 1 if left >= 3 else 2 if left >= 1 and dc > 2 else dc)
        pd = min(dd, 1 if left >= 3 else dd)
        c = np.polyval(c_coef, y)
        d = np.polyval(d_coef, y)
        if not np.all(np.isfinite(d)) or np.median(d) <= 1.0:
            return None
        dpos = np.maximum(np.abs(d), 2.0)
        x = c[:, None] + k[None, :] * d[:, None]
        half = fraction * dpos[:, None] * np.ones_like(x)
        found, mass = window_centroids(a0, a1, x, half, w, return_mass=True)
        if whole_windows:
            inside = (x - half >= 0) & (x + half <= w - 1)
        else:
            inside = (x > -0.5 * dpos[:, None]) & (x < w - 1 + 0.5 * dpos[:, None])
        ok = np.isfinite(found) & inside
        iy, ik = np.nonzero(ok)
        if len(iy) < 10:
            return None
        yo, ko = y[iy], k[ik]
        scale = 1.0 / dpos[iy]
        b = found[iy, ik] * scale
        vc = np.vander(yo / h, pc + 1)
        vd = np.vander(yo / h, pd + 1)
        a = np.hstack([vc, vd * ko[:, None]]) * scale[:, None]
        m = mass[iy, ik]
        prior = np.sqrt(m / max(float(m.max()), 1e-12))
        wt = prior
        coef = None
        for _ in range(3):
            coef = _weighted_lstsq(a, b, wt)
            r = (b - a @ coef) / tukey
            wt = prior * np.where(np.abs(r) < 1, (1 - r**2) ** 2, 0.0)
            if (wt > 0).sum() < a.shape[1] + 2:
                break
        c_coef = coef[: pc + 1] / h ** np.arange(pc, -1, -1)
        d_coef = coef[pc + 1 :] / h ** np.arange(pd, -1, -1)
        n_obs = int((wt > 0).sum())
    return JointRows(c_coef, d_coef, image_shape or (h, w), n_obs)


def test_joint_fit_with_shared_powers_equals_the_plain_passes():
    from agbot_lite.rows.joint import fit_rows
    from agbot_lite.rows.plant_score import running_sums
    from tests.test_rows_refine import T0, XV, YV, P

    fits = 0
    for seed in range(3):
        image, _ = perspective_field(weeds=150 * seed, seed=seed)
        s0, s1 = running_sums(plant_weights(image))
        h = s0.shape[0]
        rows_y = np.arange(h - 1, -1, -2)[::-1]
        for error in (0.0, 4.0, 15.0):
            # the field's model x = c(y) + k d(y), shifted by ``error`` pixels
            centre = np.array([T0, XV - YV * T0 + error])
            spacing = np.array([P, -YV * P]) * (1.0 + error / 100.0)
            for degrees in ((1, 1), (2, 1), (3, 2)):
                for whole in (False, True):
                    options = dict(degrees=degrees, whole_windows=whole)
                    for extra in (dict(), dict(rows_y=rows_y, image_shape=image.shape[:2])):
                        sums = (s0[rows_y], s1[rows_y]) if extra else (s0, s1)
                        want = _plain_fit_rows(*sums, centre, spacing, **options, **extra)
                        got = fit_rows(*sums, centre, spacing, **options, **extra)
                        assert (got is None) == (want is None)
                        if want is not None:
                            fits += 1
                            assert np.array_equal(got.centre, want.centre)
                            assert np.array_equal(got.spacing, want.spacing)
                            assert got.n_observations == want.n_observations
    assert fits > 100


def test_window_bounds_by_ufuncs_equal_numpy_clip():
    from agbot_lite.rows.plant_score import window_bounds

    rng = np.random.default_rng(8)
    width = 320
    x = rng.uniform(-60, width + 60, (120, 5))
    half = rng.uniform(0, 20, (120, 1))
    x[0, :3] = [np.nan, -0.0, 5.0]  # NaN, a -0.0 difference and a window of width 0
    half[0] = 0.0
    x[1, :2] = [1e12, -1e12]
    for h in (half, half * np.ones((1, 5)), 3.0):
        with np.errstate(invalid="ignore"):  # NaN to int, as before
            lo, hi = window_bounds(x, h, width)
            assert np.array_equal(lo, np.clip(np.floor(x - h), 0, width).astype(int))
            assert np.array_equal(hi, np.clip(np.ceil(x + h) + 1, 0, width).astype(int))
    assert window_bounds(-3.5, 2.0, width) == (0, 0)
    assert window_bounds(10.2, 2.0, width) == (8, 14)


def test_window_centroids_divide_only_where_there_is_weight():
    from agbot_lite.rows.plant_score import running_sums, window_bounds, window_centroids

    image, _ = perspective_field(weeds=40, seed=6)
    weights = plant_weights(image)
    weights[:, 100:140] = 0.0  # empty windows (weight 0 -> NaN) inside the image too
    s0, s1 = running_sums(weights)
    width = s0.shape[1] - 1
    rng = np.random.default_rng(6)
    x = rng.uniform(-30, width + 30, (s0.shape[0], 5))
    half = rng.uniform(0, 12, (s0.shape[0], 1))
    got, mass = window_centroids(s0, s1, x, half, width, return_mass=True)
    lo, hi = window_bounds(x, half, width)
    rows = np.arange(s0.shape[0])[:, None]
    weight, moment = s0[rows, hi] - s0[rows, lo], s1[rows, hi] - s1[rows, lo]
    assert np.array_equal(mass, weight)
    with np.errstate(invalid="ignore", divide="ignore"):
        want = np.where(weight > 1e-6, moment / weight, np.nan)
    assert np.isnan(want).sum() > 20
    np.testing.assert_array_equal(got, want)


def test_polyfit_score_is_the_r2_with_numpy_mean_exactly():
    from agbot_lite.rows._estimators import PolyFit

    rng = np.random.default_rng(4)
    for n in (3, 17, 200, 1001):
        X = rng.normal(size=(n, 1))
        y = 3.0 * X[:, 0] + rng.normal(0, 0.5, n) + 100.0 * rng.uniform()
        fit = PolyFit(1).fit(X, y)
        residual = y - np.polyval(fit.coef_, X[:, 0])
        total = float(((y - y.mean()) ** 2).sum())
        assert fit.score(X, y) == 1.0 - float(residual @ residual) / max(total, 1e-12)


def test_ransac_row_equals_the_plain_sklearn_call():
    """ransac_row's own preparation (extent once) around the same RANSACRegressor call."""
    import sklearn
    from sklearn.linear_model import RANSACRegressor

    from agbot_lite.rows._estimators import PolyFit
    from agbot_lite.rows.cluster_rows import ransac_row
    from agbot_lite.rows.frontend import compose

    rng = np.random.default_rng(2)
    for trial in range(12):
        n = int(rng.integers(5, 300))
        y = np.round(rng.uniform(0, 120, n))
        x = np.round(0.2 * y + 40 + rng.normal(0, 2, n) + (rng.random(n) < 0.2) * 25)
        points = np.column_stack([x, y])
        degree = 1 + trial % 2
        got = ransac_row(points, degree, 4.0, random_state=trial)
        scale = max(float(np.ptp(y)), 1.0)
        t = ((y - y.mean()) / scale)[:, None]
        ransac = RANSACRegressor(PolyFit(degree), min_samples=degree + 1, residual_threshold=4.0,
                                 max_trials=50, random_state=trial)
        with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
            ransac.fit(t, x)
        coef = compose(ransac.estimator_.coef_, 1.0 / scale, -float(y.mean()) / scale)
        assert np.array_equal(got.coef, coef)
        inliers = y[ransac.inlier_mask_]
        assert (got.y_min, got.y_max, got.support) == (inliers.min(), inliers.max(),
                                                       ransac.inlier_mask_.sum())
    assert ransac_row(np.array([[1.0, 5.0], [2.0, 5.5], [3.0, 6.0], [4.0, 6.9]]), 1) is None


def _plain_rows_to_columns(rows, height, width, extrapolate=True):
    """rows_to_columns as before the shared-speed round (each row's column at the bottom
    evaluated twice: for the sort and for the centre test)."""
    y_ref = float(height - 1)
    y = np.arange(height, dtype=float)
    out = np.full((height, 3), np.nan)
    if len(rows) == 0:
        return out
    order = sorted(rows, key=lambda r: float(r.x_at(y_ref)))
    x_ref = np.array([float(r.x_at(y_ref)) for r in order])
    centre = width / 2.0
    curves = [r.x_at(y) for r in order]
    if len(order) >= 3:
        middles = np.arange(1, len(order) - 1)
        m = int(middles[np.argmin(np.abs(x_ref[middles] - centre))])
        return np.column_stack(curves[m - 1 : m + 2])
    if len(order) == 1:
        out[:, 1] = curves[0]
        return out
    left, right = curves
    if not extrapolate:
        side = 1 if abs(x_ref[0] - centre) <= abs(x_ref[1] - centre) else 0
        out[:, side] = left
        out[:, side + 1] = right
        return out
    if abs(x_ref[0] - centre) <= abs(x_ref[1] - centre):
        return np.column_stack([2 * left - right, left, right])
    return np.column_stack([left, right, 2 * right - left])


def test_rows_to_columns_with_each_bottom_column_once_equals_the_plain_version():
    from agbot_lite.rows.base import RowCurve, rows_to_columns

    rng = np.random.default_rng(9)
    for trial in range(60):
        n = int(rng.integers(0, 7))
        rows = []
        for _ in range(n):
            if trial % 3 == 0:  # curves on part of the image (continued linearly outside)
                coef = np.array([rng.normal(0, 0.003), rng.normal(0, 0.5), rng.uniform(0, 320)])
                rows.append(RowCurve(coef, float(rng.uniform(0, 100)), 239.0))
            else:
                rows.append(RowCurve(np.array([rng.normal(0, 0.5), rng.uniform(0, 320)]),
                                     0.0, 239.0))
        if n >= 2 and trial % 4 == 1:
            rows.append(rows[0])  # a tie: two rows with the same bottom column
        for extrapolate in (True, False):
            got = rows_to_columns(rows, 240, 320, extrapolate=extrapolate)
            want = _plain_rows_to_columns(rows, 240, 320, extrapolate=extrapolate)
            np.testing.assert_array_equal(got, want)


def test_window_centroids_with_half_widths_per_image_row_equal_the_full_array():
    from agbot_lite.rows.plant_score import running_sums, window_centroids

    image, _ = perspective_field(weeds=80, seed=7)
    s0, s1 = running_sums(plant_weights(image))
    rng = np.random.default_rng(7)
    x = rng.uniform(-30, 350, (s0.shape[0], 3))
    half = rng.uniform(0.5, 25, (s0.shape[0], 1))
    got = window_centroids(s0, s1, x, half, 320, return_mass=True)
    want = window_centroids(s0, s1, x, half * np.ones((1, 3)), 320, return_mass=True)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)


def _plain_row_density(s0, y, coef, half):
    width = s0.shape[1] - 1
    c = coef[0] * y + coef[1]
    d = np.abs(coef[2] * y + coef[3])
    x = c[:, None] + np.array([-1.0, 0.0, 1.0])[None, :] * d[:, None]
    lo = np.clip(np.round(x - half[:, None]), 0, width).astype(int)
    hi = np.clip(np.round(x + half[:, None]) + 1, 0, width).astype(int)
    mass = np.take_along_axis(s0, hi, 1) - np.take_along_axis(s0, lo, 1)
    return float(mass.sum() / max(3.0 * float((2 * np.round(half) + 1).sum()), 1.0))


def _plain_periodic_rows(weights, y_rows, coef, y0, lags=(0.4, 2.5), peak=0.8,
                         bins_per_row=10, column_step=2):
    """rows.refine.periodic_rows as before the shared-speed round (two copies of the
    weights: the rows below y0, then every column_step-th column of them)."""
    w = weights.shape[1]
    y_rows = np.asarray(y_rows, dtype=float)
    bottom = float(y_rows[-1])
    c1, c0, d1, d0 = (float(v) for v in coef)
    if d1 <= 1e-3:
        return None
    yv = -d0 / d1
    if yv > y0 - 5:
        return None
    xv = c1 * yv + c0
    below = y_rows >= y0
    cols = np.arange(0, w, column_step, dtype=float)
    weights = weights[below][:, ::column_step]
    t = (cols[None, :] - xv) / (y_rows[below][:, None] - yv)
    width = d1 / bins_per_row
    index = ((t - t.min()) / width).astype(int).ravel()
    hist = np.bincount(index, weights.ravel())
    hist -= hist.mean()
    ac = np.correlate(hist, hist, "full")[len(hist) - 1:]
    lag = np.arange(len(ac))
    local = np.zeros(len(ac), bool)
    local[1:-1] = (ac[1:-1] > ac[:-2]) & (ac[1:-1] >= ac[2:])
    local &= (lag >= lags[0] * bins_per_row) & (lag <= lags[1] * bins_per_row)
    if not local.any() or ac[local].max() <= 0:
        return None
    period = float(lag[local][ac[local] >= peak * ac[local].max()].min()) * width
    angle = 2 * np.pi * t / period
    phase = np.arctan2((weights * np.sin(angle)).sum(), (weights * np.cos(angle)).sum())
    phase /= 2 * np.pi
    t_bottom = (w / 2.0 - xv) / (bottom - yv)
    tc = (phase + np.round(t_bottom / period - phase)) * period
    return np.array([tc, xv - yv * tc, period, -yv * period])


def test_periodicity_and_row_density_equal_the_plain_versions():
    from agbot_lite.rows.refine import _row_density, periodic_rows
    from tests.test_rows_refine import T0, XV, YV, P

    found = 0
    for seed in range(3):
        image, _ = perspective_field(weeds=200 * seed, seed=seed)
        weights, s0, _ = refine_sums(plant_weights(image))
        y = np.arange(1, 240, 2, dtype=float)
        for error in (0.0, 3.0, 12.0):
            coef = np.array([T0, XV - YV * T0 + error, P * (1 + error / 50), -YV * P])
            for y0 in (60.0, 140.0, 230.0):
                want = _plain_periodic_rows(weights, y, coef, y0)
                got = periodic_rows(weights, y, coef, y0)
                assert (got is None) == (want is None)
                if want is not None:
                    found += 1
                    # the phase's sines and cosines in float32 (speed): equal to ~1e-7
                    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)
                below = y >= y0
                half = np.maximum(0.2 * np.abs(coef[2] * y[below] + coef[3]), 1.0)
                assert _row_density(s0[below], y[below], coef, half) == _plain_row_density(
                    s0[below], y[below], coef, half)
    assert found > 10


def test_mask_points_from_find_non_zero_equal_numpy_nonzero():
    import cv2

    from agbot_lite.rows.frontend import mask_points

    rng = np.random.default_rng(10)
    masks = [((rng.random((120, 160)) < p) * 255).astype(np.uint8) for p in (0.0, 0.02, 0.4)]
    masks.append(np.zeros((0, 5), np.uint8))
    masks.append(rng.random((37, 53)) < 0.3)  # bool
    masks.append((rng.random((40, 60)) < 0.3).astype(np.int32) * 7)  # another dtype
    masks.append(((rng.random((90, 140)) < 0.3) * 255).astype(np.uint8)[::2, 1::3])  # view
    for mask in masks:
        for downscale in (1, 2, 3, 5):
            if downscale > 1 and (mask.dtype != np.uint8 or mask.size == 0):
                continue  # cv2.resize takes the detectors' uint8 masks
            got = mask_points(mask, downscale)
            if downscale == 1:
                ys, xs = np.nonzero(mask)
                want = np.column_stack([xs, ys]).astype(float)
            else:
                h, w = mask.shape
                small = cv2.resize(mask, (max(1, w // downscale), max(1, h // downscale)),
                                   interpolation=cv2.INTER_AREA)
                ys, xs = np.nonzero(small >= 128)
                c = (downscale - 1) / 2.0
                want = np.column_stack([xs * downscale + c, ys * downscale + c]).astype(float)
            assert got.dtype == want.dtype and got.shape == want.shape
            np.testing.assert_array_equal(got, want)


def test_rows_to_image_in_one_transform_equals_mapping_each_row_alone():
    import cv2

    from agbot_lite.rows.base import RowCurve
    from agbot_lite.rows.frontend import rows_to_image, working_view

    image = np.zeros((240, 320, 3), np.uint8)
    _, homography = working_view(image, None, CRBD_SETTINGS["boundary_points"], (160, 120))
    inverse = np.linalg.inv(homography)
    rng = np.random.default_rng(11)
    assert rows_to_image([], homography) == []
    for n in (1, 3, 6):
        rows = []
        for k in range(n):
            lo = float(rng.uniform(0, 60))
            coef = (np.array([rng.normal(0, 0.2), rng.uniform(0, 160)]) if k % 2 else
                    np.array([rng.normal(0, 0.003), rng.normal(0, 0.2), rng.uniform(0, 160)]))
            rows.append(RowCurve(coef, lo, float(rng.uniform(lo + 5, 119)), int(rng.integers(99))))
        for row, out in zip(rows, rows_to_image(rows, homography), strict=True):
            pts = row.segment(2 if row.degree <= 1 else 16).reshape(-1, 1, 2).astype(np.float64)
            mapped = cv2.perspectiveTransform(pts, inverse).reshape(-1, 2)
            fitted = RowCurve.from_points(mapped[:, 0], mapped[:, 1], 1 if row.degree <= 1 else 3)
            _assert_same_mapped_row(out, fitted, mapped)
            assert (out.y_min, out.y_max, out.support) == (fitted.y_min, fitted.y_max,
                                                            row.support)


def test_rows_to_image_of_a_row_without_height_is_polyfits():
    # a straight row of one image row maps to two points on one image row: no line x(y)
    # through them, and the mapping keeps numpy.polyfit's answer (with its warning) as before
    import warnings

    import cv2

    from agbot_lite.rows.base import RowCurve
    from agbot_lite.rows.frontend import rows_to_image, working_view

    image = np.zeros((240, 320, 3), np.uint8)
    _, homography = working_view(image, None, CRBD_SETTINGS["boundary_points"], (160, 120))
    row = RowCurve(np.array([0.3, 50.0]), 40.0, 40.0, 3)
    mapped = cv2.perspectiveTransform(row.segment(2).reshape(-1, 1, 2),
                                      np.linalg.inv(homography)).reshape(-1, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = np.polyfit(mapped[:, 1], mapped[:, 0], 1)
        got = rows_to_image([row], homography)[0]
    assert mapped[0, 1] == mapped[1, 1]
    np.testing.assert_array_equal(got.coef, want)


def test_plant_weights_in_place_equal_the_clipped_difference():
    from agbot_lite.vision.vegetation import excess_green

    rng = np.random.default_rng(12)
    images = [perspective_field(weeds=100, seed=1)[0],
              rng.integers(0, 256, (60, 80, 3), dtype=np.uint8),
              np.zeros((10, 12, 3), np.uint8)]
    for image in images:
        for offset in (0.0, 0.02, 0.1):
            got = plant_weights(image, offset)
            want = np.clip(excess_green(image) - offset, 0.0, None)
            assert got.dtype == want.dtype == np.float32
            assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))


def test_lstsq_through_scipy_dgelsd_equals_numpy_lstsq_exactly():
    """rows._lstsq.lstsq is numpy.linalg.lstsq(a, b, rcond=None)[0] bit for bit, on the
    shapes the detectors solve (RANSAC's minimal samples and inlier refits, the
    refinement's and the perspective fit's designs), rank-deficient systems included."""
    from agbot_lite.rows._lstsq import lstsq

    rng = np.random.default_rng(12)
    for m, n in [(2, 2), (3, 3), (4, 2), (40, 3), (120, 4), (300, 5), (700, 7)]:
        for trial in range(60):
            if trial % 3 == 0:  # pixel rows, centred and scaled as ransac_row does
                t = np.round(rng.uniform(0, 120, m))
                a = np.vander((t - t.mean()) / max(float(np.ptp(t)), 1.0), n)
            elif trial % 3 == 1:
                a = rng.normal(size=(m, n)) * 10.0 ** rng.uniform(-3, 3, n)
            else:  # rank-deficient: a repeated column
                a = rng.normal(size=(m, n))
                a[:, -1] = a[:, 0]
            b = np.round(rng.uniform(0, 320, m))
            assert np.array_equal(lstsq(a, b), np.linalg.lstsq(a, b, rcond=None)[0])
    # shapes outside the fast path go through numpy itself
    wide, b2 = rng.normal(size=(2, 3)), rng.normal(size=(4, 2))
    assert np.array_equal(lstsq(wide, np.ones(2)), np.linalg.lstsq(wide, np.ones(2),
                                                                    rcond=None)[0])
    tall = rng.normal(size=(4, 2))
    assert np.array_equal(lstsq(tall, b2), np.linalg.lstsq(tall, b2, rcond=None)[0])
    # non-finite input: numpy's answer or numpy's error, either way the same
    for bad in (np.nan, np.inf):
        a = rng.normal(size=(6, 3))
        a[2, 1] = bad
        outcome = []
        for solve in (lstsq, lambda a, b: np.linalg.lstsq(a, b, rcond=None)[0]):
            try:
                outcome.append(solve(a, np.ones(6)))
            except np.linalg.LinAlgError as error:
                outcome.append(str(error))
        assert type(outcome[0]) is type(outcome[1])
        if isinstance(outcome[0], str):
            assert outcome[0] == outcome[1]
        else:
            np.testing.assert_array_equal(outcome[0], outcome[1])


def test_ransac_on_the_vandermonde_matrix_equals_ransac_on_t():
    """VanderFit on numpy.vander(t) (built once per fit) gives RANSAC exactly what PolyFit
    on t gives: coefficients, inlier mask and number of trials, degrees 0-3."""
    import sklearn
    from sklearn.linear_model import RANSACRegressor

    from agbot_lite.rows._estimators import PolyFit, VanderFit

    rng = np.random.default_rng(5)
    for trial in range(24):
        degree = trial % 4
        n = int(rng.integers(degree + 3, 250))
        t = rng.uniform(-0.5, 0.5, n)
        x = np.round(3 * t**2 - 20 * t + 60 + rng.normal(0, 1.5, n)
                     + (rng.random(n) < 0.25) * rng.uniform(-30, 30, n))
        fits = []
        for estimator, design in ((PolyFit(degree), t[:, None]),
                                  (VanderFit(degree), np.vander(t, degree + 1))):
            ransac = RANSACRegressor(estimator, min_samples=degree + 1, residual_threshold=3.0,
                                     max_trials=50, random_state=trial)
            with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
                ransac.fit(design, x)
            fits.append(ransac)
        plain, fast = fits
        assert np.array_equal(plain.estimator_.coef_, fast.estimator_.coef_)
        assert np.array_equal(plain.inlier_mask_, fast.inlier_mask_)
        assert plain.n_trials_ == fast.n_trials_


def test_row_curve_evaluation_equals_numpy_polyval_bit_for_bit():
    """RowCurve.x_at / angle_deg by the in-place Horner scheme (arrays) and on Python floats
    (one image row) against numpy.polyval and numpy.clip, signs of zero, NaN and infinite
    rows included."""
    from agbot_lite.rows.base import RowCurve

    def plain(row, y):
        y = np.asarray(y, dtype=float)
        if row.degree <= 1:
            return np.polyval(row.coef, y)
        inside = np.clip(y, row.y_min, row.y_max)
        return np.polyval(row.coef, inside) + np.polyval(np.polyder(row.coef), inside) * (
            y - inside)

    rng = np.random.default_rng(21)
    special = [0.0, -0.0, 20.0, 200.0, np.nan, np.inf, -np.inf, 1e300]
    for trial in range(80):
        degree = trial % 5
        coef = rng.normal(size=degree + 1) * 10.0 ** -rng.uniform(0, 4, degree + 1)
        if trial % 7 == 0:
            coef[rng.integers(0, degree + 1)] = (0.0, -0.0)[trial % 2]
        row = RowCurve(coef, 20.0, 200.0)
        ys = np.concatenate([rng.uniform(-100, 400, 50), np.round(rng.uniform(-5, 245, 20)),
                             special])
        with np.errstate(all="ignore"):
            want = plain(row, ys)
            got = row.x_at(ys)
            assert np.array_equal(np.signbit(got), np.signbit(want))
            np.testing.assert_array_equal(got, want)
            for y in ys:
                one = row.x_at(float(y))
                ref = plain(row, float(y))
                assert isinstance(one, np.float64)
                assert (np.isnan(one) and np.isnan(ref)) or (one == ref and np.signbit(one)
                                                             == np.signbit(ref))
        dxdy = float(np.polyval(np.polyder(coef), 110.0)) if degree >= 1 else 0.0
        assert row.angle_deg() == float(np.degrees(np.arctan2(1.0, -dxdy)))


def test_plant_weights_from_the_segmentation_exg_equal_their_own_exg():
    """The curved detector's plant weights from the full-image segmentation's ExG
    (segment_mask(return_exg=True)) are plant_weights(rgb) exactly, and the mask is the same."""
    from agbot_lite.rows.frontend import segment_mask

    rng = np.random.default_rng(4)
    image, _ = perspective_field(weeds=300, seed=3)
    noisy = np.clip(image.astype(int) + rng.integers(-40, 40, image.shape), 0, 255).astype(
        np.uint8)
    black = noisy.copy()
    black[:20] = 0  # black pixels: ExG's 0 / max(total, 1)
    for rgb in (image, noisy, black):
        for min_exg in (0.03, 0.1):
            mask, exg = segment_mask(rgb, min_exg, return_exg=True)
            assert np.array_equal(mask, segment_mask(rgb, min_exg))
            want = plant_weights(rgb)
            got = plant_weights(rgb, exg=exg)
            assert got.dtype == want.dtype and np.array_equal(got, want)


def test_row_curve_checks_refuse_what_numpy_isfinite_refuses():
    """RowCurve's bound checks (math.isfinite for floats) accept and refuse exactly what
    numpy.isfinite did, for Python, numpy and 0-d array bounds."""
    from agbot_lite.rows.base import RowCurve

    values = [0.0, 3, np.float64(2.0), np.float32(1.5), np.int64(4), np.array(5.0), np.nan,
              np.inf, -np.inf, np.float32(np.nan), np.array(np.inf)]
    for lo in values:
        for hi in values:
            want = bool(np.isfinite(lo) and np.isfinite(hi)) and not hi < lo
            try:
                RowCurve(np.array([0.5, 10.0]), lo, hi)
                got = True
            except ValueError:
                got = False
            assert got == want, (lo, hi)
    for coef in ([1.0, np.nan], [np.inf], []):
        with pytest.raises(ValueError):
            RowCurve(np.array(coef), 0.0, 1.0)


def test_band_sums_of_equal_bands_equal_reduceat():
    """_band_sums' reshaped sums for bands of equal height are the integers numpy's
    reduceat gives (the general path), for every band height dividing the image; other
    heights go through reduceat itself."""
    from agbot_lite.rows.cluster_rows import _band_sums, band_sums

    def plain(fg, starts):
        h, w = fg.shape
        order = np.argsort(starts)
        first = starts[order]
        band_of_row = np.searchsorted(first, np.arange(h), side="right") - 1
        rel_y = np.arange(h) - first[np.clip(band_of_row, 0, None)]
        pixels = fg.view(np.uint8)
        counts = np.add.reduceat(pixels, first, axis=0, dtype=np.int64)
        y_sums = np.add.reduceat(pixels * rel_y.astype(np.int32)[:, None], first, axis=0,
                                 dtype=np.int64)
        back = np.empty_like(order)
        back[order] = np.arange(len(order))
        out = []
        for per_column in (counts, counts * np.arange(w), y_sums):
            total = np.zeros((len(first), w + 1), np.int64)
            np.cumsum(per_column[back], axis=1, out=total[:, 1:])
            out.append(total)
        return out

    rng = np.random.default_rng(8)
    for h, w, band in [(240, 320, 8), (240, 320, 7), (120, 160, 1), (96, 50, 96), (61, 40, 4),
                       (64, 33, 16), (300, 10, 300)]:
        fg = rng.random((h, w)) < rng.uniform(0.05, 0.9)
        starts = np.maximum(np.arange(h, 0, -band) - band, 0)
        for got, want in zip(_band_sums(fg, starts), plain(fg, starts), strict=True):
            assert got.dtype == np.int64 and np.array_equal(got, want)
        top_down = np.arange(0, h, band)  # bands given top-down
        for got, want in zip(_band_sums(fg, top_down), plain(fg, top_down), strict=True):
            assert np.array_equal(got, want)
        mask = fg.astype(np.uint8) * 255
        for got, want in zip(band_sums(mask, band), plain(fg, starts), strict=True):
            assert np.array_equal(got, want)


def test_lstsq_workspace_cache_stays_bounded_and_answers_alike_beyond_it(monkeypatch):
    from agbot_lite.rows import _lstsq

    monkeypatch.setattr(_lstsq, "_WORKSPACE", {})
    monkeypatch.setattr(_lstsq, "_WORKSPACE_SIZES", 3)
    rng = np.random.default_rng(0)
    for m in range(3, 12):  # nine shapes, three cached
        a, b = rng.normal(size=(m, 2)), rng.normal(size=m)
        np.testing.assert_array_equal(_lstsq.lstsq(a, b), np.linalg.lstsq(a, b, rcond=None)[0])
    assert len(_lstsq._WORKSPACE) == 3

def test_geometry_spectrum_gather_through_flat_indices_equals_fancy_indexing():
    from agbot_lite.rows.geometry import _interpolate

    rng = np.random.default_rng(3)
    spectra = rng.normal(size=(60, 97)) + 1j * rng.normal(size=(60, 97))
    pos = rng.uniform(0, 95, size=(40, 60))
    pos[0] = 0.0  # ends of the interpolation range
    pos[1] = 95.0
    i = pos.astype(int)
    t = pos - i
    rows = np.arange(60)[None, :]
    plain = spectra[rows, i] * (1 - t) + spectra[rows, i + 1] * t
    fast = _interpolate(spectra, i, t)
    assert fast.shape == plain.shape and fast.tobytes() == plain.tobytes()


def test_geometry_phase_sum_of_one_shared_lookup_equals_equal_rows():
    from agbot_lite.rows.geometry import _phase_sum

    rng = np.random.default_rng(4)
    s = rng.normal(size=(1, 120)) + 1j * rng.normal(size=(1, 120))
    s[0, :10] = 0.0  # rows near the vanishing point count 0
    d = rng.uniform(1e-6, 80.0, size=(1, 120))
    xv = np.arange(-200.0, 520.0, 1.7)[:600]
    plain = _phase_sum(np.repeat(s, len(xv), axis=0), np.repeat(d, len(xv), axis=0), xv, 0.5)
    shared = _phase_sum(s, d, xv, 0.5)
    assert shared.tobytes() == plain.tobytes()


def test_geometry_refinement_grid_is_25_spacing_horizon_pairs_of_5_columns():
    from agbot_lite.rows.geometry import _refinement_offsets

    offs = _refinement_offsets()
    plain = np.array(np.meshgrid(*[np.linspace(-1, 1, 5)] * 3)).reshape(3, -1).T
    assert offs.tobytes() == plain.tobytes()
    pairs = offs[:, :2].reshape(25, 5, 2)
    # the shared lookup of each group of 5 rows is the lookup of every row of the group
    assert (pairs == pairs[:, :1]).all()
    assert len({tuple(p) for p in pairs[:, 0]}) == 25
    assert (offs[:, 2].reshape(25, 5) == np.linspace(-1, 1, 5)).all()


def test_rows_to_columns_with_cached_row_columns_equals_the_plain_version_every_time():
    from agbot_lite.rows.base import RowCurve, rows_to_columns

    rng = np.random.default_rng(12)
    for trial in range(40):
        n = int(rng.integers(1, 6))
        rows = [RowCurve(np.array([rng.normal(0, 0.003), rng.normal(0, 0.5),
                                   rng.uniform(0, 320)])[trial % 2:],
                         float(rng.uniform(0, 100)), float(rng.uniform(150, 239)))
                for _ in range(n)]
        # the same curves again and again (as within a frame), other heights in between
        for height in (240, 240, 120, 240, 241):
            for extrapolate in (True, False):
                got = rows_to_columns(rows, height, 320, extrapolate=extrapolate)
                want = _plain_rows_to_columns(rows, height, 320, extrapolate=extrapolate)
                np.testing.assert_array_equal(got, want)
                got += 1000.0  # the caller's own array: writing it leaves the curves' cache
        # a subset of the rows, and rows shared by two lists
        got = rows_to_columns(rows[::-1][:3], 240, 320)
        np.testing.assert_array_equal(got, _plain_rows_to_columns(rows[::-1][:3], 240, 320))
        assert not rows[0]._columns(240).flags.writeable


def _frame_arrays(frame: dict) -> list[np.ndarray]:
    out = []
    for value in frame.values():
        stack = [value]
        while stack:
            item = stack.pop()
            if isinstance(item, np.ndarray):
                out.append(item)
            elif isinstance(item, tuple):
                stack.extend(item)
    return out


@pytest.mark.parametrize("method", ["carolif", "carolif-curved"])
def test_retries_sharing_the_first_runs_frame_equal_retries_computing_their_own(method):
    from agbot_lite.rows.benchmark import make_detector
    from agbot_lite.rows.camera import retry_geometry
    from agbot_lite.rows.spacing import retry_dense
    from agbot_lite.rows.synthetic import row_field

    # dense, narrow rows (test_rows_spacing): the first run's rows do not follow the plants
    image, _ = row_field(spacing=20.0, row_width=5.0, offset=3.0, weeds=20, seed=2)
    frame: dict = {}
    first = make_detector(method, retry_below=0.0, geometry_retry_below=0.0)._detect(
        image, "rgb", frame)
    # (the straight setting's refinement observes every 6th row: its sums say so)
    assert "weights" in frame and ("sums" if method == "carolif-curved" else ("sums", 6)) in frame
    assert ((("follow", 0.03) in frame) == (method == "carolif-curved"))
    arrays = _frame_arrays(frame)
    kept = [a.copy() for a in arrays]
    assert arrays and not any(a.flags.writeable for a in arrays)  # no run can change them
    detector = make_detector(method)
    runs = []
    for scale in (0.5, 1 / 3):
        other = type(detector)(**{**detector.get_params(), "retry_scale": scale})
        runs.append((retry_dense(other, first, image, frame), retry_dense(other, first, image)))
    runs.append((retry_geometry(detector, first, image, frame["weights"], frame),
                 retry_geometry(detector, first, image)))
    for shared, own in runs:
        assert same_rows(shared.rows, own.rows)
        assert (shared.confidence, shared.reason) == (own.confidence, own.reason)
    assert all(np.array_equal(a, b) for a, b in zip(_frame_arrays(frame)[:len(kept)], kept,
                                                   strict=True))


def test_geometry_rescue_kept_in_the_frame_equals_a_new_rescue():
    from agbot_lite.rows.benchmark import make_detector
    from agbot_lite.rows.hypotheses import geometry_rescue

    image, _ = perspective_field(weeds=30, seed=2)
    weights = plant_weights(image)
    for method in ("carolif", "carolif-curved"):
        detector = make_detector(method)
        frame: dict = {}
        plain = geometry_rescue(detector, [], None, weights, {})
        first = geometry_rescue(detector, [], None, weights, {}, frame)
        again = geometry_rescue(detector, [], None, weights, {}, frame)  # from the frame
        assert len(frame) == 1 and len(plain[0]) == 3
        for got in (first, again):
            assert same_rows(got[0], plain[0]) and got[1] == plain[1]
        assert again[0] is not first[0]  # a new list each time


def test_joint_fit_median_equals_numpy_median_exactly():
    from agbot_lite.rows.joint import _median

    rng = np.random.default_rng(4)
    for n in list(range(1, 12)) + [119, 120, 121, 240]:
        for values in (rng.normal(1.0, 0.5, n), rng.integers(0, 3, n).astype(float),
                       np.full(n, 1.0), rng.normal(0, 1e300, n)):  # ties, overflow of a + b
            got, want = _median(values.copy()), float(np.median(values))
            assert got == want or (np.isinf(got) and np.isinf(want) and got == want), (n, got)


def test_the_speed_benchmarks_reference_clusters_every_pixel():
    # the straight crbd setting's point budget (max_points=350) is the fast detector's
    # own: the benchmark's reference keeps HDBSCAN on every foreground pixel
    import importlib.util
    from pathlib import Path

    from agbot_lite.rows.benchmark import CRBD_SETTINGS, METHOD_SETTINGS

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "ch3_rows.py"
    spec = importlib.util.spec_from_file_location("ch3_rows_for_test", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    for method in ("carolif", "carolif-curved"):
        settings = {**CRBD_SETTINGS, **METHOD_SETTINGS[method]}
        ref = bench.reference(settings)
        assert ref.max_points is None and ref.downscale == 1 and ref.plain_ransac
        # everything else as the fast detector's settings
        assert ref.refine_row_step == settings.get("refine_row_step", 2)
        assert ref.min_cluster_size == settings["min_cluster_size"]
    assert METHOD_SETTINGS["carolif"]["max_points"] == 350  # (what the reference drops)


def test_the_speed_benchmark_keeps_each_frames_least_cpu_of_passes_a_pass_apart(monkeypatch):
    # time_pair: each pass runs the fast detector over all frames in turn, then the
    # reference over its frames; each frame's least CPU of the passes (a fake clock)
    import importlib.util
    from pathlib import Path

    from agbot_lite.datasets.crbd import CropRowTruth

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "ch3_rows.py"
    spec = importlib.util.spec_from_file_location("ch3_rows_for_pairs", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    clock = {"t": 0.0}
    calls = []
    # CPU seconds per (detector, frame, pass): pass 1 is slow for frame 0 only
    cost = {("fast", 0): [0.030, 0.010, 0.020], ("fast", 1): [0.005, 0.007, 0.006],
            ("fast", 2): [0.009, 0.008, 0.004], ("ref", 0): [0.100, 0.300, 0.200],
            ("ref", 1): [0.090, 0.080, 0.070]}
    seen = {key: 0 for key in cost}

    class Result:
        def columns(self):
            return np.full((240, 3), np.nan)

    class Fake:
        def __init__(self, side):
            self.side = side

        def detect(self, image):
            frame = int(image[0, 0, 0])
            calls.append((self.side, frame))
            if len(calls) > 2:  # (the two warm-up calls cost nothing)
                key = (self.side, frame)
                clock["t"] += cost[key][seen[key]]
                seen[key] += 1
            return Result()

    monkeypatch.setattr(bench.time, "process_time", lambda: clock["t"])
    truth = CropRowTruth(np.zeros(240), np.full(240, 40.0), 0)
    frames = [(np.full((240, 320, 3), k, np.uint8), truth) for k in range(3)]
    fast_cpu, _, fast_crda, ref_cpu, _, ref_crda = bench.time_pair(
        Fake("fast"), Fake("ref"), frames, n_ref=2, passes=3)
    np.testing.assert_allclose(fast_cpu, [10.0, 5.0, 4.0])
    np.testing.assert_allclose(ref_cpu, [100.0, 70.0])
    assert fast_crda.shape == (3,) and ref_crda.shape == (2,)
    one_pass = [("fast", 0), ("fast", 1), ("fast", 2), ("ref", 0), ("ref", 1)]
    assert calls == [("fast", 0), ("ref", 0)] + 3 * one_pass
