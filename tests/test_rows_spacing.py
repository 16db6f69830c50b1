"""The half-spacing alias test (``rows.spacing``) and the detector step that undoes aliases."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.evaluate import crda, rows_to_columns
from agbot_lite.rows.perspective import columns_to_rows
from agbot_lite.rows.plant_score import plant_weights, row_confidence
from agbot_lite.rows.spacing import alias_parity, doubled_columns, row_densities, undo_aliases
from agbot_lite.rows.synthetic import row_field

SPACING = 90.0


def _field(**kwargs):
    """Thin rows SPACING px apart with weeds between them (the look of crop_row_061)."""
    image, truth = row_field(spacing=SPACING, offset=7.0, row_width=8.0, weeds=60,
                             seed=1, **kwargs)
    return image, truth, plant_weights(image)


def _columns(truth, spacing_factor: float = 1.0, shift: float = 0.0) -> np.ndarray:
    """Rows -1, 0, 1 of the truth with the spacing scaled and the centre shifted (spacings)."""
    c = truth.columns(0) + shift * truth.spacing
    d = truth.spacing * spacing_factor
    return np.column_stack([c - d, c, c + d])


def test_true_spacing_is_not_an_alias():
    _, truth, weights = _field()
    assert alias_parity(weights, _columns(truth)) is None
    rows, gaps = row_densities(weights, _columns(truth))
    assert rows.min() > 3 * gaps.max()  # every row holds plants, the gaps hardly any


@pytest.mark.parametrize(("shift", "parity"), [(0.0, 0), (0.5, 1)])
def test_half_spacing_is_an_alias_and_doubling_restores_the_rows(shift, parity):
    image, truth, weights = _field()
    half = _columns(truth, 0.5, shift)  # centre on a row (0) or on a gap (1)
    assert alias_parity(weights, half) == parity
    doubled = doubled_columns(half, parity, image.shape[1])
    # back on the true rows (the same three, or shifted by one row: CRDA's window shift)
    assert crda(doubled, truth) > 0.99


def test_too_little_visible_gives_no_verdict():
    _, truth, weights = _field()
    wide = _columns(truth, 2.0)  # rows -1..1 at twice the spacing do not fit the image width
    assert row_densities(weights, wide) is None
    assert alias_parity(weights, wide) is None
    with pytest.raises(ValueError, match="columns"):
        row_densities(weights, wide[:10])
    with pytest.raises(ValueError, match="parity"):
        doubled_columns(wide, 2, 320)


def _candidates(truth, factors):
    """Detector candidates (kept, rejected, image rows, seed rows, confidence not yet
    computed) at the given spacings."""
    return [([], [], columns_to_rows(_columns(truth, f), support=100), (), None)
            for f in factors]


def test_detector_undoes_an_alias_most_seeds_agree_on():
    from agbot_lite.rows.benchmark import make_detector
    from agbot_lite.rows.refine import refine_sums

    image, truth, weights = _field()
    detector = make_detector("carolif-curved")
    assert detector.alias_check
    sums = refine_sums(weights)
    out = undo_aliases(detector, _candidates(truth, (0.5, 0.5, 1.0)), image, weights, sums)
    for _, _, rows, _, confidence in out:
        assert crda(rows_to_columns(rows, *image.shape[:2]), truth) > 0.9
        # the confidence handed on to the selection is that of the rows handed on
        assert confidence is None or confidence == pytest.approx(row_confidence(weights, rows))
    # one alias among three seeds is left alone (one seed's poor rows can look like one)
    alone = _candidates(truth, (0.5, 1.0, 1.0))
    kept = undo_aliases(detector, alone, image, weights, sums)
    assert all(a[2] is b[2] for a, b in zip(alone, kept, strict=True))


def test_detector_finds_the_rows_of_an_alias_frame():
    """End to end: with the check the curved detector's rows hold the true spacing."""
    from agbot_lite.rows.benchmark import make_detector

    image, truth, _ = _field()
    result = make_detector("carolif-curved").detect(image)
    assert crda(result.columns(), truth) > 0.9
    assert "alias" in result.timings


