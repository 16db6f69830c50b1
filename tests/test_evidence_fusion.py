"""The eight-step space fusion (§6.5), time fusion (§6.6) and space-time fusion (fig. 6.9)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agbot_lite.evidence import (
    EvidenceError,
    Frame,
    MassBatch,
    MassFunction,
    SpaceTimeFusion,
    TimeFusion,
    combine,
    fuse,
    space_fusion,
    space_time_fusion,
    time_fusion,
)
from agbot_lite.evidence import reference as ref
from agbot_lite.evidence.fusion import eight_step_arrays, sliding_fusion_arrays

ABC = Frame("ABC")


def to_ref(v):
    return {ABC.subset(int(a)): float(v[a]) for a in np.flatnonzero(v)}


def ref_vec(d):
    v = np.zeros(8)
    for k, x in d.items():
        v[ABC.mask(tuple(k))] = x
    return v


def rand_masses(rng, n, shape=()):
    x = rng.dirichlet(np.full(7, 0.6), size=shape + (n,))
    return np.concatenate([np.zeros(shape + (n, 1)), x], axis=-1)


def test_steps_are_consistent_on_a_faulty_sensor():
    good = [
        MassFunction(ABC, {"A": 0.7, "B": 0.2, "C": 0.1}),
        MassFunction(ABC, {"A": 0.6, "B": 0.3, "AC": 0.1}),
        MassFunction(ABC, {"A": 0.8, "B": 0.1, "C": 0.1}),
    ]
    bad = MassFunction(ABC, {"B": 0.9, "C": 0.1})
    r = space_fusion([*good, bad])
    # step 2-4
    np.testing.assert_allclose(r.distances, r.distances.T)
    np.testing.assert_allclose(r.d, r.distances.sum(axis=1))
    assert r.d_mean == pytest.approx(r.d.mean())
    # step 5-6: the faulty sensor is the only incredible one and gets the smallest weight
    assert r.incredible.tolist() == [3]
    assert list(r.penalties) == [3] and sorted(r.rewards) == [0, 1, 2]
    np.testing.assert_allclose(r.entropies_normalized.sum(), 1.0)
    assert r.weights.sum() == pytest.approx(1.0)
    assert int(np.argmin(r.weights)) == 3
    expected_scores = np.where(
        r.credible, -np.log(r.entropies_normalized), -np.log(1 - r.entropies_normalized)
    )
    np.testing.assert_allclose(r.scores, expected_scores)
    # step 7: weighted average
    np.testing.assert_allclose(r.modified.values, r.weights @ r.inputs.values)
    # step 8: n-1 combinations, each of the running result with the modified evidence
    assert len(r.history) == 3
    run = combine(r.modified, r.modified)
    assert r.history[0].allclose(run)
    for k in (1, 2):
        run = combine(run, r.modified)
        assert r.history[k].allclose(run)
    assert r.fused.allclose(r.history[-1])
    # and not with itself: (m⊕m)⊕(m⊕m) differs from m⊕m⊕m
    wrong = combine(r.history[0], r.history[0])
    assert not wrong.allclose(r.history[1], atol=1e-4)
    assert r.fused.decision() == "A"
    assert fuse([*good, bad], "dempster")["A"] == 0.0  # Dempster's one ballot veto
    rows = r.summary()
    assert rows[3]["credible"] is False and rows[0]["sensor"] == 1


def test_single_sensor_and_identical_sensors():
    m = MassFunction(ABC, {"A": 0.5, "B": 0.3, "Θ": 0.2})
    r = space_fusion([m])
    assert r.fused == m and r.history == () and r.weights.tolist() == [1.0]
    r2 = space_fusion([m, m, m])
    np.testing.assert_allclose(r2.weights, 1 / 3)
    assert r2.fused.allclose(combine(combine(m, m), m))


def test_certain_sensors_keep_finite_weights():
    a = MassFunction(ABC, {"A": 1.0})
    r = space_fusion([a, a, MassFunction(ABC, {"B": 1.0})])
    assert np.all(np.isfinite(r.weights)) and r.fused.decision() == "A"


def test_bad_inputs():
    with pytest.raises(EvidenceError, match="at least one"):
        space_fusion([])
    with pytest.raises(EvidenceError, match="different frames"):
        space_fusion([MassFunction("AB", {"A": 1}), MassFunction("AC", {"A": 1})])
    m = MassFunction(ABC, {"A": 1})
    with pytest.raises(EvidenceError, match="entropies"):
        space_fusion([m, m], entropies=[1.0])
    with pytest.raises(EvidenceError, match="closed-world"):
        space_fusion([MassFunction(ABC, {"∅": 0.5, "A": 0.5}, allow_empty=True)])
    with pytest.raises(EvidenceError, match="ts"):
        time_fusion([m, m], 0)
    with pytest.raises(EvidenceError, match="unknown fusion method"):
        time_fusion([m, m], 2, method="bayes")
    # eps=NaN surfaced as a "total conflict"; 0 or -1 let a certain sensor's weight go infinite
    for eps in (float("nan"), 0.0, -1.0, True):  # True was a floor of 1
        with pytest.raises(EvidenceError, match="eps"):
            space_fusion([m, m, MassFunction(ABC, {"B": 1.0})], eps=eps)
        with pytest.raises(EvidenceError, match="eps"):
            time_fusion([m, m], 2, eps=eps)
        # accepted at construction, failing only at the first update
        with pytest.raises(EvidenceError, match=r"eps \(entropy floor\) must be a finite"):
            TimeFusion(2, eps=eps)
        with pytest.raises(EvidenceError, match="eps"):  # checked for every method
            time_fusion([m, m], 2, method="dempster", eps=eps)


@pytest.mark.parametrize("make, error, match", [
    # accepted, failing only at the first update
    (lambda m: TimeFusion(2, foo=1), TypeError,
     r"TimeFusion got unexpected keyword argument\(s\) \['foo'\]; it accepts \['entropy_kind', "
     r"'eps'\]"),
    (lambda m: TimeFusion(2, method="murphy", entropy_kind="renyi"), EvidenceError,
     "unknown entropy kind 'renyi'"),
    (lambda m: TimeFusion(2, entropies=[1.0, 1.0]), TypeError, r"\['entropies'\]"),
    # silently ignored
    (lambda m: time_fusion([m] * 4, 2, method="dempster", foo=1), TypeError,
     r"time_fusion got unexpected keyword argument\(s\) \['foo'\]"),
    (lambda m: time_fusion([m] * 4, 2, entropy_kind="renyi"), EvidenceError, "entropy kind"),
    # "need 2 entropies (one per sensor)": the window's count, not the sequence's
    (lambda m: time_fusion([m] * 4, 2, entropies=np.ones(3)), EvidenceError,
     r"time_fusion: entropies must have shape \(4,\), one per frame of the sequence, got "
     r"shape \(3,\)"),
])
def test_time_fusion_keywords_are_checked_when_given(make, error, match):
    with pytest.raises(error, match=match):
        make(MassFunction(ABC, {"A": 0.6, "AB": 0.4}))


def test_time_fusion_takes_one_entropy_per_frame():
    seq = [MassFunction(ABC, s) for s in ({"A": 0.8, "ABC": 0.2}, {"B": 0.7, "ABC": 0.3},
                                          {"A": 0.6, "BC": 0.4}, {"A": 0.9, "C": 0.1})]
    entropies = np.array([0.5, 1.0, 1.5, 2.0])
    res = time_fusion(seq, 2, entropies=entropies)  # raised "need 2 entropies (one per sensor)"
    window = space_fusion(seq[2:], entropies=entropies[2:])
    assert res.last_window.entropies.tolist() == [1.5, 2.0]
    np.testing.assert_allclose(res.fused.values, window.fused.values, atol=1e-12)
    assert not np.allclose(res.fused.values, time_fusion(seq, 2).fused.values)


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 6), st.integers(0, 10_000))
def test_batched_eight_steps_match_reference(n, seed):
    x = rand_masses(np.random.default_rng(seed), n)
    ours = eight_step_arrays(x, ABC)["fused"]
    theirs = ref_vec(ref.eight_step([to_ref(v) for v in x], frozenset("ABC")))
    np.testing.assert_allclose(ours, theirs, atol=1e-10)
    assert ours.sum() == pytest.approx(1.0)


def test_batch_axis_equals_one_at_a_time():
    x = rand_masses(np.random.default_rng(3), 4, (20,))
    batch = eight_step_arrays(x, ABC)["fused"]
    for i in range(20):
        np.testing.assert_allclose(batch[i], space_fusion(MassBatch(ABC, x[i])).fused.values)


def test_time_fusion_windows_and_streaming():
    rng = np.random.default_rng(5)
    seq = MassBatch(ABC, rand_masses(rng, 12))
    ts = 4
    res = time_fusion(seq, ts)
    assert len(res.per_frame) == 12 and res.ts == ts
    for t in range(12):
        window = MassBatch(ABC, seq.values[max(0, t - ts + 1) : t + 1])
        assert res.per_frame[t].allclose(space_fusion(window).fused, atol=1e-12)
    assert res.per_frame[0].allclose(seq[0])
    assert res.fused.allclose(res.per_frame[11])
    assert res.last_window is not None and len(res.last_window.inputs) == ts
    stream = TimeFusion(ts)
    for t in range(12):
        out = stream.update(seq[t])
        assert out.allclose(res.per_frame[t], atol=1e-12)
    assert len(stream.window) == ts
    # other methods through the same sliding window
    murphy = time_fusion(seq, 3, method="murphy")
    assert murphy.per_frame[5].allclose(fuse(list(seq)[3:6], "murphy"), atol=1e-12)


def test_space_time_equals_reference_and_streaming():
    rng = np.random.default_rng(7)
    streams = [MassBatch(ABC, rand_masses(rng, 9)) for _ in range(3)]
    res = space_time_fusion(streams, ts=3)
    theirs = ref.space_time([[to_ref(v) for v in s.values] for s in streams], frozenset("ABC"), 3)
    for t in range(9):
        np.testing.assert_allclose(res.per_frame.values[t], ref_vec(theirs[t]), atol=1e-10)
    # time first: each sensor's column equals its own time fusion
    for s, stream in enumerate(streams):
        np.testing.assert_allclose(res.time_fused[s], time_fusion(stream, 3).per_frame.values)
    live = SpaceTimeFusion(ts=3)
    for t in range(9):
        step = live.update([s[t] for s in streams])
        assert step.fused.allclose(res.per_frame[t], atol=1e-12)
        assert len(step.time_fused) == 3
    with pytest.raises(EvidenceError, match="expected 3 sensors"):
        live.update([streams[0][0]])
    fast = SpaceTimeFusion(ts=3, method="murphy")
    murphy = space_time_fusion(streams, ts=3, method="murphy")
    for t in range(9):
        out = fast.update_array(np.stack([s.values[t] for s in streams]), ABC)
        np.testing.assert_allclose(out, murphy.per_frame.values[t], atol=1e-12)
    assert res.decisions().shape == (9,)


def test_sliding_fusion_arrays_short_sequence():
    x = rand_masses(np.random.default_rng(0), 2)
    out = sliding_fusion_arrays(x, ABC, ts=5)
    np.testing.assert_allclose(out[0], x[0])
    np.testing.assert_allclose(out[1], eight_step_arrays(x, ABC)["fused"])


@pytest.mark.parametrize("method", ["dempster", "murphy", "deng", "proposed"])
def test_fuse_of_one_mass_function_instead_of_a_list_asks_for_a_sequence(method):
    m = MassFunction("ABC", {"A": 0.6, "AB": 0.3, "Θ": 0.1})
    with pytest.raises(TypeError, match="fuse needs a sequence of MassFunction"):
        fuse(m, method)  # was 'bitmask 8 is outside the power set'
    assert fuse([m], method) is m


@pytest.mark.parametrize("method", ["proposed", "murphy"])
def test_streaming_update_array_keeps_its_own_copy_of_each_frame(method):
    """A pipeline that refills one buffer every frame rewrote the windows' earlier frames:
    update_array kept a reference to the caller's array, not its values."""
    seq = rand_masses(np.random.default_rng(11), 4)
    sensors = rand_masses(np.random.default_rng(12), 3, (4,))  # (frames, sensors, K)
    tf, fresh = TimeFusion(3, method=method), TimeFusion(3, method=method)
    stf, stf_fresh = SpaceTimeFusion(3, method=method), SpaceTimeFusion(3, method=method)
    buf, buf2 = np.empty(8), np.empty((3, 8))
    for t in range(4):
        buf[:] = seq[t]
        buf2[:] = sensors[t]
        np.testing.assert_allclose(tf.update_array(buf, ABC),
                                   fresh.update_array(seq[t].copy(), ABC), atol=1e-12)
        np.testing.assert_allclose(stf.update_array(buf2, ABC),
                                   stf_fresh.update_array(sensors[t].copy(), ABC), atol=1e-12)
    np.testing.assert_array_equal(np.stack([m.values for m in tf.window]), seq[1:])


