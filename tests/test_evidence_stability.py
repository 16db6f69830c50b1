"""Fusion of many sources and long windows stays normalised and exact (issue 15).

The oracle is exact rational arithmetic: Dempster's rule multiplies commonalities,
``q_12(A) ∝ q_1(A) q_2(A)``, so combining ``n`` sources (or ``n`` copies of one) is a product
of ``n`` commonalities computed with :class:`fractions.Fraction`, turned back into masses by
the Möbius transform and normalised, with no rounding at all until the final float.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agbot_lite.evidence import (
    METHODS,
    EvidenceError,
    Frame,
    MassFunction,
    TotalConflictError,
    distance_matrix,
    fuse,
    jousselme,
    space_fusion,
    time_fusion,
)
from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence.fusion import sliding_fusion_arrays
from agbot_lite.evidence.rules import fuse_arrays

ABC = Frame("ABC")


def exact_dempster(vectors: list[np.ndarray], size: int) -> np.ndarray:
    """Dempster's combination of mass vectors (bitmask order) in exact rationals."""
    n_sub = 1 << size
    q = [Fraction(1)] * n_sub
    counts: dict[tuple, int] = {}
    for v in vectors:  # equal sources are raised to a power, not multiplied one by one
        counts[tuple(float(x) for x in v)] = counts.get(tuple(float(x) for x in v), 0) + 1
    for v, c in counts.items():
        fv = [Fraction(x) for x in v]
        for a in range(n_sub):
            q[a] *= sum((fv[b] for b in range(n_sub) if b & a == a), Fraction(0)) ** c
    m = [
        sum(
            ((-1) ** bin(b & ~a).count("1") * q[b] for b in range(n_sub) if b & a == a),
            Fraction(0),
        )
        for a in range(n_sub)
    ]
    m[0] = Fraction(0)
    total = sum(m)
    return np.array([float(x / total) for x in m])


def exact_power(v: np.ndarray, n: int, size: int) -> np.ndarray:
    """``v ⊕ v ⊕ ... ⊕ v`` (``n`` copies) in exact rationals."""
    return exact_dempster([v] * n, size)


AGREEING = [
    MassFunction(ABC, {"A": 0.6, "B": 0.3, "ABC": 0.1}),  # the example
    MassFunction(ABC, {"A": 0.35, "B": 0.25, "C": 0.1, "AC": 0.2, "Θ": 0.1}),
]


