"""Combination rules: the three paradoxes (§6.2), rule definitions, algebraic properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agbot_lite.evidence import (
    RULES,
    EvidenceError,
    Frame,
    MassFunction,
    TotalConflictError,
    combine,
    conflict,
    fuse,
)
from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence import reference as ref

ABC = Frame("ABC")


def mass_vectors(size: int = 3, closed: bool = True):
    """Random mass vectors with a few focal sets (some exact zeros)."""
    n = 1 << size

    def build(raw):
        v = np.array(raw, dtype=np.float64)
        if closed:
            v[0] = 0.0
        if v.sum() <= 1e-6:
            v[-1] = 1.0
        return v / v.sum()

    elems = st.one_of(st.just(0.0), st.floats(0.01, 1.0))
    return st.lists(elems, min_size=n, max_size=n).map(build)


def as_ref(m: MassFunction) -> dict:
    return {m.frame.subset(int(a)): float(m.values[a]) for a in np.flatnonzero(m.values)}


# -- the paradoxes, computed by hand ------------------------------------------------------
def test_completely_conflicting_paradox_raises_naming_it():
    # K = 1 needs two bodies of evidence whose focal sets never meet: here A, B against C.
    # (The thesis's example 6.2 itself has K = 0.8, see the next test.)
    m1 = MassFunction("ABC", {"A": 0.7, "B": 0.3})
    m2 = MassFunction("ABC", {"C": 1.0})
    assert conflict(m1, m2) == pytest.approx(1.0)
    with pytest.raises(TotalConflictError, match="completely conflicting paradox"):
        combine(m1, m2)
    with pytest.raises(TotalConflictError, match="K = 1"):
        fuse([m1, m2], "dempster")
    # the other rules still give an answer
    assert combine(m1, m2, "yager")["Θ"] == pytest.approx(1.0)
    assert combine(m1, m2, "conjunctive").conflict == pytest.approx(1.0)
    dp = combine(m1, m2, "dubois_prade")
    assert dp["AC"] == pytest.approx(0.7) and dp["BC"] == pytest.approx(0.3)


def test_example_6_2_as_printed_conflict():
    m1 = MassFunction("ABC", {"A": 0.7, "B": 0.2, "C": 0.1})
    m2 = MassFunction("ABC", {"B": 1.0})
    # K = 1 - m1(B) = 0.8: only B survives, so Dempster puts everything on B.
    assert conflict(m1, m2) == pytest.approx(0.8)
    assert combine(m1, m2)["B"] == pytest.approx(1.0)


def test_one_ballot_veto_example_6_3():
    ms = [
        MassFunction("ABC", {"A": 0.7, "B": 0.2, "C": 0.1}),
        MassFunction("ABC", {"B": 0.9, "C": 0.1}),
        MassFunction("ABC", {"A": 0.75, "B": 0.15, "C": 0.1}),
        MassFunction("ABC", {"A": 0.8, "B": 0.1, "C": 0.1}),
    ]
    d = fuse(ms, "dempster")
    # Dempster multiplies singleton masses: A gets 0 from sensor 2 whatever the others say.
    b = 0.2 * 0.9 * 0.15 * 0.1
    c = 0.1**4
    assert d["A"] == 0.0
    assert d["B"] == pytest.approx(b / (b + c))
    assert d["C"] == pytest.approx(c / (b + c))
    # Murphy and the thesis's method recover A.
    assert fuse(ms, "murphy").decision() == "A"
    assert fuse(ms, "proposed").decision() == "A"
    assert fuse(ms, "deng").decision() == "A"


def test_total_trust_example_6_4():
    m1 = MassFunction("ABC", {"A": 0.95, "B": 0.05})
    m2 = MassFunction("ABC", {"B": 0.1, "C": 0.9})
    assert conflict(m1, m2) == pytest.approx(0.995)
    assert combine(m1, m2)["B"] == pytest.approx(1.0)


# -- rule definitions by hand -------------------------------------------------------------
def test_rules_by_hand_on_two_small_masses():
    m1 = MassFunction("AB", {"A": 0.6, "AB": 0.4})
    m2 = MassFunction("AB", {"B": 0.5, "AB": 0.5})
    # products: A∩B=∅ .30, A∩AB=A .30, AB∩B=B .20, AB∩AB=AB .20
    conj = combine(m1, m2, "conjunctive")
    assert conj.to_dict() == pytest.approx({"∅": 0.3, "A": 0.3, "B": 0.2, "Θ": 0.2})
    assert combine(m1, m2, "dempster").to_dict() == pytest.approx(
        {"A": 0.3 / 0.7, "B": 0.2 / 0.7, "Θ": 0.2 / 0.7}
    )
    assert combine(m1, m2, "yager").to_dict() == pytest.approx({"A": 0.3, "B": 0.2, "Θ": 0.5})
    assert combine(m1, m2, "dubois_prade").to_dict() == pytest.approx(
        {"A": 0.3, "B": 0.2, "Θ": 0.5}
    )
    assert combine(m1, m2, "disjunctive").to_dict() == pytest.approx({"Θ": 1.0})
    with pytest.raises(EvidenceError, match="unknown combination rule"):
        combine(m1, m2, "average")
    with pytest.raises(EvidenceError, match="unknown fusion method"):
        fuse([m1, m2], "magic")


# -- properties ---------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(mass_vectors(), mass_vectors())
def test_dempster_is_commutative(a, b):
    m1, m2 = MassFunction(ABC, a), MassFunction(ABC, b)
    if conflict(m1, m2) > 1 - 1e-9:
        return
    assert combine(m1, m2).allclose(combine(m2, m1), atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(mass_vectors(), mass_vectors(), mass_vectors())
def test_dempster_is_associative(a, b, c):
    m1, m2, m3 = (MassFunction(ABC, v) for v in (a, b, c))
    try:
        left = combine(combine(m1, m2), m3)
        right = combine(m1, combine(m2, m3))
    except TotalConflictError:
        return
    assert left.allclose(right, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(mass_vectors(), mass_vectors(), st.sampled_from(RULES))
def test_every_rule_keeps_masses_normalised(a, b, rule):
    m1, m2 = MassFunction(ABC, a), MassFunction(ABC, b)
    try:
        out = combine(m1, m2, rule)
    except TotalConflictError:
        assert rule == "dempster"
        return
    assert out.values.sum() == pytest.approx(1.0, abs=1e-9)
    assert np.all(out.values >= 0)
    if rule != "conjunctive":
        assert out.conflict == 0.0


@settings(max_examples=40, deadline=None)
@given(mass_vectors(), mass_vectors())
def test_dempster_matches_plain_reference(a, b):
    m1, m2 = MassFunction(ABC, a), MassFunction(ABC, b)
    try:
        ours = combine(m1, m2)
    except TotalConflictError:
        with pytest.raises(ZeroDivisionError):
            ref.dempster(as_ref(m1), as_ref(m2))
        return
    theirs = ref.dempster(as_ref(m1), as_ref(m2))
    assert ours.allclose({tuple(k): v for k, v in theirs.items()}, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(mass_vectors(4, closed=False), mass_vectors(4, closed=False))
def test_table_pairs_and_mobius_kernels_agree(a, b):
    f = Frame("ABCD")
    batch_a = np.stack([a, b, a])
    batch_b = np.stack([b, b, a])
    for op in (Kn.conjunctive, Kn.disjunctive):
        t = op(batch_a, batch_b, f, method="table")
        np.testing.assert_allclose(op(batch_a, batch_b, f, method="pairs"), t, atol=1e-12)
        np.testing.assert_allclose(op(batch_a, batch_b, f, method="mobius"), t, atol=1e-12)
        np.testing.assert_allclose(op(a, b, f, method="pairs"), t[0], atol=1e-12)


def test_large_frame_uses_mobius_and_dubois_prade_loop():
    f = Frame("ABCDEFGH")  # 8 hypotheses: beyond the table size
    m1 = MassFunction(f, {"A": 0.5, "ABC": 0.5})
    m2 = MassFunction(f, {"B": 0.4, "H": 0.6})
    d = combine(m1, m2)
    # products: A∩B=∅ .2, A∩H=∅ .3, ABC∩B=B .2, ABC∩H=∅ .3 -> only B survives
    assert d["B"] == pytest.approx(1.0)
    dp = combine(m1, m2, "dubois_prade")
    assert dp.to_dict() == pytest.approx({"AB": 0.2, "AH": 0.3, "B": 0.2, "ABCH": 0.3})
    assert combine(m1, m2, "yager")["Θ"] == pytest.approx(0.8)


def test_batched_combination_equals_one_at_a_time():
    rng = np.random.default_rng(1)
    x = rng.dirichlet(np.ones(7), size=(50, 2))
    x = np.concatenate([np.zeros((50, 2, 1)), x], axis=-1)
    out, k = Kn.dempster(x[:, 0], x[:, 1], ABC)
    for i in range(50):
        one = combine(MassFunction(ABC, x[i, 0]), MassFunction(ABC, x[i, 1]))
        np.testing.assert_allclose(out[i], one.values, atol=1e-14)
        pair = MassFunction(ABC, x[i, 0]), MassFunction(ABC, x[i, 1])
        assert k[i] == pytest.approx(conflict(*pair))


@settings(max_examples=30, deadline=None)
@given(
    st.lists(mass_vectors(), min_size=1, max_size=5),
    st.sampled_from(["murphy", "deng", "proposed"]),
)
def test_multi_source_methods_stay_normalised(vectors, method):
    masses = [MassFunction(ABC, v) for v in vectors]
    out = fuse(masses, method)
    assert out.values.sum() == pytest.approx(1.0, abs=1e-9)
    assert np.all(out.values >= 0) and out.conflict == 0.0
