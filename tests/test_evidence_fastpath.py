"""The single-mass fast path (sparse focal sets) against the batch kernels and the reference.

Issue 18: one call at a time goes through ``agbot_lite.evidence._sparse``; batches through
the dense kernels.  Both must give the same numbers (1e-12), the same total conflicts, and
the plain frozenset/dict reference's results.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agbot_lite.evidence import (
    METHODS,
    RULES,
    Frame,
    MassFunction,
    TotalConflictError,
    combine,
    conflict,
    entropy,
    fuse,
    jousselme,
)
from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence import _sparse as Sp
from agbot_lite.evidence import reference as ref
from agbot_lite.evidence.fusion import fuse_arrays
from agbot_lite.evidence.mass import pignistic_array
from agbot_lite.evidence.rules import combine_arrays

FRAMES = {n: Frame("ABCDEF"[:n]) for n in range(1, 7)}


@st.composite
def sparse_masses(draw, size=None, min_focal=1, max_focal=5, closed=True):
    """``(frame, [MassFunction, ...])``: masses with a few focal sets over one frame."""
    size = size or draw(st.integers(1, 5))
    frame = FRAMES[size]
    n_sub = 1 << size
    count = draw(st.integers(2, 5))
    out = []
    for _ in range(count):
        sets = draw(
            st.lists(st.integers(0 if not closed else 1, n_sub - 1), min_size=min_focal,
                     max_size=max_focal, unique=True)
        )
        if closed and not sets:
            sets = [n_sub - 1]
        w = np.array([draw(st.floats(0.01, 1.0)) for _ in sets])
        v = np.zeros(n_sub)
        v[sets] = w / w.sum()
        out.append(MassFunction(frame, v, allow_empty=not closed))
    return frame, out


def as_ref(m: MassFunction) -> dict:
    return {m.frame.subset(a): x for a, x in m._focal().items()}


def ref_vec(frame: Frame, d: dict) -> np.ndarray:
    v = np.zeros(frame.n_subsets)
    for k, x in d.items():
        v[frame.mask(tuple(k))] = x
    return v


@settings(max_examples=120, deadline=None)
@given(sparse_masses(), st.sampled_from(RULES))
def test_combine_fast_path_equals_batch_kernel_and_reference(data, rule):
    frame, (m1, m2, *_) = data
    assert Sp.use_sparse(m1._focal(), m2._focal())  # these go through the sparse path
    try:
        dense = combine_arrays(m1.values, m2.values, frame, rule)
    except TotalConflictError:
        assert rule == "dempster"
        with pytest.raises(TotalConflictError, match="completely conflicting"):
            combine(m1, m2, rule)
        with pytest.raises(ZeroDivisionError):
            ref.dempster(as_ref(m1), as_ref(m2))
        assert conflict(m1, m2) == pytest.approx(1.0, abs=1e-12)
        return
    fast = combine(m1, m2, rule)
    np.testing.assert_allclose(fast.values, dense, rtol=0, atol=1e-12)
    assert abs(fast.values.sum() - 1.0) < 1e-12
    assert conflict(m1, m2) == pytest.approx(
        float(Kn.conjunctive(m1.values, m2.values, frame)[0]), abs=1e-12
    )
    if rule == "dempster":
        theirs = ref_vec(frame, ref.dempster(as_ref(m1), as_ref(m2)))
        np.testing.assert_allclose(fast.values, theirs, rtol=0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(sparse_masses(), st.sampled_from(METHODS))
def test_fuse_fast_path_equals_batch_kernel_and_reference(data, method):
    frame, masses = data
    x = np.stack([m.values for m in masses])
    try:
        dense = fuse_arrays(x, frame, method)
    except TotalConflictError:
        assert method == "dempster"
        with pytest.raises(TotalConflictError, match="while combining source"):
            fuse(masses, method)
        return
    fast = fuse(masses, method)
    np.testing.assert_allclose(fast.values, dense, rtol=0, atol=1e-12)
    theta = frozenset(frame.names)
    rs = [as_ref(m) for m in masses]
    theirs = {
        "dempster": lambda: _ref_sequential(rs),
        "murphy": lambda: ref.murphy(rs),
        "deng": lambda: ref.deng(rs, theta),
        "proposed": lambda: ref.eight_step(rs, theta),
    }[method]()
    np.testing.assert_allclose(fast.values, ref_vec(frame, theirs), rtol=0, atol=1e-12)


def _ref_sequential(rs):
    run = rs[0]
    for m in rs[1:]:
        run = ref.dempster(run, m)
    return run


@settings(max_examples=80, deadline=None)
@given(sparse_masses(closed=False, max_focal=8))
def test_belief_functions_fast_path_equal_dense_kernels(data):
    frame, masses = data
    for m in masses:
        v = m.values
        b, p, q = m.bel_all(), m.pl_all(), m.commonality_all()
        for a in range(frame.n_subsets):
            assert m.bel(a) == pytest.approx(b[a], abs=1e-12)
            assert m.pl(a) == pytest.approx(p[a], abs=1e-12)
            assert m.commonality(a) == pytest.approx(q[a], abs=1e-12)
            assert m[a] == v[a]
        if v[1:].sum() <= Kn.TOTAL_CONFLICT_TOL:  # all on ∅: no probability, no decision
            with pytest.raises(TotalConflictError, match="total conflict"):
                m.pignistic()
        else:
            np.testing.assert_allclose(
                list(m.pignistic().values()), pignistic_array(v[None], frame)[0], atol=1e-12
            )
        for kind in ("shannon", "deng", "proposed"):
            assert entropy(m, kind) == pytest.approx(float(Kn.entropy(v, frame, kind)), abs=1e-12)


@settings(max_examples=80, deadline=None)
@given(sparse_masses())
def test_jousselme_fast_path_equals_dense_formula_and_reference(data):
    frame, (m1, m2, *_) = data
    d = m1.values - m2.values
    dense = float(np.sqrt(max(0.5 * d @ frame.jaccard @ d, 0.0)))
    assert jousselme(m1, m2) == pytest.approx(dense, abs=1e-12)
    theirs = ref.jousselme(as_ref(m1), as_ref(m2), frozenset(frame.names))
    assert jousselme(m1, m2) == pytest.approx(theirs, abs=1e-12)
    assert jousselme(m1, m1) == 0.0


def test_many_focal_sets_take_the_dense_path_with_the_same_result():
    rng = np.random.default_rng(0)
    frame = FRAMES[5]
    v1 = np.concatenate([[0.0], rng.dirichlet(np.ones(31))])  # 31 focal sets: 961 pairs
    v2 = np.concatenate([[0.0], rng.dirichlet(np.ones(31))])
    m1, m2 = MassFunction(frame, v1), MassFunction(frame, v2)
    assert not Sp.use_sparse(m1._focal(), m2._focal())
    for rule in RULES:
        out = combine(m1, m2, rule)
        sparse = (
            Sp.dempster(m1._focal(), m2._focal())[0]
            if rule == "dempster"
            else Sp.conjunctive(m1._focal(), m2._focal(), frame.theta, rule)
        )
        np.testing.assert_allclose(out.values, ref_vec(frame, {frame.subset(a): x for a, x in
                                                              sparse.items()}), atol=1e-12)
    assert jousselme(m1, m2) == pytest.approx(Sp.jousselme(m1._focal(), m2._focal()), abs=1e-12)
    for kind in ("shannon", "deng", "proposed"):
        assert entropy(m1, kind) == pytest.approx(Sp.entropy(m1._focal(), 5, kind), abs=1e-12)
    for method in METHODS:
        np.testing.assert_allclose(
            fuse([m1, m2, m1], method).values,
            fuse_arrays(np.stack([v1, v2, v1]), frame, method),
            atol=1e-12,
        )


def test_results_are_light_objects_that_still_behave_as_mass_functions():
    m1 = MassFunction("ABC", {"A": 0.41, "B": 0.29, "C": 0.30})
    m3 = MassFunction("ABC", {"A": 0.58, "B": 0.07, "AC": 0.35})
    out = combine(m1, m3)
    assert out._m is None  # no dense vector until someone asks for one
    assert out.values.flags.writeable is False
    assert out == MassFunction(m1.frame, out.values)
    assert hash(out) == hash(MassFunction(m1.frame, out.values))
    assert list(out.to_dict()) == ["A", "B", "C"]  # bitmask order, as the dense storage
    assert out.decision() == "A" and out.is_bayesian


@settings(max_examples=50, deadline=None)
@given(sparse_masses(max_focal=4), st.sampled_from(["proposed", "deng", "shannon"]))
def test_eight_steps_single_item_equal_the_batch_path(data, kind):
    from agbot_lite.evidence.fusion import eight_step_arrays

    frame, masses = data
    x = np.stack([m.values for m in masses])
    one = eight_step_arrays(x, frame, entropy_kind=kind, history=True)  # sparse entropies, step 8
    batch = eight_step_arrays(np.stack([x, x]), frame, entropy_kind=kind, history=True)
    for key in ("entropies", "weights", "modified", "conflicts", "history", "fused"):
        np.testing.assert_allclose(one[key], batch[key][1], rtol=0, atol=1e-12, err_msg=key)
    theirs = ref.eight_step([as_ref(m) for m in masses], frozenset(frame.names))
    if kind == "proposed":
        np.testing.assert_allclose(one["fused"], ref_vec(frame, theirs), rtol=0, atol=1e-12)


def test_eight_steps_on_a_large_frame_single_item_equal_the_batch_path():
    from agbot_lite.evidence.fusion import eight_step_arrays

    rng = np.random.default_rng(2)
    frame = Frame("ABCDEFGH")  # beyond the table size: sparse distances for one item
    x = np.zeros((4, frame.n_subsets))
    for row in x:
        sets = rng.choice(np.arange(1, frame.n_subsets), size=4, replace=False)
        row[sets] = rng.dirichlet(np.ones(4))
    one = eight_step_arrays(x, frame, history=True)
    batch = eight_step_arrays(np.stack([x, x]), frame, history=True)
    for key in ("distances", "d", "weights", "modified", "conflicts", "history", "fused"):
        np.testing.assert_allclose(one[key], batch[key][0], rtol=0, atol=1e-12, err_msg=key)