def test_alias_check_needs_the_refinement():
    from agbot_lite.rows.carolif import Carolif

    with pytest.raises(ValueError, match="alias_check=True needs refine=True"):
        Carolif(alias_check=True)
    with pytest.raises(ValueError, match="alias_check"):
        Carolif(refine=True, alias_check="yes")


@pytest.mark.parametrize("spacing", [20.0, 24.0])
def test_dense_narrow_rows_are_found_by_the_retry(spacing):
    """Rows 20-24 px apart: the fixed row distance (30 top-view px, about 60 image px at
    the bottom) deletes neighbouring clusters and the rows found do not follow the plants;
    the retry with half the row distance and cluster size finds them."""
    from agbot_lite.rows.benchmark import make_detector

    image, truth = row_field(spacing=spacing, row_width=spacing / 4, offset=3.0, weeds=20,
                             seed=2)
    detector = make_detector("carolif-curved")
    assert detector.retry_below > 0
    # (without the geometry retry and the takeover too, which also find them: rows.camera)
    without = make_detector("carolif-curved", retry_below=0.0, geometry_retry_below=0.0,
                            geometry_takeover=None).detect(image)
    assert without.confidence < detector.retry_below and "retry" not in without.timings
    result = detector.detect(image)
    assert "retry" in result.timings
    assert result.confidence >= detector.retry_below
    assert crda(result.columns(), truth) > 0.95 > crda(without.columns(), truth) + 0.5
    geometry_only = make_detector("carolif-curved", retry_below=0.0).detect(image)
    assert "geometry_retry" in geometry_only.timings
    assert crda(geometry_only.columns(), truth) > 0.95


def test_confident_rows_are_not_retried():
    from agbot_lite.rows.benchmark import make_detector

    image, truth = row_field(spacing=60.0, row_width=10.0, seed=3)
    result = make_detector("carolif-curved").detect(image)
    assert "retry" not in result.timings
    assert crda(result.columns(), truth) > 0.95


def test_retry_settings_are_checked():
    from agbot_lite.rows.carolif import Carolif

    with pytest.raises(ValueError, match="retry_below"):
        Carolif(retry_below=1.5)
    with pytest.raises(ValueError, match="retry_scale"):
        Carolif(retry_scale=1.0)


def test_doubled_starts_are_refitted_as_the_seeds_are(monkeypatch):
    """The alias check refits through ``Carolif.refine_seed`` (``rows.hypotheses``), the
    seeds' own path: the detector's ``joint_options`` reach the joint fit, and with
    ``perspective="selected"`` (only the winning seed is refitted, later) no doubled start
    gets a perspective refit."""
    import agbot_lite.rows.hypotheses as hypotheses_module
    from agbot_lite.rows.benchmark import make_detector
    from agbot_lite.rows.refine import refine_sums

    image, truth, weights = _field()
    sums = refine_sums(weights)
    seen_options, refits = [], []
    real_refine = hypotheses_module.refine_rows

    def spy_refine(*args, **kwargs):
        seen_options.append(kwargs.get("joint_options"))
        return real_refine(*args, **kwargs)

    monkeypatch.setattr(hypotheses_module, "refine_rows", spy_refine)
    options = {"whole_windows": True}
    detector = make_detector("carolif-curved", perspective="selected", joint_options=options)
    monkeypatch.setattr(hypotheses_module, "perspective_refit",
                        lambda *a, **k: refits.append(1) or (a[1], None))
    out = undo_aliases(detector, _candidates(truth, (0.5, 0.5, 1.0)), image, weights, sums)
    assert seen_options == [options, options]  # the two flagged seeds
    assert refits == []
    for _, _, rows, _, confidence in out[:2]:
        assert crda(rows_to_columns(rows, *image.shape[:2]), truth) > 0.9
        assert confidence == pytest.approx(row_confidence(weights, rows))