@pytest.mark.parametrize("change, match", [
    (lambda v: np.full(8, np.nan), "masses must be finite"),  # fused into all zeros
    (lambda v: v * 0.5, "masses must sum to 1"),  # fused as given
    (lambda v: np.r_[0.5, 0.5 * v[1:] / v[1:].sum()], r"closed-world \(m\(∅\) = 0\)"),
    (lambda v: np.r_[-0.2, 1.2, np.zeros(6)], "non-negative"),
    (lambda v: v.astype(str), "must be numbers"),  # parsed
    (lambda v: v[:7], r"expected mass vectors of shape .* 2\*\*M = 8"),  # numpy's stack error
])
def test_streaming_update_array_checks_its_mass_vectors(change, match):
    """update_array took any array: NaN came out as an all-zero vector, masses summing to 0.5
    or on the empty set were fused as given, strings parsed, silently."""
    good = rand_masses(np.random.default_rng(3), 2)
    tf, stf = TimeFusion(2), SpaceTimeFusion(2)
    with pytest.raises(EvidenceError, match=f"TimeFusion.update_array: .*{match}"):
        tf.update_array(change(good[0]), ABC)
    with pytest.raises(EvidenceError, match=f"SpaceTimeFusion.update_array: .*{match}"):
        stf.update_array(np.stack([change(good[1]), change(good[0])]), ABC)
    assert len(tf.window) == 0  # nothing was added
    tf.update_array(good[0], ABC)
    with pytest.raises(EvidenceError, match="frame changed"):
        tf.update_array(np.r_[0.0, 1.0, 0.0, 0.0], Frame("AB"))
    with pytest.raises(EvidenceError, match="frame must be a Frame"):
        TimeFusion(2).update_array(good[0], "ABC")


