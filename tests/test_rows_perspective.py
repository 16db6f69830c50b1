"""The perspective row model and the shift tracker (``rows.perspective``), on synthetic frames."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.perspective import (
    columns_to_rows,
    comb_response,
    fit_perspective,
    perspective_basis,
    perspective_rows,
    search_bend,
    track_shift,
)

H, W = 240, 320
HORIZON = -30.0  # image row of the horizon (above the image)


def _bent_field(bend: float = 6.0, spacing_bottom: float = 100.0, row_width: float = 0.25):
    """Plant weights of rows x = c(y) + k d(y) that bend towards the horizon, and the truth.

    ``c(y) = W/2 + 0.1 u + bend * H / u`` with ``u = y - HORIZON``: the bend term of a ground
    row of constant curvature; ``d`` is linear in ``u`` (parallel ground rows).  Rows are
    ``row_width`` spacings wide.
    """
    y = np.arange(H, dtype=float)
    u = y - HORIZON
    c = W / 2 + 0.1 * (u - u[-1]) + bend * H / u - bend * H / u[-1]
    d = spacing_bottom * u / u[-1]
    x = np.arange(W, dtype=float)[None, :]
    phase = (x - c[:, None]) / d[:, None]
    dist = np.abs(phase - np.round(phase))
    weights = np.where(dist < row_width / 2, 0.5, 0.0).astype(np.float32)
    truth = CropRowTruth(offset=c - W / 2, spacing=d, first_row=0, height=H, width=W)
    return weights, truth


def _straight_start(truth: CropRowTruth) -> np.ndarray:
    """Rows -1, 0, 1 as straight lines fitted to the lower half of the truth (CAROLIF-like)."""
    y = np.arange(H, dtype=float)
    low = y >= H / 2
    cols = []
    for k in (-1, 0, 1):
        line = np.polyfit(y[low], truth.columns(k)[low], 1)
        cols.append(np.polyval(line, y))
    return np.column_stack(cols)


def test_basis_holds_the_bend_terms():
    u = np.array([0.5, 1.0, 2.0])
    basis = perspective_basis(u, 4)
    np.testing.assert_allclose(basis, np.column_stack([u, np.ones(3), 1 / u, 1 / u**2]))
    with pytest.raises(ValueError, match="n_terms"):
        perspective_basis(u, 1)


@pytest.mark.parametrize("tracker", [search_bend, track_shift])
def test_the_model_follows_rows_that_bend_near_the_horizon(tracker):
    weights, truth = _bent_field()
    start = _straight_start(truth)
    before = crda(start, truth)
    shifted = start + tracker(weights, start)[:, None]
    fitted = fit_perspective(weights, shifted)
    assert fitted is not None
    after = crda(fitted, truth)
    # the straight start misses the top; the model puts the rows back on the plants
    assert before < 0.75
    assert after > 0.9
    # the upper part of the image (below its first 5 %, where the synthetic bend turns
    # by more than a spacing in a few rows) is where the straight start is far off
    top = slice(H // 20, H // 5)
    err_before = np.abs(start[top, 1] - truth.columns(0)[top]).mean()
    err_after = np.abs(fitted[top, 1] - truth.columns(0)[top]).mean()
    assert err_after < 0.3 * err_before


@pytest.mark.parametrize("tracker", [search_bend, track_shift])
def test_shift_is_zero_on_rows_already_right(tracker):
    weights, truth = _bent_field()
    exact = truth.columns(np.array([-1, 0, 1]))
    shift = tracker(weights, exact)
    assert np.abs(shift).max() < 0.1 * truth.spacing.min() + 1.0


def test_bend_search_moves_the_top_of_a_straight_start_towards_the_rows():
    weights, truth = _bent_field()
    start = _straight_start(truth)
    shift = search_bend(weights, start)
    need = truth.columns(0) - start[:, 1]
    top = slice(H // 20, H // 5)
    assert np.abs(need[top] - shift[top]).mean() < 0.4 * np.abs(need[top]).mean()
    assert np.abs(shift[-20:]).max() < 1.0  # the bottom, where the start is right, stays


def test_comb_response_peaks_at_the_true_shift():
    weights, truth = _bent_field()
    exact = truth.columns(np.array([-1, 0, 1]))
    start = exact + 0.25 * truth.spacing[:, None]
    y_obs, spacing, fractions, response = comb_response(weights, start)
    assert response.shape == (len(y_obs), len(fractions)) == (H // 2, 24)
    np.testing.assert_allclose(response.mean(axis=1)[response.sum(axis=1) > 0], 1.0)
    # the start a quarter spacing right of the rows: the comb peaks at a shift of -0.25
    peak = fractions[np.argmax(response[-40:].mean(axis=0))]
    assert peak == pytest.approx(-0.25, abs=0.05)
    np.testing.assert_allclose(spacing, truth.spacing[y_obs])


def test_shift_tracker_refuses_bad_columns():
    weights, _ = _bent_field()
    with pytest.raises(ValueError, match="finite"):
        track_shift(weights, np.full((H, 3), np.nan))
    with pytest.raises(ValueError, match="shape"):
        search_bend(weights, np.zeros((10, 3)))


def test_fit_gives_none_without_a_vanishing_point_or_plants():
    weights, truth = _bent_field()
    parallel = np.column_stack([np.full(H, 100.0), np.full(H, 160.0), np.full(H, 220.0)])
    assert fit_perspective(weights, parallel) is None  # spacing does not shrink upwards
    start = _straight_start(truth)
    assert fit_perspective(np.zeros((H, W), np.float32), start) is None


def test_columns_to_rows_reproduces_the_columns():
    weights, truth = _bent_field()
    fitted = fit_perspective(weights, truth.columns(np.array([-1, 0, 1])))
    rows = columns_to_rows(fitted, support=7)
    assert [r.support for r in rows] == [7, 7, 7]
    back = rows_to_columns(rows, H, W)
    assert crda(back, truth) == pytest.approx(crda(fitted, truth), abs=0.01)
    assert np.median(np.abs(back - fitted)) < 0.2


def test_perspective_rows_needs_two_rows():
    weights, truth = _bent_field()
    rows = columns_to_rows(_straight_start(truth))
    assert perspective_rows(weights, rows[:1]) is None
    with pytest.raises(ValueError, match="shift"):
        perspective_rows(weights, rows, shift="dp")
    out = perspective_rows(weights, rows)
    assert out is not None and len(out) == 3
    start = crda(rows_to_columns(rows, H, W), truth)
    assert crda(rows_to_columns(out, H, W), truth) > max(0.85, start + 0.1)


def test_carolif_with_perspective_finds_synthetic_rows():
    from agbot_lite.rows.benchmark import make_detector
    from agbot_lite.synth.field import render_field

    frame = render_field("easy", seed=3)
    detector = make_detector("carolif-curved")
    assert detector.perspective
    result = detector.detect(frame.image)
    assert len(result.rows) == 3
    assert "perspective" in result.timings
    assert crda(result.columns(), frame.truth) > 0.8


def test_carolif_perspective_needs_the_refinement():
    from agbot_lite.rows.carolif import Carolif

    with pytest.raises(ValueError, match="perspective=True needs refine=True"):
        Carolif(perspective=True)
    with pytest.raises(ValueError, match="perspective"):
        Carolif(refine=True, perspective="yes")


def test_selected_refits_only_the_winning_seed():
    from agbot_lite.rows.benchmark import make_detector
    from agbot_lite.rows.plant_score import plant_weights, row_confidence
    from agbot_lite.synth.field import render_field

    frame = render_field("challenging", seed=2)
    every = make_detector("carolif-curved").detect(frame.image)
    selected = make_detector("carolif-curved", perspective="selected").detect(frame.image)
    plain = make_detector("carolif-curved", perspective=False).detect(frame.image)
    assert "perspective" in selected.timings and "perspective" not in plain.timings
    # the winning seed's rows are the plain detector's; the refit replaces them only when
    # the plants follow it at least as well, and the confidence is that of the rows returned
    weights = plant_weights(frame.image)
    assert selected.confidence == pytest.approx(row_confidence(weights, list(selected.rows)))
    assert selected.confidence >= plain.confidence - 1e-12
    assert len(every.rows) == len(selected.rows) == 3


@pytest.mark.parametrize("spacing_bottom", [90.0, 100.0])
def test_windows_cut_by_the_border_do_not_pull_the_fit(spacing_bottom):
    """Wide rows whose outer windows the image border cuts: only whole windows are fitted
    (a cut window's plant centre lies inside the image, off the row), so the fit started
    on the truth stays on it (about 0.004 spacings off on average with cut windows)."""
    weights, truth = _bent_field(bend=6.0, spacing_bottom=spacing_bottom, row_width=0.4)
    start = truth.columns(np.array([-1, 0, 1]))
    out = fit_perspective(weights, start)
    assert out is not None
    assert np.mean(np.abs(out - start) / truth.spacing[:, None]) < 0.002
