"""Jousselme distance (eq. 6.13) and the three entropies (eq. 6.9-6.11, §6.4.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agbot_lite.evidence import (
    Frame,
    MassFunction,
    distance_matrix,
    entropy,
    jaccard_matrix,
    jousselme,
)
from agbot_lite.evidence import reference as ref
from agbot_lite.evidence.measures import entropy_terms

ABC = Frame("ABC")


def random_mass(draw_values, size=3):
    v = np.array(draw_values, dtype=np.float64)
    v[0] = 0.0
    if v.sum() < 1e-6:
        v[-1] = 1.0
    return v / v.sum()


masses = st.lists(st.one_of(st.just(0.0), st.floats(0.01, 1.0)), min_size=8, max_size=8).map(
    random_mass
)
bayesian = st.lists(st.floats(0.001, 1.0), min_size=2, max_size=6).map(
    lambda p: np.asarray(p) / np.sum(p)
)


def test_jaccard_matrix_entries():
    d = jaccard_matrix(ABC)
    assert d.shape == (8, 8)
    assert d[1, 1] == 1 and d[1, 2] == 0
    assert d[1, 5] == pytest.approx(0.5)  # |A ∩ AC| / |A ∪ AC| = 1/2
    assert d[3, 6] == pytest.approx(1 / 3)  # |AB ∩ BC| / |AB ∪ BC| = 1/3
    np.testing.assert_array_equal(d, d.T)


def test_jousselme_extremes_and_hand_value():
    a = MassFunction(ABC, {"A": 1.0})
    b = MassFunction(ABC, {"B": 1.0})
    assert jousselme(a, a) == 0.0
    assert jousselme(a, b) == pytest.approx(1.0)
    # A vs AC: diff = (1, -1) on (A, AC); ½ (1 - 2·½ + 1) = ½
    assert jousselme(a, MassFunction(ABC, {"AC": 1.0})) == pytest.approx(math.sqrt(0.5))


@settings(max_examples=40, deadline=None)
@given(masses, masses)
def test_jousselme_symmetric_bounded_and_matches_reference(x, y):
    m1, m2 = MassFunction(ABC, x), MassFunction(ABC, y)
    d = jousselme(m1, m2)
    assert 0.0 <= d <= 1.0 + 1e-12
    assert d == pytest.approx(jousselme(m2, m1))
    r1 = {ABC.subset(int(a)): float(x[a]) for a in np.flatnonzero(x)}
    r2 = {ABC.subset(int(a)): float(y[a]) for a in np.flatnonzero(y)}
    assert d == pytest.approx(ref.jousselme(r1, r2, frozenset("ABC")), abs=1e-12)


def test_distance_matrix_shape_and_diagonal():
    ms = [MassFunction(ABC, {"A": 1}), MassFunction(ABC, {"B": 1}), MassFunction(ABC, {"AC": 1})]
    dm = distance_matrix(ms)
    assert dm.shape == (3, 3)
    np.testing.assert_allclose(np.diag(dm), 0)
    assert dm[0, 1] == pytest.approx(1.0)


def test_example_6_5_all_three_entropies_are_log2_3():
    m = MassFunction("abc", {"a": 1 / 3, "b": 1 / 3, "c": 1 / 3})
    for kind in ("shannon", "deng", "proposed"):
        assert entropy(m, kind) == pytest.approx(math.log2(3), abs=1e-12)


def test_example_6_6_by_hand():
    f = Frame("abc")
    m = MassFunction(f, {mask: 1 / 7 for mask in range(1, 8)})
    assert entropy(m, "shannon") == pytest.approx(math.log2(7))
    # Deng: three singletons, three pairs (2^2-1 = 3), Θ (2^3-1 = 7)
    deng = (3 * math.log2(7) + 3 * math.log2(21) + math.log2(49)) / 7
    assert entropy(m, "deng") == pytest.approx(deng)
    # proposed: singleton centre (1/7 + 4/7)/2 = 5/14, pair centre (3/7 + 6/7)/2 = 9/14, Θ 1
    proposed = (
        -3 * (5 / 14) * math.log2(5 / 14)
        - 3 * (9 / 14) * math.log2(9 / 14 / 3 * math.exp(1 / 3))
        - math.log2(1 / 7 * math.exp(2 / 3))
    )
    assert entropy(m, "proposed") == pytest.approx(proposed)
    terms = entropy_terms(m, "proposed")
    assert len(terms) == 7 and sum(t[2] for t in terms) == pytest.approx(proposed)
    # order of §6.4.1: Shannon < Deng < proposed for this maximally vague assignment
    assert entropy(m, "shannon") < entropy(m, "deng") < entropy(m, "proposed")


@settings(max_examples=60, deadline=None)
@given(bayesian)
def test_property_2_bayesian_masses_give_shannon(p):
    names = "ABCDEF"[: len(p)]
    m = MassFunction.bayesian(names, p)
    shannon = -sum(x * math.log2(x) for x in p if x > 0)
    for kind in ("shannon", "deng", "proposed"):
        assert entropy(m, kind) == pytest.approx(shannon, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(masses)
def test_property_3_non_negative_and_zero_only_for_certainty(x):
    m = MassFunction(ABC, x)
    for kind in ("shannon", "deng", "proposed"):
        assert entropy(m, kind) >= -1e-12
    r = {ABC.subset(int(a)): float(x[a]) for a in np.flatnonzero(x)}
    assert entropy(m, "proposed") == pytest.approx(ref.proposed_entropy(r, frozenset("ABC")))


def test_entropy_zero_for_a_certain_singleton_and_positive_for_ignorance():
    assert entropy(MassFunction(ABC, {"B": 1.0}), "proposed") == 0.0
    # m(Θ) = 1: centre 1, log2(1/7 · e^{2/3}) < 0, so the entropy is positive
    assert entropy(MassFunction.vacuous(ABC), "proposed") == pytest.approx(
        -math.log2(math.exp(2 / 3) / 7)
    )


def test_entropy_rejects_unknown_kind():
    with pytest.raises(ValueError, match="unknown entropy kind"):
        entropy(MassFunction(ABC, {"A": 1}), "renyi")
