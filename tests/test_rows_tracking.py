"""Kalman tracking of row centres (agbot_lite.rows.tracking)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.tracking import (
    A,
    H,
    KalmanCV,
    RowCenterTracker,
    cv_axis_step,
    measurement_noise,
    process_noise,
    synthetic_centres,
    tracking_errors,
)


def test_model_matrices_are_the_thesis_ones():
    assert np.array_equal(A, [[1, 0, 1, 0], [0, 1, 0, 1], [0, 0, 1, 0], [0, 0, 0, 1]])
    assert np.array_equal(H, [[1, 0, 0, 0], [0, 1, 0, 0]])
    Q = process_noise(2.0)
    assert np.allclose(Q, Q.T) and np.all(np.linalg.eigvalsh(Q) >= -1e-12)
    assert Q[0, 2] == pytest.approx(2.0) and Q[0, 1] == 0  # x and y do not mix
    assert np.allclose(measurement_noise(3.0), 9 * np.eye(2))
    with pytest.raises(ValueError, match="measurement noise"):
        measurement_noise(0)


def test_written_out_axis_step_matches_the_matrix_filter():
    rng = np.random.default_rng(0)
    q, r = 0.7, 2.5
    kf = KalmanCV([100.0, 50.0], q=q, r=r, p0_velocity=10.0)
    state = [100.0, 0.0, r**2, 0.0, 100.0]  # x axis: pos, vel, p11, p12, p22
    for k in range(30):
        z = np.array([100 + 2 * k, 50]) + rng.normal(0, r, 2)
        skip = k % 7 == 3
        kf.predict()
        if not skip:
            kf.update(z)
        state = cv_axis_step(*state, None if skip else z[0], q, r)
        assert kf.x[0] == pytest.approx(state[0]) and kf.x[2] == pytest.approx(state[1])
        assert kf.P[0, 0] == pytest.approx(state[2]) and kf.P[0, 2] == pytest.approx(state[3])
        assert kf.P[2, 2] == pytest.approx(state[4])


def test_filter_learns_a_constant_velocity():
    kf = KalmanCV([0.0, 0.0], q=0.01, r=1.0)
    for k in range(1, 60):
        kf.predict()
        kf.update([3.0 * k, -1.0 * k])
    assert np.allclose(kf.x[2:], [3.0, -1.0], atol=0.05)
    assert np.allclose(kf.predict(), [180.0, -60.0], atol=0.5)


def test_tracker_births_associates_and_kills_tracks():
    tracker = RowCenterTracker(q=0.5, r=2.0, gate=15, max_misses=2, min_hits=2)
    first = tracker.step([[100, 50], [160, 50]])
    assert len(first) == 2 and not any(e.confirmed for e in first)
    ids = {e.id for e in first}
    second = tracker.step([[161, 50], [101, 50]])  # order swapped: association by distance
    assert {e.id for e in second} == ids and all(e.confirmed for e in second)
    by_id = {e.id: e.position[0] for e in second}
    assert sorted(by_id.values())[0] == pytest.approx(100.5, abs=1.0)
    tracker.step([[101, 50]])  # the right row is missed ...
    tracker.step([[101, 50]])
    assert len(tracker.tracks) == 2
    tracker.step([[101, 50]])  # ... three times: its track dies
    assert len(tracker.tracks) == 1
    tracker.step([[101, 50], [250, 50]])  # a new row far away is born
    assert len(tracker.tracks) == 2


def test_tracked_centres_beat_raw_detections_on_a_shaky_drive():
    seq = synthetic_centres(n_frames=120, vibration=4.0, dropout=0.2, seed=3)
    errors = tracking_errors(seq, RowCenterTracker(q=0.2, r=4.0))
    assert errors.tracked_rmse < 0.8 * errors.raw_rmse
    assert errors.coverage[1] > 0.95
    # with almost no vibration the filter has nothing to gain
    calm = synthetic_centres(n_frames=60, vibration=0.01, dropout=0.0, false_rate=0.0)
    e = tracking_errors(calm, RowCenterTracker(q=0.2, r=4.0))
    assert e.raw_rmse < 0.05


@pytest.mark.parametrize("bad, match", [
    (dict(q=-1.0), "process noise q"),
    (dict(r=0.0), "measurement noise r"),
    (dict(q=float("nan")), "finite"),
    (dict(gate=float("nan")), "gate"),
    (dict(gate=float("inf")), "gate"),
    (dict(gate=None), "gate must be a finite positive distance"),
    (dict(gate="20"), "gate must be a finite positive distance"),
    (dict(max_misses=1.5), "max_misses must be an integer"),
    (dict(min_hits=0), "min_hits must be an integer >= 1"),
])
def test_tracker_checks_its_noise_when_built_not_at_the_first_track(bad, match):
    with pytest.raises(ValueError, match=match):
        RowCenterTracker(**bad)


def test_tracker_step_refuses_detections_that_are_not_n_by_2():
    tracker = RowCenterTracker()
    assert len(tracker.step([[10.0, 100.0], [70.0, 100.0]])) == 2
    assert len(tracker.step(np.array([12.0, 100.0]))) == 2  # one (2,) centre is one point
    assert len(tracker.step([])) == 2  # none: both coast
    for bad in (np.zeros((2, 3)), np.zeros((3, 2, 2))):
        with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
            tracker.step(bad)
    with pytest.raises(ValueError, match="1 of the 2 centres hold NaN"):
        tracker.step([[np.nan, 1.0], [3.0, 4.0]])


def test_kalman_and_synthetic_centres_refuse_values_outside_their_range():
    with pytest.raises(ValueError, match="p0_velocity"):
        KalmanCV([1.0, 2.0], p0_velocity=0.0)
    with pytest.raises(ValueError, match="finite"):
        KalmanCV([np.inf, 2.0])
    for name in ("dropout", "false_rate"):
        with pytest.raises(ValueError, match=name):
            synthetic_centres(**{name: 1.5})
    assert all(len(d) == 0 for d in synthetic_centres(10, dropout=1.0, false_rate=0.0).detections)


@pytest.mark.parametrize("call, match", [
    (lambda: process_noise(float("nan")), "process noise q"),
    (lambda: process_noise(float("inf")), "process noise q"),
    (lambda: measurement_noise(float("nan")), "measurement noise r"),
    (lambda: measurement_noise(float("inf")), "measurement noise r"),
    (lambda: KalmanCV([1.0, 2.0], q=float("nan")), "process noise q"),
    (lambda: KalmanCV([1.0, 2.0], q=float("inf")), "process noise q"),
    (lambda: KalmanCV([1.0, 2.0], r=float("nan")), "measurement noise r"),
    (lambda: KalmanCV([1.0, 2.0], r=float("inf")), "measurement noise r"),
    (lambda: RowCenterTracker(q="1"), "process noise q"),
])
def test_kalman_noise_must_be_finite_not_a_nan_that_poisons_every_later_estimate(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize("z", [[np.nan, np.nan], [np.inf, 1.0], 5.0, [1.0, 2.0, 3.0], None])
def test_kalman_update_refuses_a_measurement_that_is_not_a_finite_pair(z):
    kf = KalmanCV([100.0, 50.0])
    kf.predict()
    before = kf.x.copy(), kf.P.copy()
    with pytest.raises(ValueError, match=r"z must be a finite .* shape \(2,\).*predict\(\) only"):
        kf.update(z)
    np.testing.assert_array_equal(kf.x, before[0])  # the filter is not poisoned
    np.testing.assert_array_equal(kf.P, before[1])
    kf.predict()
    assert np.isfinite(kf.update([101.0, 50.0])).all()


@pytest.mark.parametrize("bad, match", [
    (dict(spacing=float("nan")), "spacing"), (dict(spacing=-1.0), "spacing"),
    (dict(turn=float("inf")), "turn"), (dict(vibration=float("nan")), "vibration"),
    (dict(vibration=-1.0), "vibration"), (dict(n_frames=2.5), "n_frames"),
    (dict(n_frames=float("nan")), "n_frames"), (dict(n_frames=1), "n_frames"),
    (dict(n_rows=1.5), "n_rows"), (dict(n_rows=0), "n_rows"), (dict(seed=-1), "seed"),
    (dict(seed=1.5), "seed"), (dict(width=float("nan")), "width"), (dict(y=float("nan")), "y"),
    (dict(dropout=float("nan")), "dropout"),
])
def test_synthetic_centres_names_the_argument_instead_of_nan_truth_or_a_numpy_error(bad, match):
    with pytest.raises(ValueError, match=rf"^synthetic_centres: {match} must be"):
        synthetic_centres(**bad)


@pytest.mark.parametrize("radius", [float("nan"), float("inf"), -1.0, 0.0])
def test_tracking_errors_refuses_a_match_radius_that_matches_nothing(radius):
    with pytest.raises(ValueError, match="tracking_errors: match_radius must be"):
        tracking_errors(synthetic_centres(10), RowCenterTracker(), match_radius=radius)


def test_tracking_errors_refuses_coincident_true_rows_that_make_the_default_radius_0():
    seq = synthetic_centres(10, n_rows=2, spacing=0.0)
    with pytest.raises(ValueError, match="same place.*match_radius"):
        tracking_errors(seq, RowCenterTracker())
    assert np.isfinite(tracking_errors(seq, RowCenterTracker(), match_radius=10.0).raw_rmse)


def test_tracker_pairs_within_the_gate_even_where_the_cheapest_full_pairing_does_not():
    # tracks at x = 0 and 40; detections at 19 (within the gate of the first track) and
    # -60 (within none).  Pairing every track costs least as 0 <-> -60 and 40 <-> 19 (60 +
    # 21 < 19 + 100), both beyond the gate: the Hungarian algorithm must run on the gated
    # costs, or the first track misses the detection it should take and 19 starts a track
    tracker = RowCenterTracker(q=0.5, r=2.0, gate=20, min_hits=1)
    ids = [e.id for e in tracker.step([[0.0, 100.0], [40.0, 100.0]])]
    out = {e.id: e for e in tracker.step([[19.0, 100.0], [-60.0, 100.0]])}
    assert out[ids[0]].measured and not out[ids[1]].measured
    assert len(out) == 3  # the two tracks and one birth (at -60)
    assert {e.id for e in out.values() if e.id not in ids} == {2}
    assert 0.0 < out[ids[0]].position[0] < 19.0
    # pairings found on the gated costs are as many as the most possible, each within gate
    from scipy.optimize import linear_sum_assignment

    rng = np.random.default_rng(4)
    for _ in range(50):
        tracker = RowCenterTracker(q=0.5, r=2.0, gate=20, min_hits=1)
        tracks = rng.uniform(0, 200, (5, 2))
        old = {e.id for e in tracker.step(tracks)}
        predicted = np.array([t.kf.x[:2] + t.kf.x[2:] for t in tracker.tracks])
        dets = rng.uniform(0, 200, (5, 2))
        cost = np.linalg.norm(predicted[:, None] - dets[None], axis=2)
        r, c = linear_sum_assignment(np.where(cost <= 20, 0.0, 1.0))
        most = int(np.sum(cost[r, c] <= 20))
        out = tracker.step(dets)
        assert sum(e.measured for e in out if e.id in old) == most
