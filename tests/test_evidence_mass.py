"""Mass functions: construction, validation, Bel/Pl/commonality, pignistic (thesis §6.1)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agbot_lite.evidence import (
    EvidenceError,
    Frame,
    FrameMismatchError,
    MassBatch,
    MassFunction,
    TotalConflictError,
    combine,
)


def test_frame_parses_every_focal_set_form():
    f = Frame("ABC")
    assert f.mask("A") == 1 and f.mask("C") == 4
    assert f.mask("AC") == f.mask(("A", "C")) == f.mask(frozenset({"C", "A"})) == 5
    assert f.mask("Θ") == f.mask("theta") == 7
    assert f.label(5) == "AC" and f.label(7) == "Θ" and f.label(0) == "∅"
    g = Frame(["ragweed", "pigweed"])
    assert g.mask("pigweed") == 2 and g.mask(("ragweed", "pigweed")) == 3
    assert g.label(3) == "Θ" and g.label(1) == "ragweed"


def test_frame_rejects_bad_names():
    with pytest.raises(EvidenceError, match="distinct"):
        Frame(["A", "A"])
    with pytest.raises(EvidenceError, match="at least one"):
        Frame([])
    with pytest.raises(EvidenceError, match="unknown hypothesis"):
        Frame("ABC").mask("AD")
    with pytest.raises(EvidenceError, match="unknown hypothesis"):
        Frame(["ragweed", "pigweed"]).mask(("ragweed", "foxtail"))


def test_construction_forms_agree():
    a = MassFunction("ABC", {"A": 0.58, "B": 0.07, "AC": 0.35})
    b = MassFunction(["A", "B", "C"], {"A": 0.58, "B": 0.07, ("A", "C"): 0.35})
    vec = np.zeros(8)
    vec[[1, 2, 5]] = [0.58, 0.07, 0.35]
    c = MassFunction.from_vector("ABC", vec)
    assert a == b == c
    assert a["AC"] == pytest.approx(0.35) and a[("A", "C")] == pytest.approx(0.35)
    assert a["C"] == 0.0
    assert a.to_dict() == pytest.approx({"A": 0.58, "B": 0.07, "AC": 0.35})


@pytest.mark.parametrize(
    "masses, match",
    [
        ({"A": 0.5, "B": 0.3}, "sum to 1"),
        ({"A": 1.2, "B": -0.2}, "non-negative"),
        ({"A": 0.5, "D": 0.5}, "unknown hypothesis"),
        ({"∅": 0.1, "A": 0.9}, "empty set"),
        ({"A": float("nan"), "B": 1.0}, "finite"),
        ({"A": 0.5, "Z": 0.5}, "unknown"),
    ],
)
def test_bad_masses_raise_clear_errors(masses, match):
    with pytest.raises(EvidenceError, match=match):
        MassFunction("ABC", masses)


def test_open_world_and_normalize_options():
    m = MassFunction("AB", {"∅": 0.2, "A": 0.8}, allow_empty=True)
    assert m.conflict == pytest.approx(0.2)
    n = MassFunction("AB", {"A": 2.0, "B": 6.0}, normalize=True)
    assert n["B"] == pytest.approx(0.75)
    # finite masses whose sum overflows were turned into "sum to 0; use normalize=True"
    huge = MassFunction("AB", {"A": 1e308, "B": 1.5e308, "∅": 1e308}, normalize=True)
    assert huge["A"] == pytest.approx(0.4) and huge["B"] == pytest.approx(0.6)
    huge = MassFunction("AB", {"∅": 1e308, "A": 1e308}, allow_empty=True, normalize=True)
    assert huge.conflict == pytest.approx(0.5) and huge["A"] == pytest.approx(0.5)
    with pytest.raises(EvidenceError, match="shape"):
        MassFunction("AB", [0.0, 1.0])
    with pytest.raises(EvidenceError, match="twice"):
        MassFunction("ABC", {"AC": 0.5, ("C", "A"): 0.5})


def test_bel_pl_example_6_1_by_hand():
    # Example 6.1: m(A)=.48, m(B)=.24, m(C)=.08, m(Θ)=.2.  Bel of a set sums the masses of
    # its subsets; Pl sums the masses of every set that meets it.
    m = MassFunction("ABC", {"A": 0.48, "B": 0.24, "C": 0.08, "ABC": 0.2})
    expected_bel = {"A": 0.48, "B": 0.24, "C": 0.08, "AB": 0.72, "AC": 0.56, "BC": 0.32, "ABC": 1}
    expected_pl = {"A": 0.68, "B": 0.44, "C": 0.28, "AB": 0.92, "AC": 0.76, "BC": 0.52, "ABC": 1}
    for a in expected_bel:
        assert m.bel(a) == pytest.approx(expected_bel[a])
        assert m.pl(a) == pytest.approx(expected_pl[a])
    # vectorised versions agree with the scalar ones, and Pl(A) = 1 - Bel(not A)
    bel, pl = m.bel_all(), m.pl_all()
    for mask in range(1, 8):
        assert bel[mask] == pytest.approx(m.bel(mask))
        assert pl[mask] == pytest.approx(1 - m.bel(7 - mask) if mask != 7 else 1.0)


def test_commonality_and_pignistic():
    m = MassFunction("ABC", {"A": 0.58, "B": 0.07, "AC": 0.35})
    assert m.commonality("A") == pytest.approx(0.93)
    assert m.commonality("C") == pytest.approx(0.35)
    assert m.commonality("AC") == pytest.approx(0.35)
    q = m.commonality_all()
    assert q[0] == pytest.approx(1.0)
    betp = m.pignistic()
    assert betp == pytest.approx({"A": 0.58 + 0.175, "B": 0.07, "C": 0.175})
    assert sum(betp.values()) == pytest.approx(1.0)
    assert m.decision() == "A"


def test_display_and_focal_elements():
    m = MassFunction("ABC", {"A": 0.6, "ABC": 0.4})
    html = m._repr_html_()
    assert "<table>" in html and "Bel(A)" in html and "0.6000" in html
    assert m.focal_elements() == [(frozenset({"A"}), 0.6), (frozenset({"A", "B", "C"}), 0.4)]
    assert not m.is_bayesian and MassFunction.bayesian("ABC", [0.2, 0.3, 0.5]).is_bayesian
    assert "MassFunction" in repr(m)


def test_mismatched_frames_raise():
    with pytest.raises(FrameMismatchError, match="different frames"):
        combine(MassFunction("AB", {"A": 1}), MassFunction("AC", {"A": 1}))


def test_mass_batch_validation_and_access():
    b = MassBatch.from_columns("ABC", {"A": [0.6, 0.1], "B": [0.4, 0.2], "Θ": [0.0, 0.7]})
    assert len(b) == 2 and b[1]["Θ"] == pytest.approx(0.7)
    assert b.decisions().tolist() == [0, 1]  # row 1: BetP = (0.33, 0.43, 0.23)
    with pytest.raises(EvidenceError, match="do not sum to 1"):
        MassBatch.from_columns("AB", {"A": [0.5], "B": [0.2]})
    with pytest.raises(EvidenceError, match="shape"):
        MassBatch("AB", np.ones((2, 3)))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.just(0.0), st.floats(0.01, 1.0)), min_size=8, max_size=8))
def test_belief_function_properties(raw):
    v = np.array(raw)
    v[0] = 0.0
    if v.sum() < 1e-6:
        v[7] = 1.0
    m = MassFunction("ABC", v / v.sum())
    bel, pl, q = m.bel_all(), m.pl_all(), m.commonality_all()
    assert np.all(bel <= pl + 1e-12)
    for a in range(1, 8):
        assert pl[a] == pytest.approx(1 - bel[7 - a], abs=1e-12)
        assert bel[a] == pytest.approx(m.bel(a)) and q[a] == pytest.approx(m.commonality(a))
    betp = m.pignistic()
    assert sum(betp.values()) == pytest.approx(1.0)
    for name in "ABC":  # BetP of a singleton lies in its [Bel, Pl] interval
        assert m.bel(name) - 1e-12 <= betp[name] <= m.pl(name) + 1e-12


@pytest.mark.parametrize("tol", [np.nan, -1.0, np.inf, "1e-6", True])
def test_tolerance_must_be_a_finite_non_negative_number(tol):
    """tol=NaN made the sum test always pass: {'A': 0.5} was accepted as a mass function."""
    with pytest.raises(EvidenceError, match="tol must be a finite number"):
        MassFunction("ABC", {"A": 0.5}, tol=tol)
    with pytest.raises(EvidenceError, match="tol must be a finite number"):
        MassBatch("ABC", np.full((2, 8), 0.01), tol=tol)
    assert MassFunction("ABC", {"A": 0.5, "B": 0.5}, tol=0).to_dict() == {"A": 0.5, "B": 0.5}


@pytest.mark.parametrize("names", [5, None, 2.5])
def test_frame_of_a_non_iterable_names_the_argument(names):
    with pytest.raises(EvidenceError, match="a frame needs hypothesis names"):
        Frame(names)


def test_discount_by_hand_and_on_an_open_world_mass_function():
    """Shafer's discounting m'(A) = alpha m(A), m'(Θ) = alpha m(Θ) + 1 - alpha, by hand;
    an open-world m (mass on ∅) used to be refused with advice the caller could not follow;
    a NaN or a string alpha is refused by name."""
    from agbot_lite.evidence import discount

    m = MassFunction("ABC", {"A": 0.5, "B": 0.3, "Θ": 0.2})
    got = discount(m, 0.6)
    assert got.allclose({"A": 0.3, "B": 0.18, "Θ": 0.12 + 0.4})
    assert discount(m, 1.0).allclose(m) and discount(m, 0.0).allclose({"Θ": 1.0})
    open_world = MassFunction("ABC", {"": 0.2, "A": 0.8}, allow_empty=True)
    assert discount(open_world, 0.5).allclose({"": 0.1, "A": 0.4, "Θ": 0.5})
    for alpha in (np.nan, 1.5, -0.1, "0.5", True):
        with pytest.raises(ValueError, match="alpha"):
            discount(m, alpha)
    with pytest.raises(TypeError, match="MassFunction"):
        discount({"A": 1.0}, 0.5)


@pytest.mark.parametrize("a, b", [("A", "B"), ("C", "B")])
def test_total_conflict_has_no_pignistic_probability_and_no_decision(a, b):
    m = combine(MassFunction("ABC", {a: 1.0}), MassFunction("ABC", {b: 1.0}), "conjunctive")
    assert m.to_dict() == {"∅": 1.0}
    for ask in (m.pignistic, m.decision, MassBatch.stack([m]).pignistic,
                MassBatch.stack([MassFunction.vacuous("ABC"), m]).decisions):
        with pytest.raises(TotalConflictError, match="total conflict.*no decision"):
            ask()  # were all-zero probabilities and the decision 'A'
    partial = combine(MassFunction("ABC", {"A": 0.5, "B": 0.5}), MassFunction("ABC", {"B": 1.0}),
                      "conjunctive")  # half the mass on ∅: still a decision
    assert partial.decision() == "B" and partial.pignistic()["B"] == pytest.approx(1.0)


def test_a_mass_function_is_not_iterable():
    m = MassFunction("ABC", {"A": 0.6, "AB": 0.3, "Θ": 0.1})
    with pytest.raises(TypeError, match="MassFunction is not iterable.*list \\[m\\]"):
        list(m)  # was a 'bitmask 8 is outside the power set' EvidenceError


def test_normalize_a_mass_function_given_as_the_masses():
    """Renormalising a conjunctive result by hand, MassFunction(frame, m, normalize=True),
    was 'assignment destination is read-only' (m's own read-only vector was written to)."""
    a = MassFunction("AB", {"A": 0.7, "B": 0.3})
    open_world = combine(a, MassFunction("AB", {"B": 1.0}), "conjunctive")  # ∅: .7, B: .3
    assert MassFunction("AB", open_world, normalize=True).to_dict() == {"B": 1.0}
    again = MassFunction("AB", open_world, normalize=True, allow_empty=True)
    assert again.allclose({"∅": 0.7, "B": 0.3})
    assert MassFunction("AB", a, normalize=True) == a
    assert open_world.to_dict() == pytest.approx({"∅": 0.7, "B": 0.3})  # not modified


def test_bayesian_refuses_focal_sets_that_are_not_singletons():
    """MassFunction.bayesian({'AB': 1.0}) gave m(Θ) = 1, a mass function that is not
    Bayesian (is_bayesian False), from the constructor of Bayesian ones."""
    assert MassFunction.bayesian("ABC", {"A": 0.2, "C": 0.8}).is_bayesian
    for probabilities in ({"AB": 1.0}, {"A": 0.5, "Θ": 0.5}, {"∅": 0.0, "A": 1.0}):
        with pytest.raises(EvidenceError, match="bayesian.*singleton"):
            MassFunction.bayesian("ABC", probabilities)


def test_from_columns_refuses_a_focal_set_named_twice():
    """{'AC': ..., 'CA': ...} were summed into one column silently (MassFunction refuses the
    same dict with 'given twice')."""
    with pytest.raises(EvidenceError, match="twice"):
        MassBatch.from_columns("ABC", {"AC": [0.5], "CA": [0.5]})
    with pytest.raises(EvidenceError, match="twice"):
        MassBatch.from_columns("ABC", {"Θ": [0.5], 7: [0.5]})


@pytest.mark.parametrize("make", [
    lambda: MassFunction("AB", {"A": True}),  # was m(A) = 1
    lambda: MassFunction("AB", {"A": "0.6", "B": "0.4"}),  # parsed silently
    lambda: MassFunction("AB", [False, True, False, False]),
    lambda: MassFunction("AB", ["0", "1", "0", "0"]),
    lambda: MassFunction("AB", np.array([0, 1, 0, 0], dtype=complex)),  # imaginary part dropped
    lambda: MassFunction("AB", [0, "1", 0.0, 0]),
    lambda: MassFunction.bayesian("AB", [True, False]),
    lambda: MassFunction.from_vector("AB", [False, True, False, False]),
    lambda: MassBatch("AB", [[False, True, False, False]]),
    lambda: MassBatch("AB", [["0", "1", "0", "0"]]),
    lambda: MassBatch.from_columns("AB", {"A": ["1"]}),
    # a bool among numbers: numpy upcast the list to floats, and True was read as 1
    lambda: MassFunction("AB", [0, True, 0.0, 0]),
    lambda: MassFunction.bayesian("AB", [True, 0.0]),
    lambda: MassBatch("AB", [[0, 1.0, 0, 0], [0, False, True, 0]]),
])
def test_masses_that_are_bools_or_strings_are_refused(make):
    with pytest.raises(EvidenceError, match="not a number|must be numbers"):
        make()


def test_masses_of_other_number_types_are_still_read():
    from fractions import Fraction

    half = Fraction(1, 2)
    assert MassFunction("AB", {"A": half, "B": np.float32(0.5)}).to_dict() == {"A": 0.5, "B": 0.5}
    assert MassFunction("AB", [0, half, half, 0]).to_dict() == {"A": 0.5, "B": 0.5}
    assert MassFunction("AB", np.array([0, 1, 0, 0], dtype=np.int8)).to_dict() == {"A": 1.0}
    assert MassBatch("AB", [[0, 1, 0, 0]]).values.dtype == np.float64