@pytest.mark.parametrize("bad, match", [
    (np.nan, r"finite.*sensor 1, frame 2"),  # was 'given entropies must be finite'
    (-0.5, r"negative.*sensor 1, frame 2"),  # fused into a decision silently
    (0.5, r"sum to 1.*sensor 1, frame 2"),  # masses summing to 1.5, fused silently
])
def test_space_time_fusion_checks_an_array_of_streams(bad, match):
    x = np.tile(ref_vec({frozenset("A"): 0.6, frozenset("ABC"): 0.4}), (2, 3, 1))
    assert space_time_fusion((x, ABC), ts=2, method="murphy").fused.decision() == "A"
    x[1, 2, 2] = bad
    for method in ("proposed", "murphy", "dempster"):
        with pytest.raises(EvidenceError, match=match):
            space_time_fusion((x, ABC), ts=2, method=method)


@pytest.mark.parametrize("entropies", [["0.5", "0.2"], [True, False], np.array([1, 0], dtype=bool)])
def test_given_entropies_must_be_numbers(entropies):
    """Numeric strings were parsed, and True/False read as entropies 1 and 0, silently."""
    a, b = MassFunction(ABC, {"A": 0.7, "B": 0.3}), MassFunction(ABC, {"A": 0.2, "AB": 0.8})
    with pytest.raises(EvidenceError, match="entropies must be numbers"):
        space_fusion([a, b], entropies=entropies)
    with pytest.raises(EvidenceError, match="entropies must be numbers"):
        time_fusion([a, b], 2, entropies=entropies)
    assert space_fusion([a, b], entropies=[0.5, 0.2]).entropies.tolist() == [0.5, 0.2]


def test_reset_forgets_the_frame_too():
    """After reset() a stream over another frame starts afresh: the old frame was kept, so
    the first mass over the new frame was refused as "frame changed"."""
    ab = Frame("AB")
    m_abc = MassFunction(ABC, {"A": 0.6, "ABC": 0.4})
    m_ab = MassFunction(ab, {"A": 0.7, "AB": 0.3})
    tf = TimeFusion(2)
    tf.update(m_abc)
    with pytest.raises(EvidenceError, match="frame changed"):  # without a reset: refused
        tf.update(m_ab)
    tf.reset()
    assert tf.frame is None and tf.window == ()
    assert tf.update(m_ab).allclose(m_ab)
    assert tf.frame == ab
    stf = SpaceTimeFusion(2)
    stf.update([m_abc, m_abc])
    with pytest.raises(EvidenceError, match="frame changed"):
        stf.update([m_ab, m_ab])
    stf.reset()
    assert stf.frame is None
    assert stf.update([m_ab, m_ab]).fused.frame == ab