@pytest.mark.parametrize("method", METHODS)
def test_fuse_1000_identical_sources_equals_exact_result(method):
    m = AGREEING[0]
    out = fuse([m] * 1000, method)
    np.testing.assert_allclose(out.values, exact_power(m.values, 1000, 3), rtol=0, atol=1e-9)
    assert abs(out.values.sum() - 1.0) < 1e-12
    # the same through the batched kernel, two batch items at once
    x = np.stack([np.stack([v.values] * 1000) for v in AGREEING])
    batch = fuse_arrays(x, ABC, method)
    for v, row in zip(AGREEING, batch, strict=True):
        np.testing.assert_allclose(row, exact_power(v.values, 1000, 3), atol=1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_time_fusion_window_as_long_as_the_sequence(method):
    m = AGREEING[1]
    res = time_fusion([m] * 1000, ts=1000, method=method)
    sums = res.per_frame.values.sum(axis=1)
    np.testing.assert_allclose(sums, 1.0, atol=1e-12)
    for t in (0, 1, 7, 99, 999):  # window t is the whole sequence so far, t + 1 copies
        want = exact_power(m.values, t + 1, 3)
        np.testing.assert_allclose(res.per_frame.values[t], want, atol=1e-9, err_msg=f"t={t}")
    # a window shorter than the sequence: every full window is 60 copies
    short = time_fusion([m] * 300, ts=60, method=method)
    np.testing.assert_allclose(short.fused.values, exact_power(m.values, 60, 3), atol=1e-9)


def test_many_dempster_combinations_stay_normalised_on_a_trace():
    # the trace: the running total of 100 sequential combinations
    m = AGREEING[0]
    run = m.values
    for _ in range(99):
        run, k = Kn.dempster(run, m.values, ABC)
        assert abs(run.sum() - 1.0) < 1e-14
        assert 0 <= k < 1


def random_mass(draw, size: int, common: int) -> np.ndarray:
    """A mass with 1-4 focal sets, one of them containing ``common`` (so sources agree)."""
    n_sub = 1 << size
    sets = draw(st.lists(st.integers(1, n_sub - 1), min_size=0, max_size=3))
    sets.append(common | draw(st.integers(0, n_sub - 1)))
    v = np.zeros(n_sub)
    for a in sets:
        v[a] += draw(st.floats(0.05, 1.0))
    return v / v.sum()


@st.composite
def agreeing_sources(draw, max_n: int = 300):
    size = draw(st.integers(2, 4))
    common = 1 << draw(st.integers(0, size - 1))
    n = draw(st.integers(1, max_n))
    k = draw(st.integers(1, 4))  # a few distinct sources, repeated in a random order
    base = [random_mass(draw, size, common) for _ in range(k)]
    order = draw(st.lists(st.integers(0, k - 1), min_size=n, max_size=n))
    return size, np.stack([base[i] for i in order])


@settings(max_examples=30, deadline=None)
@given(agreeing_sources(), st.sampled_from(METHODS))
def test_hundreds_of_agreeing_sources_never_total_conflict(data, method):
    size, x = data
    frame = Frame("ABCD"[:size])
    masses = [MassFunction(frame, v) for v in x]
    out = fuse(masses, method)  # every source gives mass to a set holding `common`
    assert abs(out.values.sum() - 1.0) < 1e-12 and np.all(out.values >= 0)
    if method == "dempster":
        want = exact_dempster(list(x), size)
    elif method == "proposed":
        want = exact_power(space_fusion(masses).modified.values, len(x), size)
    elif method == "murphy":
        want = exact_power(x.mean(axis=0), len(x), size)
    else:
        from agbot_lite.evidence.rules import deng_weights

        want = exact_power(deng_weights(x, frame) @ x, len(x), size)
    np.testing.assert_allclose(out.values, want, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(agreeing_sources(max_n=150), st.sampled_from(METHODS), st.data())
def test_sliding_windows_of_any_length_equal_each_window_fused_alone(data, method, draw):
    size, x = data
    frame = Frame("ABCD"[:size])
    t_len = len(x)
    ts = draw.draw(st.integers(1, t_len + 3))
    out = sliding_fusion_arrays(x, frame, ts, method)
    np.testing.assert_allclose(out.sum(axis=-1), 1.0, atol=1e-12)
    for t in {0, t_len // 2, t_len - 1, min(ts, t_len) - 1}:
        alone = fuse_arrays(x[max(0, t - ts + 1) : t + 1], frame, method)
        np.testing.assert_allclose(out[t], alone, atol=1e-12, err_msg=f"t={t}, ts={ts}")


def test_fuse_reads_an_iterator_once():
    m1 = MassFunction(ABC, {"A": 0.41, "B": 0.29, "C": 0.30})
    m3 = MassFunction(ABC, {"A": 0.58, "B": 0.07, "AC": 0.35})
    for method in METHODS:
        assert fuse(iter([m1, m3]), method).allclose(fuse([m1, m3], method), atol=0)
    np.testing.assert_array_equal(distance_matrix(iter([m1, m3])), distance_matrix([m1, m3]))
    with pytest.raises(EvidenceError, match="at least one"):
        fuse(iter([]))


def test_batch_total_conflict_names_the_item_in_plain_numbers():
    good = np.array([0, 0.5, 0.5, 0, 0, 0, 0, 0])
    x1 = np.stack([good, np.eye(8)[1], good])
    x2 = np.stack([good, np.eye(8)[4], good])
    with pytest.raises(TotalConflictError, match=r"\(batch index 1\)") as err:
        Kn.dempster(x1, x2, ABC)
    assert "np." not in str(err.value)
    with pytest.raises(TotalConflictError, match=r"\(batch index 0, 1\)"):
        Kn.dempster(x1[None], x2[None], ABC)


BIG = Frame([f"h{i}" for i in range(16)])


@pytest.mark.parametrize(
    "call",
    [
        lambda a, b: jousselme(a, b),
        lambda a, b: distance_matrix([a, b]),
        lambda a, b: space_fusion([a, b]),
        lambda a, b: fuse([a, b], "deng"),
        lambda a, b: fuse([a, b], "proposed"),
        lambda a, b: time_fusion([a, b], 2),
        lambda a, b: time_fusion([a, b], 2, method="deng"),
    ],
)
def test_distance_on_a_too_large_frame_fails_up_front(call):
    a = MassFunction(BIG, {"h0": 0.5, "Θ": 0.5})
    b = MassFunction(BIG, {"h1": 0.5, "Θ": 0.5})
    with pytest.raises(EvidenceError, match=r"at most 12 hypotheses") as err:
        call(a, b)
    assert "16 hypotheses" in str(err.value) and "32 GiB" in str(err.value)
    assert "jaccard" not in BIG.__dict__  # nothing was allocated
    # the rules that need no distance still work on that frame
    assert fuse([a, b], "dempster")["Θ"] == pytest.approx(1 / 3)
    assert fuse([a, b], "murphy").values.sum() == pytest.approx(1.0)
