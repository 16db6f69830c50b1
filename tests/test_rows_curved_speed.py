"""Shortcuts of the curved option's seed loop and perspective refit (speed, curved-speed).

Each shortcut is checked against the plain computation it skips: a seed that is not
refined or not run gives what running it would give, a coarse-to-fine bend search lands
where the whole grid does; speed itself is measured in ``benchmarks/ch3_rows.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows import hypotheses
from agbot_lite.rows.base import rows_distance, rows_to_columns
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.perspective import search_bend
from agbot_lite.rows.plant_score import plant_weights
from agbot_lite.rows.refine import refine_sums
from tests.test_rows_perspective import _bent_field, _straight_start
from tests.test_rows_refine import perspective_field
from tests.test_rows_speed import CURVED, same_rows


def _count_refinements(monkeypatch) -> list[int]:
    calls: list[int] = []
    plain = hypotheses.refine_seed

    def counted(detector, rows, rgb, weights, sums, seed, stages=None):
        calls.append(seed)
        return plain(detector, rows, rgb, weights, sums, seed, stages)

    monkeypatch.setattr(hypotheses, "refine_seed", counted)
    return calls


def test_rows_distance_is_the_mean_offset_in_spacings():
    h = 50
    base = np.column_stack([np.full(h, 100.0), np.full(h, 140.0), np.full(h, 180.0)])
    assert rows_distance(base, base) == 0.0
    assert rows_distance(base + 4.0, base) == pytest.approx(0.1)  # 4 px of a 40 px spacing
    part = base.copy()
    part[: h - 5] = np.nan  # 5 comparable image rows are too few
    assert rows_distance(part, base) == np.inf
    assert rows_distance(None, base) == np.inf
    with pytest.raises(ValueError, match=r"rows_distance: a and b must be \(H, 3\)"):
        rows_distance(base[:, :2], base[:, :2])
    with pytest.raises(ValueError, match="of one shape"):
        rows_distance(base[:-1], base)


def test_a_seed_with_the_same_followed_rows_takes_the_earlier_seeds_result(monkeypatch):
    image, _ = perspective_field(weeds=600, seed=1)  # weedy: the seeds' rows differ a little
    plain = Carolif(**CURVED, hypotheses=3, perspective=True).detect(image)
    calls = _count_refinements(monkeypatch)
    # tolerance 0: only seeds whose followed rows are exactly an earlier seed's are skipped,
    # so the result is the plain one (the refinement is deterministic)
    exact = Carolif(**CURVED, hypotheses=3, perspective=True, same_rows=0.0).detect(image)
    assert same_rows(exact.rows, plain.rows)
    assert exact.hypothesis_scores == plain.hypothesis_scores
    refined_exact = len(calls)
    calls.clear()
    # a tolerance above every seed's distance: only seed 0 is refined, and every seed
    # then scores what seed 0 scores
    loose = Carolif(**CURVED, hypotheses=3, perspective=True, same_rows=1e9).detect(image)
    assert calls == [0]
    assert loose.seeds_skipped == 2
    assert len(set(loose.hypothesis_scores)) == 1
    single = Carolif(**CURVED, hypotheses=1, perspective=True).detect(image)
    assert same_rows(loose.rows, single.rows)
    assert refined_exact >= 1


def test_two_agreeing_seeds_stop_the_loop(monkeypatch):
    image, _ = perspective_field(weeds=600, seed=1)
    calls = _count_refinements(monkeypatch)
    follows: list[int] = []
    plain_follow = hypotheses.follow_seed

    def counted(detector, fit, clusters, homography, follow, seed, stages):
        follows.append(seed)
        return plain_follow(detector, fit, clusters, homography, follow, seed, stages)

    monkeypatch.setattr(hypotheses, "follow_seed", counted)
    result = Carolif(**CURVED, hypotheses=3, perspective=True, same_rows=1e9,
                     stop_on_same=True).detect(image)
    # seed 1 coincides with seed 0 (any distance does here): seed 2 is not even followed
    assert follows == [0, 1] and calls == [0]
    assert len(result.hypothesis_scores) == 2
    assert result.hypothesis_scores[0] == result.hypothesis_scores[1]
    assert result.seeds_skipped == 2 and "skipped" not in result.timings  # a count, not ms


def test_with_plausible_selection_the_loop_does_not_stop_at_an_implausible_seed(monkeypatch):
    image, _ = perspective_field(weeds=30, seed=2)
    calls = _count_refinements(monkeypatch)
    monkeypatch.setattr(hypotheses, "plausible", lambda rows, shape: False)
    Carolif(**CURVED, hypotheses=3, perspective=True, stop_confidence=0.3,
            plausible_selection=True).detect(image)
    assert calls == [0, 1, 2]  # every seed ran: a stop would leave nothing to choose from
    calls.clear()
    stopped = Carolif(**CURVED, hypotheses=3, perspective=True,
                      stop_confidence=0.3).detect(image)
    assert calls == [0] and stopped.seeds_skipped == 2  # without the selection it stops


def test_stopping_at_a_confident_seed_returns_that_seeds_rows(monkeypatch):
    image, truth = perspective_field(weeds=30, seed=2)
    single = Carolif(**CURVED, hypotheses=1, perspective=True).detect(image)
    assert single.confidence > 0.3
    calls = _count_refinements(monkeypatch)
    stopped = Carolif(**CURVED, hypotheses=3, perspective=True,
                      stop_confidence=0.3).detect(image)
    assert calls == [0]  # seeds 1 and 2 were not run
    assert stopped.seeds_skipped == 2
    assert stopped.hypothesis_scores == (single.confidence,)
    assert same_rows(stopped.rows, single.rows)
    assert crda(rows_to_columns(stopped.rows, *image.shape[:2]), truth) > 0.9
    calls.clear()
    # a confidence no seed reaches: every seed runs, the plain selection
    never = Carolif(**CURVED, hypotheses=3, perspective=True, stop_confidence=1.0).detect(image)
    assert calls == [0, 1, 2]
    plain = Carolif(**CURVED, hypotheses=3, perspective=True).detect(image)
    assert same_rows(never.rows, plain.rows)
    assert never.hypothesis_scores == plain.hypothesis_scores


def test_an_alias_does_not_stop_the_seed_loop(monkeypatch):
    image, _ = perspective_field(weeds=30, seed=2)
    calls = _count_refinements(monkeypatch)
    monkeypatch.setattr(hypotheses, "aliased", lambda detector, rows, weights, sums: True)
    result = Carolif(**CURVED, hypotheses=3, perspective=True, alias_check=True,
                     stop_confidence=0.0).detect(image)
    # every seed is needed for the alias check's vote (the alias refits add calls)
    assert calls[:3] == [0, 1, 2]
    assert len(result.hypothesis_scores) == 3


def test_coarse_to_fine_bend_search_finds_the_full_grid_shift():
    weights, truth = _bent_field()
    start = _straight_start(truth)
    full = search_bend(weights, start)
    for stride in [(2, 2), (4, 2)]:
        np.testing.assert_allclose(search_bend(weights, start, stride=stride), full)
    assert np.array_equal(search_bend(weights, start, stride=(1, 1)), full)
    with pytest.raises(ValueError, match="stride"):
        search_bend(weights, start, stride=(0, 2))


def test_the_curved_shortcuts_still_find_synthetic_rows():
    fast = dict(CURVED, hypotheses=3, perspective=True, alias_check=True,
                stop_confidence=0.4, same_rows=0.02, stop_on_same=True, bend_stride=(4, 2))
    for seed in range(3):
        image, truth = perspective_field(weeds=30, seed=seed)
        result = Carolif(**fast).detect(image)
        assert crda(rows_to_columns(result.rows, *image.shape[:2]), truth) > 0.85


def test_bend_grid_reaches_the_bend_search_and_the_default_call_is_unchanged(monkeypatch):
    from agbot_lite.rows import perspective

    seen: list[dict] = []
    plain = perspective.search_bend

    def recorded(weights, columns, **options):
        seen.append(options)
        return plain(weights, columns, **options)

    monkeypatch.setattr(perspective, "search_bend", recorded)
    image, truth = perspective_field(weeds=30, seed=0)
    fast = dict(CURVED, perspective=True, bend_stride=(4, 2))
    Carolif(**fast).detect(image)
    assert seen and all("n_grid" not in o and o["stride"] == (4, 2) for o in seen)
    seen.clear()
    result = Carolif(**fast, bend_grid=(29, 15)).detect(image)
    assert seen and all(o["n_grid"] == (29, 15) for o in seen)
    # a coarser grid still finds the rows of a bent synthetic field
    assert crda(rows_to_columns(result.rows, *image.shape[:2]), truth) > 0.85


def test_a_coarse_bend_grid_lands_within_its_step_of_the_fine_one():
    weights, truth = _bent_field()
    start = _straight_start(truth)
    fine = search_bend(weights, start)
    coarse = search_bend(weights, start, n_grid=(29, 15))
    spacing = np.abs(start[:, 2] - start[:, 0]) / 2.0
    # the coarse grid's step is 0.25 / 0.5 spacings of a and b (each term 1 at the top):
    # its shift is within one step of both terms of the fine one's
    assert np.max(np.abs(coarse - fine) / spacing) <= 0.75


@pytest.mark.parametrize("bad, match", [
    (dict(stop_confidence=1.5), "stop_confidence"),
    (dict(stop_confidence=float("nan")), "stop_confidence"),
    (dict(same_rows=-0.1), "same_rows"),
    (dict(bend_stride=(0, 2)), "bend_stride"),
    (dict(bend_stride=(2,)), "bend_stride"),
    (dict(bend_grid=(1, 15)), "bend_grid"),
    (dict(bend_grid=(29, 15.5)), "bend_grid"),
    (dict(bend_grid=29), "bend_grid"),
    (dict(stop_confidence=0.4, refine=False, perspective=False), "stop_confidence"),
    (dict(same_rows=0.05, refine=False, perspective=False), "same_rows"),
    (dict(stop_on_same=True), "same_rows"),
    (dict(stop_moved=-1.0), "stop_moved"),
    (dict(stop_moved=0.1, refine=False, perspective=False), "stop_moved"),
    (dict(stop_on_same=1, same_rows=0.05), "stop_on_same"),
])
def test_bad_shortcut_settings_name_the_argument(bad, match):
    with pytest.raises(ValueError, match=match):
        Carolif(**dict(CURVED, **bad))




def test_alias_check_tests_and_refits_seeds_sharing_rows_once(monkeypatch):
    from agbot_lite.rows import spacing

    image, _ = perspective_field(weeds=30, seed=2)
    detector = Carolif(**CURVED, hypotheses=3, perspective=True, alias_check=True)
    single = Carolif(**CURVED, hypotheses=1, perspective=True).detect(image)
    rows = list(single.rows)
    weights = plant_weights(image)
    sums = refine_sums(weights)
    tested: list[int] = []
    monkeypatch.setattr(spacing, "alias_parity",
                        lambda w, cols, **kw: tested.append(1) or 0)  # every seed an alias
    calls = _count_refinements(monkeypatch)
    candidates = [([], [], rows, (), 0.0), ([], [], rows, (), 0.0),
                  ([], [], list(rows), (), 0.0)]  # two seeds share one list, one a copy
    out = spacing.undo_aliases(detector, candidates, image, weights, sums)
    assert len(tested) == 2 and len(calls) == 2  # the shared list once, the copy once
    assert out[0][2] is out[1][2]  # the twins get the same refit
    assert same_rows(out[0][2], out[2][2])


def test_a_stop_at_the_first_seed_skips_the_alias_vote(monkeypatch):
    from agbot_lite.rows import spacing

    image, _ = perspective_field(weeds=30, seed=2)
    votes: list[int] = []
    plain = spacing.undo_aliases
    monkeypatch.setattr(spacing, "undo_aliases",
                        lambda *a: votes.append(len(a[1])) or plain(*a))
    settings = dict(CURVED, perspective=True, alias_check=True)
    one = Carolif(**settings, hypotheses=1).detect(image)
    assert votes == [1]
    stopped = Carolif(**settings, hypotheses=3, stop_confidence=0.0).detect(image)
    assert votes == [1]  # no vote: one seed that is no alias cannot be most seeds
    assert same_rows(stopped.rows, one.rows)


def test_a_seed_the_refinement_hardly_moved_stops_the_loop(monkeypatch):
    image, truth = perspective_field(weeds=30, seed=2)
    single = Carolif(**CURVED, hypotheses=1, perspective=True).detect(image)
    refined = rows_to_columns(single.rows, *image.shape[:2])
    followed = rows_to_columns(single.seed_rows, *image.shape[:2])
    moved = rows_distance(followed, refined)
    assert 0.0 < moved < 0.5
    calls = _count_refinements(monkeypatch)
    # at or above the distance seed 0's refinement moved its rows: stop there
    stopped = Carolif(**CURVED, hypotheses=3, perspective=True, stop_moved=moved).detect(image)
    assert calls == [0] and stopped.seeds_skipped == 2
    assert same_rows(stopped.rows, single.rows)
    calls.clear()
    # below it: seed 0 does not stop the loop
    Carolif(**CURVED, hypotheses=3, perspective=True, stop_moved=0.5 * moved).detect(image)
    assert calls[0] == 0 and len(calls) >= 2
